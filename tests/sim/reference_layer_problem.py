"""The layer problem's constraints in plain numpy: the reference the compiled version
(:func:`fold_env.sim.constraints.build_layer_problem`) is checked against
(``tests/sim/test_arrangement.py``).

This is the vectorized numpy code the simulator used until December 2026, unchanged but
for its arrangement, which comes from :mod:`reference_arrangement`.
"""

from __future__ import annotations

import itertools
import time
from functools import lru_cache
from typing import Any

import numpy as np
from reference_arrangement import build_arrangement
from reference_numpy_helpers import _components, _stack, _unique, join_on

from fold_env.cp.pattern import CreasePattern
from fold_env.sim.constraints import (
    LITERALS,
    MAX_LITERALS,
    TACO_TACO,
    TACO_TORTILLA,
    TORTILLA_TORTILLA,
    TRANSITIVITY,
    LayerProblem,
    csr_gather,
)
from fold_env.sim.flat import FlatGeometry

#: Key spaces up to this size use dense marks / tables instead of sorting and searching.
_DENSE_MARK = 1 << 24
_DENSE_TABLE = 1 << 22


def _unique_keys(keys: np.ndarray, space: int) -> np.ndarray:
    """Sorted unique non-negative integer keys below ``space``."""
    if space <= _DENSE_MARK:
        mark = np.zeros(space, dtype=bool)
        mark[keys] = True
        return np.flatnonzero(mark)
    return np.unique(keys)


def _lookup(table_keys: np.ndarray, space: int) -> Any:
    """A function mapping keys to their index in the sorted ``table_keys`` (-1: absent)."""
    if space <= _DENSE_TABLE:
        dense = np.full(space, -1, dtype=np.int64)
        dense[table_keys] = np.arange(len(table_keys))
        return lambda q: dense[q]
    n = len(table_keys)

    def find(q: np.ndarray) -> np.ndarray:
        if n == 0:
            return np.full(len(q), -1, dtype=np.int64)
        k = np.minimum(np.searchsorted(table_keys, q), n - 1)
        return np.where(table_keys[k] == q, k, -1)

    return find


@lru_cache(maxsize=256)
def _combination_index(n: int, r: int) -> np.ndarray:
    return np.asarray(list(itertools.combinations(range(n), r)), dtype=np.int64).reshape(-1, r)


def _combos(cells_offsets: np.ndarray, cells_faces: np.ndarray, r: int, n_f: int) -> np.ndarray:
    """Unique sorted r-subsets of faces sharing a cell, encoded in base n_f."""
    sizes = np.diff(cells_offsets)
    out = []
    for n in _unique(sizes[sizes >= r])[0].tolist():
        cells = np.flatnonzero(sizes == n)
        rows = cells_faces[cells_offsets[cells][:, None] + np.arange(n)]  # (m, n) sorted
        idx = _combination_index(n, r)
        sub = rows[:, idx]  # (m, C(n, r), r)
        key = np.zeros(sub.shape[:2], dtype=np.int64)
        for t in range(r):
            key = key * n_f + sub[..., t]
        out.append(key.ravel())
    if not out:
        return np.zeros(0, dtype=np.int64)
    return _unique_keys(np.concatenate(out), n_f**r)


