"""The overlap arrangement of a flat-folded state: the folded edge images cut into cells.

Fold every face into place and draw all folded edge images (every CP edge: folded, flat
and outline) on one plane. Their arrangement (segments cut at every crossing, overlaps
merged) splits the folded shape into *cells*, regions covered by one fixed set of faces;
:mod:`fold_env.sim.constraints` reads the layer-order variables and constraints off it.

How it is built (:func:`build_arrangement`):

1. **Merge points.** Folded vertices closer than ``eps`` merge (single linkage, the
   lowest index represents its cluster); the CP edges become unique folded segments.
2. **Split segments.** An endpoint within ``eps`` of another segment's interior splits
   it there, and so does a proper crossing of two segments (the crossing points merge
   with each other and with the existing points, existing points first). The pieces are
   the arrangement's segments; each knows the CP edges lying on it and on which side of
   it each edge's two faces lie.
3. **Cells.** The half-edges around every point are sorted by angle; tracing
   next-half-edge cycles gives the planar graph's faces, the ones of positive area being
   the cells. Each cell gets a point strictly inside it (from the middle of its longest
   side, half way to the first side a ray inwards meets) and the CP faces whose folded
   polygon contains that point.

The steps run as three compiled kernels (numba, :mod:`fold_env.sim.kernels`), with
numpy's ``arctan2`` for the angles between steps 2 and 3 (numba's differs from it in the
last bit, and the rotation order must not depend on that). They reproduce bit for bit the
vectorized numpy code they replaced, which is kept as the reference in
``tests/sim/reference_arrangement.py``: at tens of faces that code cost numpy's per-call
overhead (about 150 small array calls), not arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..cp.planarize import candidate_pairs
from .kernels import compiled, helper

__all__ = ["Arrangement", "build_arrangement", "faces_containing", "padded_faces"]


@dataclass(frozen=True)
class Arrangement:
    """Cells and segments of the folded edge images.

    Attributes:
        points: ``(P, 2)`` arrangement vertices.
        segments: ``(S, 2)`` point indices.
        segments_cells: ``(S, 2)`` cell to the left / right of ``points[s0] -> points[s1]``
            (``-1``: outside the folded shape).
        cells_offsets, cells_faces: CSR, the sorted CP faces covering each cell.
        cells_point: ``(C, 2)`` a point strictly inside each cell.
        cells_area: ``(C,)``.
        inc_segment, inc_edge: the (segment, CP edge) incidences, one row per CP edge lying
            on a segment.
        inc_side: ``(I, 2)`` int8, the side of the segment (+1 left, -1 right) on which the
            CP edge's left and right faces lie.
        eps: the merge tolerance used.
    """

    points: np.ndarray
    segments: np.ndarray
    segments_cells: np.ndarray
    cells_offsets: np.ndarray
    cells_faces: np.ndarray
    cells_point: np.ndarray
    cells_area: np.ndarray
    inc_segment: np.ndarray
    inc_edge: np.ndarray
    inc_side: np.ndarray
    eps: float

    @property
    def n_cells(self) -> int:
        return len(self.cells_offsets) - 1

    def cell_faces(self, c: int) -> np.ndarray:
        return self.cells_faces[self.cells_offsets[c] : self.cells_offsets[c + 1]]


@lru_cache(maxsize=64)
def padded_faces(faces_vertices: tuple[tuple[int, ...], ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(F, K)`` vertex cycles padded by repeating the last vertex (the padded sides have
    zero length and never cross), and the same rolled by one (each side's far end).
    Depends on the CP only, so it is computed once per pattern."""
    k = max(len(f) for f in faces_vertices)
    fv = np.array([list(f) + [f[-1]] * (k - len(f)) for f in faces_vertices], dtype=np.int64)
    nxt = np.roll(fv, -1, axis=1)
    for arr in (fv, nxt):
        arr.setflags(write=False)
    return fv, nxt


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
    each cell. ``edges_faces`` is the CP's ``[left, right]`` face of every edge.

    Raises ``ValueError`` when an edge folds onto a single point."""
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    edges = np.ascontiguousarray(edges, dtype=np.int64)
    pts, segments, inc_segment, inc_edge, inc_side, hdx, hdy = _split(
        vertices,
        edges,
        edges_faces,
        faces_orientation,
        eps,
        "an edge folds onto a single point (eps too large?)",
    )
    angle = np.arctan2(hdy, hdx)  # numpy's, as the rotation system always used
    fv, fv_next = padded_faces(faces_vertices)
    segments_cells, cells_offsets, cells_faces, cells_point, cells_area = compiled(_cells)(
        pts, segments, angle, vertices, fv, fv_next
    )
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


def arrangement_size(
    vertices: np.ndarray,
    edges: np.ndarray,
    edges_faces: np.ndarray,
    faces_orientation: np.ndarray,
    *,
    eps: float,
) -> tuple[int, int]:
    """``(points, segments)`` of the arrangement of the segments ``vertices[edges]`` with
    merge radius ``eps`` (steps 1 and 2 of :func:`build_arrangement`, without the cells):
    the feature counts Flat-Folder watches while it shrinks its merge radius.

    Raises ``ValueError`` when an edge collapses onto a single point."""
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    edges = np.ascontiguousarray(edges, dtype=np.int64)
    pts, segments = _split(
        vertices,
        edges,
        edges_faces,
        faces_orientation,
        eps,
        "an edge collapses onto a single point",
    )[:2]
    return len(pts), len(segments)


def _split(
    vertices: np.ndarray,
    edges: np.ndarray,
    edges_faces: np.ndarray,
    faces_orientation: np.ndarray,
    eps: float,
    collapse_message: str,
) -> tuple:
    """Steps 1 and 2 of :func:`build_arrangement`: merge points within ``eps``, split the
    segments at their crossings (``ValueError(collapse_message)`` if an edge collapses)."""
    pts0, useg, edge_useg, a, b, length, bad = compiled(_merge_points)(vertices, edges, eps)
    if bad:
        raise ValueError(collapse_message)
    # the candidate pairs (bounding boxes within eps) in numpy's order: the crossing points
    # that merge keep the coordinates of the first one found
    ci, cj = candidate_pairs(a, b, eps)
    return compiled(_split_segments)(
        pts0,
        useg,
        edge_useg,
        a,
        b,
        length,
        ci,
        cj,
        eps,
        vertices,
        edges,
        np.ascontiguousarray(edges_faces, dtype=np.int64),
        np.ascontiguousarray(faces_orientation, dtype=np.int64),
    )


def faces_containing(
    points: np.ndarray, vertices: np.ndarray, faces_vertices: tuple[tuple[int, ...], ...]
) -> tuple[np.ndarray, np.ndarray]:
    """CSR ``(offsets, faces)`` of the faces (folded polygons ``vertices[faces_vertices]``,
    convex or not) containing each point, sorted per point.

    Crossing-number test of a ray towards +x, with half-open sides (a side counts when
    exactly one endpoint lies above the point), so rays through vertices count right; a
    point on a face's outline may count either way."""
    fv, fv_next = padded_faces(faces_vertices)
    return compiled(_faces_containing)(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(vertices, dtype=np.float64),
        fv,
        fv_next,
    )


