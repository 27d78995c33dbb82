"""Box-pleated insect (complex tier): a segmented box-pleated base on a 16 × 16 grid,
folded from the preliminary base pleat by pleat.

Source: the box-pleating practice of models.md C4 (every crease on x, y = k/16 or on a 45°
line through grid points). The designs are not a designer's insect: a segmented
multi-flap body is built on the preliminary base (square base) on the 16-grid — body
*segments* are pleats across the base's axis (45° lines x + y = k/16 of the folded base),
optional *legs* are pleats parallel to the axis (x − y = ±k/16) that move the flaps'
edges. Program: precrease both diagonals and midlines, collapse to the preliminary base,
then every pleat through all layers as a diagram folds it — valley fold the part beyond
the pleat's far line over, then valley fold it back along the near line (the flap that
came over). Body pleats go from the one nearest the closed point to the one nearest the
open corner, then the two leg pleats on each side. Every crease pattern is box-pleated
(reflections across grid and 45° lines map the grid to itself), and Level-0 checks each
step exactly. Ops: Pc, collapse, V. Flat (a real insect would go on with sinks and
swivels to thin the legs; those are not modelled).

Why pleat by pleat (not "precrease every line, collapse once", the box-pleater's habit):
on the precreased square the pleats' copies in the four corners share no interior vertex
with each other or with the base's creases, and the one collapse of them all has no token
grounding (no single compound op reaches every component; a collapse seeded in one
component takes its smallest sub-completion). The base's collapse, and each pleat as two
line folds through the folded layers, ground as single token actions. (With the body
pleats folded from the open corner outwards instead, the third pleat's fold back moves
only part of the layers and no token flap fold reproduces it.)

Parameters: ``segments`` — the number of body pleats (1–3; OOD 4), each one grid unit
wide, two apart; ``start`` — the first pleat's distance from the open corner (grid units);
``legs`` — none, or the two pairs of axis-parallel pleats at 2 and 3 (``"short"``), 3 and 4
(``"long"``) or 4 and 5 (``"very_long"``) grid units off the axis. 3 × 2 × 4 = 24
settings; OOD: the very long legs (pleats farther off the axis than any in training, 6
settings, 25 %). (A four-segment body was the OOD value before: with ``start`` = 2 its
fourth pleat lies at 11–12/16, near the closed point, and the fold back of the third one
moves only part of the layers, which no token flap fold reproduces.)
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import PRECREASES, PRELIMINARY

G = 1 / 16
Point = tuple[float, float]

_LEGS = {"none": (), "short": (2, 3), "long": (3, 4), "very_long": (4, 5)}
# Points inside the folded base's faces (off the F diagonal x = y): the open corner's tip,
# and the corners (1/2, 0), (0, 1/2) of the front quadrant that the leg pleats fold.
_TIP: Point = (0.004, 0.002)
_SIDES: tuple[Point, Point] = ((0.499, 0.0005), (0.0005, 0.499))


def body_pleats(segments: int, start: int, width: int = 1) -> list[tuple[int, int]]:
    """The body pleats as (near, far) grid offsets u of their lines x + y = u/16 (in the
    folded preliminary base's frame, the front quadrant [0, ½]², whose paper points lie
    where they are folded), from the open corner outwards."""
    out = []
    s = start
    for _ in range(segments):
        out.append((s, s + width))
        s += width + 2
    return out


def _pleat(near: tuple[Point, Point], far: tuple[Point, Point], at: Point, note: str) -> list[S]:
    """A pleat through every layer: fold the part holding ``at`` over along ``far``, then
    back along ``near`` (the flap that came over)."""
    return [
        S("valley", far, moving=at, note=note),
        S("valley", near, moving=at, scope="flap", flap=at, note=f"{note}, fold back"),
    ]


def program(p: Setting) -> list[S]:
    steps = [*PRECREASES, PRELIMINARY]
    for a, b in reversed(body_pleats(int(p["segments"]), int(p["start"]))):
        steps += _pleat(((a * G, 0.0), (0.0, a * G)), ((b * G, 0.0), (0.0, b * G)), _TIP, "body")
    legs = _LEGS[str(p["legs"])]
    if legs:
        d1, d2 = legs
        below, above = _SIDES
        # x − y = d/16 (towards the corner (1/2, 0)) and its mirror y − x = d/16.
        steps += _pleat(
            ((d1 * G, 0.0), (0.5, 0.5 - d1 * G)), ((d2 * G, 0.0), (0.5, 0.5 - d2 * G)), below, "leg"
        )
        steps += _pleat(
            ((0.0, d1 * G), (0.5 - d1 * G, 0.5)), ((0.0, d2 * G), (0.5 - d2 * G, 0.5)), above, "leg"
        )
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
            words={
                1: "with one body segment",
                2: "with two body segments",
                3: "with three body segments",
            },
        ),
        Param("start", (1, 2), words={1: "with a short tail", 2: "with a long tail"}),
        Param(
            "legs",
            ("none", "short", "long"),
            ood=("very_long",),
            words={
                "short": "with short legs",
                "long": "with long legs",
                "very_long": "with very long legs",
            },
        ),
    ),
    program=program,
    ood_doc=(
        "legs = very_long (leg pleats 4 and 5 grid units off the axis, farther than any in "
        "training) is held out."
    ),
)
