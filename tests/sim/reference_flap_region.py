"""The flap region's "paper in the way" closure in plain numpy and Python, one face pair
at a time: the reference of the compiled closure in
:func:`fold_env.sim.linefold._flap_region` (:func:`~fold_env.sim.kernels.moving_parts`,
:func:`~fold_env.sim.kernels.faces_in_the_way`), compared in ``test_flap_region.py``.
This is the code the simulator ran until December 2026, unchanged but for the names.
"""

from __future__ import annotations

import numpy as np
from reference_numpy_helpers import _components

from fold_env.sim.linefold import (
    _TOUCH,
    ON_LINE_RTOL,
    _cp_geometry,
    convex_overlap,
)
from fold_env.sim.state import FoldState


def flap_region(
    state: FoldState,
    n: np.ndarray,
    d: float,
    seed: int,
    *,
    moving_side: int,
    towards: int,
    in_the_way: bool,
    sides: tuple[np.ndarray, np.ndarray],
) -> np.ndarray:
    """:func:`flap_region` given :func:`side_of_faces` of the line."""
    cp = state.cp
    geo = _cp_geometry(cp)
    side, s = sides
    allowed = side != -moving_side
    reach = np.maximum(s.take(geo.ev0) * moving_side, s.take(geo.ev1) * moving_side) > 0
    # "Joined beyond L" links two allowed faces across an edge that reaches into the
    # moving side; a flap grown from an allowed face is its connected component in that
    # graph (the set a breadth-first search reaches, whatever its order).
    link = geo.both & reach
    link &= allowed.take(geo.ef0)
    link &= allowed.take(geo.ef1)
    comp = _components(cp.n_faces, geo.ef0[link], geo.ef1[link])

    flap = np.zeros(cp.n_faces, dtype=bool)
    if allowed[seed]:
        flap |= comp == comp[seed]
    else:  # a seed off the moving side holds only what is joined to it there
        flap[seed] = True
        for e, g in zip(cp.faces_edges[seed].tolist(), cp.faces_faces[seed].tolist(), strict=True):
            if g >= 0 and reach[e] and allowed[g]:
                flap |= comp == comp[g]
    if len(state.pairs) == 0 or not in_the_way:
        return flap
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    above = state.above.astype(int)
    parts = _MovingParts(state, n, d, moving_side, side)
    while True:
        # j is in the way of moving i when it lies on i's swing side (above i for +z).
        cand = np.concatenate(
            [
                j[flap[i] & ~flap[j] & allowed[j] & (above == -towards)],
                i[flap[j] & ~flap[i] & allowed[i] & (above == towards)],
            ]
        )
        new = [int(g) for g in np.unique(cand) if _overlaps_flap(parts, g, flap, state, i, j)]
        if not new:
            return flap
        for g in new:
            if not flap[g]:  # g is allowed: its whole component joins
                flap |= comp == comp[g]


class _MovingParts:
    """Folded polygon (corner array) of each face's part on the moving side (None if it
    has none), computed on first use: the "paper in the way" closure looks at a few
    faces only."""

    def __init__(
        self, state: FoldState, n: np.ndarray, d: float, moving_side: int, side: np.ndarray
    ) -> None:
        self.state, self.n, self.d, self.moving_side, self.side = state, n, d, moving_side, side
        self.tol = ON_LINE_RTOL * state.cp.scale
        self.got: dict[int, np.ndarray | None] = {}

    def __getitem__(self, f: int) -> np.ndarray | None:
        if f in self.got:
            return self.got[f]
        side_f = self.side[f]
        if side_f == -self.moving_side:
            part = None
        else:
            poly = self.state.vertices_folded[list(self.state.cp.faces_vertices[f])]
            part = (
                poly
                if side_f == self.moving_side
                else clip_half_plane(poly, self.n, self.d, self.moving_side, self.tol)
            )
        self.got[f] = part
        return part


def clip_half_plane(
    poly: np.ndarray, n: np.ndarray, d: float, keep: int, tol: float = 0.0
) -> np.ndarray | None:
    """The part of a convex polygon (corner array) with ``keep * (n·x - d) >= 0`` (None if
    it has no area there). One Sutherland-Hodgman pass: a convex polygon stays convex."""
    s = keep * (poly @ np.asarray(n, dtype=float) - d)
    s[np.abs(s) <= tol] = 0.0
    if (s <= 0).all():
        return None
    out = []
    k = len(poly)
    for a in range(k):
        b = (a + 1) % k
        if s[a] >= 0:
            out.append(poly[a])
        if s[a] * s[b] < 0:
            out.append(poly[a] + (s[a] / (s[a] - s[b])) * (poly[b] - poly[a]))
    return np.asarray(out) if len(out) >= 3 else None


def _overlaps_flap(
    parts: _MovingParts | list[np.ndarray | None],
    g: int,
    flap: np.ndarray,
    state: FoldState,
    i: np.ndarray,
    j: np.ndarray,
) -> bool:
    part = parts[g]
    if part is None:
        return False
    tol = _TOUCH * state.cp.scale
    partners = np.concatenate([j[(i == g) & flap[j]], i[(j == g) & flap[i]]])
    return any(
        (other := parts[f]) is not None and convex_overlap(part, other) > tol
        for f in partners.tolist()
    )
