"""Dog face (simple tier): a triangle, two ears, the chin folded behind.

Source: the traditional dog face (models.md S4): valley the diagonal (corner (0,0) onto
(1,1)); valley both ears down along lines from points on the folded edge; mountain the top
point behind. 4 steps, ops V and M, flat.

Parameters: ``ear`` — where the ear creases meet the long edge (distance from its middle,
along it); ``tilt`` — the ears' angle away from the 22.5° family's line (degrees);
``chin`` — how far down the chin is folded behind. OOD: a structural holdout, stated in
``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def program(p: Setting) -> list[S]:
    ear, tilt, chin = float(p["ear"]), float(p["tilt"]), p["chin"]
    # Ear hinge: from the point of the folded diagonal (1,0)-(0,1) at `ear` (along x) from
    # its middle, at -22.5° + tilt, to the edge x = 1 (the reference: ear = 0.25, tilt = 0).
    a = np.array([0.5 + ear, 0.5 - ear])
    ang = np.deg2rad(-22.5 + tilt)
    b = a + np.array([np.cos(ang), np.sin(ang)]) * ((1.0 - a[0]) / np.cos(ang))  # meets x = 1
    ear_r = ((float(a[0]), float(a[1])), (1.0, float(b[1])))
    ear_l = ((float(a[1]), float(a[0])), (float(b[1]), 1.0))  # mirrored in y = x
    steps = [
        S("valley", ((0, 1), (1, 0)), moving=(0, 0)),
        S("valley", ear_r, moving=(1, 0)),
        S("valley", ear_l, moving=(0, 1)),
    ]
    if chin != "none":
        c = float(chin)
        steps.append(S("mountain", ((1, 1 - c), (1 - c, 1)), moving=(1, 1)))
    return steps


CATEGORY = Category(
    name="dog_face",
    tier="simple",
    title="Dog face",
    nouns=("dog face", "puppy face", "dog's head"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "ear",
            (0.2, 0.25, 0.28, 0.3, 0.33),
            words={
                0.2: "with small ears",
                0.28: "with large ears",
                0.3: "with big ears",
                0.33: "with very big ears",
            },
        ),
        Param("tilt", (0.0, 5.0, -5.0), words={5.0: "ears turned out", -5.0: "ears turned in"}),
        Param(
            "chin",
            (0.25, 0.3, 0.2),
            ood=("none",),
            words={0.3: "a long chin", 0.2: "a short chin", "none": "a pointed chin"},
        ),
    ),
    program=program,
    ood_doc="chin = none (the chin left pointed: a fold less than every training face) is held out.",
)
