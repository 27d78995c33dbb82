"""Box-pleated insect (complex tier): a generator-defined box-pleated crease pattern on a
16 × 16 grid, folded by precreasing its lines and one collapse.

Source: the box-pleating practice of models.md C4 (every crease on x, y = k/16 or on a 45°
line through grid points; the program is "precrease the grid, collapse"). The designs are
not a designer's insect: a generator builds a segmented multi-flap body from the
preliminary base (square base) on the 16-grid — body *segments* are pleats across the
base's axis (45° lines x + y = k/16 of the folded base), optional *legs* are pleats
parallel to the axis (x − y = ±k/16) that swing the flaps' edges out beyond the body
outline. The generator folds that design through Level-0 (preliminary-base collapse, the
pleat lines precreased through all layers, one collapse of them whose senses the layer
order decides), so every crease pattern it emits is exactly flat-foldable and
box-pleated (reflections across grid and 45° lines map the grid to itself). The category
program is then the box-pleater's: precrease every crease line as a full line through the
flat square (the unused parts stay flat creases), then one collapse to the generated
labels, verified by the layer solver. Ops: Pc, collapse. Flat (a real insect would go on
with sinks and swivels to thin the legs; those are not modelled).

Parameters: ``segments`` — the number of body pleats (1–3; OOD 4), each one grid unit
wide, two apart; ``start`` — the first pleat's distance from the open corner (grid units); ``legs`` — none, or the two pairs of axis-parallel pleats at 2 and 3
(``"short"``) or 3 and 4 (``"long"``; 1 and 3 or 2 and 4 make the generator's layer solve take minutes) grid units off the axis. OOD: a four-segment body.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ...sim.level0 import Level0Sim
from ...sim.program import LineStep as S
from ...sim.program import run_line_program
from ..types import Category, Param, Setting
from ._bases import PRECREASES, PRELIMINARY

G = 1 / 16
Point = tuple[float, float]
Segment = tuple[Point, Point, str]

_LEGS = {"none": (), "short": (2, 3), "long": (3, 4)}


class BoxPleatDesignError(ValueError):
    """A design whose generated folding is not flat-foldable (a bug in the parameters)."""


def design_lines(segments: int, start: int, legs: str, width: int = 1) -> list[tuple[Point, Point]]:
    """The pleat lines in the folded preliminary base's frame (= the front quadrant
    [0, ½]², whose paper points lie where they are folded)."""
    lines: list[tuple[Point, Point]] = []
    s = start  # the first body pleat, in grid units from the open corner
    for _ in range(segments):
        for u in (s, s + width):  # x + y = u/16: across the axis
            lines.append(((u * G, 0.0), (0.0, u * G)))
        s += width + 2
    for d in _LEGS[legs]:  # x − y = ±d/16: along the axis
        lines.append(((d * G, 0.0), (0.5, 0.5 - d * G)))
        lines.append(((0.0, d * G), (0.5 - d * G, 0.5)))
    return lines


@cache
def generated_creases(segments: int, start: int, legs: str) -> tuple[Segment, ...]:
    """Fold the design through Level-0 and return every folded crease (paper segments with
    their labels, one per CP edge, flat creases included). Raises :class:`BoxPleatDesignError` if it fails."""
    prog = [*PRECREASES, PRELIMINARY]
    for p, q in design_lines(segments, start, legs):
        prog.append(S("precrease", (p, q), moving=(0.5, 0.5) if p[1] == 0.0 else (0.5, 0.0)))
    run = run_line_program(prog)
    if not run.valid:
        raise BoxPleatDesignError(f"design pleat precrease failed at step {run.failed_step}")
    st = run.final
    cp = st.cp
    ends = cp.vertices_coords[cp.edges_vertices]
    on_diag = (np.abs(ends[:, :, 0] - ends[:, :, 1]) <= 1e-12).all(axis=1)  # the F diagonal
    pleats = [
        (_pt(ends[e, 0]), _pt(ends[e, 1]), "U")
        for e in range(cp.n_edges)
        if not cp.edges_is_boundary[e] and st.z[e] == "F" and not on_diag[e]
    ]
    res = Level0Sim().collapse_line(st, pleats, hold=(0.3, 0.1))
    if not res.valid:
        raise BoxPleatDesignError(f"design collapse has no flat state: {res.reason}")
    fin = res.next_state
    fc = fin.cp
    fe = fc.vertices_coords[fc.edges_vertices]
    # Every crease, folded or flat (the F diagonal, unused pleat parts): the flat square's
    # precreases must split the paper where the generated pattern has vertices.
    return tuple(
        (_pt(fe[e, 0]), _pt(fe[e, 1]), str(fin.z[e]))
        for e in range(fc.n_edges)
        if not fc.edges_is_boundary[e] and (fin.z[e] in ("M", "V") or fin.rho[e] > 0)
    )


def _pt(p: np.ndarray) -> Point:
    return (float(np.round(p[0], 15)), float(np.round(p[1], 15)))


def _line_key(p: Point, q: Point) -> tuple[float, float, float]:
    d = np.subtract(q, p) / np.hypot(*np.subtract(q, p))
    if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
        d = -d
    return (
        round(float(d[0]), 9),
        round(float(d[1]), 9),
        round(float(-d[1] * p[0] + d[0] * p[1]), 9),
    )


def _precrease(p: Point, q: Point) -> S:
    """Precrease the full line through p and q (moving: the square's farthest corner)."""
    p_, q_ = np.asarray(p), np.asarray(q)
    d = (q_ - p_) / np.hypot(*(q_ - p_))
    n = np.array([-d[1], d[0]])
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    moving = max(corners, key=lambda c: float(n @ (np.asarray(c) - p_)))
    return S("precrease", (p, q), moving=moving)


def program(p: Setting) -> list[S]:
    creases = generated_creases(int(p["segments"]), int(p["start"]), str(p["legs"]))
    steps: list[S] = []
    seen: set[tuple[float, float, float]] = set()
    for a, b, _ in creases:  # one precrease per supporting line, in a fixed order
        key = _line_key(a, b)
        if key not in seen:
            seen.add(key)
            steps.append(_precrease(a, b))
    steps.append(S("collapse", creases=creases, hold=(0.3, 0.1), note="collapse"))
    return steps


CATEGORY = Category(
    name="box_pleat_insect",
    tier="complex",
    title="Box-pleated insect",
    nouns=("box-pleated insect", "box-pleated bug", "segmented box-pleated base"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "segments",
            (1, 2, 3),
            ood=(4,),
            words={
                1: "with one body segment",
                2: "with two body segments",
                3: "with three body segments",
                4: "with four body segments",
            },
        ),
        Param("start", (1, 2), words={1: "with a short tail", 2: "with a long tail"}),
        Param(
            "legs",
            ("none", "short", "long"),
            words={"short": "with short legs", "long": "with long legs"},
        ),
    ),
    program=program,
    ood_doc="segments = 4 (a body with more segments than any in training) is held out.",
)
