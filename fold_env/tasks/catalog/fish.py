"""Fish (intermediate tier): the fish base, the tail folded behind with a fin, the mouth.

Source: the traditional fish from the fish base (models.md I4). The fish base is two kite
folds at opposite corners plus two rabbit ears; here, as in the diagram, the kite lines of
both corners (1,0) and (0,1) and both diagonals are precreased and unfolded, the rabbit
ears' spines (x = 1 − √2/2 and y = √2/2) precreased too, and the base is collapsed in one
compound move (both rabbit ears at once). Its folded creases are models.md's verified
fish base (6 M, 2 V); the full-line precreases stay on the paper as F lines beyond the
incentres, as they do on folded paper. Then the tail end (corner (0,1)) is mountain
folded behind across the axis, its tip folded back out (a second mountain fold of that
flap alone) so it sticks out as the tail fin, and optionally the mouth (corner (1,0)) is
mountain folded behind. Ops: Pc ×8, collapse (rabbit ears), M ×1–3. Flat.

Parameters: ``tail`` — how far from the tip (along the axis) the tail is folded behind;
``fin`` — how far the tail fin sticks out past that fold (0: no fin fold); ``mouth`` — the
depth of the mouth fold (0: none). OOD: a structural holdout, stated in ``ood_doc``
(``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

R2 = float(np.sqrt(2))
A, B, T = 1 - R2 / 2, R2 / 2, R2 - 1  # incentres (A, A), (B, B); tan 22.5°

PRECREASES: tuple[S, ...] = (
    S("precrease", ((1, 0), (0, 1)), moving=(1, 1), note="axis"),
    S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
    # Kite lines of the corners (1,0) and (0,1): each edge there onto the axis.
    S("precrease", ((1, 0), (0, T)), moving=(0, 0), note="kite"),
    S("precrease", ((1, 0), (1 - T, 1)), moving=(1, 1), note="kite"),
    S("precrease", ((0, 1), (T, 0)), moving=(0, 0), note="kite"),
    S("precrease", ((0, 1), (1, 1 - T)), moving=(1, 1), note="kite"),
    # The rabbit ears' spines, perpendicular from each incentre to an edge.
    S("precrease", ((A, 0), (A, 1)), moving=(0, 0.5), note="ear spine"),
    S("precrease", ((0, B), (1, B)), moving=(0.5, 1), note="ear spine"),
)
FISH_BASE = S(
    "collapse",
    creases=(
        ((A, 0), (A, A), "V"),
        ((1, B), (B, B), "V"),
        ((0, 0), (A, A), "M"),
        ((0, 1), (A, A), "M"),
        ((0, 1), (B, B), "M"),
        ((1, 0), (A, A), "M"),
        ((1, 0), (B, B), "M"),
        ((1, 1), (B, B), "M"),
    ),
    hold=(0.6, 0.3),
    note="fish base (two rabbit ears)",
)

# The base's axis (the F diagonal from (0,1) to (1,0)) and the layer holding it stay where
# they are on the sheet, so paper points on and just beside the axis are their own images.
_U = np.array([1.0, -1.0]) / R2  # along the axis, from the tail end (0,1) to the mouth (1,0)
_ACROSS = np.array([1.0, 1.0])  # perpendicular to the axis


def _across_axis(at: np.ndarray, off: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Two paper points on the line across the axis at paper point ``at`` (the second one
    ``off`` beside the axis, inside the layer the axis lies in)."""
    q = at + off * _ACROSS
    return (float(at[0]), float(at[1])), (float(q[0]), float(q[1]))


def program(p: Setting) -> list[S]:
    d, fin, mouth = float(p["tail"]), float(p["fin"]), float(p["mouth"])
    tip, head = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    near_tip = tuple(float(x) for x in tip + 0.1 * d * _U + 0.01 * d * _ACROSS)
    steps = [
        *PRECREASES,
        FISH_BASE,
        S(
            "mountain",
            _across_axis(tip + d * _U, 0.2 * d),
            moving=tuple(float(x) for x in tip + 0.3 * d * _U),
            note="tail behind",
        ),
    ]
    if fin:
        # The tail lies behind, pointing back along the axis: paper at distance s from the
        # tip lies 2d − s from where the tip was. Folding it out again at s = (d + fin)/2
        # puts the tip at d − fin: ``fin`` past the first fold, outside the body.
        e = (d + fin) / 2
        steps.append(
            S(
                "mountain",
                _across_axis(tip + e * _U, 0.2 * e),
                moving=near_tip,
                scope="flap",
                flap=near_tip,
                note="tail fin",
            )
        )
    if mouth:
        steps.append(
            S(
                "mountain",
                _across_axis(head - mouth * _U, 0.2 * mouth),
                moving=tuple(float(x) for x in head - 0.3 * mouth * _U),
                note="mouth",
            )
        )
    return steps


CATEGORY = Category(
    name="fish",
    tier="intermediate",
    title="Fish",
    nouns=("fish", "paper fish"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "tail",
            (0.3, 0.25, 0.35, 0.4),
            words={
                0.25: "with a short tail",
                0.35: "with a long tail",
                0.4: "with a very long tail",
            },
            doc="distance from the tail tip to the fold behind, along the axis",
        ),
        Param(
            "fin",
            (0.08, 0.12, 0.0),
            words={
                0.08: "with a small tail fin",
                0.12: "with a big tail fin",
                0.0: "without a tail fin",
            },
            doc="how far the tail fin sticks out past the tail fold",
        ),
        Param("mouth", (0.1, 0.0), words={0.1: "with a blunt mouth"}),
    ),
    program=program,
    ood_doc=(
        "a fish with neither a tail fin nor a mouth fold (fin = 0 with mouth = 0): each "
        "omission is seen in training, never both."
    ),
    ood_combos=({"fin": 0.0, "mouth": 0.0},),
)
