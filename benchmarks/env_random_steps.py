"""100,000 random unmasked steps over all tiers: nothing raises, invalid steps change nothing.

    python benchmarks/env_random_steps.py [--steps 100000] [--seed 0] [--pool N] [--write]

Uniform random ``MultiDiscrete`` actions (plus a share of malformed ones: wrong length,
out-of-range indices, NaN) in ``Origami-v0`` envs, one per tier (``tier=...``, train split,
caps large enough for every instance), reset at ``stop`` or after 32 steps with a new
seeded draw of the instance. Every step is checked: an invalid action must leave the state
object untouched and report a reason; any exception aborts the run. Prints the counts per
tier and reason and the steps/s; ``--write`` puts them in ``docs/benchmarks.md``. (A smaller
count runs in the tests: ``tests/envs/test_env.py``.)
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.report import write_section
from fold_env.envs.origami.env import OrigamiEnv
from fold_env.tasks import TIERS, list_instances

JUNK = ([1, 2], [99, 0, 0, 0, 0], [0, 10**6, 0, 0, 7], [np.nan] * 5, None, "valley")


def run_tier(tier: str, steps: int, seed: int, pool: int = 0) -> tuple[Counter, float, int]:
    env = OrigamiEnv(tier=tier, n_max=2048, e_max=4096, mask_in_obs=False)
    rng = np.random.default_rng(seed)
    ids = list_instances(tier=tier, split="train")
    # A new instance costs a build (line replay + grounding, seconds for complex ones), so
    # ``--pool N`` draws the episodes' instances from a seeded pool of N ids per tier.
    pool_ids = [ids[i] for i in rng.choice(len(ids), size=pool, replace=False)] if pool else []

    def reset() -> None:
        s = int(rng.integers(1 << 30))
        if pool_ids:
            env.reset(seed=s, options={"instance": pool_ids[int(rng.integers(len(pool_ids)))]})
        else:
            env.reset(seed=s)

    env.reset(seed=seed, options={"instance": pool_ids[0]} if pool_ids else None)
    env.action_space.seed(seed)
    reasons: Counter = Counter()
    resets = 1
    t0 = time.perf_counter()
    for k in range(steps):
        action = JUNK[k % len(JUNK)] if k % 50 == 49 else env.action_space.sample()
        before = env.state
        _, _, term, _, info = env.step(action)
        reasons[info["reason"]] += 1
        if not info["valid"]:
            assert env.state is before, (tier, k, info["reason"])
        if term or env.state.t >= 32:
            reset()
            resets += 1
    return reasons, time.perf_counter() - t0, resets


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=100_000, help="total over the tiers")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pool", type=int, default=0, help="instances per tier (0: the whole tier)")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    per = args.steps // len(TIERS)
    rows = []
    for tier in TIERS:
        reasons, wall, resets = run_tier(tier, per, args.seed, args.pool)
        top = ", ".join(f"{r} {n}" for r, n in reasons.most_common(6))
        rows.append(f"| {tier} | {per} | {resets} | {per / wall:.0f} | {top} |")
        print(rows[-1], flush=True)
    body = (
        "| tier | steps | episodes | steps/s | reasons (most common) |\n|---|---|---|---|---|\n"
        + "\n".join(rows)
        + f"\n\n{args.steps} random unmasked steps"
        + (f" (instances drawn from a seeded pool of {args.pool} per tier)" if args.pool else "")
        + ": no exception, every invalid step left the state untouched."
    )
    print(body)
    if args.write:
        write_section(
            "Env random steps",
            body,
            command=f"python benchmarks/env_random_steps.py --steps {args.steps}"
            + (f" --pool {args.pool}" if args.pool else "")
            + " --write",
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
