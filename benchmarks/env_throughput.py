"""Throughput of ``Origami-v0``: env steps per second, single and vectorized, and mask cost.

Rows (median over ``--repeat`` runs, one process, on whatever cores the machine has):

* ``single, expert replay`` — the instance's reference program and ``stop``, again and
  again: every step a valid fold; observations without masks (``mask_in_obs=False``);
* ``single, random unmasked`` — uniform random ``MultiDiscrete`` actions (mostly invalid
  no-ops), no masks;
* ``single, random masked`` — each slot of the ``MultiDiscrete`` action drawn uniformly
  among the values the default factorized mask allows (``action_masks()``, computed every
  step and counted in the time): what a MaskablePPO policy with equal logits samples. A
  factorized mask cannot be exact, so some of these are still jointly invalid no-ops;
* ``single, random valid`` — **random valid actions, defined**: each step's action is
  drawn uniformly from the *exact* valid set of the current state (the distinct canonical
  actions ``Level0Sim.step`` accepts), by rejection: a candidate of the cheap mask
  (``env.candidate_rows()``, a superset of the valid set) is drawn uniformly and kept iff
  the simulator accepts it (``env.sample_valid_action``; each probe is memoized for the
  state, so the kept one is not simulated twice). ``stop`` is one valid action like the
  others (episodes end when it is drawn). The default (cheap) factorized mask is in the
  observation; the probes are counted in the time; a run stops after ``BUDGET_S`` (30 s)
  and counts the steps it did;
* ``sync x N`` — the same random policies in a ``SyncVectorEnv`` of ``--n-envs`` envs
  (env-steps/s, summed over envs);
* ``async x N`` — random valid play in an ``AsyncVectorEnv`` of ``--n-envs`` forked
  processes: what the machine's cores give together (the targets name SyncVectorEnv,
  which steps its envs one after another in one process);
* ``N independent processes side by side`` — the single random-valid run in as many
  forked processes as the machine has cores, at once (the sum of their rates): the cores'
  worth without a vector env's per-step barrier;
* ``cheap mask`` — one ``action_masks()`` (default ``mask_mode="cheap"``) on the expert's
  states, fresh each time (ms per state);
* ``joint mask, cold`` / ``warm`` — one exact ``joint_action_mask()`` on the expert's
  states with the cache cleared / filled (ms per state; ``--no-joint`` skips it).

    python benchmarks/env_throughput.py [--task ID|CATEGORY] [--steps 400] [--n-envs 8]
        [--mask-steps 64] [--ops all|valley,mountain,stop]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import fold_env  # noqa: E402,F401
from fold_env.envs.origami.masks import MaskComputer  # noqa: E402
from fold_env.tasks import get_instance, list_instances  # noqa: E402


def pick_instance(task: str | None) -> str:
    if task is None:
        return list_instances(category="dog_face", split="train")[0]
    if "/" in task:
        return task
    return list_instances(category=task, split="train")[0]


OPS: tuple[str, ...] | None = None  # set from --ops


def make(instance: str, **kw):
    return gym.make("Origami-v0", instance=instance, max_episode_steps=32, ops=OPS, **kw)


#: Wall-clock budget (s) of one run of a random-valid row: a run stops early (counting the
#: steps it did) so that the slow rows still report a rate in bounded time.
BUDGET_S = 30.0


def rate(fn, steps: int, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        n = fn(steps)
        out.append(n / (time.perf_counter() - t))
    return statistics.median(out)


def _over(t0: float) -> bool:
    return time.perf_counter() - t0 > BUDGET_S


def expert_replay(instance: str):
    env = make(instance, mask_in_obs=False)
    env.reset(seed=0)
    base = env.unwrapped
    vecs = [base.encode_action(a) for a in base.task.expert_actions]

    def run(steps: int) -> int:
        env.reset(seed=0)
        k = 0
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(vecs[k])
            k += 1
            if term or trunc:
                env.reset()
                k = 0
        return steps

    return run


def random_unmasked(instance: str):
    env = make(instance, mask_in_obs=False)
    env.reset(seed=0)
    env.action_space.seed(0)

    def run(steps: int) -> int:
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                env.reset()
        return steps

    return run


def _sample_factorized(mask: np.ndarray, nvec: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One MultiDiscrete vector drawn slot by slot, uniformly among the slot's allowed
    values (what MaskablePPO's masked distribution does with equal logits)."""
    out = np.empty(len(nvec), dtype=np.int64)
    start = 0
    for i, n in enumerate(nvec.tolist()):
        allowed = np.flatnonzero(mask[start : start + n])
        out[i] = allowed[rng.integers(len(allowed))] if len(allowed) else 0
        start += n
    return out


