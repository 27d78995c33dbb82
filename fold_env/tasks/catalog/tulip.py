"""Tulip (intermediate tier): the flower head from the waterbomb base — the flat stage.

Source: the traditional tulip flower head (the Japanese tulip, folded from the waterbomb
base). Precrease both diagonals and both midlines; collapse into the waterbomb base (the
models.md base: M both diagonals, V the midline y = ½, F the midline x = ½), the bottom
triangle held in front, the centre of the sheet at the top point. Valley the front
layers' two bottom corners up to the top point (the model becomes a diamond); turn over
and do the same at the back. Then the side folds: valley the left side point of the
diamond over *past* the centre line, then the right one over it, so the two sides overlap
(the diagram tucks one into the other); turn over and repeat behind. Ops: Pc ×4,
collapse, V ×8 (flap scope), turn over.

Flat stage only, stated plainly: the diagram's last steps tuck one side flap into the
other's pocket (Level-0 has no insert-into-pocket op, so the sides only overlap), blow
the model up through the hole at the bottom and peel the petals down (3-D: partial
angles, bent faces; Level-0 has neither). The target is the flat model just before the
tuck and the inflation.

The difference from the waterbomb category (same base, same corner folds): the side folds
cross the centre line and overlap each other, where the waterbomb's stop at or short of
it. The second side fold must not catch the first side's tip (Level-0's "paper in the
way" would carry it along, which is not the diagram's fold), which bounds the overlap:
the tip passes the centre by at most (½ − side point) / 3.

Parameters: ``corner`` — the height on the centre line the bottom corners are folded to
(½ = the top point, as in the diagram; lower = corners short of the top, so the diamond
is shorter and the petals blunter); ``overlap`` — how far each side point is folded past
the centre line (a share of the side sheet width ½); ``back`` — whether the back is folded
too (corners and sides). OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold
tasks list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from .waterbomb import BASE, PRECREASES

Point = tuple[float, float]


def _geometry(h: float) -> tuple[float, float]:
    """The corner fold x/2 + h·y = k (perpendicular bisector of paper corner (0,0) and the
    target (½, h) on the centre line) and the new side point (s, s) where it meets the
    bottom triangle's side y = x: returns (k, s)."""
    k = (0.25 + h * h) / 2
    return k, k / (0.5 + h)


def _corners(h: float) -> list[S]:
    """The front layers' bottom corners up to (½, h), in paper points of the held bottom
    triangle (whose points are their own images while the front is seen)."""
    k, s = _geometry(h)
    foot = 2 * k  # where the corner fold meets the bottom edge
    return [
        S(
            "valley",
            ((foot, 0), (s, s)),
            moving=(0.02, 0.005),
            scope="flap",
            flap=(0.02, 0.005),
            note="corner up",
        ),
        S(
            "valley",
            ((1 - foot, 0), (1 - s, s)),
            moving=(0.98, 0.005),
            scope="flap",
            flap=(0.98, 0.005),
            note="corner up",
        ),
    ]


def _sides(h: float, overlap: float) -> list[S]:
    """The side folds: vertical lines x = c and x = 1 − c taking the side points (s, s) to
    ½ ± overlap. The through points and the flap seed lie in the part of the bottom
    triangle that the corner folds left in place (x/2 + h·y > k), left of the line."""
    k, s = _geometry(h)
    c = (0.5 + overlap + s) / 2
    lo = (k - c / 2) / h  # where x = c meets the corner fold
    y1 = lo + 0.5 * (c - lo)
    # Just below the triangle's side y = x, between the side point and the line.
    px = s + 0.5 * (c - s)
    seed = (px, px - 1e-3)
    return [
        S(
            "valley",
            ((c, c), (c, y1)),
            moving=seed,
            scope="flap",
            flap=seed,
            note="left side over the centre",
        ),
        S(
            "valley",
            ((1 - c, c), (1 - c, y1)),
            moving=(1 - seed[0], seed[1]),
            scope="flap",
            flap=(1 - seed[0], seed[1]),
            note="right side over the left",
        ),
    ]


def _mirror(steps: list[S]) -> list[S]:
    """The same folds on the back layers: paper (x, y) → (x, 1 − y) swaps the bottom and
    top triangles of the base (the back of the model is the front's mirror image)."""

    def m(p: Point | None) -> Point | None:
        return None if p is None else (p[0], 1 - p[1])

    out = []
    for st in steps:
        assert st.through is not None
        out.append(
            S(
                st.op,
                (m(st.through[0]), m(st.through[1])),  # type: ignore[arg-type]
                moving=m(st.moving),
                scope=st.scope,
                flap=m(st.flap),
                note=st.note + " (back)",
            )
        )
    return out


def program(p: Setting) -> list[S]:
    h, overlap = float(p["corner"]), float(p["overlap"])
    corners, sides = _corners(h), _sides(h, overlap)
    steps = [*PRECREASES, BASE, *corners]
    if p["back"]:
        # Diagram order: corners front, corners back, sides front, sides back.
        steps += [S("turn_over"), *_mirror(corners), S("turn_over"), *sides]
        steps += [S("turn_over"), *_mirror(sides)]
    else:
        steps += sides
    return steps


CATEGORY = Category(
    name="tulip",
    tier="intermediate",
    title="Tulip",
    nouns=("tulip", "tulip flower", "paper tulip"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "corner",
            (0.5, 0.47, 0.44),
            words={
                0.47: "with slightly blunt petals",
                0.44: "with blunt petals",
            },
            doc="height on the centre line the bottom corners are folded to (½ = top point)",
        ),
        Param(
            "overlap",
            (0.01, 0.025, 0.04, 0.055, 0.075),
            words={
                0.01: "with the sides just overlapping",
                0.04: "with the sides well overlapped",
                0.055: "with the sides deeply overlapped",
                0.075: "with the sides very deeply overlapped",
            },
            doc="how far each side point is folded past the centre line",
        ),
        Param("back", (True, False), words={False: "folded on the front only"}),
    ),
    program=program,
    ood_doc=(
        "the corners folded to the top point on a tulip folded front and back (corner = 0.5 "
        "with back = yes): each is seen in training, never together. Folded on the front "
        "only, a tulip's token program is the waterbomb's, so the front-only option is no "
        "structural holdout."
    ),
    ood_combos=({"corner": 0.5, "back": True},),
)
