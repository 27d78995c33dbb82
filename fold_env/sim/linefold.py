"""Simple folds along a line: the one mechanism under valley, mountain, precrease, unfold.

Geometric definition (all in the model frame of the current flat state; see ``state.py``):

1. **Fold line** L = {x : n·x = d} with unit normal n. Faces lie on the *positive* side
   (all folded vertices have n·x ≥ d), the negative side, or are *crossed* by L.
   A crossed face means the CP has no crease there: ``line_cuts_face`` — unless the fold
   runs in line mode, which first splits those faces along L (``split_along_line``).
2. **Moving set** M, on the moving side: scope ``all`` takes every face there; scope
   ``flap`` takes the faces connected to a seed face without crossing an edge on L, then
   closes the set under "paper in the way": any face on the moving side that overlaps a
   moving face on the side the fold swings towards must move too (with its own flap).
3. **No tearing**: every CP edge joining M to the rest must lie on L (``tear``).
4. **Motion**: M is reflected across L (a 180° rotation about L). Within M the stacking
   reverses (M turns over); the fixed faces keep theirs; M lands above every fixed face it
   now overlaps when it swings towards model +z, below when towards −z. Valley swings
   towards the viewer (+z unless the model is turned over), mountain away.
5. **Creases**: every *hinge* edge (joining M to the rest) changes: one that was flat is now
   folded, with sense V iff the moving face lies on the fixed face's front side; one that
   was folded (a flap folded back) is now flat. Edges inside M or inside the rest keep α.
6. **Verification**: the new stacking is checked against every layer constraint
   (:mod:`fold_env.sim.layers`), and the local checks run at the vertices on L.

The result is a :class:`LineFoldOutcome` — a new state or a reason with attribution.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import numpy as np

from ..cp.pattern import CreasePattern
from .constraints import (
    KINDS,
    LITERALS,
    TACO_TACO,
    TACO_TORTILLA,
    TORTILLA_TORTILLA,
    constraint_tables,
)
from .flat import FlatGeometry, padded_cycles
from .kernels import (
    components,
    faces_in_the_way,
    fold_finish,
    hinges_clear,
    lines_cut_faces,
    moving_parts,
    new_overlaps,
)
from .kernels import side_of_faces as kernel_side_of_faces
from .reasons import Attribution, Reason
from .state import (
    FoldState,
    _layers_checked,
    _mark_layers_checked,
    _place_vertices,
    _raw_state,
    _ro,
    _share_vertices_folded,
)

__all__ = [
    "LineFoldOutcome",
    "flap_region",
    "fold_along_line",
    "geometry_of",
    "layer_assignment",
    "line_through",
    "lines_clearly_cut",
    "reflect_moving",
    "select_moving",
    "side_of_faces",
]

#: Distance (relative to the CP's scale) under which a point counts as on the fold line.
ON_LINE_RTOL = 1e-9


@dataclass(frozen=True)
class LineFoldOutcome:
    valid: bool
    reason: Reason
    state: FoldState | None = None
    moving: np.ndarray | None = None  # face mask of M
    hinges: np.ndarray | None = None  # edge ids whose angle changed
    attribution: Attribution = field(default_factory=Attribution)


def line_through(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit normal n (pointing left of p -> q) and offset d of the line through p and q."""
    (px, py), (qx, qy) = (float(c) for c in p), (float(c) for c in q)
    norm = math.hypot(qx - px, qy - py)
    nx, ny = -(qy - py) / norm, (qx - px) / norm
    return np.array([nx, ny]), nx * px + ny * py