def random_masked(instance: str):
    env = make(instance, mask_in_obs=False)
    env.reset(seed=0)
    base = env.unwrapped
    nvec = np.asarray(env.action_space.nvec)
    rng = np.random.default_rng(0)

    def run(steps: int) -> int:
        for _ in range(steps):
            action = _sample_factorized(base.action_masks(), nvec, rng)
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        return steps

    return run


def random_valid(instance: str):
    env = make(instance)
    env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(0)

    def run(steps: int) -> int:
        t0 = time.perf_counter()
        for k in range(steps):
            _, _, term, trunc, _ = env.step(base.sample_valid_action(rng))
            if term or trunc:
                env.reset()
            if _over(t0):
                return k + 1
        return steps

    return run


def vector(instance: str, n_envs: int, valid: bool):
    fns = [lambda: make(instance, mask_in_obs=valid)] * n_envs
    vec = gym.vector.SyncVectorEnv(fns)
    vec.reset(seed=0)
    vec.action_space.seed(0)
    rng = np.random.default_rng(0)

    def run(steps: int) -> int:
        n = max(1, steps // n_envs)
        t0 = time.perf_counter()
        for k in range(n):
            if valid and k and _over(t0):
                return k * n_envs
            if valid:
                action = np.stack([env.unwrapped.sample_valid_action(rng) for env in vec.envs])
            else:
                action = vec.action_space.sample()
            vec.step(action)
        return n * n_envs

    return run


def vector_async(instance: str, n_envs: int):
    """Random valid play in an ``AsyncVectorEnv`` (one process per env, forked): each
    step asks every env for a valid action (``call("sample_valid_action", rng)``, one
    round trip) and then steps them all. The envs of one step share that step's seeded
    generator (each draws from its own state's valid set with it)."""
    fns = [lambda: make(instance)] * n_envs
    vec = gym.vector.AsyncVectorEnv(fns, context="fork")
    vec.reset(seed=0)

    def run(steps: int) -> int:
        n = max(1, steps // n_envs)
        t0 = time.perf_counter()
        for k in range(n):
            if k and _over(t0):
                return k * n_envs
            rng = np.random.default_rng([0, k])
            vec.step(np.stack(vec.call("sample_valid_action", rng)))
        return n * n_envs

    return run


def _one_process_rate(args: tuple[str, int]) -> float:
    instance, steps = args
    run = random_valid(instance)
    run(8)  # kernels loaded from numba's cache outside the timing
    return rate(run, steps, 1)


def processes_side_by_side(instance: str, procs: int, steps: int, repeat: int) -> float:
    """Random valid play in ``procs`` independent processes at once, one env each (no
    vector env, no step barrier): the sum of their rates, median over ``repeat``."""
    import multiprocessing

    out = []
    with multiprocessing.get_context("fork").Pool(procs) as pool:
        for _ in range(repeat):
            out.append(sum(pool.map(_one_process_rate, [(instance, steps)] * procs)))
    return statistics.median(out)


def cheap_mask_ms(instance: str, repeat: int) -> float:
    env = make(instance, mask_in_obs=False)
    env.reset(seed=0)
    base = env.unwrapped
    base.action_masks()  # the per-CP probe of unsupported ops, once
    out = []
    for _ in range(repeat):
        for s in get_instance(instance).states:
            base.set_state(s.evolve())  # a fresh state object: no per-state reuse
            t = time.perf_counter()
            base.action_masks()
            out.append(time.perf_counter() - t)
    return statistics.median(out) * 1e3


def mask_ms(instance: str, repeat: int) -> tuple[float, float]:
    env = make(instance, mask_in_obs=False)
    env.reset(seed=0)
    base = env.unwrapped
    states = list(get_instance(instance).states)
    cold, warm = [], []
    for _ in range(repeat):
        MaskComputer._cache.clear()
        for s in states:
            base.set_state(s)
            t = time.perf_counter()
            base.joint_action_mask()
            cold.append(time.perf_counter() - t)
            t = time.perf_counter()
            base.joint_action_mask()
            warm.append(time.perf_counter() - t)
    return statistics.median(cold) * 1e3, statistics.median(warm) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default=None, help="instance id or category (default: dog face)")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--mask-steps", type=int, default=64, help="steps of the masked rows")
    ap.add_argument("--no-masks", action="store_true", help="skip the rows that need masks")
    ap.add_argument("--no-joint", action="store_true", help="skip the exact joint mask rows")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--ops", default="all", help="op vocabulary: 'all' or a comma list (valley,mountain,stop)"
    )
    ap.add_argument("--write", action="store_true", help="put the table in docs/benchmarks.md")
    args = ap.parse_args()
    global OPS
    OPS = None if args.ops == "all" else tuple(args.ops.split(","))
    inst = pick_instance(args.task)
    n, m = args.n_envs, args.mask_steps
    cores = os.cpu_count() or 1
    head = (
        f"Env throughput on `{inst}`, ops={args.ops} ({args.steps} steps per run, random-valid "
        f"rows {m}; median of {args.repeat}; shared 2-core machine, noisy). Random valid = "
        "uniform over the exact valid set by rejection from the cheap candidates (see the "
        "script's docstring). Targets: single env ≥ 5,000 steps/s with random valid "
        "actions, SyncVectorEnv of 8 ≥ 10,000 steps/s."
    )
    print(head + "\n")
    lines = ["| setting | env-steps/s |", "|---|---|"]
    print("\n".join(lines), flush=True)
    rows = [
        ("single, expert replay", lambda: rate(expert_replay(inst), args.steps, args.repeat)),
        ("single, random unmasked", lambda: rate(random_unmasked(inst), args.steps, args.repeat)),
        (
            f"sync x {n}, random unmasked",
            lambda: rate(vector(inst, n, False), args.steps, args.repeat),
        ),
        (
            "single, random masked (factorized cheap mask)",
            lambda: rate(random_masked(inst), args.steps, args.repeat),
        ),
        ("single, random valid", lambda: rate(random_valid(inst), m, args.repeat)),
        (f"sync x {n}, random valid", lambda: rate(vector(inst, n, True), m, args.repeat)),
        (
            f"async x {n} (one process per env), random valid",
            lambda: rate(vector_async(inst, n), m, args.repeat),
        ),
        (
            f"{cores} independent processes side by side, random valid (sum)",
            lambda: processes_side_by_side(inst, cores, m, args.repeat),
        ),
    ]
    if args.no_masks:
        rows = rows[:3]
    for name, fn in rows:
        r = fn()
        lines.append(f"| {name} | {r:,.0f} |" if r >= 10 else f"| {name} | {r:.2f} |")
        print(lines[-1], flush=True)
    if not args.no_masks:
        lines.append(f"| cheap mask (ms per state) | {cheap_mask_ms(inst, args.repeat):.3f} |")
        print(lines[-1], flush=True)
    if not args.no_masks and not args.no_joint:
        cold, warm = mask_ms(inst, args.repeat)
        lines.append(f"| joint mask, cold (ms per state) | {cold:.1f} |")
        lines.append(f"| joint mask, warm cache (ms per state) | {warm:.3f} |")
        print("\n".join(lines[-2:]))
    if args.write:
        from benchmarks.report import write_section

        cmd = "python benchmarks/env_throughput.py " + " ".join(sys.argv[1:])
        write_section(
            f"Env throughput ({inst.split('/')[0]}, {args.ops} ops)",
            "\n".join(lines),
            command=cmd.strip(),
            notes=head,
        )


if __name__ == "__main__":
    main()
