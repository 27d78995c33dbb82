"""Drinking cup (simple tier): a triangle, two side flaps, the two rim flaps.

Source: the traditional drinking cup (models.md S2): valley the diagonal (corner (1,1)
onto (0,0)), a triangle with both free corners at the apex; valley each base corner across
to the opposite side, through both layers; fold the front apex layer down and the back one
down behind along the line through the two flaps' tips. 5 steps, ops V and M. Two
deviations, said plainly: (1) the diagrams tuck the front apex layer into the pocket of the
front flap; Level-0's line folds have no tuck, so it is folded down as a valley over the
front — the same crease pattern (same creases, same M/V labels), only that flap's place in
the stack differs; (2) the diagrams end by opening the cup's mouth, which bends the layers
apart rather than turning one flap about one line (the only partial angle Level-0 has,
docs/ops.md), so the target is the flat-folded cup before that 3-D step.

Parameters: ``reach`` — where each base corner lands on the opposite side, as its height
above the apex along that side (√2 − 1 in the reference, the 22.5° construction whose
creases meet the edges exactly at the flaps' tips; lower folds the flaps' tips lower; higher than the reference would make the rim line
cut through the first flap);
``rim`` — how far below the flaps' tips the rim flaps are folded (0 in the reference; the
line x + y = reach − rim in the triangle's frame). OOD: a structural holdout, stated in
``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

R2 = float(np.sqrt(2))


def _corner_fold(h: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The crease taking base corner (1, 0) onto (0, h) (the triangle's frame is the back
    layer's paper frame): the perpendicular bisector, from the edge y = 0 to the base
    x + y = 1, as two paper points of the back layer."""
    mid = np.array([0.5, h / 2])
    d = np.array([h, 1.0])
    on_edge = mid + (-h / 2) * d
    on_base = mid + ((0.5 - h / 2) / (1 + h)) * d
    return (float(on_base[0]), float(on_base[1])), (float(on_edge[0]), float(on_edge[1]))


def program(p: Setting) -> list[S]:
    h, rim = float(p["reach"]), float(p["rim"])
    (bx, by), (ex, ey) = _corner_fold(h)
    c = h - rim  # the rim line x + y = c in the triangle's frame
    steps = [
        S("valley", ((1, 0), (0, 1)), moving=(1, 1)),
        S("valley", ((bx, by), (ex, ey)), moving=(1, 0)),
        S("valley", ((by, bx), (ey, ex)), moving=(0, 1)),  # mirrored in y = x
        # Front apex layer (paper corner (1,1), mirrored in x + y = 1 by step 1).
        S("valley", ((1, 1 - c), (1 - c, 1)), moving=(0.99, 0.99), scope="flap", flap=(0.99, 0.99)),
    ]
    if p["back"]:
        steps.append(
            S("mountain", ((c, 0), (0, c)), moving=(0.01, 0.01), scope="flap", flap=(0.01, 0.01))
        )
    return steps


CATEGORY = Category(
    name="cup",
    tier="simple",
    title="Drinking cup",
    nouns=("cup", "drinking cup", "paper cup"),
    source=__doc__ or "",
    final="3d",
    params=(
        Param(
            "reach",
            (R2 - 1, 0.34, 0.36, 0.38, 0.4, 0.32),
            words={
                0.34: "with low side flaps",
                0.36: "with fairly low side flaps",
                0.38: "with slightly low side flaps",
                0.4: "with nearly level side flaps",
                0.32: "with very low side flaps",
            },
        ),
        Param(
            "rim",
            (0.0, 0.03, 0.06, 0.09, 0.045),
            words={
                0.03: "with a low rim",
                0.045: "with a medium rim",
                0.06: "with a deep rim",
                0.09: "with a very deep rim",
            },
        ),
        Param(
            "back",
            (True,),
            ood=(False,),
            words={False: "with only the front flap folded down"},
            doc="whether the back rim flap is folded down behind too",
        ),
    ),
    program=program,
    ood_doc="back = no (the back rim flap left up: a flap less than every training cup) is held out.",
)