def _redundant_triples(
    taco_taco: np.ndarray, taco_tortilla: np.ndarray, tri: np.ndarray, n_f: int
) -> np.ndarray:
    """Mask of transitivity triples (sorted faces) the taco constraints already keep
    acyclic (Flat-Folder's reduction):

    * the three faces all belong to one taco-taco or taco-tortilla constraint (whose valid
      patterns are total orders of its faces); or
    * for some member X the other two are connected in X's graph, whose edges are the
      taco-tortillas (A, B, X): each edge says A and B lie on the same side of X, so X
      cannot lie between the other two.
    """
    out = np.zeros(len(tri), dtype=bool)
    if len(tri) == 0:
        return out
    tri_key = (tri[:, 0] * n_f + tri[:, 1]) * n_f + tri[:, 2]
    subs = [np.sort(taco_tortilla[:, :3], axis=1)]
    s4 = np.sort(taco_taco, axis=1)
    subs += [s4[:, list(c)] for c in ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))]
    sub = np.concatenate(subs)
    sub_key = (sub[:, 0] * n_f + sub[:, 1]) * n_f + sub[:, 2]
    if n_f**3 <= _DENSE_MARK:
        mark = np.zeros(n_f**3, dtype=bool)
        mark[sub_key] = True
        out |= mark[tri_key]
    else:
        out |= np.isin(tri_key, sub_key)
    if len(taco_tortilla) == 0:
        return out
    a = taco_tortilla[:, 2] * n_f + taco_tortilla[:, 0]
    b = taco_tortilla[:, 2] * n_f + taco_tortilla[:, 1]
    nodes, _, inv = _unique(np.concatenate([a, b]))
    m = len(a)
    lab = _components(len(nodes), inv[:m], inv[m:])
    find = _lookup(nodes, n_f * n_f)

    def comp(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        k = find(x * n_f + y)
        return np.where(k >= 0, lab[k], -1)

    for x, y, z in ((0, 1, 2), (1, 0, 2), (2, 0, 1)):
        cy = comp(tri[:, x], tri[:, y])
        out |= (cy >= 0) & (cy == comp(tri[:, x], tri[:, z]))
    return out


def build_layer_problem(
    cp: CreasePattern,
    geometry: FlatGeometry,
    assignment: np.ndarray | None = None,
    *,
    eps: float | None = None,
    reduce_transitivity: bool = True,
) -> LayerProblem:
    """Variables and constraints of the flat state of ``cp`` folded as ``geometry``.

    ``assignment`` (default: the CP's) decides which creases fold (M, V, U) and which
    orders the creases force (M, V); ``geometry`` must come from folding exactly the M/V/U
    creases. ``eps`` is the merge tolerance of the arrangement (default: 1e-9 of the
    pattern's size, or twice the fold's closure error if that is larger).

    ``reduce_transitivity`` drops (as Flat-Folder does) the transitivity triples that the
    taco constraints already keep acyclic (see :func:`_redundant_triples`); the solution
    set is unchanged, only propagation has fewer, weaker constraints to look at.
    """
    t0 = time.perf_counter()
    assign = cp.edges_assignment if assignment is None else np.asarray(assignment)
    if eps is None:
        eps = max(1e-9 * cp.scale, 2.0 * geometry.closure_error * cp.scale)
    orient = np.asarray(geometry.faces_orientation, dtype=np.int64)
    n_f = cp.n_faces
    ef = cp.edges_faces
    arr = build_arrangement(
        geometry.vertices_coords, cp.edges_vertices, cp.faces_vertices, orient, ef, eps=eps
    )
    t1 = time.perf_counter()

    # -- variables: pairs of faces sharing a cell
    pair_keys = _combos(arr.cells_offsets, arr.cells_faces, 2, n_f)
    pairs = _stack([pair_keys // n_f, pair_keys % n_f])
    n_p = len(pairs)

    find_pair = _lookup(pair_keys, n_f * n_f)

    def lit(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = find_pair(np.minimum(x, y) * n_f + np.maximum(x, y))
        if (k < 0).any():
            i0 = int(np.flatnonzero(k < 0)[0])
            raise ValueError(
                f"faces {int(x[i0])} and {int(y[i0])} take part in a constraint but do not "
                "overlap (inconsistent folded geometry?)"
            )
        return k, np.where(x < y, 1, -1).astype(np.int8)

    fams_faces: list[np.ndarray] = []
    fams_kind: list[int] = []
    fams_edges: list[np.ndarray] = []

    def add(kind: int, faces: np.ndarray, edges: np.ndarray) -> None:
        if len(faces):
            fams_faces.append(faces)
            fams_kind.append(kind)
            fams_edges.append(edges)

    # -- per (segment, edge) incidence: the edge's faces and their sides. Outline (B) and
    # cut (C) edges join nothing, so they produce no constraint.
    inc_s, inc_e, side = arr.inc_segment, arr.inc_edge, arr.inc_side
    a_inc = assign[inc_e]
    interior = (ef[inc_e] >= 0).all(axis=1) & (a_inc != "B") & (a_inc != "C")
    inc_s, inc_e, side = inc_s[interior], inc_e[interior], side[interior]
    fa, fb = ef[inc_e, 0], ef[inc_e, 1]
    taco = side[:, 0] == side[:, 1]

    # -- edge x edge on a common segment
    i, j = join_on(inc_s, inc_s)
    keep = inc_e[i] < inc_e[j]
    i, j = i[keep], j[keep]
    _, first, _ = _unique(inc_e[i] * cp.n_edges + inc_e[j])
    i, j = i[first], j[first]
    t1_, t2_ = taco[i], taco[j]
    # taco-taco: both folded, same side
    m = t1_ & t2_ & (side[i, 0] == side[j, 0])
    add(
        TACO_TACO,
        _stack([fa[i[m]], fb[i[m]], fa[j[m]], fb[j[m]]]),
        _stack([inc_e[i[m]], inc_e[j[m]]]),
    )
    # taco-tortilla: one folded, the other flat; the flat one's face on the taco's side
    for tk, fl in ((i, j), (j, i)):
        m = taco[tk] & ~taco[fl]
        a_, b_ = tk[m], fl[m]
        c = np.where(side[b_, 0] == side[a_, 0], fa[b_], fb[b_])
        add(TACO_TORTILLA, _stack([fa[a_], fb[a_], c]), _stack([inc_e[a_], inc_e[b_]]))
    # tortilla-tortilla: both flat; pair the faces on each side
    m = ~t1_ & ~t2_
    a_, b_ = i[m], j[m]
    same = side[b_, 0] == side[a_, 0]
    c = np.where(same, fa[b_], fb[b_])
    d = np.where(same, fb[b_], fa[b_])
    add(TORTILLA_TORTILLA, _stack([fa[a_], fb[a_], c, d]), _stack([inc_e[a_], inc_e[b_]]))

    # -- edge x face: faces covering both cells of a segment the edge lies on
    sc = arr.segments_cells
    both = np.flatnonzero((sc >= 0).all(axis=1))
    lf, owner = csr_gather(arr.cells_offsets, arr.cells_faces, sc[both, 0])
    seg_of = both[owner]
    cf_keys = np.repeat(np.arange(arr.n_cells), np.diff(arr.cells_offsets)) * n_f + arr.cells_faces
    rk = sc[seg_of, 1] * n_f + lf
    pos = np.minimum(np.searchsorted(cf_keys, rk), max(len(cf_keys) - 1, 0))
    spans = cf_keys[pos] == rk if len(cf_keys) else np.zeros(0, bool)
    span_seg, span_face = seg_of[spans], lf[spans]
    ii, jj = join_on(inc_s, span_seg)
    f3 = span_face[jj]
    ok = (f3 != fa[ii]) & (f3 != fb[ii])
    ii, f3 = ii[ok], f3[ok]
    _, first, _ = _unique(inc_e[ii] * n_f + f3)
    ii, f3 = ii[first], f3[first]
    m = taco[ii]
    add(
        TACO_TORTILLA,
        _stack([fa[ii[m]], fb[ii[m]], f3[m]]),
        _stack([inc_e[ii[m]], np.full(int(m.sum()), -1)]),
    )
    nm = ~m
    add(
        TORTILLA_TORTILLA,
        _stack([fa[ii[nm]], fb[ii[nm]], f3[nm], f3[nm]]),
        _stack([inc_e[ii[nm]], np.full(int(nm.sum()), -1)]),
    )

    # -- transitivity: triples sharing a cell, less those the taco-tortillas imply
    tri = _combos(arr.cells_offsets, arr.cells_faces, 3, n_f)
    tri_faces = _stack([tri // (n_f * n_f), (tri // n_f) % n_f, tri % n_f])
    n_trans_all = len(tri_faces)
    if reduce_transitivity:

        def family(kind: int, width: int) -> np.ndarray:
            got = [f for k, f in zip(fams_kind, fams_faces, strict=True) if k == kind]
            return np.concatenate(got) if got else np.zeros((0, width), dtype=np.int64)

        red = _redundant_triples(family(TACO_TACO, 4), family(TACO_TORTILLA, 3), tri_faces, n_f)
        tri_faces = tri_faces[~red]
    add(TRANSITIVITY, tri_faces, np.full((len(tri_faces), 2), -1))

    # -- assemble the merged literal arrays
    kinds_l, faces_l, var_l, sign_l, edges_l = [], [], [], [], []
    # every literal of every family in one lookup (in family, then literal order, so a
    # missing pair is reported for the same literal as one lookup per column would)
    lit_x = [
        fc[:, x] for kind, fc in zip(fams_kind, fams_faces, strict=True) for x, _ in LITERALS[kind]
    ]
    lit_y = [
        fc[:, y] for kind, fc in zip(fams_kind, fams_faces, strict=True) for _, y in LITERALS[kind]
    ]
    if lit_x:
        all_v, all_s = lit(np.concatenate(lit_x), np.concatenate(lit_y))
    at = 0
    for kind, fc, ed in zip(fams_kind, fams_faces, fams_edges, strict=True):
        n = len(fc)
        lv = np.full((n, MAX_LITERALS), n_p, dtype=np.int64)
        ls = np.ones((n, MAX_LITERALS), dtype=np.int8)
        for t in range(len(LITERALS[kind])):
            lv[:, t], ls[:, t] = all_v[at : at + n], all_s[at : at + n]
            at += n
        f4 = np.full((n, 4), -1, dtype=np.int64)
        f4[:, : fc.shape[1]] = fc
        kinds_l.append(np.full(n, kind, dtype=np.int8))
        faces_l.append(f4)
        var_l.append(lv)
        sign_l.append(ls)
        edges_l.append(ed.astype(np.int64))
    if kinds_l:
        kinds = np.concatenate(kinds_l)
        order = np.argsort(kinds, kind="stable")
        kinds = kinds[order]
        faces = np.concatenate(faces_l)[order]
        lit_var = np.concatenate(var_l)[order]
        lit_sign = np.concatenate(sign_l)[order]
        source_edges = np.concatenate(edges_l)[order]
    else:
        kinds = np.zeros(0, dtype=np.int8)
        faces = np.zeros((0, 4), dtype=np.int64)
        lit_var = np.zeros((0, MAX_LITERALS), dtype=np.int64)
        lit_sign = np.zeros((0, MAX_LITERALS), dtype=np.int8)
        source_edges = np.zeros((0, 2), dtype=np.int64)

    # -- unit constraints of M/V creases: B above A iff (V and A up) or (M and A flipped)
    mv = np.flatnonzero(((assign == "M") | (assign == "V")) & (ef >= 0).all(axis=1))
    a_f, b_f = ef[mv, 0], ef[mv, 1]
    val = orient[a_f] * np.where(assign[mv] == "V", 1, -1)
    uv, us = lit(b_f, a_f) if len(mv) else (np.zeros(0, np.int64), np.zeros(0, np.int8))
    unit_value = (val * us).astype(np.int8)
    t2 = time.perf_counter()
    return LayerProblem(
        n_faces=n_f,
        faces_orientation=orient.astype(np.int8),
        pairs=pairs,
        kinds=kinds,
        faces=faces,
        lit_var=lit_var,
        lit_sign=lit_sign,
        source_edges=source_edges,
        unit_var=uv.astype(np.int64),
        unit_value=unit_value,
        unit_edge=mv.astype(np.int64),
        arrangement=arr,
        eps=float(eps),
        n_transitivity_all=int(n_trans_all),
        timings_ms={"arrangement": 1e3 * (t1 - t0), "constraints": 1e3 * (t2 - t1)},
    )
