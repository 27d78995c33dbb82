"""Crane (orizuru, complex tier): the bird base, narrowed legs, neck, tail and head.

Source: the traditional crane as diagrammed in models.md C1 (= Flat-Folder's Traditional
Crane): the bird base from the blank square (precrease both diagonals and midlines,
collapse to the preliminary base, kite and top-triangle precreases, petal fold front and
back), turn over, narrow both legs front and back (V, V, M, M from each leg tip), inside
reverse fold the neck and the tail through the hinge centre, inside reverse fold the head.
About 20 steps; ops Pc, collapse (preliminary base, 2 petal folds), V, M, TO, IR ×3. The
final form of the real model is 3-D (wings spread down to about 90°: two open folds at
once; ``final`` says so); Level-0's partial angles open one fold at a time (docs/ops.md,
"Partial angles"), so the target is the flat-folded crane before that shaping step.

Parameters: ``neck`` and ``tail`` —
where the neck's (tail's) reverse-fold line crosses the leg's narrowed edge, as the distance
along that edge from the model's waist (the reference √(2+√2)/4 ≈ 0.462 makes the neck point
up at 45°; shorter means a lower, wider-angled neck); ``head`` — the distance of the head's
reverse fold from the neck's tip along the spine (the reference 0.1147). OOD: a structural
holdout, stated in ``ood_doc`` (``learn2fold tasks list`` prints it). The legs' narrowing
is not a parameter: it must
bring the raw edges onto the centre line (11.25°) — with a shallower narrowing (8° tried)
the neck's reverse fold has no layer order (the tip cannot go between the leg's layers).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import BIRD_BASE, T16

Q_REF = float(np.sqrt(2 + np.sqrt(2)) / 4)  # ≈ 0.46194
HEAD_REF = 1 - 0.8852990250365  # the reference crane's head spine point, (1 - t, t)


def program(p: Setting) -> list[S]:
    tn = T16
    qn, qt, head = float(p["neck"]), float(p["tail"]), p["head"]
    # The crane steps start from the bird base seen from the front (BIRD_BASE ends at the
    # back). Narrowing creases run from each leg tip, (1,0) and (0,1), at 11.25°.
    steps = [
        *BIRD_BASE,
        S("turn_over"),
        S("valley", ((1, 0), (0.9, 0.1 * tn)), moving=(0.7, 0.1), scope="flap", flap=(0.7, 0.1)),
        S("valley", ((0, 1), (0.1 * tn, 0.9)), moving=(0.1, 0.7), scope="flap", flap=(0.1, 0.7)),
        S(
            "mountain",
            ((0, 1), (0.1, 1 - 0.1 * tn)),
            moving=(0.3, 0.9),
            scope="flap",
            flap=(0.3, 0.9),
        ),
        S(
            "mountain",
            ((1, 0), (1 - 0.1 * tn, 0.1)),
            moving=(0.9, 0.3),
            scope="flap",
            flap=(0.9, 0.3),
        ),
        # Neck and tail: inside reverse folds through the hinge centre (paper (1/2, 0) and
        # (1/2, 1)) and a point of the leg's narrowing crease.
        S(
            "inside_reverse",
            ((0.5, 0), (1 - qn, tn * qn)),
            moving=(0.97, 0.015),
            scope="flap",
            flap=(0.97, 0.015),
            note="neck",
        ),
        S(
            "inside_reverse",
            ((0.5, 1), (qt, 1 - tn * qt)),
            moving=(0.015, 0.97),
            scope="flap",
            flap=(0.015, 0.97),
            note="tail",
        ),
    ]
    if head == "none":
        return steps
    # Head: an inside reverse fold of the neck's tip along the paper vertical through
    # the spine point (1 - t, t) (horizontal in the folded frame for the reference).
    t = float(head)
    steps.append(
        S(
            "inside_reverse",
            ((1 - t, t), (1 - t, 0.7 * t)),
            moving=(0.995, 0.002),
            scope="flap",
            flap=(0.995, 0.002),
            note="head",
        )
    )
    return steps


CATEGORY = Category(
    name="crane",
    tier="complex",
    title="Crane",
    nouns=("crane", "paper crane", "orizuru"),
    source=__doc__ or "",
    final="3d",
    params=(
        Param(
            "neck",
            (Q_REF, 0.40, 0.43, 0.50, 0.36),
            words={
                0.40: "with a low neck",
                0.43: "with a slightly low neck",
                0.50: "with a tall neck",
                0.36: "with a very low neck",
            },
        ),
        Param("tail", (Q_REF, 0.42), words={0.42: "with a low tail"}),
        Param(
            "head",
            (HEAD_REF, 0.09, 0.14),
            ood=("none",),
            words={0.09: "with a small head", 0.14: "with a big head", "none": "without a head"},
        ),
    ),
    program=program,
    ood_doc="head = none (no head reverse fold: a fold less than every training crane) is held out.",
)
