"""Stag beetle (complex tier): a bird-base insect seen from above — two hooked mandibles,
the head between them and a long body of both wings folded down.

Replaces the box-pleated insect (``box_pleat_insect``): the version that grounded was a
preliminary base with one to three pleats through all layers, a square with pleats and
no legs or antennae; thinning a box-pleated base's flaps into legs needs sinks and
swivels, which have no token grounding here, and the shaping tried with line folds
failed (docs/design/complex-tier-pending.md). This category makes the complex tier's
insect from the bird base instead, with ops that already ground in the crane and the
long-tailed bird.

Source: the bird-base family of models.md C1 (``_bases.BIRD_BASE``: precrease both
diagonals and midlines, collapse to the preliminary base, kite and top-triangle
precreases, petal fold front and back), turn over; narrow both lower flaps front (V) and
back (M) with the crane's 11.25° creases from their tips; inside reverse fold both up
and out through the waist, as the crane's neck and tail, for the two mandibles; inside
reverse fold each mandible's tip inwards (the crane's head, along a line 30° off the
paper vertical) for the hooks; fold both wings (petals) down along a line parallel to the
hinge, front (V) and back (M), onto each other as the beetle's body. The closed top
triangle between the mandibles is the head. Seen flat: a pointed body below, the head,
and two long mandibles in a V with inward hooks (an insect silhouette; the legs of a real
stag beetle would need more flaps than the bird base has). 25 steps; ops Pc ×9, collapse
×3 (preliminary base, two petal folds), TO ×2, V ×3, M ×3, IR ×4, rotate. Flat.

Parameters: ``mandibles`` — where the mandibles' reverse-fold line crosses the narrowed
edge, as the distance along it from the waist (the crane's √(2+√2)/4 ≈ 0.462 puts them
at 45°; larger is steeper: 0.462, 0.47, 0.48); ``hooks`` — how far from a mandible's tip
its hook's reverse fold crosses the spine (paper units); ``body`` — the distance along
the wings' spine from the hinge to the line they are folded down along (a longer body
for a smaller value). OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks
list`` prints it). A wing line nearer the
hinge (body = 0.08) is refused for the back wing with the mandibles at 0.462 or steeper
("nothing holds the moving part"), so the body's values start at 0.10. The last step
turns the model 45° so that it is seen upright (as the sailboat's).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import BIRD_BASE, R2, T16
from .long_tail_bird import Q_REF, _exact, _flap

HOOK_ANGLE = np.deg2rad(30.0)  # the hooks' fold line, off the paper vertical (inwards)

# The front wing (petal, paper tip (0, 0)): its hinge centre and unit vectors along its
# spine (towards the tip) and along the hinge; the back wing is the image under p ↦ 1 − p
# (seen from the front it lies on the front one, mirrored).
_SW = np.array([R2 / 4, R2 / 4])
_SPINE = np.array([-1.0, -1.0]) / R2
_HINGE = np.array([-1.0, 1.0]) / R2


def program(p: Setting) -> list[S]:
    tn = T16
    q, d = float(p["mandibles"]), float(p["body"])
    t = 0.1 if p["hooks"] == "none" else float(p["hooks"])
    # The hook of the flap with tip (1, 0): through the spine point (1 − t, t), 30° off the
    # paper vertical; the flap with tip (0, 1) is its mirror image in y = x.
    hook = np.array([1 - t, t])
    hd = 0.03 * np.array([np.sin(-HOOK_ANGLE), -np.cos(HOOK_ANGLE)])
    # The wings' fold line: through the spine point at distance d from the hinge centre,
    # parallel to the hinge; a point near the tip moves.
    w1, w2 = _SW + d * _SPINE, _SW + d * _SPINE + 0.1 * _HINGE
    tip = _SW + 0.45 * _SPINE + 0.01 * _HINGE
    steps = [
        *BIRD_BASE,
        S("turn_over", note="bird base seen from the front"),
        # Narrow both lower flaps, 11.25° from their tips, both layers (as the crane).
        _flap("valley", ((1, 0), (0.9, 0.1 * tn)), (0.7, 0.1), "narrow a mandible"),
        _flap("valley", ((0, 1), (0.1 * tn, 0.9)), (0.1, 0.7), "narrow a mandible"),
        _flap("mountain", ((0, 1), (0.1, 1 - 0.1 * tn)), (0.3, 0.9), "narrow a mandible"),
        _flap("mountain", ((1, 0), (1 - 0.1 * tn, 0.1)), (0.9, 0.3), "narrow a mandible"),
        # The mandibles: up and out through the waist (the crane's neck and tail).
        _flap("inside_reverse", ((0.5, 0), (1 - q, tn * q)), (0.97, 0.015), "mandible"),
        _flap("inside_reverse", ((0.5, 1), (q, 1 - tn * q)), (0.015, 0.97), "mandible"),
        # The hooks: each mandible's tip reversed inwards.
        _flap("inside_reverse", (_exact(hook), _exact(hook + hd)), (0.995, 0.002), "hook"),
        _flap(
            "inside_reverse",
            (_exact(hook[::-1]), _exact((hook + hd)[::-1])),
            (0.002, 0.995),
            "hook",
        ),
        # The body: both wings down onto each other, front (V) and back (M).
        _flap("valley", (_exact(w1), _exact(w2)), _exact(tip), "body"),
        _flap("mountain", (_exact(1 - w1), _exact(1 - w2)), _exact(1 - tip), "body"),
        S("rotate", angle=45.0, note="body upright, mandibles up"),
    ]
    if p["hooks"] == "none":  # the mandibles' tips left straight
        steps = [s for s in steps if s.note != "hook"]
    return steps


CATEGORY = Category(
    name="stag_beetle",
    tier="complex",
    title="Stag beetle (bird base)",
    nouns=("stag beetle", "beetle", "pincer beetle"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "mandibles",
            (Q_REF, 0.47, 0.48, 0.45),
            words={
                0.47: "with raised mandibles",
                0.48: "with steep mandibles",
                0.45: "with wide mandibles",
            },
            doc="where the mandibles' reverse fold crosses the narrowed edge (from the waist)",
        ),
        Param(
            "hooks",
            (0.10, 0.13),
            ood=("none",),
            words={0.10: "with small hooks", 0.13: "with big hooks", "none": "without hooks"},
            doc="distance of the hooks' reverse fold from the mandible's tip (paper units)",
        ),
        Param(
            "body",
            (0.10, 0.12, 0.14),
            words={0.10: "with a long body", 0.14: "with a short body"},
            doc="where the wings are folded down: distance from the hinge along the spine",
        ),
    ),
    program=program,
    ood_doc=(
        "hooks = none (the mandibles' tips left straight: two reverse folds less than every "
        "training beetle) is held out."
    ),
)