# ----------------------------------------------------------------------------- kernels
# Plain loops over points, segments and faces, doing the numpy reference's arithmetic in
# its order (numba without fast-math gives the same bits).


@helper
def _find(root: np.ndarray, i: int) -> int:
    while root[i] != i:
        root[i] = root[root[i]]
        i = root[i]
    return i


@helper
def _cluster(pts: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Single-linkage clusters of points at most ``eps`` apart (squared distances against
    eps², as a k-d tree's pair query compares them): each point's cluster number, clusters
    numbered in the order of their lowest-index member, and those members."""
    n = pts.shape[0]
    root = np.arange(n)
    e2 = eps * eps
    order = np.argsort(pts[:, 0])
    for s in range(n):
        i = order[s]
        for t in range(s + 1, n):
            j = order[t]
            dx = pts[j, 0] - pts[i, 0]
            if dx * dx > e2:
                break  # sorted by x: every later point is farther in x
            dy = pts[j, 1] - pts[i, 1]
            if dx * dx + dy * dy <= e2:
                ri, rj = _find(root, i), _find(root, j)
                if ri < rj:
                    root[rj] = ri
                elif rj < ri:
                    root[ri] = rj
    rank = np.full(n, -1, dtype=np.int64)
    n_rep = 0
    for i in range(n):
        if _find(root, i) == i:
            rank[i] = n_rep
            n_rep += 1
    reps = np.empty(n_rep, dtype=np.int64)
    labels = np.empty(n, dtype=np.int64)
    for i in range(n):
        r = _find(root, i)
        labels[i] = rank[r]
        if r == i:
            reps[rank[i]] = i
    return labels, reps


@helper
def _unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique values of ``keys`` and each key's index among them."""
    n = len(keys)
    order = np.argsort(keys, kind="mergesort")
    uniq = np.empty(n, dtype=np.int64)
    inverse = np.empty(n, dtype=np.int64)
    m = -1
    for s in range(n):
        k = keys[order[s]]
        if m < 0 or k != uniq[m]:
            m += 1
            uniq[m] = k
        inverse[order[s]] = m
    return uniq[: m + 1], inverse


@helper
def _grouped(group: np.ndarray, n_groups: int, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A stable sort by ``group`` (integers below ``n_groups``), then by ``key`` (as a
    lexsort): the order, and where each group starts in it (``n_groups + 1`` offsets).
    Counting sort by group, insertion sort by key within one (groups hold a few items)."""
    n = len(group)
    start = np.zeros(n_groups + 1, dtype=np.int64)
    for e in range(n):
        start[group[e] + 1] += 1
    for s in range(n_groups):
        start[s + 1] += start[s]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for e in range(n):
        order[fill[group[e]]] = e
        fill[group[e]] += 1
    for s in range(n_groups):
        for x in range(start[s] + 1, start[s + 1]):
            cur = order[x]
            y = x - 1
            while y >= start[s] and key[order[y]] > key[cur]:
                order[y + 1] = order[y]
                y -= 1
            order[y + 1] = cur
    return order, start


def _merge_points(vertices: np.ndarray, edges: np.ndarray, eps: float):
    """Step 1: merged points, unique folded segments (point pairs, lower id first), each
    CP edge's segment, the segments' ends and lengths; ``bad`` when an edge folds onto a
    point."""
    vlab, reps = _cluster(vertices, eps)
    n0 = len(reps)
    pts0 = np.empty((n0, 2))
    for r in range(n0):
        pts0[r, 0] = vertices[reps[r], 0]
        pts0[r, 1] = vertices[reps[r], 1]
    m = edges.shape[0]
    keys = np.empty(m, dtype=np.int64)
    bad = False
    for e in range(m):
        p, q = vlab[edges[e, 0]], vlab[edges[e, 1]]
        bad |= p == q
        keys[e] = min(p, q) * n0 + max(p, q)
    ukey, edge_useg = _unique_inverse(keys)
    n_u = len(ukey)
    useg = np.empty((n_u, 2), dtype=np.int64)
    a = np.empty((n_u, 2))
    b = np.empty((n_u, 2))
    length = np.empty(n_u)
    for s in range(n_u):
        useg[s, 0], useg[s, 1] = ukey[s] // n0, ukey[s] % n0
        for c in range(2):
            a[s, c] = pts0[useg[s, 0], c]
            b[s, c] = pts0[useg[s, 1], c]
        length[s] = np.hypot(b[s, 0] - a[s, 0], b[s, 1] - a[s, 1])
    return pts0, useg, edge_useg, a, b, length, bad


def _split_segments(
    pts0: np.ndarray,
    useg: np.ndarray,
    edge_useg: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    length: np.ndarray,
    ci: np.ndarray,
    cj: np.ndarray,
    eps: float,
    vertices: np.ndarray,
    edges: np.ndarray,
    edges_faces: np.ndarray,
    faces_orientation: np.ndarray,
):
    """Step 2: the split points, the arrangement's points and segments, the (segment, CP
    edge) incidences with their sides, and every half-edge's direction (half-edge 2s runs
    along segment s, 2s + 1 against it)."""
    n0, n_u, m = pts0.shape[0], useg.shape[0], len(ci)
    cap = 2 * n_u + 6 * m
    # one entry per point on a unique segment: (segment, parameter, point id; a new
    # crossing point k is n0 + k), in the reference's concatenation order
    seg_ids = np.empty(cap, dtype=np.int64)
    seg_t = np.empty(cap)
    raw = np.empty(cap, dtype=np.int64)
    n = 0
    for end in range(2):
        for s in range(n_u):
            seg_ids[n], seg_t[n], raw[n] = s, float(end), useg[s, end]
            n += 1
    # endpoint col of segment src on the interior of dst, for (src, dst, col) in
    # ((i, j, 0), (i, j, 1), (j, i, 0), (j, i, 1))
    for blk in range(4):
        col = blk % 2
        for k in range(m):
            src, dst = (ci[k], cj[k]) if blk < 2 else (cj[k], ci[k])
            pid = useg[src, col]
            dx, dy = b[dst, 0] - a[dst, 0], b[dst, 1] - a[dst, 1]
            ld = length[dst]
            pax, pay = pts0[pid, 0] - a[dst, 0], pts0[pid, 1] - a[dst, 1]
            t = (pax * dx + pay * dy) / (ld * ld)
            dist = abs(dx * pay - dy * pax) / ld
            if dist <= eps and t * ld > eps and (1 - t) * ld > eps:
                seg_ids[n], seg_t[n], raw[n] = dst, t, pid
                n += 1
    # proper crossings (nearly parallel pairs have none: their overlaps and touches are
    # the endpoint cases above, and a computed crossing would be noise)
    hit = np.empty(m, dtype=np.int64)
    hit_t = np.empty(m)
    hit_u = np.empty(m)
    n_x = 0
    for k in range(m):
        i, j = ci[k], cj[k]
        rx, ry = b[i, 0] - a[i, 0], b[i, 1] - a[i, 1]
        sx, sy = b[j, 0] - a[j, 0], b[j, 1] - a[j, 1]
        denom = rx * sy - ry * sx
        li, lj = length[i], length[j]
        if not abs(denom) > eps * max(li, lj):
            continue
        qx, qy = a[j, 0] - a[i, 0], a[j, 1] - a[i, 1]
        t = (qx * sy - qy * sx) / denom
        u = (qx * ry - qy * rx) / denom
        if t * li > eps and (1 - t) * li > eps and u * lj > eps and (1 - u) * lj > eps:
            hit[n_x], hit_t[n_x], hit_u[n_x] = k, t, u
            n_x += 1
    allp = np.empty((n0 + n_x, 2))
    allp[:n0] = pts0
    for w in range(2):  # the crossings on their first segments, then on their second
        for x in range(n_x):
            k = hit[x]
            if w == 0:
                i = ci[k]
                allp[n0 + x, 0] = a[i, 0] + hit_t[x] * (b[i, 0] - a[i, 0])
                allp[n0 + x, 1] = a[i, 1] + hit_t[x] * (b[i, 1] - a[i, 1])
                seg_ids[n], seg_t[n] = i, hit_t[x]
            else:
                seg_ids[n], seg_t[n] = cj[k], hit_u[x]
            raw[n] = n0 + x
            n += 1
    if n_x:
        lab, reps = _cluster(allp, eps)  # lowest index wins: existing points first
        pts = np.empty((len(reps), 2))
        for r in range(len(reps)):
            pts[r, 0], pts[r, 1] = allp[reps[r], 0], allp[reps[r], 1]
    else:
        lab = np.arange(n0)
        pts = pts0.copy()
    n_p = pts.shape[0]

    # the entries by segment, then parameter (stable, as a lexsort)
    order, _ = _grouped(seg_ids[:n], n_u, seg_t[:n])
    # consecutive points on a unique segment bound a piece of it
    sub_key = np.empty(n, dtype=np.int64)
    parent = np.empty(n, dtype=np.int64)
    n_sub = 0
    for x in range(n - 1):
        e, f = order[x], order[x + 1]
        if seg_ids[e] != seg_ids[f]:
            continue
        p, q = lab[raw[e]], lab[raw[f]]
        if p != q:
            sub_key[n_sub] = min(p, q) * n_p + max(p, q)
            parent[n_sub] = seg_ids[e]
            n_sub += 1
    skey, sub_seg = _unique_inverse(sub_key[:n_sub])
    n_s = len(skey)
    segments = np.empty((n_s, 2), dtype=np.int64)
    for s in range(n_s):
        segments[s, 0], segments[s, 1] = skey[s] // n_p, skey[s] % n_p

    # (segment, CP edge) incidences, through the unique folded segments
    n_e = edges.shape[0]
    e_of, e_start = _grouped(edge_useg, n_u, np.zeros(n_e))
    n_inc = 0
    for r in range(n_sub):
        n_inc += e_start[parent[r] + 1] - e_start[parent[r]]
    inc_keys = np.empty(n_inc, dtype=np.int64)
    w = 0
    for r in range(n_sub):
        for x in range(e_start[parent[r]], e_start[parent[r] + 1]):
            inc_keys[w] = sub_seg[r] * n_e + e_of[x]
            w += 1
    inc_keys = np.unique(inc_keys)
    n_inc = len(inc_keys)
    inc_segment = np.empty(n_inc, dtype=np.int64)
    inc_edge = np.empty(n_inc, dtype=np.int64)
    inc_side = np.empty((n_inc, 2), dtype=np.int8)
    for r in range(n_inc):
        s, e = inc_keys[r] // n_e, inc_keys[r] % n_e
        inc_segment[r], inc_edge[r] = s, e
        p0, p1 = segments[s, 0], segments[s, 1]
        v0, v1 = edges[e, 0], edges[e, 1]
        dot = (pts[p1, 0] - pts[p0, 0]) * (vertices[v1, 0] - vertices[v0, 0]) + (
            pts[p1, 1] - pts[p0, 1]
        ) * (vertices[v1, 1] - vertices[v0, 1])
        along = 1 if dot >= 0 else -1
        f0, f1 = edges_faces[e, 0], edges_faces[e, 1]
        o0 = faces_orientation[f0] if f0 >= 0 else 0
        o1 = faces_orientation[f1] if f1 >= 0 else 0
        inc_side[r, 0], inc_side[r, 1] = o0 * along, -o1 * along

    hdx = np.empty(2 * n_s)
    hdy = np.empty(2 * n_s)
    for s in range(n_s):
        p0, p1 = segments[s, 0], segments[s, 1]
        hdx[2 * s], hdy[2 * s] = pts[p1, 0] - pts[p0, 0], pts[p1, 1] - pts[p0, 1]
        hdx[2 * s + 1], hdy[2 * s + 1] = pts[p0, 0] - pts[p1, 0], pts[p0, 1] - pts[p1, 1]
    return pts, segments, inc_segment, inc_edge, inc_side, hdx, hdy


def _cells(
    pts: np.ndarray,
    segments: np.ndarray,
    angle: np.ndarray,
    vertices: np.ndarray,
    fv: np.ndarray,
    fv_next: np.ndarray,
):
    """Step 3: cells from the half-edge cycles, a point inside each, the faces over it."""
    n_p, n_s = pts.shape[0], segments.shape[0]
    n_h = 2 * n_s
    tails = np.empty(n_h, dtype=np.int64)
    heads = np.empty(n_h, dtype=np.int64)
    for s in range(n_s):
        tails[2 * s], heads[2 * s] = segments[s, 0], segments[s, 1]
        tails[2 * s + 1], heads[2 * s + 1] = segments[s, 1], segments[s, 0]
    # rotation system: each point's outgoing half-edges by angle (stable, as a lexsort)
    order, offsets = _grouped(tails, n_p, angle)
    position = np.empty(n_h, dtype=np.int64)
    for x in range(n_h):
        position[order[x]] = x - offsets[tails[order[x]]]
    # the next half-edge of every face cycle: at the head, the one clockwise-before the twin
    nxt = np.empty(n_h, dtype=np.int64)
    for h in range(n_h):
        v = heads[h]
        deg = offsets[v + 1] - offsets[v]
        k = position[h ^ 1] - 1
        if k < 0:
            k += deg
        nxt[h] = order[offsets[v] + k]
    # cycles numbered by their lowest half-edge; signed areas summed in half-edge order
    cycle = np.full(n_h, -1, dtype=np.int64)
    n_cyc = 0
    for h in range(n_h):
        if cycle[h] < 0:
            g = h
            while cycle[g] < 0:
                cycle[g] = n_cyc
                g = nxt[g]
            n_cyc += 1
    area = np.zeros(n_cyc)
    for h in range(n_h):
        pa, pb = tails[h], heads[h]
        area[cycle[h]] += pts[pa, 0] * pts[pb, 1] - pts[pa, 1] * pts[pb, 0]
    cell_of = np.full(n_cyc, -1, dtype=np.int64)
    n_c = 0
    for c in range(n_cyc):
        area[c] = 0.5 * area[c]
        if area[c] > 0:
            cell_of[c] = n_c
            n_c += 1
    cells_area = np.empty(n_c)
    for c in range(n_cyc):
        if cell_of[c] >= 0:
            cells_area[cell_of[c]] = area[c]
    he_cell = np.empty(n_h, dtype=np.int64)
    for h in range(n_h):
        he_cell[h] = cell_of[cycle[h]]
    segments_cells = np.empty((n_s, 2), dtype=np.int64)
    for s in range(n_s):
        segments_cells[s, 0], segments_cells[s, 1] = he_cell[2 * s], he_cell[2 * s + 1]

    # a point strictly inside every cell: from the middle of the cell's longest side (the
    # first of equally long ones), cast a ray inwards (to the left) and stop halfway to
    # the first side it meets
    h0 = np.full(n_c, -1, dtype=np.int64)
    best = np.zeros(n_c)
    for h in range(n_h):
        c = he_cell[h]
        if c < 0:
            continue
        hl = np.hypot(pts[heads[h], 0] - pts[tails[h], 0], pts[heads[h], 1] - pts[tails[h], 1])
        if h0[c] < 0 or hl > best[c]:
            h0[c], best[c] = h, hl
    m0 = np.empty((n_c, 2))
    nrm = np.empty((n_c, 2))
    d0n = np.empty(n_c)
    for c in range(n_c):
        pa, pb = tails[h0[c]], heads[h0[c]]
        dx, dy = pts[pb, 0] - pts[pa, 0], pts[pb, 1] - pts[pa, 1]
        m0[c, 0], m0[c, 1] = 0.5 * (pts[pa, 0] + pts[pb, 0]), 0.5 * (pts[pa, 1] + pts[pb, 1])
        d0n[c] = np.hypot(dx, dy)
        nrm[c, 0], nrm[c, 1] = -dy / d0n[c], dx / d0n[c]
    dist = np.full(n_c, np.inf)
    for h in range(n_h):
        c = he_cell[h]
        if c < 0 or h == h0[c]:
            continue
        sax, say = pts[tails[h], 0], pts[tails[h], 1]
        sdx, sdy = pts[heads[h], 0] - sax, pts[heads[h], 1] - say
        nx, ny = nrm[c, 0], nrm[c, 1]
        den = nx * sdy - ny * sdx
        if not abs(den) > 1e-300:
            continue
        wx, wy = sax - m0[c, 0], say - m0[c, 1]
        tt = (wx * sdy - wy * sdx) / den
        uu = (wx * ny - wy * nx) / den
        if uu >= -1e-12 and uu <= 1 + 1e-12 and tt > 1e-12 * d0n[c]:
            dist[c] = min(dist[c], tt)
    cells_point = np.empty((n_c, 2))
    for c in range(n_c):
        dc = dist[c] if np.isfinite(dist[c]) else 0.0
        cells_point[c, 0] = m0[c, 0] + nrm[c, 0] * (0.5 * dc)
        cells_point[c, 1] = m0[c, 1] + nrm[c, 1] * (0.5 * dc)
    cells_offsets, cells_faces = _faces_containing(cells_point, vertices, fv, fv_next)
    return segments_cells, cells_offsets, cells_faces, cells_point, cells_area


@helper
def _faces_containing(
    points: np.ndarray, vertices: np.ndarray, fv: np.ndarray, fv_next: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n_pt, n_f, k_max = points.shape[0], fv.shape[0], fv.shape[1]
    lo = np.empty((n_f, 2))
    hi = np.empty((n_f, 2))
    for f in range(n_f):
        for c in range(2):
            lo[f, c] = hi[f, c] = vertices[fv[f, 0], c]
            for k in range(1, k_max):
                x = vertices[fv[f, k], c]
                lo[f, c] = min(lo[f, c], x)
                hi[f, c] = max(hi[f, c], x)
    offsets = np.zeros(n_pt + 1, dtype=np.int64)
    out = np.empty(16, dtype=np.int64)
    n = 0
    for i in range(n_pt):
        px, py = points[i, 0], points[i, 1]
        for f in range(n_f):
            if not (lo[f, 0] < px < hi[f, 0] and lo[f, 1] < py < hi[f, 1]):
                continue
            inside = False
            for k in range(k_max):
                ax, ay = vertices[fv[f, k], 0], vertices[fv[f, k], 1]
                bx, by = vertices[fv_next[f, k], 0], vertices[fv_next[f, k], 1]
                if (ay > py) != (by > py):
                    x = ax + (py - ay) * (bx - ax) / (by - ay)
                    if px < x:
                        inside = not inside
            if inside:
                if n == len(out):
                    grown = np.empty(2 * n, dtype=np.int64)
                    grown[:n] = out
                    out = grown
                out[n] = f
                n += 1
        offsets[i + 1] = n
    return offsets, out[:n].copy()
