"""Benchmark of the Level-0 step (:class:`fold_env.sim.level0.Level0Sim`).

Median step time over repeated runs, on one core, for:

* each implemented op on a small state (the dog face CP, 8 faces);
* a simple fold through all layers on crane-size (the reference crane CP, 72 faces) and
  ~200-face (a 10 x 10 grid with diagonals) flat states;
* how the step time grows with the number of faces (n x n grids with diagonals, folding
  the sheet in half along its middle after folding it in half the other way).

    python benchmarks/level0.py [--repeat 201] [--write]

``--write`` replaces the Level-0 section of docs/benchmarks.md with the printed tables.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.report import write_section  # noqa: E402
from fold_env.cp import CreasePattern, canonicalize, load  # noqa: E402
from fold_env.cp.io.soup import cp_from_segments  # noqa: E402
from fold_env.sim.level0 import Level0Sim  # noqa: E402
from fold_env.sim.state import FoldState  # noqa: E402


def median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - t))
    return statistics.median(times)


def speed_probe_ms(repeat: int) -> float:
    """A fixed workload of plain Python arithmetic and small numpy calls (the mix a step
    spends its time on), timed like the rows: the VM's speed when the rows ran. Its speed
    drifts by a factor of two or more between hours; runs compare by this figure."""
    a = np.arange(64.0)

    def work() -> float:
        s = 0.0
        for i in range(2000):
            s += i * 0.5
        for _ in range(50):
            s += float(np.sort(a[::-1])[0] + (a * 2.0).sum())
        return s

    return median_ms(work, repeat)


def grid_with_diagonals(n: int) -> CreasePattern:
    ts = np.linspace(0, 1, n + 1)
    segs = [((0, 0), (1, 0)), ((1, 0), (1, 1)), ((1, 1), (0, 1)), ((0, 1), (0, 0))]
    segs += [((0, t), (1, t)) for t in ts[1:-1]] + [((t, 0), (t, 1)) for t in ts[1:-1]]
    for i in range(n):
        for j in range(n):
            segs.append(((ts[i], ts[j]), (ts[i + 1], ts[j + 1])))
    return canonicalize(
        cp_from_segments(np.asarray(segs, float), ["B"] * 4 + ["U"] * (len(segs) - 4))
    )[0]


def edge_on(cp: CreasePattern, p: tuple[float, float], q: tuple[float, float]) -> int:
    """An interior edge lying on segment p-q (first found)."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    d = (q - p) / np.hypot(*(q - p))
    for e in range(cp.n_edges):
        if cp.edges_is_boundary[e]:
            continue
        a, b = cp.vertices_coords[cp.edges_vertices[e]]
        off = [d[0] * (x - p)[1] - d[1] * (x - p)[0] for x in (a, b)]
        if max(abs(o) for o in off) < 1e-9:
            return e
    raise ValueError("no edge on that line")


def time_step(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, action: str, repeat: int
) -> float:
    r = sim.step(cp, state, action)
    assert r.valid, (action, r.reason, r.info["attribution"])
    return median_ms(lambda: sim.step(cp, state, action), repeat)


