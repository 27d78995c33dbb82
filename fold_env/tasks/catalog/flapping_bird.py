"""Flapping bird (intermediate tier): the bird base, neck and tail reversed up, a head.

Source: the traditional flapping bird (models.md I3). The bird base exactly as models.md
C1 builds it (and as ``bird_base.fold`` stores it): precrease both diagonals and both
midlines, collapse to the preliminary base, kite-fold the front flap's lower edges to the
centre and the top triangle down (precreases), petal fold the front, turn over, the same
at the back. Then, with the base seen from the front, inside reverse fold both lower
flaps — unnarrowed, unlike the crane — up and out between the wings along a line from the
hinge centre (neck and tail), and inside reverse fold the neck's tip (head). Ops: Pc ×9,
collapse ×3 (preliminary base, two petal folds), TO ×2, IR ×3.

The diagram's last step curves the wings and pulls the tail to flap them (3-D: the wings
bend, which no rigid partial fold of one flap about one line — Level-0's partial angles —
expresses), so the target is the flat bird before that shaping.

Parameters: ``neck`` and ``tail`` — the angle between each raised flap and the body's
axis (degrees; 45° puts them where the crane's neck goes); ``head`` — how far from the
neck's tip the head's reverse fold crosses the spine (paper units). OOD: a structural
holdout, stated in ``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import BIRD_BASE, R2

# Seen from the front, the bird base's axis runs along y = x: the lower flaps' tips (paper
# corners (1,0), (0,1)) at the origin, the hinge centre at H = (√2/4, √2/4), and the lower
# flap of corner (1,0) is the triangle (0,0), H, SIDE, folded along its spine (0,0)–H; its
# near layer is the paper triangle (1,0), (1−√2/4, √2/4), (½, √2/2−½), placed by
# (x, y) ↦ (1 − x, y), and the other flap is its mirror image in y = x.
_H = np.array([R2 / 4, R2 / 4])
_SIDE = np.array([0.5, R2 / 2 - 0.5])


def _edge_point(beta: float) -> np.ndarray:
    """Where the reverse fold line from H meets the flap's raw edge (0,0)–SIDE, for a flap
    raised to ``beta`` degrees from the axis: reflecting the flap's direction (225°) across
    the line gives 45° − beta, so the line runs at 315° − beta/2."""
    phi = np.deg2rad(315.0 - beta / 2)
    u = np.array([np.cos(phi), np.sin(phi)])
    t, _ = np.linalg.solve(np.column_stack([_SIDE, -u]), _H)
    return t * _SIDE


def program(p: Setting) -> list[S]:
    h = R2 / 4
    qn, qt = _edge_point(float(p["neck"])), _edge_point(float(p["tail"]))
    head = p["head"]
    neck = ((1 - h, h), (float(1 - qn[0]), float(qn[1])))
    tail = ((h, 1 - h), (float(qt[1]), float(1 - qt[0])))  # the mirror flap, corner (0,1)
    steps = [
        *BIRD_BASE,
        S("turn_over", note="bird base seen from the front"),
        S(
            "inside_reverse",
            neck,
            moving=(0.97, 0.015),
            scope="flap",
            flap=(0.97, 0.015),
            note="neck",
        ),
        S(
            "inside_reverse",
            tail,
            moving=(0.015, 0.97),
            scope="flap",
            flap=(0.015, 0.97),
            note="tail",
        ),
    ]
    if head == "none":
        return steps
    th = float(head)
    steps += [
        # Head: the line crosses the neck's spine (paper x + y = 1) at (1 − th, th), at 45°
        # to it (the paper vertical), as in the crane.
        S(
            "inside_reverse",
            ((1 - th, th), (1 - th, th / 2)),
            moving=(0.99, 0.005),
            scope="flap",
            flap=(0.99, 0.005),
            note="head",
        ),
    ]
    return steps


CATEGORY = Category(
    name="flapping_bird",
    tier="intermediate",
    title="Flapping bird",
    nouns=("flapping bird", "flapping crane", "paper flapping bird"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "neck",
            (45.0, 35.0, 55.0, 65.0),
            words={
                35.0: "with a low neck",
                55.0: "with a raised neck",
                65.0: "with a steeply raised neck",
            },
            doc="angle between the neck and the body's axis (degrees)",
        ),
        Param(
            "tail",
            (45.0, 35.0, 55.0),
            words={35.0: "with a low tail", 55.0: "with a raised tail"},
            doc="angle between the tail and the body's axis (degrees)",
        ),
        Param(
            "head",
            (0.1, 0.13),
            ood=("none",),
            words={0.1: "with a small head", 0.13: "with a big head", "none": "without a head"},
            doc="distance from the neck's tip to the head fold along the spine",
        ),
    ),
    program=program,
    ood_doc="head = none (no head reverse fold: a fold less than every training bird) is held out.",
)