def side_of_faces(state: FoldState, n: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Per face: +1 positive side, −1 negative, 0 crossed; and per-vertex signed distances."""
    cp = state.cp
    tol = ON_LINE_RTOL * cp.scale
    vf = state.vertices_folded
    if cp.n_faces == 0:
        s = vf[:, 0] * float(n[0]) + vf[:, 1] * float(n[1]) - d
        s[np.abs(s) <= tol] = 0.0
        return np.zeros(0, dtype=np.int8), s
    # one compiled pass (kernels.py); padded face cycles repeat a corner, harmless here
    return kernel_side_of_faces(vf, n, d, tol, _cp_geometry(cp).fv_t)


#: Margin (relative to the CP's scale) of :func:`lines_clearly_cut`: 100x the on-line
#: tolerance, so that a crossing it reports survives any rounding difference between its
#: batched arithmetic and :func:`side_of_faces`'s (those are ~1e-16 of the scale).
CLEAR_CUT_RTOL = 1e-7


def lines_clearly_cut(state: FoldState, edges: np.ndarray) -> np.ndarray:
    """Per edge of ``edges``: does the line through its folded image *clearly* cross a
    face (a corner more than ``CLEAR_CUT_RTOL · scale`` on each side)?

    A necessary condition, batched over edges, for the cheap action masks: where it is
    True, :func:`side_of_faces` of that line marks the face crossed, so a scope-``all``
    fold along it answers ``line_cuts_face``. Where it is False the fold may still be
    refused (a crossing within the margin, a tear, the layers): callers must treat False
    as "unknown", never as "valid". One compiled call (:mod:`fold_env.sim.kernels`).
    """
    cp = state.cp
    edges = np.asarray(edges, dtype=np.int64)
    if len(edges) == 0 or cp.n_faces == 0:
        return np.zeros(len(edges), dtype=bool)
    geo = _cp_geometry(cp)
    return lines_cut_faces(
        state.vertices_folded,
        geo.ev0.take(edges),
        geo.ev1.take(edges),
        geo.fv_t,
        CLEAR_CUT_RTOL * cp.scale,
    )


def _edges_on_line(cp: CreasePattern, s: np.ndarray) -> np.ndarray:
    geo = _cp_geometry(cp)
    return (s.take(geo.ev0) == 0) & (s.take(geo.ev1) == 0)


def geometry_of(state: FoldState) -> FlatGeometry:
    """The state's isometries as the layer solver's :class:`FlatGeometry`."""
    return FlatGeometry(
        faces_matrix=state.faces_matrix,
        faces_translation=state.faces_translation,
        faces_orientation=state.faces_orientation,
        vertices_coords=state.vertices_folded,
        closure_error=0.0,
        worst_vertex=-1,
    )


def _reflect(n: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    nx, ny = float(n[0]), float(n[1])
    r = np.array([[1.0 - 2.0 * nx * nx, -2.0 * nx * ny], [-2.0 * nx * ny, 1.0 - 2.0 * ny * ny]])
    return r, np.array([2.0 * d * nx, 2.0 * d * ny])


def reflect_moving(state: FoldState, moving: np.ndarray, n: np.ndarray, d: float) -> FoldState:
    """The state with the faces of ``moving`` reflected across n·x = d (the fold's motion).

    Only the moved faces' vertices are refolded; the others keep their positions.
    """
    mats, trans, vf = _reflected(state, moving.nonzero()[0], n, d)
    return _moved_state(state, mats, trans, vf)


def _reflected(
    state: FoldState, mov: np.ndarray, n: np.ndarray, d: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``faces_matrix``, ``faces_translation`` and ``vertices_folded`` of ``state`` with
    the faces ``mov`` (indices) reflected across n·x = d, as plain arrays (the simple
    fold builds its one new state from them at the end)."""
    r, t = _reflect(n, d)
    mats = state.faces_matrix.copy()
    trans = state.faces_translation.copy()
    mats[mov] = r @ mats[mov]
    trans[mov] = trans[mov] @ r.T + t
    # the same bits as FoldState.vertices_folded of the moved state (see _place_vertices)
    vf = _place_vertices(state.cp, mats, trans) if len(mov) else state.vertices_folded
    return mats, trans, vf


def _moved_state(
    state: FoldState, mats: np.ndarray, trans: np.ndarray, vf: np.ndarray
) -> FoldState:
    """``state.evolve(faces_matrix=mats, faces_translation=trans)`` with its vertices."""
    moved = state.evolve(faces_matrix=mats, faces_translation=trans)
    if vf is state.vertices_folded:
        moved.__dict__["vertices_folded"] = vf
    else:
        moved.__dict__["vertices_folded"] = _ro(vf)
    return moved


def fold_along_line(
    state: FoldState,
    n: np.ndarray,
    d: float,
    *,
    moving_side: int,
    towards: int,
    scope: str = "all",
    seed_face: int | None = None,
    flap_mask: np.ndarray | None = None,
    verify: bool = True,
    incremental: bool = True,
    sides: tuple[np.ndarray, np.ndarray] | None = None,
) -> LineFoldOutcome:
    """Fold the faces on ``moving_side`` (+1 / −1 of n·x = d) by 180° about the line.

    ``towards``: +1 if the moving part swings towards model +z, −1 towards −z.
    ``scope``: ``"all"`` or ``"flap"``: then ``flap_mask`` gives the flap's faces (from
    :func:`flap_region`, computed before any line-mode split), or ``seed_face`` picks it.
    The line is in the model frame; the CP must already have creases along it.

    ``incremental`` (default) maintains the layer order from the state's own (see
    :func:`_incremental_layers`) when the state is known to be checked and the geometry is
    clear-cut, and otherwise rebuilds the whole layer problem; ``False`` always rebuilds
    (the reference the property tests compare with). ``sides``: :func:`side_of_faces` of
    this line on ``state``, if the caller has it already.
    """
    cp = state.cp
    n = np.asarray(n, dtype=float)
    if sides is None:
        sides = side_of_faces(state, n, d)
    selected = _select_moving(
        state,
        n,
        d,
        moving_side=moving_side,
        scope=scope,
        seed_face=seed_face,
        flap_mask=flap_mask,
        towards=towards,
        in_the_way=True,
        sides=sides,
    )
    if isinstance(selected, LineFoldOutcome):
        return selected
    moving, hinges, on_line = selected
    ef = cp.edges_faces

    mats, trans, vf = _reflected(state, moving.nonzero()[0], n, d)
    if incremental:
        fast = _incremental_fold(
            state, mats, trans, vf, n, sides, moving, hinges, on_line, moving_side, towards, verify
        )
        if isinstance(fast, LineFoldOutcome):
            return fast

    from .layers import build_layer_problem, check_orders

    moved = _moved_state(state, mats, trans, vf)
    # Provisional crease labels: hinges become U (folded, sense decided by the stack) or F.
    was_folded = np.abs(state.alpha[hinges]) >= 180.0 - 1e-9
    assign = layer_assignment(state)
    assign[hinges[~was_folded]] = "U"
    assign[hinges[was_folded]] = "F"
    try:
        problem = build_layer_problem(cp, geometry_of(moved), assign)
    except ValueError as exc:
        # Sliver faces (a fold line a hair off an existing crease) make the overlap
        # arrangement degenerate: refuse the step rather than guess.
        return LineFoldOutcome(
            False,
            Reason.PRECONDITION,
            moving=moving,
            attribution=Attribution(message=f"degenerate folded geometry: {exc}"),
        )

    # Stacking: keep old relative orders, M reversed, M vs fixed by the swing direction.
    pairs = np.asarray(problem.pairs, dtype=np.int64).reshape(-1, 2)
    above = _new_stacking(state, pairs, moving, towards)
    zero = np.flatnonzero(above == 0)
    if len(zero):
        # A pair inside one part that did not overlap before cannot overlap now.
        i, j = (int(f) for f in pairs[zero[0]])
        return LineFoldOutcome(
            False,
            Reason.PRECONDITION,
            attribution=Attribution(
                faces=(i, j), message="internal: stacking of a rigid part changed"
            ),
        )

    if verify:
        bad = check_orders(problem, above)
        if bad:
            faces = sorted({int(f) for v in bad for f in v.faces})
            return LineFoldOutcome(
                False,
                Reason.NO_LAYER_ORDER,
                moving=moving,
                attribution=Attribution(
                    faces=tuple(faces),
                    edges=tuple(sorted({int(e) for v in bad for e in getattr(v, "edges", ())})),
                    message=f"the folded paper would pass through itself ({bad[0].kind})",
                ),
            )

    # New crease angles on the hinges: V iff the moving face is on the fixed face's front.
    alpha = state.alpha.copy()
    orient = moved.faces_orientation
    n_f = cp.n_faces
    pair_keys = pairs[:, 0] * n_f + pairs[:, 1]  # sorted: problem.pairs is sorted

    def order_of(i: int, j: int) -> int:
        k = int(np.searchsorted(pair_keys, i * n_f + j))
        if k >= len(pair_keys) or pair_keys[k] != i * n_f + j:
            raise KeyError((i, j))
        return int(above[k])

    for e, folded_before in zip(hinges.tolist(), was_folded.tolist(), strict=True):
        if folded_before:
            alpha[e] = 0.0
            continue
        a_, b_ = int(ef[e, 0]), int(ef[e, 1])
        fixed, mov = (a_, b_) if not moving[a_] else (b_, a_)
        key = (min(fixed, mov), max(fixed, mov))
        o_key = order_of(*key)
        mov_above = o_key if key[0] == mov else -o_key
        alpha[e] = 180.0 if mov_above * orient[fixed] > 0 else -180.0
    rho = np.maximum(state.rho, np.abs(alpha) / 180.0)
    new_state = moved.evolve(alpha=alpha, rho=rho, pairs=pairs, above=above)
    _share_vertices_folded(new_state, moved, None)  # same transforms
    if verify:
        _mark_layers_checked(new_state)  # pairs from the geometry, order checked
    return LineFoldOutcome(True, Reason.OK, state=new_state, moving=moving, hinges=hinges)


def old_orders(state: FoldState, pairs: np.ndarray) -> np.ndarray:
    """The state's order (+1 / −1, int8) of each of ``pairs`` (``(P, 2)``, as the state
    stores them), 0 where the state has none; of equal stored pairs the last counts, as
    a dict built from them would keep."""
    out = np.zeros(len(pairs), dtype=np.int8)
    n_f = state.cp.n_faces
    old_pairs = np.asarray(state.pairs, dtype=np.int64).reshape(-1, 2)
    if len(old_pairs) == 0 or len(pairs) == 0:
        return out
    old_keys = old_pairs[:, 0] * n_f + old_pairs[:, 1]
    order = np.argsort(old_keys, kind="stable")
    sk = old_keys[order]
    q = pairs[:, 0] * n_f + pairs[:, 1]
    k = np.searchsorted(sk, q, side="right") - 1
    hit = (k >= 0) & (sk[np.maximum(k, 0)] == q)
    out[hit] = np.asarray(state.above, dtype=np.int8)[order[k[hit]]]
    return out


def _new_stacking(
    state: FoldState, pairs: np.ndarray, moving: np.ndarray, towards: int
) -> np.ndarray:
    """Step 4's stacking of the new overlapping ``pairs`` (``i < j``): the old order inside
    the fixed part, reversed inside M, M above the fixed faces if it swings towards +z
    (below otherwise); 0 for a pair inside one part that did not overlap before."""
    above = np.zeros(len(pairs), dtype=np.int8)
    if len(pairs) == 0:
        return above
    i, j = pairs[:, 0], pairs[:, 1]
    prev = old_orders(state, pairs)
    mi, mj = moving[i], moving[j]
    above[mi & mj] = -prev[mi & mj]
    above[~mi & ~mj] = prev[~mi & ~mj]
    cross = mi != mj
    above[cross] = np.where(mi[cross], towards, -towards)
    return above


def select_moving(
    state: FoldState,
    n: np.ndarray,
    d: float,
    *,
    moving_side: int,
    scope: str,
    seed_face: int | None = None,
    flap_mask: np.ndarray | None = None,
    towards: int = 1,
    in_the_way: bool = True,
    sides: tuple[np.ndarray, np.ndarray] | None = None,
) -> LineFoldOutcome | tuple[np.ndarray, np.ndarray]:
    """Steps 1-3 of a fold along L: the moving set M and its hinge edges, or why not.

    ``scope="all"`` takes every face on ``moving_side``; ``"flap"`` the faces of
    ``flap_mask`` there (default: :func:`flap_region` of ``seed_face``, closed under
    paper in the way of a swing ``towards`` if ``in_the_way``). Fails (a
    :class:`LineFoldOutcome`) when L crosses a face that has to move, nothing moves,
    moving paper is joined to fixed paper off L, or nothing holds the moving part.
    ``sides``: :func:`side_of_faces` of this line, if the caller has it.
    """
    n = np.asarray(n, dtype=float)
    got = _select_moving(
        state,
        n,
        d,
        moving_side=moving_side,
        scope=scope,
        seed_face=seed_face,
        flap_mask=flap_mask,
        towards=towards,
        in_the_way=in_the_way,
        sides=side_of_faces(state, n, d) if sides is None else sides,
    )
    return got if isinstance(got, LineFoldOutcome) else got[:2]


def _select_moving(
    state: FoldState,
    n: np.ndarray,
    d: float,
    *,
    moving_side: int,
    scope: str,
    seed_face: int | None,
    flap_mask: np.ndarray | None,
    towards: int,
    in_the_way: bool,
    sides: tuple[np.ndarray, np.ndarray],
) -> LineFoldOutcome | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`select_moving`, also returning the edges-on-L mask (the incremental fold
    needs it again)."""
    cp = state.cp
    geo = _cp_geometry(cp)
    side, s = sides
    on_line = (s.take(geo.ev0) == 0) & (s.take(geo.ev1) == 0)
    candidates = side == moving_side
    if scope == "all":
        moving = candidates
    elif scope == "flap":
        if flap_mask is None:
            if seed_face is None or not candidates[seed_face]:
                return LineFoldOutcome(
                    False,
                    Reason.PRECONDITION,
                    attribution=Attribution(
                        faces=() if seed_face is None else (int(seed_face),),
                        message="the flap's seed face is not on the moving side",
                    ),
                )
            flap_mask = _flap_region(
                state,
                n,
                d,
                seed_face,
                moving_side=moving_side,
                towards=towards,
                in_the_way=in_the_way,
                sides=sides,
            )
        moving = candidates & np.asarray(flap_mask, dtype=bool)
    else:
        raise ValueError(f"unknown scope {scope!r}")
    # A crossed face that would have to move means the CP has no crease there.
    crossed = ((side == 0) & flap_mask if scope == "flap" else side == 0).nonzero()[0]
    if len(crossed):
        return LineFoldOutcome(
            False,
            Reason.LINE_CUTS_FACE,
            attribution=Attribution(
                faces=tuple(int(f) for f in crossed),
                message=f"the fold line crosses {len(crossed)} face(s) where the pattern has no crease",
            ),
        )
    if not np.count_nonzero(moving):
        return LineFoldOutcome(
            False, Reason.NOTHING_MOVES, attribution=Attribution(message="no paper on that side")
        )

    # No tearing: edges between M and the rest lie on L.
    cut = geo.both & (moving.take(geo.ef0) != moving.take(geo.ef1))
    if np.count_nonzero(cut > on_line):  # cut and not on L (booleans)
        torn = np.flatnonzero(cut & ~on_line)
        return LineFoldOutcome(
            False,
            Reason.TEAR,
            attribution=Attribution(
                edges=tuple(int(e) for e in torn),
                message="moving paper is joined to fixed paper off the fold line",
            ),
        )
    hinges = cut.nonzero()[0]
    if len(hinges) == 0:
        return LineFoldOutcome(
            False,
            Reason.PRECONDITION,
            moving=moving,
            attribution=Attribution(
                faces=tuple(int(f) for f in np.flatnonzero(moving)),
                message="nothing holds the moving part: it is the whole model (use turn_over)",
            ),
        )
    return moving, hinges, on_line


def layer_assignment(state: FoldState) -> np.ndarray:
    """Assignment the layer solver sees: M/V for folded edges, F for flat ones, B outline."""
    a = np.where(state.alpha > 0, "V", np.where(state.alpha < 0, "M", "F")).astype("<U1")
    a[state.cp.edges_assignment == "B"] = "B"
    a[state.cp.edges_is_boundary] = "B"
    return a


def flap_region(
    state: FoldState,
    n: np.ndarray,
    d: float,
    seed: int,
    *,
    moving_side: int,
    towards: int,
    in_the_way: bool = True,
) -> np.ndarray:
    """The faces whose moving-side part forms the flap that holds ``seed``.

    Works before line-mode splitting (faces may straddle L). Two faces belong to one flap
    when they share an edge that reaches strictly into the moving side: the paper beyond
    L is joined there. An edge on L, or on the fixed side, is where the flap is hinged
    or where it ends. The set is then closed under "paper in the way": a face whose
    moving-side part overlaps the flap's and lies on the side the flap swings towards
    must move too, with its own flap (skipped when ``in_the_way`` is False: a reverse
    fold's halves swing towards each other, not towards one side).
    """
    n = np.asarray(n, dtype=float)
    return _flap_region(
        state,
        n,
        d,
        seed,
        moving_side=moving_side,
        towards=towards,
        in_the_way=in_the_way,
        sides=side_of_faces(state, n, d),
    )


def _flap_region(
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
    comp = components(cp.n_faces, geo.ef0[link], geo.ef1[link])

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
    parts = None  # every face's part on the moving side, computed on first need
    while True:
        # j is in the way of moving i when it lies on i's swing side (above i for +z).
        cand = np.unique(
            np.concatenate(
                [
                    j[flap[i] & ~flap[j] & allowed[j] & (above == -towards)],
                    i[flap[j] & ~flap[i] & allowed[i] & (above == towards)],
                ]
            )
        )
        if not len(cand):
            return flap
        if parts is None:
            parts = moving_parts(
                state.vertices_folded,
                geo.fv_t,
                geo.n_corners,
                side,
                float(n[0]),
                float(n[1]),
                float(d),
                int(moving_side),
                ON_LINE_RTOL * cp.scale,
            )
        # g must move too if its moving-side part overlaps a flap face's it is paired with
        hit = faces_in_the_way(cand, flap, i, j, *parts, _TOUCH * cp.scale)
        if not np.count_nonzero(hit):
            return flap
        for g in cand[hit].tolist():
            if not flap[g]:  # g is allowed: its whole component joins
                flap |= comp == comp[g]


def convex_overlap(p: np.ndarray, q: np.ndarray) -> float:
    """How deep two convex polygons (corner arrays, either orientation) overlap: the least
    overlap of their projections over every side normal of both (separating axis
    theorem); <= 0 when they are disjoint or only touch.

    Used instead of a polygon overlay's intersection area, which GEOS can get wrong for
    two faces that coincide up to rounding (two folded triangles 1e-16 apart once gave an
    empty intersection, so a split dropped their layer order)."""
    best = np.inf
    for poly in (p, q):
        edge = np.roll(poly, -1, axis=0) - poly
        length = np.hypot(edge[:, 0], edge[:, 1])
        ok = length > 0
        axes = np.stack([-edge[ok, 1], edge[ok, 0]], axis=1) / length[ok, None]
        pp, qq = p @ axes.T, q @ axes.T  # (corners, axes)
        ov = np.minimum(pp.max(axis=0), qq.max(axis=0)) - np.maximum(pp.min(axis=0), qq.min(axis=0))
        if len(ov):
            best = min(best, float(ov.min()))
    return best


# ----------------------------------------------------------------------------- incremental
# The simple fold's cost is numpy's per-call overhead, not arithmetic (tens of faces), so
# the hot path below prefers the cheapest spelling of each call: ``m.nonzero()[0]`` for
# ``np.flatnonzero(m)`` of a 1-D array and ``np.count_nonzero(m)`` for ``m.any()`` (same
# results; the wrapped forms cost several times more per call in numpy 2).
#: Lengths (relative to the CP's scale) that the incremental fold treats as clear-cut: an
#: overlap (of two faces, or of two collinear edges) at most ``_TOUCH`` is a touch, one at
#: least ``_CLEAR`` is real; anything in between, or a vertex closer than ``_CLEAR`` to the
#: fold line without being on it, sends the fold to the full rebuild, whose arrangement
#: decides such near-degenerate cases with its own tolerance.
_TOUCH = 1e-8
_CLEAR = 1e-6


@dataclass(frozen=True)
class _CPGeometry:
    """Per-CP arrays of the incremental fold (the CP is immutable, so they are cached).

    ``fv_t``: ``(K, F)`` vertex cycles padded by repeating the first vertex (harmless for
    projections); ``e0``, ``e1``: ``(F, K)`` each side's ends, padded by repeating side 0
    (a duplicated axis changes no separating-axis test); ``nx``, ``ny``: ``(K, F)`` unit
    normals of those sides in paper coordinates; ``convex``: every face is convex (then two
    faces overlap iff no side normal separates them); ``interior``: edges that join two
    faces and are not the outline; ``ev0``, ``ev1``: the edges' ends (contiguous);
    ``ef0``, ``ef1``: their left and right faces (0 where none); ``both``: edges with two
    faces; ``n_corners``: each face's number of corners (its cycle's length in ``fv_t``).
    """

    fv_t: np.ndarray
    e0: np.ndarray
    e1: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    convex: bool
    interior: np.ndarray
    ev0: np.ndarray
    ev1: np.ndarray
    ef0: np.ndarray
    ef1: np.ndarray
    both: np.ndarray
    n_corners: np.ndarray


_CP_GEOMETRY: weakref.WeakKeyDictionary[CreasePattern, _CPGeometry] = weakref.WeakKeyDictionary()


def _cp_geometry(cp: CreasePattern) -> _CPGeometry:
    got = _CP_GEOMETRY.get(cp)
    if got is not None:
        return got
    k = max((len(f) for f in cp.faces_vertices), default=1)
    ef = cp.edges_faces
    fv = padded_cycles(cp.faces_vertices)
    e0 = fv.copy()
    e1 = np.array([[*f[1:], f[0], *[f[1]] * (k - len(f))] for f in cp.faces_vertices])
    e1 = e1.astype(np.int64).reshape(len(fv), k)
    xy = cp.vertices_coords
    vec = xy[e1] - xy[e0]
    length = np.hypot(vec[..., 0], vec[..., 1])
    normals = np.stack([-vec[..., 1], vec[..., 0]], axis=-1) / length[..., None]
    # Convex: every turn of the (CCW) cycle is a left turn or straight.
    tol = 1e-12 * cp.scale**2
    convex = True
    for f in cp.faces_vertices:
        p = xy[list(f)]
        a, b = np.roll(p, -1, axis=0) - p, np.roll(p, -2, axis=0) - np.roll(p, -1, axis=0)
        if (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] < -tol).any():
            convex = False
            break
    interior = (ef >= 0).all(axis=1) & ~cp.edges_is_boundary & (cp.edges_assignment != "B")
    fv_t = np.ascontiguousarray(fv.T)
    nx, ny = np.ascontiguousarray(normals[..., 0].T), np.ascontiguousarray(normals[..., 1].T)
    ev0 = np.ascontiguousarray(cp.edges_vertices[:, 0])
    ev1 = np.ascontiguousarray(cp.edges_vertices[:, 1])
    ef0, ef1 = np.maximum(ef[:, 0], 0), np.maximum(ef[:, 1], 0)
    both = (ef >= 0).all(axis=1)
    n_corners = np.array([len(f) for f in cp.faces_vertices], dtype=np.int64)
    arrays = (fv_t, e0, e1, nx, ny, interior, ev0, ev1, ef0, ef1, both, n_corners)
    for arr in arrays:
        arr.setflags(write=False)
    got = _CP_GEOMETRY[cp] = _CPGeometry(*arrays[:5], convex, *arrays[5:])
    return got


def _incremental_fold(
    state: FoldState,
    mats: np.ndarray,
    trans: np.ndarray,
    vf: np.ndarray,
    n: np.ndarray,
    sides: tuple[np.ndarray, np.ndarray],
    moving: np.ndarray,
    hinges: np.ndarray,
    on_line: np.ndarray,
    moving_side: int,
    towards: int,
    verify: bool,
) -> LineFoldOutcome | str:
    """Step 4-6 of a simple fold from the previous layer order (SPEC §4: "maintained
    incrementally"), or a string saying why the full rebuild has to decide instead.

    Starting from a *checked* state (its pairs are its geometry's, its order valid):

    * pairs inside the fixed part keep their order; pairs inside M keep overlapping and
      their order reverses (M turns over); pairs between M and the rest all vanish (M
      leaves the moving side) and the new ones are found by a separating-axis test of the
      convex folded faces (numpy, every moved face against every fixed face off the
      moving side, boxes first); M lies above them when it swings towards +z;
    * the only layer constraints that can fail are those of a *hinge* crease (one whose
      fold angle changes; all lie on L): every other constraint either involves one part
      only, where a rigid motion (reflection with the stack turned over) keeps it, or
      both parts on creases that stay inside their part, and those hold whenever M lies
      wholly above (or below) the fixed faces it overlaps: two U-turns in disjoint
      intervals of the stack never interleave (taco-taco), a face of the other part is
      never between the two faces of a crease (taco-tortilla), the faces of the two sides
      of a flat crease compare alike with the other part (tortilla-tortilla), and the
      order of a triple with faces of both parts has no cycle (transitivity). So only
      the hinges' constraints are built, from the edges on L (1-D intervals along L) and
      the fixed faces L crosses, and checked against the new order with the families'
      tables. A hinge's own crease sense follows from the stacking (step 5), so its unit
      constraint holds by construction.

    The full path (:func:`~fold_env.sim.constraints.build_layer_problem` over the whole
    state) stays the reference: the property tests compare both on random programs.
    At tens of faces numpy's per-call overhead, not the arithmetic, was the cost, so the
    overlap test, the new state's pairs and angles and the hinge check's common case are
    compiled kernels (:mod:`fold_env.sim.kernels`), each checked against the numpy code it
    replaced (``tests/sim/test_kernels.py``).
    """
    if not _layers_checked(state):
        return "the state's layers are not known to be checked"
    # ``mats``, ``trans``, ``vf``: the moved faces' transforms and the vertices
    # (:func:`_reflected`); ``on_line``: the edges on L. The new state is built once, at
    # the end, from plain arrays: building intermediate states costs more than the
    # arithmetic at these sizes.
    cp = state.cp
    geo = _cp_geometry(cp)
    if not geo.convex:
        return "a face of the crease pattern is not convex"
    side, s = sides
    touch, clear = _TOUCH * cp.scale, _CLEAR * cp.scale
    a_s = np.abs(s)
    if np.count_nonzero((a_s < clear) & (a_s > 0)):
        return "a vertex lies a hair off the fold line"
    n_f = cp.n_faces

    # -- new pairs: moved faces against the fixed faces off the moving side, by the
    # separating-axis test of the convex folded faces (one compiled call: kernels.py)
    mov = moving.nonzero()[0]
    fix = (~moving & (side != moving_side)).nonzero()[0]
    found = new_overlaps(vf, geo.fv_t, geo.nx, geo.ny, mats, mov, fix, touch, clear)
    if found is None:
        return "two faces overlap by a sliver"
    fa, fb = found

    # -- the rest in one compiled call (kernels.fold_finish): kept pairs (the fixed part's
    # as they were, M's turned over) and the new ones (M above iff it swings towards +z),
    # sorted; each hinge's angle (step 5: V iff the moving face lies on the fixed face's
    # front side, 0 if it was folded); ρ; the orientations (a reflection turns each moved
    # face over, det −1: exactly the old signs, negated)
    keys, vals, pairs, alpha, rho, orient = fold_finish(
        state.pairs,
        state.above,
        moving,
        fa,
        fb,
        n_f,
        towards,
        hinges,
        geo.ef0,
        geo.ef1,
        state.alpha,
        state.rho,
        state.faces_orientation,
    )

    if verify:
        bad = _hinge_violations(
            cp, geo, vf, n, s, side, moving, moving_side, hinges, on_line, keys, vals, touch, clear
        )
        if isinstance(bad, str):
            return bad
        if bad:
            kind, faces, edges = bad
            return LineFoldOutcome(
                False,
                Reason.NO_LAYER_ORDER,
                moving=moving,
                attribution=Attribution(
                    faces=faces,
                    edges=edges,
                    message=f"the folded paper would pass through itself ({kind})",
                ),
            )
    for arr in (alpha, rho, mats, trans, pairs, vals, vf, orient):
        arr.setflags(write=False)  # all fresh and contiguous: what evolve's freezing does
    new_state = _raw_state(
        {
            "cp": cp,
            "alpha": alpha,
            "rho": rho,
            "faces_matrix": mats,
            "faces_translation": trans,
            "pairs": pairs,
            "above": vals,
            "psi": state.psi,
            "flipped": state.flipped,
            "t": state.t,
            "open_fold": None,  # a line fold starts from and ends in a flat state
            "faces_orientation": orient,
            "vertices_folded": vf,
        }
    )
    if verify:
        _mark_layers_checked(new_state)
    return LineFoldOutcome(True, Reason.OK, state=new_state, moving=moving, hinges=hinges)


def _order_lookup(
    keys: np.ndarray, vals: np.ndarray, n_f: int, x: np.ndarray, y: np.ndarray
) -> np.ndarray:
    """+1 where face x lies above face y, -1 below, 0 where they do not overlap (``keys``:
    the sorted pair keys ``i * n_f + j``, ``vals`` their orders)."""
    lo, hi = np.minimum(x, y), np.maximum(x, y)
    q = lo * n_f + hi
    if len(keys) == 0:
        return np.zeros(len(q), dtype=np.int8)
    k = np.minimum(np.searchsorted(keys, q), len(keys) - 1)
    found = keys.take(k) == q
    return np.where(found, vals.take(k) * np.where(x == lo, 1, -1), 0).astype(np.int8)


def _hinge_violations(
    cp: CreasePattern,
    geo: _CPGeometry,
    vf: np.ndarray,
    n: np.ndarray,
    s: np.ndarray,
    side: np.ndarray,
    moving: np.ndarray,
    moving_side: int,
    hinges: np.ndarray,
    on_line: np.ndarray,
    keys: np.ndarray,
    vals: np.ndarray,
    touch: float,
    clear: float,
) -> tuple[str, tuple[int, ...], tuple[int, ...]] | tuple[()] | str:
    """The layer constraints of the hinge creases in the folded state, checked against
    the new order (``keys``/``vals``): ``()`` when all hold, else the first violated
    family (in :data:`~fold_env.sim.constraints.KINDS` order, as the full check reports
    it) and the faces and edges of every violated constraint; a string when the geometry
    is not clear-cut or a constraint names two faces that do not overlap (the full
    rebuild then decides).

    Built as :func:`~fold_env.sim.constraints.build_layer_problem` builds them, restricted
    to L: two creases on L that overlap along it give taco-taco (both folded, faces on the
    same side), taco-tortilla (one folded: the flat one's face on the taco's side) or
    tortilla-tortilla (both flat: faces paired by side); a fixed face that L crosses
    spans every crease on L it overlaps (taco-tortilla, or tortilla-tortilla with C = D).
    """
    ef = cp.edges_faces
    on_l = geo.interior & on_line
    # The common case first, in one compiled call: no face is crossed by L and no two
    # creases on L overlap by more than a touch (the very differences ``ov`` takes below,
    # pair by pair), so no hinge has anything to run into.
    if hinges_clear(on_l, vf, n, geo.ev0, geo.ev1, side, touch):
        return ()
    el = on_l.nonzero()[0]
    t = vf[:, 0] * -float(n[1]) + vf[:, 1] * float(n[0])  # position along L
    tu, tv = t.take(geo.ev0.take(el)), t.take(geo.ev1.take(el))
    t0, t1 = np.minimum(tu, tv), np.maximum(tu, tv)
    crossed = (side == 0).nonzero()[0]
    hp = el.searchsorted(hinges)  # hinges lie on L: their rows in el
    is_h = np.zeros(len(el), dtype=bool)
    is_h[hp] = True
    # hinge x crease on L: each pair once (a hinge with a later edge, or with a non-hinge)
    ov = np.minimum.outer(t1.take(hp), t1) - np.maximum.outer(t0.take(hp), t0)
    ov[(el[None] <= hinges[:, None]) & is_h[None]] = -np.inf
    if np.count_nonzero((ov > touch) & (ov < clear)):
        return "two creases on the fold line overlap by a sliver"
    xh, y = (ov >= clear).nonzero()
    if len(xh) == 0 and len(crossed) == 0:
        return ()  # no crease or face for a hinge to run into
    x = hp.take(xh)
    new_side = np.where(moving, -moving_side, side)
    fa, fb = ef[el, 0], ef[el, 1]
    sa, sb = new_side.take(fa), new_side.take(fb)
    if np.count_nonzero(sa == 0) or np.count_nonzero(sb == 0):
        return "a face with a side on the fold line is crossed by it"
    taco = sa == sb
    rows: list[tuple[int, np.ndarray, np.ndarray]] = []  # (kind, faces (m, 4), edges (m, 2))
    if len(x):
        edges_xy = np.stack([el[x], el[y]], axis=1)
        m = taco[x] & taco[y] & (sa[x] == sa[y])
        rows.append((TACO_TACO, np.stack([fa[x], fb[x], fa[y], fb[y]], axis=1)[m], edges_xy[m]))
        for tk, fl, e2 in ((x, y, edges_xy), (y, x, edges_xy[:, ::-1])):
            m = taco[tk] & ~taco[fl]
            c = np.where(sa[fl] == sa[tk], fa[fl], fb[fl])
            rows.append((TACO_TORTILLA, np.stack([fa[tk], fb[tk], c, c], axis=1)[m], e2[m]))
        m = ~taco[x] & ~taco[y]
        same = sa[y] == sa[x]
        c, dd = np.where(same, fa[y], fb[y]), np.where(same, fb[y], fa[y])
        rows.append((TORTILLA_TORTILLA, np.stack([fa[x], fb[x], c, dd], axis=1)[m], edges_xy[m]))
    if len(crossed):
        # hinge x fixed face that L crosses: the face's span on L, from its sides' crossings
        a0, a1 = geo.e0[crossed], geo.e1[crossed]  # (C, K)
        s0, s1 = s[a0], s[a1]
        ta, tb = t[a0], t[a1]
        with np.errstate(divide="ignore", invalid="ignore"):
            at = np.where((s0 < 0) != (s1 < 0), ta + (tb - ta) * s0 / (s0 - s1), np.nan)
        at = np.where(s0 == 0, ta, np.where(s1 == 0, tb, at))
        c_lo, c_hi = np.nanmin(at, axis=1), np.nanmax(at, axis=1)
        ovc = np.minimum.outer(t1[hp], c_hi) - np.maximum.outer(t0[hp], c_lo)
        if ((ovc > touch) & (ovc < clear)).any():
            return "a hinge and a crossed face overlap by a sliver"
        hi_, ci_ = np.nonzero(ovc >= clear)
        h, cf = hp[hi_], crossed[ci_]
        e2 = np.stack([el[h], np.full(len(h), -1)], axis=1)
        f4 = np.stack([fa[h], fb[h], cf, cf], axis=1)
        rows.append((TACO_TORTILLA, f4[taco[h]], e2[taco[h]]))
        rows.append((TORTILLA_TORTILLA, f4[~taco[h]], e2[~taco[h]]))

    live = [(kind, f4, e2) for kind, f4, e2 in rows if len(f4)]
    if not live:
        return ()
    tab = constraint_tables()
    n_f = cp.n_faces
    # Every literal of every constraint looked up in one batch (literal-major per family):
    # one searchsorted instead of one per literal.
    xs, ys = [], []
    for kind, f4, _ in live:
        xs.append(f4.take([p for p, _ in LITERALS[kind]], axis=1).T.ravel())
        ys.append(f4.take([q for _, q in LITERALS[kind]], axis=1).T.ravel())
    orders = _order_lookup(keys, vals, n_f, np.concatenate(xs), np.concatenate(ys))
    if np.count_nonzero(orders == 0):
        return "a hinge constraint names faces that do not overlap"
    first_kind = len(KINDS)
    bad_faces: set[int] = set()
    bad_edges: set[int] = set()
    at = 0
    for kind, f4, e2 in live:
        n_lit = len(LITERALS[kind])
        o = orders[at : at + n_lit * len(f4)].reshape(n_lit, len(f4))
        at += n_lit * len(f4)
        # base-3 digit per literal: 1 where x is above y, 2 below (exact integers)
        pow3 = np.asarray(tab.pow3[:n_lit], dtype=np.int64)
        code = tab.base[kind] + (np.where(o > 0, 1, 2) * pow3[:, None]).sum(axis=0)
        bad = tab.conflict[code]
        if np.count_nonzero(bad):
            n_named = 3 if kind == TACO_TORTILLA else 4
            bad_faces.update(int(f) for f in f4[bad][:, :n_named].ravel())
            bad_edges.update(int(e) for e in e2[bad].ravel() if e >= 0)
            first_kind = min(first_kind, kind)
    if first_kind == len(KINDS):
        return ()
    return KINDS[first_kind], tuple(sorted(bad_faces)), tuple(sorted(bad_edges))
