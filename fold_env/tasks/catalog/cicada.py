"""Cicada (semi; simple tier): a triangle, a diamond, two wings, a head of two bands.

Source: the traditional cicada (models.md S6): valley the diagonal (corner (1,1) onto
(0,0)); valley both base corners up to the apex (a diamond); valley the two wings down
(top layer only) along lines from the side corners through the centre line; valley the
top layer of the head point down, then the second layer a little higher, leaving a band.
7 steps, op V only, flat.

Parameters: ``wing`` — the wings' angle away from the reference's 22.5° below the
horizontal (degrees; positive turns them towards the body's axis); ``head`` — the height, as a fraction
of the triangle's height, of the first head fold (5/8 in the reference); ``band`` — how
much higher the second layer is folded (as a fraction of the height; 1/8 in the
reference). OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list``
prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def program(p: Setting) -> list[S]:
    wing, head, band = float(p["wing"]), float(p["head"]), p["band"]
    # Right wing hinge: from the side corner (paper (1, 1/2) after step 2) across the front
    # flap. On that flap, the reference hinge runs from (1, 1/2) to (1 - √2/4, √2/4), i.e.
    # at -180° + 22.5° = -157.5° in paper coordinates; `wing` turns it about (1, 1/2).
    ang = np.deg2rad(-157.5 - wing)
    d = np.array([np.cos(ang), np.sin(ang)])
    a = np.array([1.0, 0.5]) + 0.3 * d  # a second paper point on the hinge, on the flap
    right = ((1.0, 0.5), (float(a[0]), float(a[1])))
    # The left wing's layer is the right one's image under the half turn about the centre.
    left = ((0.0, 0.5), (float(1 - a[0]), float(1 - a[1])))
    # Head folds: the apex (paper (1,1) in front, (0,0) behind) lies at the triangle's
    # height a = √2/2 above the folded diagonal; a fold at height f·a is the paper line
    # x + y = 1 + f (front layer) or x + y = 1 - f (second layer).
    f1 = head
    steps = [
        S("valley", ((1, 0), (0, 1)), moving=(1, 1)),
        S("valley", ((1, 0.5), (0.5, 0.5)), moving=(1, 0)),
        S("valley", ((0, 0.5), (0.5, 0.5)), moving=(0, 1)),
        S("valley", right, moving=(0.98, 0.01), scope="flap", flap=(0.98, 0.01)),
        S("valley", left, moving=(0.01, 0.98), scope="flap", flap=(0.01, 0.98)),
        S("valley", ((1, f1), (f1, 1)), moving=(1, 1), scope="flap", flap=(0.99, 0.99)),
    ]
    if band != "none":
        f2 = head + float(band)
        steps.append(
            S("valley", ((1 - f2, 0), (0, 1 - f2)), moving=(0, 0), scope="flap", flap=(0.01, 0.01))
        )
    return steps


CATEGORY = Category(
    name="cicada",
    tier="simple",
    title="Cicada",
    nouns=("cicada", "paper cicada", "insect"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "wing",
            (0.0, 4.0, -4.0, 8.0),
            words={
                4.0: "with wings held close",
                -4.0: "with spread wings",
                8.0: "with wings held very close",
            },
        ),
        Param("head", (0.625, 0.6, 0.65), words={0.6: "a big head", 0.65: "a small head"}),
        Param(
            "band",
            (0.125, 0.1, 0.15, 0.175),
            ood=("none",),
            words={
                0.1: "a thin band",
                0.15: "a wide band",
                0.175: "a very wide band",
                "none": "a single head fold",
            },
        ),
    ),
    program=program,
    ood_doc=(
        "band = none (the second head fold left out: a fold less than every training cicada) "
        "is held out."
    ),
)
