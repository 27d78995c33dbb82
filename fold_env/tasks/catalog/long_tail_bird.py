"""Long-tailed bird (complex tier): a bird-base bird with a narrowed neck and head, an
unnarrowed long tail and both wings folded down.

Source: the bird-base family of models.md C1 / I3 (the crane and the flapping bird are its
best-known members): the bird base from the blank square (``_bases.BIRD_BASE``: precrease
both diagonals and midlines, collapse to the preliminary base, kite and top-triangle
precreases, petal fold front and back), turn over; narrow only the neck flap, front (V)
and back (M), with the crane's 11.25° creases from its tip; inside reverse fold the neck
up through the waist and its tip as the head (the crane's neck and head); inside reverse
fold the other lower flap, left at full width as in the flapping bird, up as a long, broad
tail at a low angle; fold both wings down along a line parallel to the petal hinge (valley
in front, mountain behind). 20 steps; ops Pc ×9, collapse ×3 (preliminary base, two petal
folds), TO, V ×2, M ×2, IR ×3. Unlike the crane (both lower flaps narrowed, wings up) and
the flapping bird (neither narrowed, no head shaping of a narrowed neck, wings up), the
two lower flaps differ — a thin neck with a head against a wide tail — and the wings are
folded down, so the silhouette is a long-tailed bird (a pheasant- or magpie-like shape).
Flat: the diagrams would spread both wings in 3-D afterwards (two open folds at once;
Level-0's partial angles open one), so the target is the flat bird.

Parameters: ``neck`` — where the neck's reverse-fold line crosses the narrowed edge, as
the distance along it from the waist (the crane's reference √(2+√2)/4 ≈ 0.462 puts the
neck at 45°); ``tail`` — the angle between the raised tail and the body's axis (degrees,
the flapping bird's construction); ``wings`` — the fraction of the petal's hinge→tip
distance at which the wings are folded down. OOD: a structural holdout, stated in
``ood_doc`` (``learn2fold tasks list`` prints it).
Tried and not used: the tail by an *outside* reverse fold (Level-0 finds no layer order
for it around the unnarrowed flap).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import BIRD_BASE, R2, T16
from .flapping_bird import _edge_point

Point = tuple[float, float]

Q_REF = float(np.sqrt(2 + np.sqrt(2)) / 4)  # ≈ 0.46194, the crane's neck
HEAD = 1 - 0.8852990250365  # the crane's head: the spine point (1 - t, t)

# The front petal's hinge ends (tip (0, 0)); the back petal's are mirrored through the
# centre. (Seen from the front after the turn over, the petals are the wings.)
_W, _SOUTH = np.array([R2 / 2 - 0.5, 0.5]), np.array([0.5, R2 / 2 - 0.5])


def _exact(p: np.ndarray) -> Point:
    return (float(np.round(p[0], 15)), float(np.round(p[1], 15)))


def _flap(op: str, through: tuple[Point, Point], at: Point, note: str) -> S:
    return S(op, through, moving=at, scope="flap", flap=at, note=note)


def _wing(s: float, tip: tuple[int, int], op: str) -> S:
    """Fold the wing (petal) with paper tip ``tip`` down along the line parallel to its
    hinge at fraction ``s`` of the way from the hinge to the tip."""
    t = np.asarray(tip, float)
    a, b = (_W, _SOUTH) if tip == (0, 0) else (1 - _W, 1 - _SOUTH)
    m = 0.9 * t + 0.07 * a + 0.03 * b  # a point near the tip, off the petal's spine crease
    return _flap(op, (_exact(a + s * (t - a)), _exact(b + s * (t - b))), _exact(m), "wing")


def neck_head_tail(neck: float, tail: float) -> list[S]:
    """The bird base seen from the front with the neck narrowed and reverse folded, the
    head, and the unnarrowed tail reversed up (shared with :mod:`.dove`).

    ``neck`` is where the neck's reverse-fold line crosses the narrowed edge (the crane's
    :data:`Q_REF`), ``tail`` the tail's angle to the body's axis in degrees."""
    tn, h, t = T16, R2 / 4, HEAD
    qt = _edge_point(tail)  # on the tail flap's raw edge (mirror frame)
    return [
        *BIRD_BASE,
        S("turn_over", note="bird base seen from the front"),
        # Narrow the neck flap (paper corner (1, 0)) only: 11.25° from its tip, both layers.
        _flap("valley", ((1, 0), (0.9, 0.1 * tn)), (0.7, 0.1), "narrow the neck"),
        _flap("mountain", ((1, 0), (1 - 0.1 * tn, 0.1)), (0.9, 0.3), "narrow the neck"),
        # Neck through the waist (paper (1/2, 0)), then the head, as in the crane.
        _flap("inside_reverse", ((0.5, 0), (1 - neck, tn * neck)), (0.97, 0.015), "neck"),
        _flap("inside_reverse", ((1 - t, t), (1 - t, 0.7 * t)), (0.995, 0.002), "head"),
        # The tail: the unnarrowed flap of corner (0, 1), reversed up from the hinge centre
        # (√2/4, 1 − √2/4) as the flapping bird's tail.
        _flap(
            "inside_reverse",
            ((h, 1 - h), (float(qt[1]), float(1 - qt[0]))),
            (0.015, 0.97),
            "tail",
        ),
    ]


def program(p: Setting) -> list[S]:
    steps = neck_head_tail(float(p["neck"]), float(p["tail"]))
    if p["wings"] != "none":
        steps += wings_down(float(p["wings"]))
    return steps


def wings_down(s: float) -> list[S]:
    """Both wings folded down, front (V) and back (M), at fraction ``s`` of the way from
    the hinge to the tip (shared with :mod:`.dove`)."""
    return [_wing(s, (0, 0), "valley"), _wing(s, (1, 1), "mountain")]


#: The body's parameters (:func:`neck_head_tail`), shared with :mod:`.dove`.
NECK = Param(
    "neck",
    (Q_REF, 0.43, 0.50, 0.40),
    words={
        0.43: "with a slightly low neck",
        0.50: "with a tall neck",
        0.40: "with a low neck",
    },
)

TAIL = Param(
    "tail",
    (30.0, 40.0),
    words={30.0: "with a low tail", 40.0: "with a raised tail"},
    doc="angle between the tail and the body's axis (degrees)",
)

CATEGORY = Category(
    name="long_tail_bird",
    tier="complex",
    title="Long-tailed bird",
    nouns=("long-tailed bird", "pheasant", "bird of paradise"),
    source=__doc__ or "",
    final="flat",
    params=(
        NECK,
        TAIL,
        Param(
            "wings",
            (0.15, 0.25),
            ood=("none",),
            words={
                "none": "with the wings left up",
                0.15: "with the wings folded down",
                0.25: "with the wings folded down farther out",
            },
            doc="fraction of the wing's hinge-to-tip distance where it is folded down",
        ),
    ),
    program=program,
    ood_doc="wings = none (the wings left up: two folds less than every training bird) is held out.",
)
