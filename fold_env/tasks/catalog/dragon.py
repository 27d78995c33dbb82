"""Dragon (complex tier): a bird base folded from the blintzed square, then shaped flat.

Source: the traditional blintzed-bird-base dragon of models.md C3, as far as it is exact in
Level-0 today. Valley the four corners to the centre (blintz);
fold a bird base from the blintzed square — the bird-base program (``_bases.BIRD_BASE``:
precreases, preliminary-base collapse, kite precreases, petal fold front and back) mapped
onto the diamond whose corners are the edge midpoints, every line going through all
layers, so the four blintz triangles carry the reflected continuations of the creases
that reach the diamond's edge (the collapses list them too, with the opposite paper
sense, since a blintz layer lies face down on the diamond). Then, as in the crane: narrow
both legs front and back, inside reverse fold the neck and the tail through the waist,
inside reverse fold the head; optionally reverse fold the tail's tip (a curled tail) and
fold both wings down (valley in front, mountain behind, parallel to the petal hinge).
25 to 28 steps; ops Pc, V, M, TO, collapse (preliminary base, 2 petal folds), IR ×3–4.

The blintz goes inside: the map is the orientation-reversing similarity
p ↦ ((x + y)/2, ½ + (x − y)/2) (models.md's R45°/√2 map after the mirror y = ½) with every
sense reversed (V ↔ M in the collapses, valley ↔ mountain), i.e. the bird base folded with
the blintzed side inwards, as the diagrams do. With the blintz outside (the plain R45° map)
the front petal fold has no layer order — the blintz triangles on the outside cannot follow
the lifted flap — so that variant is not used. Of the four mirrors, y = ½ is one whose eight
symmetric programs all fold: with the mirror y = x, the program's flip_diag image fails at
the first kite precrease (Level-0's internal "stacking of a rigid part changed" check).

Not modelled: the diagrams then pull the four blintz corners out from inside the base
(they become the legs) and thin the body with sinks, and the wings are spread in 3-D.
Pulling a hidden corner out needs new creases formed while others unfold, which neither a
line fold nor a collapse of precreased creases can express (nor a partial angle, which
turns one flap rigidly about one line). The target is the flat blintzed-base dragon with
the corners inside.

Parameters: ``neck`` — where the neck's reverse-fold line crosses the leg's narrowed edge,
as the distance along that edge from the waist (the crane's reference √(2+√2)/4 ≈ 0.462
makes the neck point up at 45° in the bird-base frame); ``wings`` — 0 (wings up, as the
bird base leaves them) or the fraction of the petal's hinge→tip distance at which both
wings are folded down; ``tail_curl`` — whether the tail's tip is reverse folded too.
5 × 3 × 2 = 30 settings; OOD: a neck reverse-folded lower than any in training
(neck = 0.36, 6 settings, 20 %).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import BIRD_BASE, R2, T16

Point = tuple[float, float]

Q_REF = float(np.sqrt(2 + np.sqrt(2)) / 4)  # ≈ 0.46194, the crane's neck and tail
HEAD = 1 - 0.8852990250365  # the crane's head: the spine point (1 - t, t)

#: Valley the four corners to the centre. (The diagrams precrease the diagonals first to
#: mark the centre; here the bird base's midline precreases, mapped onto the diamond, are
#: those diagonals, so precreasing them before would repeat two steps.)
BLINTZ: tuple[S, ...] = (
    S("valley", ((0.5, 0), (1, 0.5)), moving=(1, 0), note="blintz"),
    S("valley", ((1, 0.5), (0.5, 1)), moving=(1, 1), note="blintz"),
    S("valley", ((0.5, 1), (0, 0.5)), moving=(0, 1), note="blintz"),
    S("valley", ((0, 0.5), (0.5, 0)), moving=(0, 0), note="blintz"),
)

_CENTRE = np.array([0.5, 0.5])
_CORNERS = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
_SENSE = {"M": "V", "V": "M", "F": "F", "U": "U"}
_OPS = {"valley": "mountain", "mountain": "valley"}


def _exact(p: np.ndarray) -> Point:
    # Rounded as transform_program rounds, so the same point always has the same floats.
    return (float(np.round(p[0], 15)), float(np.round(p[1], 15)))


def to_diamond(p: Point | None) -> Point | None:
    """The bird-base paper point ``p`` on the blintzed square's diamond (mirror y = ½, then
    R45°/√2 about the centre): corners go to edge midpoints, the centre stays."""
    if p is None:
        return None
    x, y = float(p[0]), float(p[1])
    return _exact(np.array([(x + y) / 2, 0.5 + (x - y) / 2]))


def _reflect_into_corner(p: np.ndarray, k: int) -> np.ndarray:
    """Reflect ``p`` across corner k's blintz line (the bisector of the corner and the
    centre): where the blintz layer over ``p`` has its paper."""
    n = _CORNERS[k] - _CENTRE
    n = n / np.hypot(*n)
    mid = (_CORNERS[k] + _CENTRE) / 2
    return p - 2 * ((p - mid) @ n) * n


def _continuations(p: Point, q: Point, label: str) -> list[tuple[Point, Point, str]]:
    """The blintz layers' copies of the diamond segment p–q.

    Corner k's triangle, folded onto the centre, covers the diamond's quarter in corner k's
    quadrant; the piece of p–q in that quadrant reflected across the blintz line is where
    the same fold creases that layer, with the opposite paper sense (the layer lies face
    down). Pieces that land on the square's raw edge (from the midlines, which the corners'
    raw edges cover) are no creases and are dropped.
    """
    a, b = np.asarray(p, float), np.asarray(q, float)
    out = []
    for k, corner in enumerate(_CORNERS):
        # Clip a + t (b - a) to the quadrant of the corner: x, y on the corner's side of 1/2.
        lo, hi = 0.0, 1.0
        for i in range(2):
            sign = 1.0 if corner[i] > 0.5 else -1.0  # need sign * (coord - 1/2) >= 0
            da, db = sign * (a[i] - 0.5), sign * (b[i] - 0.5)
            if abs(db - da) <= 1e-12:
                if da < -1e-12:
                    lo, hi = 1.0, 0.0
                continue
            t0 = -da / (db - da)
            if db > da:
                lo = max(lo, t0)
            else:
                hi = min(hi, t0)
        if hi - lo <= 1e-9:
            continue
        u = _reflect_into_corner(a + lo * (b - a), k)
        v = _reflect_into_corner(a + hi * (b - a), k)
        if any(abs(u[i] - v[i]) <= 1e-9 and min(abs(u[i]), abs(u[i] - 1)) <= 1e-9 for i in (0, 1)):
            continue  # on the raw edge
        out.append((_exact(u), _exact(v), _SENSE[label]))
    return out


def on_blintzed_square(step: S) -> S:
    """A step written for the bird base on the plain square, done on the blintzed square
    with the blintzed side inwards (see the module docstring): points mapped to the diamond,
    senses reversed, collapses given the blintz layers' continuations."""
    creases: list[tuple[Point, Point, str]] = []
    for p, q, z in step.creases:
        pp, qq, zz = to_diamond(p), to_diamond(q), _SENSE[z]
        assert pp is not None and qq is not None
        creases.append((pp, qq, zz))
        creases.extend(_continuations(pp, qq, zz))
    through = None
    if step.through is not None:
        through = (to_diamond(step.through[0]), to_diamond(step.through[1]))
    return replace(
        step,
        op=_OPS.get(step.op, step.op),
        through=through,  # type: ignore[arg-type]
        moving=to_diamond(step.moving),
        flap=to_diamond(step.flap),
        hold=to_diamond(step.hold),
        creases=tuple(creases),
    )


