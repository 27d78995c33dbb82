"""A random agent on ``Origami-v0``: uniform over the exact valid actions of each state.

Shows the basic loop, the masks, the info fields and the text rendering. The default op
vocabulary is a cheap subset; ``--ops all`` uses every op (exact masks then also run the
compound ops' completion search on every seed: seconds per new state on a dog face).

    python examples/random_agent.py [--task dog_face] [--episodes 3] [--seed 0] [--ops all]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fold_env  # noqa: F401  (registers Origami-v0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="dog_face", help="instance id, category or tier")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ops", default="valley,mountain,unfold,turn_over,stop")
    args = ap.parse_args()

    ops = None if args.ops == "all" else tuple(args.ops.split(","))
    env = gym.make("Origami-v0", task=args.task, ops=ops, render_mode="ansi", max_episode_steps=10)
    rng = np.random.default_rng(args.seed)
    _obs, info = env.reset(seed=args.seed)
    for ep in range(args.episodes):
        print(f"=== episode {ep}: {info['instance']}")
        done = False
        total = 0.0
        while not done:
            base = env.unwrapped
            valid = base.valid_actions()  # exact: every one of these passes Level-0
            action = valid[int(rng.integers(len(valid)))]
            _obs, r, term, trunc, info = env.step(base.encode_action(action))
            total += r
            print(
                f"{action!s:28} reward {r:+.3f}  reason {info['reason']:10} "
                f"goal distance {info['goal_distance']:.3f}"
            )
            done = term or trunc
        print(env.render())
        print(f"return {total:+.3f}, success {info['success']}")
        _obs, info = env.reset()
    env.close()


if __name__ == "__main__":
    main()
