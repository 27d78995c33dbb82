"""Where a random-valid env step's time goes: simulator calls by op and answer, and the
observation (mask included), during random valid play (``env_throughput.py``'s
"single, random valid" policy: uniform over the exact valid set by rejection).

Each ``Level0Sim.step`` the env makes (the probes of the rejection sampler; the kept one
is memoized, so the step itself does not simulate again) is timed and filed under
(op, valid); ``_observe`` (observation and the cheap mask of the new state) is timed on
its own; the rest (action decoding, sampling, reward, Gymnasium's wrappers) is what is
left of the wall time. One process, one env, a fixed seed; the timers add about a
microsecond per call.

    python benchmarks/env_step_breakdown.py [--task crane] [--steps 2000] [--write]
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.env_throughput import make, pick_instance  # noqa: E402
from fold_env.sim.completion import COMPOUND_OPS  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="crane", help="instance id or category")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--write", action="store_true", help="put the table in docs/benchmarks.md")
    args = ap.parse_args()
    inst = pick_instance(args.task)
    env = make(inst)
    base = env.unwrapped
    env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)

    # timers around the simulator and the observation (instance attributes shadow the
    # methods, so only this env is affected)
    sim_step, observe = base._sim.step, base._observe
    calls: dict[tuple[str, bool], list[float]] = collections.defaultdict(lambda: [0, 0.0])
    obs_time = [0.0, 0]

    def timed_step(cp, state, action):  # type: ignore[no-untyped-def]
        t = time.perf_counter()
        res = sim_step(cp, state, action)
        row = calls[(action.op.value, bool(res.valid))]
        row[0] += 1
        row[1] += time.perf_counter() - t
        return res

    def timed_observe(*a):  # type: ignore[no-untyped-def]
        t = time.perf_counter()
        out = observe(*a)
        obs_time[0] += time.perf_counter() - t
        obs_time[1] += 1
        return out

    base._sim.step, base._observe = timed_step, timed_observe
    base.sample_valid_action(rng)  # compile / load the kernels outside the timing
    env.reset(seed=args.seed)
    obs_time[:] = [0.0, 0]
    calls.clear()
    t0 = time.perf_counter()
    for _ in range(args.steps):
        _, _, term, trunc, _ = env.step(base.sample_valid_action(rng))
        if term or trunc:
            env.reset()
    wall = time.perf_counter() - t0

    n = args.steps
    sim_total = sum(t for _, t in calls.values())
    lines = [
        f"{n} random valid steps on `{inst}`: {n / wall:,.0f} steps/s, "
        f"{wall / n * 1e3:.3f} ms per step.",
        "",
        "| part | calls | ms per call | ms per env step | share |",
        "|---|---|---|---|---|",
    ]

    def row(name: str, count: int, total: float) -> None:
        per_call = f"{total / count * 1e3:.3f}" if count else "-"
        lines.append(
            f"| {name} | {count:,} | {per_call} | {total / n * 1e3:.3f} | {total / wall:.0%} |"
        )

    by_op: dict[str, list[float]] = collections.defaultdict(lambda: [0, 0.0])
    for (op, _), (c, t) in calls.items():
        by_op[op][0] += c
        by_op[op][1] += t
    for op, (c, t) in sorted(by_op.items(), key=lambda kv: -kv[1][1]):
        valid_c, valid_t = calls.get((op, True), (0, 0.0))
        each = f", {valid_t / valid_c * 1e3:.3f} ms each" if valid_c else ""
        share = f"{valid_t / max(t, 1e-12):.0%}"
        row(f"simulator: {op} (valid {valid_c:,}{each}, {share} of its time)", c, t)
    row("simulator, all calls", sum(c for c, _ in calls.values()), sim_total)
    row("observation + cheap mask (steps and resets)", obs_time[1], obs_time[0])
    row("rest (sampling, decoding, reward, wrappers)", n, wall - sim_total - obs_time[0])
    # What the step could reach if a part cost nothing, from this run's own times: the
    # ceilings say which parts alone keep a target out of reach.
    compound = {op.value for op in COMPOUND_OPS}
    t_compound = sum(t for (op, _), (_, t) in calls.items() if op in compound)
    lines += [
        "",
        "Ceilings from this run (steps/s if a part cost nothing):",
        f"- compound probes free: {n / (wall - t_compound):,.0f}",
        f"- line-fold and other simulator calls free (compound probes kept): "
        f"{n / (wall - (sim_total - t_compound)):,.0f}",
        f"- the whole simulator free (observation, mask and the rest only): "
        f"{n / (wall - sim_total):,.0f}",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        from benchmarks.report import write_section

        cmd = "python benchmarks/env_step_breakdown.py " + " ".join(sys.argv[1:])
        write_section(
            f"Env step breakdown ({inst.split('/')[0]})",
            text,
            command=cmd.strip(),
            notes=(
                "Random valid play (env_throughput.py's policy); every simulator call the "
                "env makes is timed by op and answer, the observation on its own. One "
                "process, shared 2-core machine (noisy)."
            ),
        )


if __name__ == "__main__":
    main()
