"""Train sb3-contrib's MaskablePPO to fold a dog face (simple tier) on ``Origami-v0``.

Choices (kept small so that it learns on 2 CPU cores in a few minutes):

* one training instance of the dog face category (4 folds + stop), the op vocabulary of
  the simple tier (``valley``, ``mountain``, ``stop``), caps ``n_max=16``, ``e_max=24``,
  ``max_episode_steps=6``; the default observation (not goal-conditioned: the agent sees
  the CP with its labels z₀, not α*);
* :class:`fold_env.envs.JointDiscreteActions`: one ``Discrete`` action per distinct token
  action (1,537 here) with the *exact* simulator mask, so MaskablePPO never proposes an
  invalid fold;
* the graph features extractor :class:`agents.sb3_graph.OrigamiGraphExtractor`.

Measured on the project's 2-core CPU machine (seed 0, defaults, torch 2 threads):
MEASURED_RESULT

    python examples/train_maskable_ppo.py [--timesteps 6000] [--seed 0] [--instance ID]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fold_env  # noqa: F401  (registers Origami-v0)
from fold_env.envs import JointDiscreteActions
from fold_env.tasks import list_instances

OPS = ("valley", "mountain", "stop")


def make_env(instance: str, rollout: int) -> gym.Env:
    env = gym.make(
        "Origami-v0",
        instance=instance,
        n_max=16,
        e_max=24,
        ops=OPS,
        max_episode_steps=6,
    )
    return JointDiscreteActions(env, rollout_size=rollout)


def run_episode(env: gym.Env, choose, seed: int) -> tuple[bool, int, float]:
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        action = choose(obs, env.action_masks())
        obs, r, term, trunc, info = env.step(action)
        total += r
        steps += 1
        if term or trunc:
            return bool(info["success"]), steps, total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--timesteps", type=int, default=6000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--instance", default=None, help="an instance id (default: first dog face)")
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--verbose", type=int, default=1)
    args = ap.parse_args()

    import torch
    from sb3_contrib import MaskablePPO

    from agents.sb3_graph import OrigamiGraphExtractor

    torch.set_num_threads(2)
    instance = args.instance or list_instances(category="dog_face", split="train")[0]
    n_steps = 256
    env = make_env(instance, rollout=n_steps)
    print(f"instance {instance}: {env.action_space.n} joint actions")

    # Baseline: uniform random over the valid actions.
    rng = np.random.default_rng(args.seed)

    def random_valid(_obs, mask):
        return int(rng.choice(np.flatnonzero(mask)))

    t0 = time.perf_counter()
    rand = [run_episode(env, random_valid, seed=i) for i in range(args.eval_episodes)]
    print(
        f"random valid agent: success {sum(s for s, _, _ in rand)}/{len(rand)} "
        f"({time.perf_counter() - t0:.1f} s)"
    )

    model = MaskablePPO(
        "MultiInputPolicy",
        env,
        n_steps=n_steps,
        batch_size=64,
        n_epochs=4,
        learning_rate=3e-4,
        gamma=0.99,
        ent_coef=0.01,
        policy_kwargs={
            "features_extractor_class": OrigamiGraphExtractor,
            "features_extractor_kwargs": {"hidden": 64, "layers": 2, "per_edge": 8},
            "net_arch": {"pi": [128], "vf": [128]},
        },
        seed=args.seed,
        verbose=args.verbose,
        device="cpu",
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    train_s = time.perf_counter() - t0

    def greedy(obs, mask):
        action, _ = model.predict(obs, action_masks=mask, deterministic=True)
        return int(action)

    ev = [run_episode(env, greedy, seed=1000 + i) for i in range(args.eval_episodes)]
    wins = sum(s for s, _, _ in ev)
    steps = np.mean([n for _, n, _ in ev])
    ret = np.mean([r for _, _, r in ev])
    stats = env.unwrapped.masker.stats
    print(
        f"MaskablePPO after {args.timesteps} steps ({train_s:.0f} s): success {wins}/{len(ev)}, "
        f"mean episode length {steps:.1f}, mean return {ret:.2f}"
    )
    print(f"mask computations: {stats['computed']} states, {stats['cache_hits']} cache hits")


if __name__ == "__main__":
    main()
