"""Square-twist tessellation (complex tier, in place of the twist rose): several square
twists of alternating sense, joined by their pleats.

Source: the classic square twist of models.md I8 (Hull's form: a V diamond, from each
diamond corner a V radial ray along a grid line and an M tangential ray, every corner
vertex V, V, V, M), tiled on an nx × ny array of blocks in Fujimoto's alternating way:
the twist of block (i, j) is the base twist mirrored i times across a vertical and j times
across a horizontal, so that a pleat leaving one twist (its radial V line and the M line
beside it) is exactly the pleat entering its neighbour. The program precreases every
crease line of the pattern on the flat square (full lines, as a folder creases a grid
before twisting; the unused parts stay flat creases), then collapses all twists at once.
Ops: Pc, collapse. Flat.

Why it replaces the twist rose (models.md C5): a rose needs the designer's CP (not
verified in models.md), closed sinks and 3-D curling of the petals; none of these is exact
in Level-0. A multi-twist tessellation is the long, many-crease flat model of the same
family (twist folds on a precreased grid) that is exact.

Parameters: ``layout`` — the number of twists along x and y (``"2x1"`` = two twists side
by side); ``r`` — the diamond's half-diagonal as a fraction of the block's shorter side
(0.25 is the classic 4 × 4-grid twist). OOD: a structural holdout, stated in ``ood_doc``
(``learn2fold tasks list`` prints it). Wider
diamonds (r = 0.27, 0.3) fold validly in line mode, but with more than one twist their
final collapse has no token grounding yet (the completion search finds no single collapse
that reproduces it), so they are not in the suite.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

Point = tuple[float, float]
Segment = tuple[Point, Point, str]

# The base twist around its centre (counter-clockwise), in units of r and block halves:
# the V diamond, then per corner its radial V ray to the block edge and its M tangential
# ray (to the block edge in the perpendicular direction).
_CORNERS = ((1, 0), (0, 1), (-1, 0), (0, -1))


def twist_segments(nx: int, ny: int, rr: float) -> list[Segment]:
    """The tessellation's crease segments (maximal runs), paper coordinates and labels."""
    bx, by = 1.0 / nx, 1.0 / ny
    r = rr * min(bx, by)
    raw: list[tuple[np.ndarray, np.ndarray, str]] = []
    for i in range(nx):
        for j in range(ny):
            centre = np.array([(i + 0.5) * bx, (j + 0.5) * by])
            mirror = np.array([-1.0 if i % 2 else 1.0, -1.0 if j % 2 else 1.0])
            local: list[tuple[tuple[float, float], tuple[float, float], str]] = []
            for k, (ux, uy) in enumerate(_CORNERS):
                vx, vy = _CORNERS[(k + 1) % 4]
                corner = (ux * r, uy * r)
                local.append((corner, (vx * r, vy * r), "V"))  # diamond edge
                local.append((corner, (ux * bx / 2, uy * by / 2), "V"))  # radial
                # tangential: from the corner along the next corner's direction to the edge
                local.append((corner, (ux * r + vx * bx / 2, uy * r + vy * by / 2), "M"))
            for p, q, z in local:
                raw.append((centre + mirror * p, centre + mirror * q, z))
    return _merge(raw)


def _merge(raw: Sequence[tuple[np.ndarray, np.ndarray, str]]) -> list[Segment]:
    """Join collinear, touching segments of one label (the CP has no vertex between
    them, so a compound fold's segment must span the whole run)."""
    groups: dict[tuple[float, float, float, str], list[tuple[float, float]]] = {}
    dirs: dict[tuple[float, float, float, str], tuple[np.ndarray, np.ndarray]] = {}
    for p, q, z in raw:
        d = (q - p) / np.hypot(*(q - p))
        if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
            d = -d
        n = np.array([-d[1], d[0]])
        key = (round(float(d[0]), 9), round(float(d[1]), 9), round(float(n @ p), 9), z)
        t0, t1 = sorted((float(p @ d), float(q @ d)))
        groups.setdefault(key, []).append((t0, t1))
        dirs[key] = (d, n * float(n @ p))
    out: list[Segment] = []
    for key, spans in groups.items():
        d, base = dirs[key]
        spans.sort()
        runs = [list(spans[0])]
        for t0, t1 in spans[1:]:
            if t0 <= runs[-1][1] + 1e-9:
                runs[-1][1] = max(runs[-1][1], t1)
            else:
                runs.append([t0, t1])
        for t0, t1 in runs:
            p, q = base + t0 * d, base + t1 * d
            out.append((_pt(p), _pt(q), key[3]))
    return sorted(out)


def _pt(p: np.ndarray) -> Point:
    return (float(np.round(p[0], 15)), float(np.round(p[1], 15)))


def _precrease(p: Point, q: Point) -> S:
    """Precrease the full line through p and q (moving: the square's farthest corner)."""
    p_, q_ = np.asarray(p), np.asarray(q)
    d = (q_ - p_) / np.hypot(*(q_ - p_))
    n = np.array([-d[1], d[0]])
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    moving = max(corners, key=lambda c: float(n @ (np.asarray(c) - p_)))
    return S("precrease", (p, q), moving=moving)


def program(p: Setting) -> list[S]:
    nx, ny = (int(v) for v in str(p["layout"]).split("x"))
    rr = float(p["r"])
    segs = twist_segments(nx, ny, rr)
    steps: list[S] = []
    seen: set[tuple[float, float, float]] = set()
    for a, b, _ in segs:  # one precrease per supporting line
        a_, b_ = np.asarray(a), np.asarray(b)
        d = (b_ - a_) / np.hypot(*(b_ - a_))
        if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
            d = -d
        key = (
            round(float(d[0]), 9),
            round(float(d[1]), 9),
            round(float(-d[1] * a_[0] + d[0] * a_[1]), 9),
        )
        if key not in seen:
            seen.add(key)
            steps.append(_precrease(a, b))
    # Hold the first twist's central square (no crease inside the diamond).
    r = rr * min(1.0 / nx, 1.0 / ny)
    hold = (0.5 / nx + r / 4, 0.5 / ny + r / 8)
    steps.append(S("collapse", creases=tuple(segs), hold=hold, note="twist all at once"))
    return steps


CATEGORY = Category(
    name="twist_tessellation",
    tier="complex",
    title="Square-twist tessellation",
    nouns=("square twist tessellation", "twist tessellation", "tessellation of square twists"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "layout",
            ("2x1", "2x2"),
            ood=("3x1",),
            words={
                "2x1": "with two twists side by side",
                "3x1": "with a row of three twists",
                "2x2": "with four twists in a square",
            },
        ),
        Param(
            "r",
            (0.25, 0.22, 0.2, 0.15),
            words={
                0.22: "with slightly small twists",
                0.2: "with small twists",
                0.15: "with tiny twists",
            },
        ),
    ),
    program=program,
    ood_doc=(
        "layout = 3x1 (a row of three twists: another number of twists than any training "
        "tessellation) is held out. A single twist (1x1) is not a layout: it is the square "
        "twist category's centred twist, and one sheet may not be in two categories. r = "
        "0.35 was tried: the pleats of neighbouring twists then have no layer order."
    ),
)
