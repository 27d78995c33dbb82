"""Line-mode programs of the classic bases that several complex categories start from.

Not a category (it defines no ``CATEGORY``): the preliminary base and the bird base of
``models.md`` §1a (C1), written in paper points on the unit square, as in
``tests/sim/test_compound.py``. The bird base ends seen from the back (its last step is the
back petal fold after a turn over); categories that go on from the front turn it over.
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S

__all__ = [
    "BIRD_BASE",
    "PRECREASES",
    "PRELIMINARY",
    "R2",
    "T16",
    "bird_base",
    "petal",
]

R2 = float(np.sqrt(2))
T16 = float(np.tan(np.pi / 16))  # 11.25° narrowing folds

Point = tuple[float, float]

C = (0.5, 0.5)
# Midline points at distance 1 − √2/2 from the centre, and the petal hinges' diagonal points.
W, SOUTH = (R2 / 2 - 0.5, 0.5), (0.5, R2 / 2 - 0.5)
E, N = (1.5 - R2 / 2, 0.5), (0.5, 1.5 - R2 / 2)
SW, NE = (R2 / 4, R2 / 4), (1 - R2 / 4, 1 - R2 / 4)

#: Both diagonals and both midlines, precreased on the flat square.
PRECREASES: tuple[S, ...] = (
    S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
    S("precrease", ((0, 1), (1, 0)), moving=(1, 1)),
    S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
    S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
)

#: The preliminary base: V the diagonal (0,1)–(1,0), M both midlines, the diagonal
#: (0,0)–(1,1) flat; the quadrant at (0,0) stays in place, in front; every corner on (0,0).
PRELIMINARY = S(
    "collapse",
    creases=(((0, 1), (1, 0), "V"), ((0, 0.5), (1, 0.5), "M"), ((0.5, 0), (0.5, 1), "M")),
    hold=(0.3, 0.1),
    note="collapse to the preliminary base",
)


def petal(tip: Point, a: Point, b: Point, mid: Point, hold: Point) -> S:
    """Petal fold of the preliminary-base flap whose tip is paper corner ``tip``.

    Its kite creases tip→a, tip→b and their mirror copies in the layers behind (from the
    neighbouring corners) fold M, the hinge a–mid–b folds V, the outer midline pieces
    (edge→a, edge→b) unfold: ``models.md`` §2, petal fold.
    """
    ta, tb = (tip[0], 1 - tip[1]), (1 - tip[0], tip[1])  # the corners beside the tip
    ea, eb = (tip[0], 0.5), (0.5, tip[1])  # the midlines' ends on the tip's edges
    return S(
        "collapse",
        creases=(
            (tip, a, "M"),
            (ta, a, "M"),
            (tip, b, "M"),
            (tb, b, "M"),
            (a, mid, "V"),
            (mid, b, "V"),
            (ea, a, "F"),
            (eb, b, "F"),
        ),
        hold=hold,
        note="petal fold",
    )


def bird_base() -> list[S]:
    """The bird base from the blank square (models.md C1 step 0); ends seen from the back."""
    return [
        *PRECREASES,
        PRELIMINARY,
        # Kite folds of the front flap's lower edges to the centre line, then the top triangle.
        S("precrease", ((0, 0), W), moving=(0.02, 0.3), scope="flap", flap=(0.02, 0.3)),
        S("precrease", ((0, 0), SOUTH), moving=(0.3, 0.02), scope="flap", flap=(0.3, 0.02)),
        S("precrease", (W, SOUTH), moving=(0.45, 0.4), scope="flap", flap=(0.45, 0.4)),
        petal((0, 0), W, SOUTH, SW, hold=(0.9, 0.8)),
        S("turn_over"),
        S("precrease", ((1, 1), E), moving=(0.98, 0.7), scope="flap", flap=(0.98, 0.7)),
        S("precrease", ((1, 1), N), moving=(0.7, 0.98), scope="flap", flap=(0.7, 0.98)),
        petal((1, 1), E, N, NE, hold=(0.3, 0.1)),  # its hinge came with the front's triangle
    ]


BIRD_BASE: tuple[S, ...] = tuple(bird_base())
