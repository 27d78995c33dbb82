"""Samurai helmet (kabuto; simple tier): a triangle, a square, two horns, a brim.

Source: the traditional kabuto (models.md S5): valley the diagonal (corner (1,1) onto
(0,0)); valley both side corners down to the bottom point (a square); valley the two
front flap points up to the top point; valley each point down-outward as a horn along a
line from the square's centre; valley the front bottom point up, then the brim up again
along the centre line; mountain the back bottom point up behind. 10 steps, ops V and M.
The diagrams end by opening the helmet from below (its layers spread apart, not one flap
turned about one line as Level-0's partial angles do), so the target is the flat-folded
helmet before that 3-D step.

Parameters: ``horn`` — the horns' angle away from the reference's 22.5° to the vertical
(degrees; positive turns them up towards the crown); ``brim`` — where the front point's first fold
lies (the paper line x + y = 1 + brim; 3/4 in the reference, the point's tip reaching the
centre line); ``back`` — how the back point is finished: folded up behind along the centre
line (the reference) or left hanging down (a shorter program, as in diagrams that tuck it
in later). OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list``
prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def program(p: Setting) -> list[S]:
    horn, brim, back = float(p["horn"]), float(p["brim"]), p["back"]
    # Horn hinge on the front flap at corner (1,0): from the square's centre (paper
    # (3/4, 1/4)) to the edge y = 0; the reference ends at (1/2 + √2/4, 0), i.e. runs at
    # -67.5° in paper coordinates. `horn` turns it about (3/4, 1/4).
    ang = np.deg2rad(-67.5 + horn)
    x_end = 0.75 + 0.25 * np.cos(ang) / -np.sin(ang)  # meets y = 0
    steps = [
        S("valley", ((1, 0), (0, 1)), moving=(1, 1)),
        S("valley", ((0.5, 0.5), (0.5, 0)), moving=(1, 0)),
        S("valley", ((0.5, 0.5), (0, 0.5)), moving=(0, 1)),
        S("valley", ((0.75, 0.25), (0.5, 0)), moving=(1, 0), scope="flap", flap=(0.98, 0.01)),
        S("valley", ((0.25, 0.75), (0, 0.5)), moving=(0, 1), scope="flap", flap=(0.01, 0.98)),
        S(
            "valley",
            ((0.75, 0.25), (float(x_end), 0)),
            moving=(1, 0),
            scope="flap",
            flap=(0.98, 0.01),
        ),
        S(
            "valley",
            ((0.25, 0.75), (0, float(x_end))),  # mirrored in y = x
            moving=(0, 1),
            scope="flap",
            flap=(0.01, 0.98),
        ),
        S(
            "valley",
            ((1, brim), (brim, 1)),
            moving=(1, 1),
            scope="flap",
            flap=(0.99, 0.99),
        ),
        S("valley", ((1, 0.5), (0.5, 1)), moving=(0.8, 0.8), scope="flap", flap=(0.8, 0.8)),
    ]
    if back == "up":
        steps.append(
            S("mountain", ((0.5, 0), (0, 0.5)), moving=(0, 0), scope="flap", flap=(0.01, 0.01))
        )
    return steps


CATEGORY = Category(
    name="kabuto",
    tier="simple",
    title="Samurai helmet",
    nouns=("samurai helmet", "kabuto", "helmet"),
    source=__doc__ or "",
    final="3d",
    params=(
        Param(
            "horn",
            (0.0, 4.5, -4.5, 9.0),
            words={
                4.5: "with upright horns",
                -4.5: "with wide horns",
                9.0: "with very upright horns",
            },
        ),
        Param(
            "brim",
            (0.75, 0.7, 0.8, 0.85),
            words={
                0.7: "with the brim folded deep",
                0.8: "with the brim folded shallow",
                0.85: "with a narrow brim",
            },
        ),
        Param("back", ("up",), ood=("down",), words={"down": "with the back point left down"}),
    ),
    program=program,
    ood_doc=(
        "back = down (the back point left hanging: a fold less than every training helmet) is"
        " held out."
    ),
)
