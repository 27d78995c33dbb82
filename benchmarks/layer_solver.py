"""Benchmark of the layer-order solver (:mod:`fold_env.sim.layers`).

For each crease pattern: the median over repeated runs of (a) building the layer problem
from the folded geometry (arrangement + constraints) and (b) solving it: propagation,
components and counting every valid layer order (up to the count limit). Folding the
geometry itself (``flat_geometry``) is timed separately. Prints a Markdown table.

    python benchmarks/layer_solver.py [--repeat 7] [--limit 10000]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fold_env.cp import load  # noqa: E402
from fold_env.sim.flat import flat_geometry  # noqa: E402
from fold_env.sim.layers import LayerSolver, build_layer_problem  # noqa: E402

FF = ROOT / "tests" / "fixtures" / "flat-folder"
#: (name, file, Flat-Folder's state count, Flat-Folder's published setup + solve ms, JS)
CASES = [
    ("Crane (reference)", ROOT / "fold_env" / "data" / "crane.fold", 5, 29.6 + 2.1),
    ("Kabuto", FF / "002_traditional_Kabuto.fold", 9, 7.2 + 0.4),
    ("Sailboat", FF / "001_traditional_Sailboat.fold", 4, 15.1 + 0.7),
    ("Pig", FF / "045_traditionaloripa_Pig.fold", 144, 10.8 + 0.5),
    ("4 Birdbase", FF / "082_traditionaloripa_4_Birdbase.fold", 81, 25.0 + 2.5),
    ("Yakko", FF / "038_traditionaloripa_Yakko.fold", 1, 50.6 + 0.0),
]


def _median_ms(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(1e3 * (time.perf_counter() - t))
    return statistics.median(times), out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--limit", type=int, default=10_000)
    ap.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = ap.parse_args(argv)
    rows = []
    for name, path, expected, ff_ms in CASES:
        cp = load(path)
        folded = cp.folded_edges
        t_geom, geom = _median_ms(
            lambda cp=cp, folded=folded: flat_geometry(cp, folded), args.repeat
        )
        # warm-up (table construction, imports) outside the timings
        LayerSolver(build_layer_problem(cp, geom)).solve(count_limit=args.limit)
        t_build, problem = _median_ms(
            lambda cp=cp, geom=geom: build_layer_problem(cp, geom), args.repeat
        )
        t_solve, result = _median_ms(
            lambda problem=problem: LayerSolver(problem).solve(count_limit=args.limit), args.repeat
        )
        c = problem.counts()
        rows.append((name, cp.n_faces, c, result, expected, t_geom, t_build, t_solve, ff_ms))
    lines = [
        f"median of {args.repeat} runs, one core, count limit {args.limit}",
        "",
        "| CP | faces | variables | taco-taco | taco-tortilla | tortilla-tortilla | transitivity "
        "(all / kept) | states | Flat-Folder states | fold geometry ms | build ms | solve ms | "
        "build+solve ms | Flat-Folder setup+solve ms (JS, published) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, n_f, c, r, exp, tg, tb, ts, ff in rows:
        states = f"{r.count}{'+' if r.limited else ''}"
        lines.append(
            f"| {name} | {n_f} | {c['variables']} | {c['taco_taco']} | {c['taco_tortilla']} | "
            f"{c['tortilla_tortilla']} | {c['transitivity_all']} / {c['transitivity']} | {states} | "
            f"{exp} | {tg:.1f} | {tb:.1f} | {ts:.1f} | {tb + ts:.1f} | {ff:.1f} |"
        )
    text = "\n".join(lines)
    print(text)
    if args.write:
        from benchmarks.report import write_section

        write_section(
            "Layer solver",
            text,
            command="python benchmarks/layer_solver.py --write",
            notes="Target (Level-0 issue): full layer solve of the crane CP, build + solve "
            "counting all states, <= 30 ms on one core.",
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