def blintzed_bird_base() -> list[S]:
    """The blintzed bird base from the blank square (ends seen as ``BIRD_BASE`` ends)."""
    return [*BLINTZ, *(on_blintzed_square(s) for s in BIRD_BASE)]


BLINTZED_BIRD_BASE: tuple[S, ...] = tuple(blintzed_bird_base())

# The petal hinge's ends for the front petal (tip (0, 0)); the back petal's are mirrored.
_W, _SOUTH = np.array([R2 / 2 - 0.5, 0.5]), np.array([0.5, R2 / 2 - 0.5])


def _flap(op: str, through: tuple[Point, Point], at: Point, note: str) -> S:
    return S(op, through, moving=at, scope="flap", flap=at, note=note)


def _wing(s: float, tip: tuple[int, int], op: str) -> S:
    """Fold the petal (wing) with ``tip`` down along the line parallel to its hinge at
    fraction ``s`` of the way from the hinge to the tip."""
    t = np.asarray(tip, float)
    a, b = (_W, _SOUTH) if tip == (0, 0) else (1 - _W, 1 - _SOUTH)
    m = 0.9 * t + 0.07 * a + 0.03 * b  # near the tip, off the petal's spine crease
    return _flap(op, (_exact(a + s * (t - a)), _exact(b + s * (t - b))), _exact(m), "wing")


