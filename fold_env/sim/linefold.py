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

import weakref
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..cp.pattern import CreasePattern
from .flat import FlatGeometry
from .reasons import Attribution, Reason
from .state import FoldState, _share_vertices_folded

__all__ = [
    "LineFoldOutcome",
    "flap_region",
    "fold_along_line",
    "geometry_of",
    "layer_assignment",
    "line_through",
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
    v = np.asarray(q, float) - np.asarray(p, float)
    n = np.array([-v[1], v[0]]) / np.hypot(*v)
    return n, float(n @ p)


#: Per CP: the face cycles as CSR (offsets, concatenated vertices); CP-only data.
_FACES_CSR: weakref.WeakKeyDictionary[CreasePattern, tuple[np.ndarray, np.ndarray]] = (
    weakref.WeakKeyDictionary()
)


def _faces_csr(cp: CreasePattern) -> tuple[np.ndarray, np.ndarray]:
    got = _FACES_CSR.get(cp)
    if got is None:
        off = np.zeros(cp.n_faces + 1, dtype=np.int64)
        np.cumsum([len(f) for f in cp.faces_vertices], out=off[1:])
        flat = (
            np.concatenate([np.asarray(f) for f in cp.faces_vertices])
            if cp.n_faces
            else np.zeros(0, int)
        )
        off.setflags(write=False)
        flat.setflags(write=False)
        got = _FACES_CSR[cp] = (off, flat)
    return got


def side_of_faces(state: FoldState, n: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Per face: +1 positive side, −1 negative, 0 crossed; and per-vertex signed distances."""
    cp = state.cp
    tol = ON_LINE_RTOL * cp.scale
    s = state.vertices_folded @ n - d
    s = np.where(np.abs(s) <= tol, 0.0, s)
    off, flat = _faces_csr(cp)
    vals = s[flat]
    hi = np.maximum.reduceat(vals, off[:-1]) if cp.n_faces else np.zeros(0)
    lo = np.minimum.reduceat(vals, off[:-1]) if cp.n_faces else np.zeros(0)
    side = np.where(lo >= 0, 1, np.where(hi <= 0, -1, 0))
    return side.astype(np.int8), s


def _edges_on_line(cp: CreasePattern, s: np.ndarray) -> np.ndarray:
    ev = cp.edges_vertices
    return (s[ev[:, 0]] == 0) & (s[ev[:, 1]] == 0)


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
    r = np.eye(2) - 2.0 * np.outer(n, n)
    return r, 2.0 * d * n


def reflect_moving(state: FoldState, moving: np.ndarray, n: np.ndarray, d: float) -> FoldState:
    """The state with the faces of ``moving`` reflected across n·x = d (the fold's motion).

    Only the moved faces' vertices are refolded; the others keep their positions.
    """
    r, t = _reflect(n, d)
    mats = state.faces_matrix.copy()
    trans = state.faces_translation.copy()
    mats[moving] = r @ mats[moving]
    trans[moving] = trans[moving] @ r.T + t
    moved = state.evolve(faces_matrix=mats, faces_translation=trans)
    _share_vertices_folded(moved, state, moving)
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
) -> LineFoldOutcome:
    """Fold the faces on ``moving_side`` (+1 / −1 of n·x = d) by 180° about the line.

    ``towards``: +1 if the moving part swings towards model +z, −1 towards −z.
    ``scope``: ``"all"`` or ``"flap"``: then ``flap_mask`` gives the flap's faces (from
    :func:`flap_region`, computed before any line-mode split), or ``seed_face`` picks it.
    The line is in the model frame; the CP must already have creases along it.
    """
    from .layers import build_layer_problem, check_orders

    cp = state.cp
    n = np.asarray(n, dtype=float)
    selected = select_moving(
        state,
        n,
        d,
        moving_side=moving_side,
        scope=scope,
        seed_face=seed_face,
        flap_mask=flap_mask,
        towards=towards,
    )
    if isinstance(selected, LineFoldOutcome):
        return selected
    moving, hinges = selected
    ef = cp.edges_faces

    moved = reflect_moving(state, moving, n, d)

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
    return LineFoldOutcome(True, Reason.OK, state=new_state, moving=moving, hinges=hinges)


def _new_stacking(
    state: FoldState, pairs: np.ndarray, moving: np.ndarray, towards: int
) -> np.ndarray:
    """Step 4's stacking of the new overlapping ``pairs`` (``i < j``): the old order inside
    the fixed part, reversed inside M, M above the fixed faces if it swings towards +z
    (below otherwise); 0 for a pair inside one part that did not overlap before."""
    above = np.zeros(len(pairs), dtype=np.int8)
    if len(pairs) == 0:
        return above
    n_f = state.cp.n_faces
    i, j = pairs[:, 0], pairs[:, 1]
    old_pairs = np.asarray(state.pairs, dtype=np.int64).reshape(-1, 2)
    old_keys = old_pairs[:, 0] * n_f + old_pairs[:, 1]
    old_above = np.asarray(state.above, dtype=np.int8)
    order = np.argsort(old_keys, kind="stable")
    sk = old_keys[order]
    q = i * n_f + j
    prev = np.zeros(len(pairs), dtype=np.int8)
    if len(sk):
        # the last of equal keys, as a dict built from the old pairs would keep
        k = np.searchsorted(sk, q, side="right") - 1
        hit = (k >= 0) & (sk[np.maximum(k, 0)] == q)
        prev[hit] = old_above[order[k[hit]]]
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
) -> LineFoldOutcome | tuple[np.ndarray, np.ndarray]:
    """Steps 1-3 of a fold along L: the moving set M and its hinge edges, or why not.

    ``scope="all"`` takes every face on ``moving_side``; ``"flap"`` the faces of
    ``flap_mask`` there (default: :func:`flap_region` of ``seed_face``, closed under
    paper in the way of a swing ``towards`` if ``in_the_way``). Fails (a
    :class:`LineFoldOutcome`) when L crosses a face that has to move, nothing moves,
    moving paper is joined to fixed paper off L, or nothing holds the moving part.
    """
    cp = state.cp
    n = np.asarray(n, dtype=float)
    side, s = side_of_faces(state, n, d)
    on_line = _edges_on_line(cp, s)
    candidates = side == moving_side
    if scope == "all":
        moving = candidates.copy()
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
            flap_mask = flap_region(
                state,
                n,
                d,
                seed_face,
                moving_side=moving_side,
                towards=towards,
                in_the_way=in_the_way,
            )
        moving = candidates & np.asarray(flap_mask, dtype=bool)
    else:
        raise ValueError(f"unknown scope {scope!r}")
    # A crossed face that would have to move means the CP has no crease there.
    crossed = np.flatnonzero((side == 0) & (flap_mask if scope == "flap" else True))
    if len(crossed):
        return LineFoldOutcome(
            False,
            Reason.LINE_CUTS_FACE,
            attribution=Attribution(
                faces=tuple(int(f) for f in crossed),
                message=f"the fold line crosses {len(crossed)} face(s) where the pattern has no crease",
            ),
        )
    if not moving.any():
        return LineFoldOutcome(
            False, Reason.NOTHING_MOVES, attribution=Attribution(message="no paper on that side")
        )

    # No tearing: edges between M and the rest lie on L.
    ef = cp.edges_faces
    both = (ef >= 0).all(axis=1)
    m_left = np.where(ef[:, 0] >= 0, moving[ef[:, 0]], False)
    m_right = np.where(ef[:, 1] >= 0, moving[ef[:, 1]], False)
    cut = both & (m_left != m_right)
    torn = np.flatnonzero(cut & ~on_line)
    if len(torn):
        return LineFoldOutcome(
            False,
            Reason.TEAR,
            attribution=Attribution(
                edges=tuple(int(e) for e in torn),
                message="moving paper is joined to fixed paper off the fold line",
            ),
        )
    hinges = np.flatnonzero(cut)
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
    return moving, hinges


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
    cp = state.cp
    side, s = side_of_faces(state, n, d)
    allowed = side != -moving_side
    ev = cp.edges_vertices
    reach = np.maximum(s[ev[:, 0]] * moving_side, s[ev[:, 1]] * moving_side) > 0
    ff, fe = cp.faces_faces, cp.faces_edges

    def grow(start: int, mask: np.ndarray) -> None:
        mask[start] = True
        queue = deque([start])
        while queue:
            f = queue.popleft()
            for e, g in zip(fe[f].tolist(), ff[f].tolist(), strict=True):
                if g >= 0 and not mask[g] and allowed[g] and reach[e]:
                    mask[g] = True
                    queue.append(g)

    flap = np.zeros(cp.n_faces, dtype=bool)
    grow(seed, flap)
    if len(state.pairs) == 0 or not in_the_way:
        return flap
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    above = state.above.astype(int)
    parts = _moving_parts(state, n, d, moving_side, side)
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
            if not flap[g]:
                grow(g, flap)


def _moving_parts(
    state: FoldState, n: np.ndarray, d: float, moving_side: int, side: np.ndarray
) -> list:
    """Folded polygon of each face's part on the moving side (None if it has none)."""
    from shapely.geometry import Polygon

    cp = state.cp
    vf = state.vertices_folded
    big = 4.0 * (cp.scale + abs(d)) + float(np.abs(vf).max(initial=0.0))
    t = np.array([-n[1], n[0]])
    c = n * d
    half = Polygon(
        [
            c + big * t,
            c - big * t,
            c - big * t + moving_side * big * n,
            c + big * t + moving_side * big * n,
        ]
    )
    parts = []
    for f, cyc in enumerate(cp.faces_vertices):
        if side[f] == -moving_side:
            parts.append(None)
            continue
        poly = Polygon(vf[list(cyc)])
        parts.append(poly if side[f] == moving_side else poly.intersection(half))
    return parts


def _overlaps_flap(
    parts: list, g: int, flap: np.ndarray, state: FoldState, i: np.ndarray, j: np.ndarray
) -> bool:
    if parts[g] is None or parts[g].is_empty:
        return False
    tol = 1e-12 * state.cp.scale**2
    partners = np.concatenate([j[(i == g) & flap[j]], i[(j == g) & flap[i]]])
    return any(
        parts[f] is not None and parts[g].intersection(parts[f]).area > tol
        for f in partners.tolist()
    )
