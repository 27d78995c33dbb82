"""Lily (intermediate tier): the frog base, narrowed, the petals folded down — flat stage.

Source: the traditional lily (models.md I2). The frog base is models.md §1b's verified base:
precrease both diagonals and midlines and the squash rays (22.5° off each midline),
collapse the preliminary base, squash its four flaps, precrease the petal lines and petal
fold the four squashed flaps (``_bases.FROG_BASE``, shared with the traditional frog).
The base then lies with its closed point (the centre of the sheet) at one end and the
four corners — the lily's petals — at the other.
Narrowing: the lower edges of each plain face (the faces centred on a diagonal) are
valley folded to the centre line along 11.25° lines from the closed point, front and back,
then two pages are turned on each side to reach the other two plain faces (4 faces × 2 =
8 folds; each fold takes the half of the neighbouring face that is joined to it, so all 16
layers at the stem are narrowed). Last, each petal (corner) is valley folded down on a line
across the model. Ops: Pc ×18, collapse ×9 (preliminary base, 4 squashes, 4 petal folds),
V ×8 narrowing (flap), V ×4 page turns, turn over, V ×2–4 petals (flap).

The narrowing lines are precreased on the flat square too, as 8 full lines through the
centre (every 11.25° + k·22.5° ray): a Level-0 limitation, not the diagram. A fold line
through the closed point of the frog base (where 16 layers meet at one vertex) is refused
by Level-0 with "internal: stacking of a rigid part changed" when it must split the faces
there; folding along creases that already exist needs no split and is accepted. The extra
rays stay flat (F) wherever they are not folded.

Flat stage only, stated plainly: the diagram's last step curls the petals (cylindrical
bending, no creases; Level-0 has no bent paper), so the target is the
flat lily just before the curl.

Parameters: ``petal`` — where the petals are folded down, as the distance of the fold from
the corners along the axis (``H`` = where the narrowing creases meet the edges, as in the
diagram); ``narrow`` — all four plain faces narrowed (the lily) or only the front and back
ones (a wide-stemmed lily); ``petals`` — four petals folded down, or only the front and
back ones (a half-open flower). OOD: the shallowest petal fold, 0.15 (range extrapolation; a fold past the
widest point, e.g. 0.3, is refused: the petal is no longer a free flap there).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import FROG_BASE

Point = tuple[float, float]

R2 = float(np.sqrt(2))
C: Point = (0.5, 0.5)
#: Distance from the corners along the base's axis to where the 11.25° narrowing creases
#: meet the base's edges (the widest point of the narrowed model): L·t₁₆ / (t₈ + t₁₆) with
#: L = √2/2 the length of the base.
H = float((R2 / 2) * np.tan(np.pi / 16) / (np.tan(np.pi / 8) + np.tan(np.pi / 16)))


def _ray(deg: float, r: float) -> Point:
    """The paper point at distance r from the centre, at angle ``deg`` (degrees)."""
    a = np.deg2rad(deg)
    return (float(0.5 + r * np.cos(a)), float(0.5 + r * np.sin(a)))


# ----------------------------------------------------------------------------- frog base
def _line_precrease(deg: float) -> S:
    """The full line through the centre at angle ``deg``, precreased on the flat square."""
    d = np.array([np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))])
    t = min(0.5 / abs(d[0]) if abs(d[0]) > 1e-12 else np.inf, 0.5 / abs(d[1]))
    return S("precrease", (_ray(deg, t), _ray(deg + 180, t)), moving=_ray(deg + 90, 0.2))


#: The narrowing lines (11.25° + k·22.5° rays), precreased on the flat square (see above).
NARROW_PRECREASES: tuple[S, ...] = tuple(_line_precrease(11.25 + 22.5 * k) for k in range(8))


# ----------------------------------------------------------------------------- lily
def _narrow(edge_deg: float, line_deg: float) -> S:
    """Valley the face edge at paper angle ``edge_deg`` (a ray from the centre, now an
    edge of the base) onto the axis along the ray ``line_deg`` (11.25° from it)."""
    m = _ray((edge_deg + line_deg) / 2, 0.2)
    return S("valley", (C, _ray(line_deg, 0.2)), moving=m, scope="flap", flap=m, note="narrow")


def _turn_page(page_deg: float, axis_deg: float) -> S:
    """Turn the page holding the paper ray ``page_deg`` across the axis (the ray
    ``axis_deg``, a diagonal or midline lying on the base's axis)."""
    m = _ray(page_deg, 0.2)
    return S("valley", (C, _ray(axis_deg, 0.2)), moving=m, scope="flap", flap=m, note="turn page")


def _petal_down(corner: Point, h: float) -> S:
    """Valley the petal at ``corner`` down across the axis, at distance h from the tip."""
    cx, cy = corner
    ux, uy = (0.5 - cx) * R2, (0.5 - cy) * R2  # unit vector along the diagonal, to the centre
    p = (cx + ux * h, cy + uy * h)
    q = (p[0] - uy * 0.01, p[1] + ux * 0.01)
    m = (cx + ux * h / 2 - uy * 0.01, cy + uy * h / 2 + ux * 0.01)  # off the diagonal crease
    return S("valley", (p, q), moving=m, scope="flap", flap=m, note="petal down")


def stem_program(narrow: int) -> list[S]:
    """The frog base and its narrowing (the part of the program before the petals)."""
    steps = [
        *NARROW_PRECREASES,
        *FROG_BASE,
        _narrow(22.5, 33.75),
        _narrow(67.5, 56.25),
        S("turn_over"),
        _narrow(202.5, 213.75),
        _narrow(247.5, 236.25),
    ]
    if narrow == 4:
        steps += [
            _turn_page(218, 225),
            _turn_page(170, 180),
            _narrow(112.5, 123.75),
            _narrow(157.5, 146.25),
            S("turn_over"),
            _turn_page(38, 45),
            _turn_page(350, 0),
            _narrow(292.5, 303.75),
            _narrow(337.5, 326.25),
        ]
    return steps


def program(p: Setting) -> list[S]:
    narrow, petals, h = int(p["narrow"]), int(p["petals"]), float(p["petal"])
    steps = stem_program(narrow)
    front = ((1, 0), (0, 1)) if narrow == 4 else ((1, 1), (0, 0))
    steps += [_petal_down(front[0], h), S("turn_over"), _petal_down(front[1], h)]
    if petals == 4:
        steps += [_petal_down(c, h) for c in ((0, 0), (1, 1)) if c not in front]
        steps += [_petal_down(c, h) for c in ((1, 0), (0, 1)) if c not in front]
    return steps


CATEGORY = Category(
    name="lily",
    tier="intermediate",
    title="Lily",
    nouns=("lily", "lily flower", "paper lily"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "petal",
            (H, 0.2, 0.25, 0.27, 0.18),
            ood=(0.15,),
            words={
                0.2: "with short petals",
                0.18: "with very short petals",
                0.25: "with long petals",
                0.27: "with very long petals",
                0.15: "with tiny petals",
            },
            doc="distance of the petal fold from the corners along the axis (H: the diagram's)",
        ),
        Param("narrow", (4, 2), words={2: "with a wide stem"}),
        Param("petals", (4, 2), words={2: "with two petals folded down"}),
    ),
    program=program,
    ood_doc="petal = 0.15 (petals shorter than any in training) is held out.",
)
