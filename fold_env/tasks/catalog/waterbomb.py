"""Waterbomb (intermediate tier): the waterbomb base, corners up, sides in — the flat stage.

Source: the traditional waterbomb / balloon (models.md I5). Precrease both diagonals and
both midlines; collapse into the waterbomb base (models.md's verified base: M both
diagonals, V the midline y = ½, F the midline x = ½), the bottom triangle held in front,
the centre of the sheet at the top point. Valley the front layers' two bottom corners up
to the top point (flap folds), then the two side points to the centre line; turn over and
do the same at the back. Ops: Pc ×4, collapse, V ×8 (flap scope), turn over.

Flat stage only, stated plainly: the diagram's last steps tuck the small top flaps into
the pockets (a tuck: Level-0 has no insert-into-pocket op) and inflate the model (3-D:
every crease at a partial angle, the faces bend). The target is the flat model just
before the tucks.

Parameters: ``corner`` — the height on the centre line the bottom corners are folded to
(½ = the top point, as in the diagram; lower = corners short of the top); ``sides`` — the
side points folded to the centre line (``centre``), short of it (``short``), or not at
all (``none``); ``back`` — whether the back is folded too. OOD: a structural holdout,
stated in ``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

PRECREASES = [
    S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
    S("precrease", ((0, 1), (1, 0)), moving=(1, 1)),
    S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
    S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
]
# Waterbomb base: the bottom triangle (0,0),(1,0),(½,½) stays, in front.
BASE = S(
    "collapse",
    creases=(((0, 0), (1, 1), "M"), ((0, 1), (1, 0), "M"), ((0, 0.5), (1, 0.5), "V")),
    hold=(0.45, 0.2),
    note="waterbomb base",
)


def _front(h: float, sides: str) -> list[S]:
    """The front layers' folds, in paper points of the held bottom triangle (whose paper
    points are their own images): valley the corner (0,0) onto (½, h), then the side point
    towards the centre line; the right half is the mirror image in x = ½."""
    # The corner fold is the perpendicular bisector of (0,0) and (½,h): x/2 + h·y = k.
    k = (0.25 + h * h) / 2
    foot = (2 * k, 0.0)  # where it meets the bottom edge
    side = k / (0.5 + h)  # where it meets the triangle's side y = x (the new side point)
    steps = [
        S(
            "valley",
            (foot, (side, side)),
            moving=(0.02, 0.005),
            scope="flap",
            flap=(0.02, 0.005),
            note="corner up",
        ),
        S(
            "valley",
            ((1 - foot[0], 0), (1 - side, side)),
            moving=(0.98, 0.005),
            scope="flap",
            flap=(0.98, 0.005),
            note="corner up",
        ),
    ]
    if sides != "none":
        c = side + (0.5 - side) * (0.5 if sides == "centre" else 0.35)  # the side fold x = c
        y1 = (k - c / 2) / h + 0.5 * (c - (k - c / 2) / h)  # between the corner fold and y = x
        point = (side + 0.3 * (c - side), side)  # just above the side point, on the layers
        point = (point[0], point[0] - 1e-3)
        steps += [
            S(
                "valley",
                ((c, c), (c, y1)),
                moving=point,
                scope="flap",
                flap=point,
                note="side to centre",
            ),
            S(
                "valley",
                ((1 - c, c), (1 - c, y1)),
                moving=(1 - point[0], point[1]),
                scope="flap",
                flap=(1 - point[0], point[1]),
                note="side to centre",
            ),
        ]
    return steps


def _mirror(steps: list[S]) -> list[S]:
    """The same folds on the back layers: paper (x, y) → (x, 1 − y) swaps the bottom and
    top triangles of the base (the back of the model is the front's mirror image)."""

    def m(p: tuple[float, float] | None) -> tuple[float, float] | None:
        return None if p is None else (p[0], 1 - p[1])

    out = []
    for s in steps:
        assert s.through is not None
        out.append(
            S(
                s.op,
                (m(s.through[0]), m(s.through[1])),
                moving=m(s.moving),
                scope=s.scope,
                flap=m(s.flap),
                note=s.note + " (back)",
            )
        )
    return out


def program(p: Setting) -> list[S]:
    front = _front(float(p["corner"]), str(p["sides"]))
    steps = [*PRECREASES, BASE, *front]
    if p["back"]:
        steps += [S("turn_over"), *_mirror(front)]
    return steps


CATEGORY = Category(
    name="waterbomb",
    tier="intermediate",
    title="Waterbomb",
    nouns=("waterbomb", "water bomb", "paper balloon"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "corner",
            (0.5, 0.45, 0.42, 0.35),
            words={
                0.45: "with the corners just short of the top",
                0.42: "with the corners well short of the top",
                0.35: "with the corners far short of the top",
            },
            doc="height on the centre line the bottom corners are folded to (½ = top point)",
        ),
        Param(
            "sides",
            ("centre", "short"),
            ood=("none",),
            words={"short": "with the sides folded part way in", "none": "without the side folds"},
        ),
        Param("back", (True, False), words={False: "folded on the front only"}),
    ),
    program=program,
    ood_doc=(
        "sides = none (the side points left unfolded: folds less than every training "
        "waterbomb) is held out."
    ),
)
