"""The overlap arrangement in plain numpy: the reference the compiled version
(:mod:`fold_env.sim.arrangement`) is checked against, bit for bit
(``tests/sim/test_arrangement.py``).

This is the vectorized numpy code the simulator used until December 2026, unchanged. At
tens of faces it costs numpy's per-call overhead (a hundred and fifty small array calls,
about 1 ms) rather than arithmetic, which is why the simulator now runs compiled kernels.
"""

from __future__ import annotations

import numpy as np
from reference_numpy_helpers import _components, _stack, _unique, join_on
from scipy.spatial import cKDTree

from fold_env.cp.embedding import rotation_system
from fold_env.cp.planarize import candidate_pairs as _candidate_pairs
from fold_env.sim.arrangement import Arrangement
from fold_env.sim.arrangement import padded_faces as _padded_faces


def _cluster(points: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge points closer than eps (single linkage). Returns (labels, representatives);
    a cluster is represented by its member of lowest index, and clusters are numbered in
    the order of their representatives."""
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=np.int64), points
    pairs = cKDTree(points).query_pairs(eps, output_type="ndarray")
    if len(pairs) == 0:
        return np.arange(n), points
    reps = _components(n, pairs[:, 0], pairs[:, 1])
    uniq, _, labels = _unique(reps)
    return labels.astype(np.int64), points[uniq]


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _cycle_labels(nxt: np.ndarray) -> np.ndarray:
    """Label every element of a permutation by the smallest index on its cycle
    (pointer doubling: O(n log n), no Python loop over elements)."""
    lab = np.arange(len(nxt))
    p = nxt.copy()
    while True:
        new = np.minimum(lab, lab[p])
        if np.array_equal(new, lab) and np.array_equal(lab[p], lab):
            return lab
        lab = new
        p = p[p]


def build_arrangement(
    vertices: np.ndarray,
    edges: np.ndarray,
    faces_vertices: tuple[tuple[int, ...], ...],
    faces_orientation: np.ndarray,
    edges_faces: np.ndarray,
    *,
    eps: float,
) -> Arrangement:
    """Arrangement of the folded edge images ``vertices[edges]`` and the faces covering
    each cell. ``edges_faces`` is the CP's ``[left, right]`` face of every edge."""
    vertices = np.asarray(vertices, dtype=np.float64)
    # (1) merge coincident folded vertices; unique folded segments.
    vlab, pts0 = _cluster(vertices, eps)
    ends = vlab[edges]
    lo_, hi_ = ends.min(axis=1), ends.max(axis=1)
    n0 = len(pts0)
    ukey, _, edge_useg = _unique(lo_ * n0 + hi_)
    useg = _stack([ukey // n0, ukey % n0])
    if (useg[:, 0] == useg[:, 1]).any():
        raise ValueError("an edge folds onto a single point (eps too large?)")
    a, b = pts0[useg[:, 0]], pts0[useg[:, 1]]
    n_u = len(useg)
    length = np.hypot(*(b - a).T)

    # (2) split points: endpoints on other segments' interiors, proper crossings.
    i, j = _candidate_pairs(a, b, eps)
    split_seg: list[np.ndarray] = []
    split_t: list[np.ndarray] = []
    split_pt: list[np.ndarray] = []  # point ids (into pts0) or -1 - k for new point k
    new_pts: list[np.ndarray] = []
    if len(i):
        # endpoint col of segment src on the interior of dst, for (src, dst, col) in
        # ((i, j, 0), (i, j, 1), (j, i, 0), (j, i, 1)), all in one pass
        src = np.concatenate([i, i, j, j])
        dst = np.concatenate([j, j, i, i])
        col = np.repeat(np.array([0, 1, 0, 1]), len(i))
        pid_ = useg[src, col]
        p = pts0[pid_]
        d = b[dst] - a[dst]
        ld = length[dst]
        pa_ = p - a[dst]
        t = np.einsum("ij,ij->i", pa_, d) / ld**2
        dist = np.abs(_cross(d, pa_)) / ld
        inner = (dist <= eps) & (t * ld > eps) & ((1 - t) * ld > eps)
        split_seg.append(dst[inner])
        split_t.append(t[inner])
        split_pt.append(pid_[inner])
        r, s = b[i] - a[i], b[j] - a[j]
        denom = _cross(r, s)
        qp = a[j] - a[i]
        li, lj = length[i], length[j]
        # Nearly parallel pairs (the shorter one deviates from the other's direction by
        # less than eps over its length) have no proper crossing: their overlaps and
        # touches are the endpoint cases above, and a computed "crossing" would be noise.
        ok = np.abs(denom) > eps * np.maximum(li, lj)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ok, _cross(qp, s) / denom, -1.0)
            u = np.where(ok, _cross(qp, r) / denom, -1.0)
        cross = ok & (t * li > eps) & ((1 - t) * li > eps) & (u * lj > eps) & ((1 - u) * lj > eps)
        k = np.flatnonzero(cross)
        x = a[i[k]] + t[k, None] * r[k]
        new_ids = -1 - np.arange(len(k))
        new_pts.append(x)
        split_seg += [i[k], j[k]]
        split_t += [t[k], u[k]]
        split_pt += [new_ids, new_ids]
    # merge new crossing points with each other and with existing points
    x_all = np.concatenate(new_pts) if new_pts else np.zeros((0, 2))
    if len(x_all):
        allp = np.concatenate([pts0, x_all])
        lab, pts = _cluster(allp, eps)  # lowest index wins: existing points first
    else:
        lab, pts = np.arange(n0), pts0
    seg_ids = np.concatenate([np.arange(n_u), np.arange(n_u), *split_seg])
    seg_t = np.concatenate([np.zeros(n_u), np.ones(n_u), *split_t])
    raw = np.concatenate([useg[:, 0], useg[:, 1], *split_pt]).astype(np.int64)
    raw = np.where(raw >= 0, raw, n0 + (-1 - raw))
    pid = lab[raw]
    order = np.lexsort((seg_t, seg_ids))
    seg_ids, pid = seg_ids[order], pid[order]
    same = seg_ids[1:] == seg_ids[:-1]
    p, q, parent = pid[:-1][same], pid[1:][same], seg_ids[:-1][same]
    keep = p != q
    p, q, parent = p[keep], q[keep], parent[keep]
    n_p = len(pts)
    skey, _, sub_seg = _unique(np.minimum(p, q) * n_p + np.maximum(p, q))
    segments = _stack([skey // n_p, skey % n_p])
    n_s = len(segments)

    # (3) which CP edges lie on each segment (through the unique folded segments).
    ue_seg, ue_edge = join_on(parent, edge_useg)  # sub-segment rows x CP edges
    inc_key = _unique(sub_seg[ue_seg] * len(edges) + ue_edge)[0]
    inc_segment, inc_edge = inc_key // len(edges), inc_key % len(edges)
    # side of the segment on which each face of the edge lies
    sd = pts[segments[inc_segment, 1]] - pts[segments[inc_segment, 0]]
    ed = vertices[edges[inc_edge, 1]] - vertices[edges[inc_edge, 0]]
    along = np.where(np.einsum("ij,ij->i", sd, ed) >= 0, 1, -1)
    ef = edges_faces[inc_edge]
    o = np.where(ef >= 0, faces_orientation[np.maximum(ef, 0)], 0)
    inc_side = _stack([o[:, 0] * along, -o[:, 1] * along]).astype(np.int8)

    # (4) faces of the planar graph (cells): trace half-edge cycles.
    rot = rotation_system(pts, segments)
    tails = np.empty(2 * n_s, dtype=np.int64)
    heads = np.empty(2 * n_s, dtype=np.int64)
    tails[0::2], heads[0::2] = segments[:, 0], segments[:, 1]
    tails[1::2], heads[1::2] = segments[:, 1], segments[:, 0]
    h = np.arange(2 * n_s)
    deg = rot.offsets[heads + 1] - rot.offsets[heads]
    nxt = rot.order[rot.offsets[heads] + (rot.position[h ^ 1] - 1) % deg]
    lab = _cycle_labels(nxt)
    cyc_ids, _, he_cycle = _unique(lab)
    pa, pb = pts[tails], pts[heads]
    area = 0.5 * np.bincount(he_cycle, weights=_cross(pa, pb), minlength=len(cyc_ids))
    bounded = area > 0
    cell_of_cycle = np.full(len(cyc_ids), -1, dtype=np.int64)
    cell_of_cycle[bounded] = np.arange(int(bounded.sum()))
    he_cell = cell_of_cycle[he_cycle]
    segments_cells = _stack([he_cell[0::2], he_cell[1::2]])
    n_c = int(bounded.sum())
    cells_area = area[bounded]

    # (5) a point strictly inside every cell: from the middle of the cell's longest side,
    # cast a ray inwards (to the left) and stop halfway to the first boundary it meets.
    in_cell = he_cell >= 0
    hc = np.flatnonzero(in_cell)
    hl = np.hypot(*(pb[hc] - pa[hc]).T)
    order = np.lexsort((-hl, he_cell[hc]))
    first = np.ones(len(order), dtype=bool)
    first[1:] = he_cell[hc[order]][1:] != he_cell[hc[order]][:-1]
    h0 = np.empty(n_c, dtype=np.int64)
    h0[he_cell[hc[order[first]]]] = hc[order[first]]
    d0 = pb[h0] - pa[h0]
    m0 = 0.5 * (pa[h0] + pb[h0])
    nrm = _stack([-d0[:, 1], d0[:, 0]]) / np.hypot(*d0.T)[:, None]
    c_of = he_cell[hc]
    m, n = m0[c_of], nrm[c_of]
    sa, sb = pa[hc], pb[hc]
    sdir = sb - sa
    den = _cross(n, sdir)
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = _cross(sa - m, sdir) / den
        uu = _cross(sa - m, n) / den
    hit = (
        (np.abs(den) > 1e-300)
        & (uu >= -1e-12)
        & (uu <= 1 + 1e-12)
        & (tt > 1e-12 * np.hypot(*d0.T)[c_of])
    )
    hit &= hc != h0[c_of]
    dist = np.full(n_c, np.inf)
    np.minimum.at(dist, c_of[hit], tt[hit])
    dist = np.where(np.isfinite(dist), dist, 0.0)
    cells_point = m0 + nrm * (0.5 * dist)[:, None]

    # (6) which faces cover each cell: point in (convex) folded face polygon.
    cells_offsets, cells_faces = _cells_faces(cells_point, vertices, faces_vertices)
    return Arrangement(
        points=pts,
        segments=segments,
        segments_cells=segments_cells,
        cells_offsets=cells_offsets,
        cells_faces=cells_faces,
        cells_point=cells_point,
        cells_area=cells_area,
        inc_segment=inc_segment,
        inc_edge=inc_edge,
        inc_side=inc_side,
        eps=eps,
    )


def _cells_faces(
    points: np.ndarray,
    vertices: np.ndarray,
    faces_vertices: tuple[tuple[int, ...], ...],
) -> tuple[np.ndarray, np.ndarray]:
    """CSR of the faces (folded polygons, convex or not) containing each point.

    Crossing-number test of a ray towards +x, with half-open edges (an edge counts when
    exactly one endpoint lies above the point), so rays through vertices count right;
    the points are strictly inside cells, never on a face's outline.
    """
    n_f = len(faces_vertices)
    fv, fv_next = _padded_faces(faces_vertices)
    k = fv.shape[1]
    poly = vertices[fv]  # (F, K, 2)
    nxt = vertices[fv_next]  # == np.roll(poly, -1, axis=1)
    lo = poly.min(axis=1)
    hi = poly.max(axis=1)
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    chunk = max(1, int(4_000_000 // max(1, n_f * k)))
    for s in range(0, len(points), chunk):
        p = points[s : s + chunk]
        inbox = (
            (p[:, None, 0] > lo[None, :, 0])
            & (p[:, None, 0] < hi[None, :, 0])
            & (p[:, None, 1] > lo[None, :, 1])
            & (p[:, None, 1] < hi[None, :, 1])
        )
        ci, fi = np.nonzero(inbox)
        a, b = poly[fi], nxt[fi]  # (n, K, 2)
        px, py = p[ci, 0][:, None], p[ci, 1][:, None]
        straddle = (a[..., 1] > py) != (b[..., 1] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a[..., 0] + (py - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
        inside = (straddle & (px < x)).sum(axis=1) % 2 == 1
        rows.append(ci[inside] + s)
        cols.append(fi[inside])
    r = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    c = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
    order = np.lexsort((c, r))
    r, c = r[order], c[order]
    offsets = np.zeros(len(points) + 1, dtype=np.int64)
    np.cumsum(np.bincount(r, minlength=len(points)), out=offsets[1:])
    return offsets, c.astype(np.int64)