def time_both(cp: CreasePattern, state: FoldState, action: str, repeat: int) -> tuple[float, float]:
    """Median ms of the step with incremental layer maintenance and with the full rebuild
    (``Level0Sim(incremental=False)``, the path every step took before), in alternating
    blocks of runs so that both see the same machine load. (Blocks, not single runs:
    right after a full rebuild, which allocates and touches far more memory, the next
    incremental step runs 20-40 % slower than in a run of steps, which is how an env or
    the data engine calls it.)"""
    inc, full = Level0Sim(), Level0Sim(incremental=False)
    a, b = inc.step(cp, state, action), full.step(cp, state, action)
    assert a.valid and b.valid and a.next_state == b.next_state, action
    t_inc, t_full = [], []
    block = 10
    for _ in range(max(1, repeat // block)):
        for sim, out in ((inc, t_inc), (full, t_full)):
            sim.step(cp, state, action)  # the block's first run warms up, untimed
            for _ in range(block):
                t = time.perf_counter()
                sim.step(cp, state, action)
                out.append(1e3 * (time.perf_counter() - t))
    return statistics.median(t_inc), statistics.median(t_full)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=201)
    ap.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = ap.parse_args(argv)
    sim = Level0Sim()
    probe_before = speed_probe_ms(args.repeat)
    lines = [
        "### Step time per op (median ms, one core)",
        "",
        "| state | faces | op | step ms | full rebuild ms |",
        "|---|---|---|---|---|",
    ]

    dog = canonicalize(load(ROOT / "tests" / "reference_models" / "dog.fold"))[0]
    s0 = FoldState.initial(dog)
    e = edge_on(dog, (0, 1), (1, 0))
    folded = sim.step(dog, s0, f"valley e{e} left all 180").next_state
    for label, state, action in [
        ("dog CP, flat", s0, f"valley e{e} left all 180"),
        ("dog CP, flat", s0, f"mountain e{e} left all 180"),
        ("dog CP, flat", s0, f"precrease e{e} left all 180"),
        ("dog CP, folded", folded, f"unfold e{e} left all -"),
        ("dog CP, flat", s0, "turn_over - - - -"),
        ("dog CP, flat", s0, "rotate - - - 90"),
    ]:
        op = action.split()[0]
        if op in ("turn_over", "rotate"):
            ms = time_step(sim, dog, state, action, args.repeat)
            lines.append(f"| {label} | {dog.n_faces} | `{op}` | {ms:.3f} | - |")
            continue
        ms, ref = time_both(dog, state, action, args.repeat)
        lines.append(f"| {label} | {dog.n_faces} | `{op}` | {ms:.3f} | {ref:.3f} |")

    crane = canonicalize(load(ROOT / "fold_env" / "data" / "crane.fold"))[0]
    ec = edge_on(crane, (0, 1), (1, 0))
    ms, ref = time_both(crane, FoldState.initial(crane), f"valley e{ec} left all 180", args.repeat)
    lines.append(
        f"| crane CP, flat, fold along the diagonal | {crane.n_faces} | `valley` | {ms:.3f} "
        f"| {ref:.3f} |"
    )
    crane_ms = ms
    # Partial angles: a 3-D state (valley) and a soft crease (precrease), both checked in
    # 3-D; the incremental column does not apply (the 180 fold underneath is the same).
    for op, angle in (("valley", 90), ("valley", 157.5), ("precrease", 90)):
        ms = time_step(
            sim, crane, FoldState.initial(crane), f"{op} e{ec} left all {angle}", args.repeat
        )
        lines.append(
            f"| crane CP, flat, fold along the diagonal at {angle}° | {crane.n_faces} | `{op}` "
            f"| {ms:.3f} | - |"
        )
    g10 = grid_with_diagonals(10)
    eg = edge_on(g10, (0.5, 0), (0.5, 1))
    ms, ref = time_both(g10, FoldState.initial(g10), f"valley e{eg} left all 180", args.repeat)
    lines.append(
        f"| 10x10 grid + diagonals, flat, fold in half | {g10.n_faces} | `valley` | {ms:.3f} "
        f"| {ref:.3f} |"
    )

    # Compound and reverse folds (line mode: the step includes splitting the flap).
    from fold_env.sim.program import LineStep as S
    from fold_env.sim.program import run_line_program, step_line

    pre = run_line_program(
        [
            S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
            S("precrease", ((0, 1), (1, 0)), moving=(1, 1)),
            S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
            S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
        ]
    ).final
    creases = (((0, 1), (1, 0), "V"), ((0, 0.5), (1, 0.5), "M"), ((0.5, 0), (0.5, 1), "M"))
    assert sim.collapse_line(pre, creases, hold=(0.3, 0.1)).valid
    ms = median_ms(lambda: sim.collapse_line(pre, creases, hold=(0.3, 0.1)), args.repeat)
    collapse_ms = ms
    lines.append(
        f"| precreased square, collapse to the preliminary base | {pre.cp.n_faces} | `collapse` | {ms:.3f} | - |"
    )
    tri = run_line_program([S("valley", ((1, 0), (0, 1)), moving=(1, 1))]).final
    rev = S(
        "inside_reverse",
        ((0.85, 0.0), (0.85, 0.15)),
        moving=(0.95, 0.02),
        scope="flap",
        flap=(0.95, 0.02),
    )
    line = step_line(tri, rev)

    def reverse_step():
        return sim.fold_line(
            tri, line, op="inside_reverse", scope="flap", flap_paper_point=(0.95, 0.02)
        )

    assert reverse_step().valid
    ms = median_ms(reverse_step, args.repeat)
    lines.append(
        f"| diagonal triangle, inside reverse of a corner (line mode) | {tri.cp.n_faces} | `inside_reverse` | {ms:.3f} | - |"
    )

    lines += ["", "### Growth with size: second fold in half of an n x n grid (median ms)", ""]
    lines += [
        "| n | faces | overlapping pairs after | step ms | full rebuild ms |",
        "|---|---|---|---|---|",
    ]
    for n in (2, 4, 6, 8, 10, 12):
        g = grid_with_diagonals(n)
        first = sim.step(
            g, FoldState.initial(g), f"valley e{edge_on(g, (0.5, 0), (0.5, 1))} left all 180"
        )
        assert first.valid
        ex = edge_on(g, (0, 0.5), (0.5, 0.5))
        r = sim.step(g, first.next_state, f"valley e{ex} left all 180")
        if not r.valid:
            r = sim.step(g, first.next_state, f"valley e{ex} right all 180")
            action = f"valley e{ex} right all 180"
        else:
            action = f"valley e{ex} left all 180"
        ms, ref = time_both(g, first.next_state, action, args.repeat)
        lines.append(f"| {n} | {g.n_faces} | {len(r.next_state.pairs)} | {ms:.3f} | {ref:.2f} |")
    probe = (probe_before + speed_probe_ms(args.repeat)) / 2
    lines += [
        "",
        f"Speed probe (fixed Python + numpy workload, mean of before and after): {probe:.3f} ms.",
    ]
    text = "\n".join(lines)
    print(text)
    if args.write:
        write_section(
            "Level-0 step",
            text,
            command="python benchmarks/level0.py --write",
            notes="Targets (Level-0 issue): a simple fold on a crane-size flat state <= 0.2 ms "
            f"median ({'met' if crane_ms <= 0.2 else 'not met'} in this run: {crane_ms:.3f} "
            f"ms); a verified compound fold <= 2 ms ({'met' if collapse_ms <= 2 else 'not met'}"
            f" in this run: {collapse_ms:.3f} ms for the collapse row). Simple folds (valley, "
            "mountain, precrease, unfold) maintain the layer order incrementally: only the new "
            "overlaps between moved and fixed faces (a separating-axis test) and only the hinge "
            "creases' constraints (see linefold._incremental_fold). The overlap test, the side "
            "test, the vertex placement, the hinge check's common case and the new state's "
            "pairs and angles are numba kernels (fold_env/sim/kernels.py, "
            "docs/design/compiled-kernels.md); the reflection stays numpy's @ for its exact "
            "bits. The 'full rebuild' column is the same step with the whole layer problem "
            "rebuilt (Level0Sim(incremental=False)), timed in alternating blocks of 10 runs "
            "with the incremental one. Collapse and reverse folds rebuild and solve the layer "
            "problem: its arrangement, constraint families and the solver's propagation are "
            "kernels too (fold_env/sim/arrangement.py, constraints.py, layers.py); the rest "
            "of a collapse is flat_geometry (numpy's @), the solver's search set-up and the "
            "refold's bookkeeping. The line-mode reverse fold row includes splitting the "
            "flap's faces (a new CP), two thirds of its time. The machine is a shared 2-core "
            "VM whose speed drifts by tens of percent within an hour; 201 repeats per row "
            "average over some of that.",
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
