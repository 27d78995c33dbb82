"""Paper airplane (simple tier): the classic dart folded from a square.

Source: the classic dart on a square (models.md S1), nose at paper (1/2, 1): precrease the
centre line x = 1/2; valley both top corners to it; valley both slanted edges to it again
(22.5° to the axis, the "dart" narrowing); mountain the model in half along x = 1/2; valley
the front wing down and mountain the back wing behind along one line from the nose to a
point at the keel depth from the tail. 8 steps, ops Pc, V, M. The diagrams end by opening
both wings to about 90°, two open folds at once; Level-0's partial angles open one fold at a
time (docs/ops.md, "Partial angles"), so the target is the flat-folded plane before that
3-D shaping step.

Parameters: ``keel`` — the keel's depth at the tail (the wing line runs from the nose to
x = 1/2 + keel on the tail edge; the reference has 1/8); ``dart`` — whether the slanted
edges are narrowed a second time (steps 4–5; without them the plane has the wide nose of
the basic glider); ``wing`` — the wing line tapers from the nose (the reference) or runs
parallel to the keel. OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks
list`` prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

R2 = float(np.sqrt(2))


def program(p: Setting) -> list[S]:
    keel, dart = float(p["keel"]), bool(p["dart"])
    parallel = p["wing"] == "parallel"
    steps = [
        S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
        S("valley", ((0, 0.5), (0.5, 1)), moving=(0, 1)),
        S("valley", ((0.5, 1), (1, 0.5)), moving=(1, 1)),
    ]
    # The right half's outermost raw edge on the tail edge y = 0 (paper x): it bounds the
    # main sheet's part that the wing line must stay inside.
    edge = R2 - 0.5 if dart else 1.0
    if dart:
        steps += [
            S("valley", ((0.5, 1), (1.5 - R2, 0)), moving=(0, 0)),
            S("valley", ((0.5, 1), (R2 - 0.5, 0)), moving=(1, 0)),
        ]
    steps.append(S("mountain", ((0.5, 0), (0.5, 1)), moving=(0.45, 0.1)))
    # The wing line in the folded frame (the right half stays where it was): from the nose,
    # or parallel to the keel, to x = 1/2 + keel on the tail edge. Its paper points on the
    # front wing are themselves; on the back wing they are mirrored in x = 1/2.
    top = (0.5 + keel, 0.5) if parallel else (0.5, 1.0)
    tail = (0.5 + keel, 0.0)
    seed_r = (0.5 * (0.5 + keel + edge), 0.01)  # between the wing line and the raw edge
    seed_l = (1 - seed_r[0], 0.01)
    steps += [
        S("valley", (top, tail), moving=seed_r, scope="flap", flap=seed_r),
        S(
            "mountain",
            ((1 - top[0], top[1]), (1 - tail[0], 0.0)),
            moving=seed_l,
            scope="flap",
            flap=seed_l,
        ),
    ]
    return steps


CATEGORY = Category(
    name="airplane",
    tier="simple",
    title="Paper airplane",
    nouns=("paper airplane", "paper plane", "dart"),
    source=__doc__ or "",
    final="3d",
    params=(
        Param(
            "keel",
            (0.125, 0.09375, 0.109375, 0.140625, 0.15625, 0.078125, 0.1875),
            words={
                0.078125: "with a very shallow keel",
                0.09375: "with a shallow keel",
                0.109375: "with a fairly shallow keel",
                0.140625: "with a fairly deep keel",
                0.15625: "with a deep keel",
                0.1875: "with a very deep keel",
            },
        ),
        Param("dart", (True, False), words={False: "with a wide nose"}),
        Param("wing", ("tapered", "parallel"), words={"parallel": "with straight wings"}),
    ),
    program=program,
    ood_doc=(
        "a wide-nosed plane with straight wings (dart = no with wing = parallel): both "
        "options are seen in training, never together."
    ),
    ood_combos=({"dart": False, "wing": "parallel"},),
)
