"""Swan (simple tier): a kite base narrowed twice, folded in half, neck and head reversed.

Source: the traditional swan (models.md S7), kite axis along the paper diagonal
(0,0)–(1,1), the narrow point at (0,0): precrease the diagonal; valley both edges at (0,0)
onto it (kite base); turn over; valley the new edges onto the axis again (11.25° to the
axis, through all layers); mountain the model in half along the axis; inside reverse fold
the narrow point up as the neck along a line at 45° to the spine; inside reverse fold its
tip as the head the same way, or outside reverse it (the head wraps around the neck's
outside and ends level). 9 steps, ops Pc, V, TO, M, IR, OR; flat. The program
without the head fold ends with the neck's tip pointing straight up (a shorter diagram).

Parameters: ``neck`` — the spine point, in paper (s, s), where the neck's reverse fold
crosses the spine (7/16 in the reference: smaller gives a shorter neck); ``head`` — the
same for the head (1/16 in the reference; ``0`` leaves the head unfolded); ``head_fold`` —
``inside`` (the reference) or ``outside`` reverse. Every crease of
the kite and of the narrowing runs through (0, 0), so each layer near the spine is a
linear image of the paper there: the paper point (s, s·tan 3π/16) lies on the 45° line
through the spine point (s, s) for every s, which is why one formula serves every setting.
OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

R2 = float(np.sqrt(2))
T16 = float(np.tan(np.pi / 16))  # the narrowing creases: 11.25° to the axis
T3 = float(np.tan(3 * np.pi / 16))  # the 45° line's paper image in the narrowed layers


def _reverse(s: float, seed: tuple[float, float]) -> S:
    return S("inside_reverse", ((s, s), (s, s * T3)), moving=seed, scope="flap", flap=seed)


def _outside_reverse(s: float, seed: tuple[float, float]) -> S:
    # The fold line through the spine point (s, s) along the paper's vertical: on the
    # upright neck it runs at 45° the other way from the inside reverse's line, so the tip
    # wraps around the outside of the neck and ends level.
    return S("outside_reverse", ((s, s), (s, s * (2 - T3))), moving=seed, scope="flap", flap=seed)


def program(p: Setting) -> list[S]:
    neck, head = float(p["neck"]), float(p["head"])
    head_step = _outside_reverse if p["head_fold"] == "outside" else _reverse
    steps = [
        S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
        S("valley", ((0, 0), (R2 - 1, 1)), moving=(0, 1)),  # kite
        S("valley", ((0, 0), (1, R2 - 1)), moving=(1, 0)),
        S("turn_over"),
        S("valley", ((0, 0), (1, T16)), moving=(1, 0.3)),  # narrow again, all layers
        S("valley", ((0, 0), (T16, 1)), moving=(0.3, 1)),
        S("mountain", ((0, 0), (1, 1)), moving=(1, 0.01)),  # in half along the axis
        _reverse(neck, (0.05, 0.04)),  # neck
    ]
    if head > 0:
        steps.append(head_step(head, (0.01, 0.008)))  # head, on the neck's tip
    return steps


CATEGORY = Category(
    name="swan",
    tier="simple",
    title="Swan",
    nouns=("swan", "paper swan", "goose"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "neck",
            (0.4375, 0.375, 0.40625, 0.46875, 0.5, 0.5625),
            words={
                0.375: "with a short neck",
                0.40625: "with a shortish neck",
                0.46875: "with a longish neck",
                0.5: "with a long neck",
                0.5625: "with a very long neck",
            },
        ),
        Param(
            "head",
            (0.0625, 0.09375, 0.125, 0.03125),
            ood=(0.0,),
            words={
                0.03125: "with a short head",
                0.0: "without a head fold",
                0.09375: "with a long head",
                0.125: "with a very long head",
            },
        ),
        Param(
            "head_fold",
            ("inside", "outside"),
            words={"outside": "with the head reversed outside"},
        ),
    ),
    # An unfolded head is folded neither way: one setting, not two.
    redundant=({"head": 0.0, "head_fold": "outside"},),
    program=program,
    ood_doc="head = 0 (no head fold: a reverse fold less than every training swan) is held out.",
)