def shaping(neck: float, wings: float, tail_curl: bool) -> list[S]:
    """The steps after the bird base, in the plain bird base's frame (as the crane's)."""
    tn, qt, t = T16, Q_REF, HEAD
    steps = [
        S("turn_over"),
        # Narrow both legs front and back: 11.25° creases from each leg tip, (1,0), (0,1).
        _flap("valley", ((1, 0), (0.9, 0.1 * tn)), (0.7, 0.1), "narrow"),
        _flap("valley", ((0, 1), (0.1 * tn, 0.9)), (0.1, 0.7), "narrow"),
        _flap("mountain", ((0, 1), (0.1, 1 - 0.1 * tn)), (0.3, 0.9), "narrow"),
        _flap("mountain", ((1, 0), (1 - 0.1 * tn, 0.1)), (0.9, 0.3), "narrow"),
        # Neck and tail through the waist (paper (1/2, 0), (1/2, 1)), then the head.
        _flap("inside_reverse", ((0.5, 0), (1 - neck, tn * neck)), (0.97, 0.015), "neck"),
        _flap("inside_reverse", ((0.5, 1), (qt, 1 - tn * qt)), (0.015, 0.97), "tail"),
        _flap("inside_reverse", ((1 - t, t), (1 - t, 0.7 * t)), (0.995, 0.002), "head"),
    ]
    if tail_curl:  # the head's fold turned half round: the tail's tip reverse folded
        steps.append(
            _flap("inside_reverse", ((t, 1 - t), (t, 1 - 0.7 * t)), (0.005, 0.998), "tail tip")
        )
    if wings:
        steps += [_wing(wings, (0, 0), "valley"), _wing(wings, (1, 1), "mountain")]
    return steps


def program(p: Setting) -> list[S]:
    rest = shaping(float(p["neck"]), float(p["wings"]), bool(p["tail_curl"]))
    return [*BLINTZED_BIRD_BASE, *(on_blintzed_square(s) for s in rest)]


CATEGORY = Category(
    name="dragon",
    tier="complex",
    title="Dragon",
    nouns=("dragon", "paper dragon", "origami dragon"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "neck",
            (Q_REF, 0.40, 0.43, 0.50),
            ood=(0.36,),
            words={
                0.40: "with a low neck",
                0.43: "with a slightly low neck",
                0.50: "with a tall neck",
                0.36: "with a very low neck",
            },
        ),
        Param(
            "wings",
            (0.0, 0.15, 0.25),
            words={
                0.15: "with the wings folded down",
                0.25: "with the wings folded down farther out",
            },
        ),
        Param("tail_curl", (False, True), words={True: "with a curled tail"}),
    ),
    program=program,
    ood_doc="neck = 0.36 (a neck reverse-folded lower than any in training) is held out.",
)
