"""Train sb3-contrib's MaskablePPO to fold a dog face (simple tier) on ``Origami-v0``.

Choices (kept small so that it learns on 2 CPU cores in a few minutes):

* one training instance of the dog face category (4 folds + stop), the op vocabulary of
  the simple tier (``valley``, ``mountain``, ``stop``), caps ``n_max=16``, ``e_max=24``,
  ``max_episode_steps=8``, a step cost of 0.01 (the other reward weights at their defaults); the default observation (not goal-conditioned: the agent sees
  the CP with its labels z₀, not α*);
* :class:`fold_env.envs.JointDiscreteActions`: one ``Discrete`` action per distinct token
  action (1,537 here) with the *exact* simulator mask, so MaskablePPO never proposes an
  invalid fold;
* the graph features extractor :class:`agents.sb3_graph.OrigamiGraphExtractor`;
* a reverse curriculum (``--expert-starts 0.5``): half the training episodes start from a
  random state of the expert's trajectory (``env.set_state``), so the success bonus is
  met early. Without it (``--expert-starts 0``; 6-step limit, no step cost) 4,000 steps
  ended at 0/10 successes with the greedy policy folding ~7 of 9 creases right.
  Evaluation always starts from the unfolded sheet;
* :class:`FlatFoldsOnly`: the partial angles masked out (a flat model needs 180° folds).

Measured on the project's 2-core CPU machine (shared, noisy), seed 0, defaults, torch 1
thread, on 2026-12-25 (commit ``3b4b817``): 8,000 steps of training took 105 s (112 s in
a second run with the same result: seeded runs repeat exactly; about 75 env steps/s,
dominated by exact masks of newly visited states, cached after). The greedy policy then
folds the dog face from the unfolded sheet in 4 folds and ``stop`` (return 1.95), which
is 10/10 evaluation episodes (a deterministic policy on one instance, so in effect one
trajectory). It found its own program (valley e13, valley e15 as a flap, valley e5,
mountain e12), not the reference one. After partial angles landed (an earlier simulator)
the same defaults took 219 s for the same 10/10 with another program of its own (valley
e7, valley e3, mountain e8, mountain e12). The same run with every angle allowed (no
``FlatFoldsOnly``) ended at 0/10 after 687 s: the greedy policy re-opened a valley at
22.5° until the time limit. The uniform random valid agent: 0/10. Before partial angles
existed, 8,000 steps took 450 s for the same 10/10 (training success with the expert
starts 0.97 at 4,900 steps, 0.81 at the end); earlier settings failed (lr 3e-4, γ 0.99
and batch 64: 0/10 after 6,000 steps with the same curriculum).

    python examples/train_maskable_ppo.py [--timesteps 8000] [--seed 0] [--instance ID]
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
from fold_env.tasks import get_instance, list_instances

OPS = ("valley", "mountain", "stop")


class ExpertStateStarts(gym.Wrapper):
    """Reverse curriculum: with probability ``p`` an episode starts from a random state of
    the expert's trajectory (``set_state``) instead of the unfolded sheet, so the agent
    meets the success bonus early and learns the program backwards. Evaluation uses the
    plain env (``p = 0``: every episode from the unfolded sheet)."""

    def __init__(self, env: gym.Env, p: float) -> None:
        super().__init__(env)
        self.p = p

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        base = self.env.unwrapped
        if self.p > 0 and base.np_random.random() < self.p:
            states = get_instance(base.task.id).states  # start ... target
            base.set_state(states[int(base.np_random.integers(len(states)))])
            obs, info = base.observe()
        return obs, info

    def action_masks(self):
        return self.env.action_masks()


class FlatFoldsOnly(gym.Wrapper):
    """Masks out the partial angles (22.5 … 157.5°): the dog face is a flat model, and a
    policy that may open a fold part-way can stall in 3-D states (re-opening the same fold
    at the same angle is valid and changes nothing), which it did: 0/10 after 8,000 steps
    with every angle allowed. Only the 180° folds and ``stop`` stay."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        table = env.table
        self._flat = np.array(
            [table.action(k).angle in (None, 180.0) for k in range(len(table))], dtype=bool
        )

    def action_masks(self):
        return self.env.action_masks() & self._flat


def make_env(instance: str, rollout: int, p_expert_start: float = 0.0) -> gym.Env:
    env = gym.make(
        "Origami-v0",
        instance=instance,
        n_max=16,
        e_max=24,
        ops=OPS,
        max_episode_steps=8,
        horizon=8,
        reward={"step_cost": 0.01},
    )
    env = FlatFoldsOnly(JointDiscreteActions(env, rollout_size=rollout))
    return ExpertStateStarts(env, p_expert_start) if p_expert_start > 0 else env


def run_episode(env: gym.Env, choose, seed: int, show: bool = False) -> tuple[bool, int, float]:
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        action = choose(obs, env.action_masks())
        obs, r, term, trunc, info = env.step(action)
        total += r
        steps += 1
        if show:
            print(f"  {info['action']:72} {r:+.3f}  d={info['goal_distance']:.3f}")
        if term or trunc:
            return bool(info["success"]), steps, total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--timesteps", type=int, default=8000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--instance", default=None, help="an instance id (default: first dog face)")
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--verbose", type=int, default=1)
    ap.add_argument(
        "--expert-starts",
        type=float,
        default=0.5,
        help="probability that a training episode starts from an expert state (0: never)",
    )
    args = ap.parse_args()

    import torch
    from sb3_contrib import MaskablePPO

    from agents.sb3_graph import OrigamiGraphExtractor

    # One thread: the networks are tiny, and on a busy 2-core machine two torch threads
    # spin against each other (a 24x192 linear layer went from 0.07 ms to 14 ms).
    torch.set_num_threads(1)
    instance = args.instance or list_instances(category="dog_face", split="train")[0]
    n_steps = 128
    env = make_env(instance, rollout=n_steps)
    train_env = make_env(instance, rollout=n_steps, p_expert_start=args.expert_starts)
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
        train_env,
        n_steps=n_steps,
        batch_size=32,
        n_epochs=10,
        learning_rate=1e-3,
        gamma=0.95,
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

    print("greedy episode:")
    run_episode(env, greedy, seed=999, show=True)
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
