"""Dove (complex tier): a bird-base bird with a narrowed neck and head and a broad tail
whose tip is sunk (blunted), the wings raised.

Source: the bird-base family of models.md C1 / I3: the bird base from the blank square
(``_bases.BIRD_BASE``: precrease both diagonals and midlines, collapse to the preliminary
base, kite and top-triangle precreases, petal fold front and back), turn over; narrow only
the neck flap, front (V) and back (M), with the crane's 11.25° creases from its tip;
inside reverse fold the neck up through the waist and its tip as the head (the crane's
neck and head); inside reverse fold the other lower flap, left at full width as in the
flapping bird, up as a broad tail at a low angle; then precrease a line across the tail
perpendicular to its axis and **open-sink** the tail's tip along it (models.md §2, sink
(open): the ring of creases across the four-layer point folds, every crease inside it
flips — the two kite creases and the spine, M since the tail's reverse fold, turn V),
giving the blunt, square-ended tail of the dove. 21 steps; ops Pc ×10, collapse ×3
(preliminary base, two petal folds), TO ×2, V, M, IR ×3, sink ×1 (a line-mode collapse
whose creases flip; the grounder records it as a ``collapse`` token, the op it tries
first, and the ``sink`` token with the same seed reproduces it: see
docs/design/compound-completion.md).
Unlike the crane (both lower flaps narrowed, pointed tail), the flapping bird (neither
flap narrowed, no head) and the long-tailed bird (pointed tail, wings folded down), the
tail is a broad flap with its point sunk. Flat: a folder would spread both wings in 3-D
afterwards (two open folds at once; Level-0's partial angles open one), so the target is
the flat dove.

Parameters: ``neck`` — where the neck's reverse-fold line crosses the narrowed edge, as
the distance along it from the waist (the crane's reference √(2+√2)/4 ≈ 0.462 puts the
neck at 45°); ``tail`` — the angle between the raised tail and the body's axis (degrees,
the flapping bird's construction); ``sink`` — the depth of the sink, the distance from the
tail's tip to the sink line along the tail's axis. OOD: a structural holdout, stated in
``ood_doc`` (``learn2fold tasks list`` prints it).
The sink ring's creases are all M (seen from the front after the tail's reverse fold);
written as U (left to the stacking) they come out the same on the reference setting; a V
ring has no layer order. Provenance: the dove (hato) is one of the bird base's
traditional models, and blunting a point by an open sink is a standard diagram step, but
this sequence is composed here from the crane's and the flapping bird's documented steps
plus that sink, not copied from one published diagram.
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import R2
from .long_tail_bird import NECK, TAIL, _exact, _flap, neck_head_tail, wings_down

Point = tuple[float, float]

TAIL_TIP = np.array([0.0, 1.0])  # paper corner of the tail flap
# The tail flap's creases from its tip: the two kite creases (to the midline points W and
# N of the petal folds) and the spine (the diagonal to the centre); 22.5° apart, so the
# folded tail is a point of half-angle 22.5° with the spine and raw edges on its axis.
_W, _N, _C = np.array([R2 / 2 - 0.5, 0.5]), np.array([0.5, 1.5 - R2 / 2]), np.array([0.5, 0.5])
_COS = float(np.cos(np.pi / 8))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def sink_ring(s: float) -> tuple[Point, Point, Point, Point, Point]:
    """The sink line at distance ``s`` from the tail's tip, as the paper points where it
    crosses the raw edge x = 0, the kite crease to W, the spine, the kite crease to N and
    the raw edge y = 1. On the axis lines (raw edges, spine) the line is ``s`` from the
    tip; on the kite creases (the flap's folded outline, 22.5° off the axis) s / cos 22.5°."""
    t = TAIL_TIP
    return (
        _exact(t + s * np.array([0.0, -1.0])),
        _exact(t + s / _COS * _unit(_W - t)),
        _exact(t + s * _unit(_C - t)),
        _exact(t + s / _COS * _unit(_N - t)),
        _exact(t + s * np.array([1.0, 0.0])),
    )


def sink_tail(s: float) -> list[S]:
    """Precrease the sink line across the tail (all its layers), then open-sink the tip:
    the ring folds (M) and the creases inside it flip."""
    px, qw, pd, qn, py = sink_ring(s)
    tip: Point = (0.0, 1.0)
    near = _exact(TAIL_TIP + 0.3 * s * _unit(_C - TAIL_TIP) + np.array([0.002, 0.0]))
    return [
        _flap("precrease", (pd, qw), near, "sink line"),
        S(
            "collapse",
            creases=(
                (px, qw, "M"),
                (qw, pd, "M"),
                (pd, qn, "M"),
                (qn, py, "M"),
                # Inside the ring every crease flips, M → V: the two kite creases and the
                # spine (V in the bird base, M since the tail's reverse fold).
                (tip, qw, "V"),
                (tip, pd, "V"),
                (tip, qn, "V"),
            ),
            hold=(0.55, 0.31),
            note="sink the tail's tip",
        ),
    ]


def program(p: Setting) -> list[S]:
    # The long-tailed bird's body (bird base, neck, head, tail), then the tail's tip sunk.
    steps = [
        *neck_head_tail(float(p["neck"]), float(p["tail"])),
        *sink_tail(float(p["sink"])),
    ]
    if p["wings"] != "none":  # the long-tailed bird's wing folds on the dove's body
        steps += wings_down(float(p["wings"]))
    return steps


CATEGORY = Category(
    name="dove",
    tier="complex",
    title="Dove",
    nouns=("dove", "paper dove", "pigeon"),
    source=__doc__ or "",
    final="flat",
    params=(
        NECK,
        TAIL,
        Param(
            "sink",
            (0.10, 0.15),
            words={
                0.10: "with the tail's tip sunk a little",
                0.15: "with the tail's tip sunk deep",
            },
            doc="distance from the tail's tip to the sink line, along its axis",
        ),
        Param(
            "wings",
            ("none",),
            ood=(0.15,),
            words={0.15: "with the wings folded down"},
            doc="the wings left up (none) or folded down as the long-tailed bird's",
        ),
    ),
    program=program,
    ood_doc=(
        "wings = 0.15 (the wings folded down: a composition of the dove's sunk tail with the "
        "long-tailed bird's wing folds, never seen together) is held out."
    ),
)
