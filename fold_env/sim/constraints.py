"""Layer-order constraints of a flat-folded crease pattern, read off its folded geometry.

**Variables.** A *variable* is an unordered pair of faces ``(i, j)``, ``i < j``, whose
folded images overlap in a region of positive area; its value is ``+1`` when ``i`` lies
above ``j`` (towards +z of the folded frame) and ``-1`` when it lies below. A *literal*
is an ordered pair ``(x, y)`` read as "x above y"; it is the variable of ``{x, y}`` times
``+1`` if ``x < y`` and ``-1`` otherwise.

**The overlap arrangement.** Fold every face into place and draw all folded edge images
(every CP edge: folded, flat and outline) on one plane. Their arrangement (segments cut
at every crossing, overlaps merged) splits the folded shape into *cells*, regions covered
by one fixed set of faces. Two faces overlap iff they cover a common cell. Each
arrangement segment knows the CP edges lying on it and, for each such edge, on which side
of the segment its two faces lie: a folded crease ("taco") has both faces on one side, a
flat crease ("tortilla" join) one on each side. The faces covering the cells on both
sides of a segment, without an edge on it, span it. Points closer than ``eps`` are
merged and a point within ``eps`` of a segment's interior splits it; everything is
vectorized in numpy (no Python loop over pairs of anything).

**The families** (Jason Ku's Flat-Folder formulation, reproduced count for count on its
published examples; each is stated by the configuration that produces it and the
stacking rule it imposes):

``taco_taco`` (faces A, B, C, D; literals AB, CD, AC, AD, BC, BD)
    Two folded creases A|B and C|D whose folded images overlap along a segment, all four
    faces on the same side of it (two "tacos" that open the same way). Each crease is a
    U-turn of the paper at that segment, so in the stack the intervals [A, B] and [C, D]
    must be nested or disjoint, never interleaved (A < C < B < D would make the two
    U-turns cross). 16 of the 64 patterns are valid (those of the 16 total orders).

``taco_tortilla`` (faces A, B, C; literals AB, AC, BC)
    A folded crease A|B whose image runs through the interior of a third face C (a
    "tortilla" lying flat across the fold line), or along a flat crease of C on the
    taco's side. C cannot lie between A and B: the U-turn would pierce it. 4 of 8 valid.

``tortilla_tortilla`` (faces A, B, C, D; literals AC, BD)
    Two flat (unfolded) creases A|B and C|D whose images overlap, A and C on one side of
    the segment, B and D on the other, or (with C = D) a face C spanning the flat crease
    A|B. Across a flat crease the paper continues in the same layer, so the order of A
    against C must equal the order of B against D. 2 of 4 valid.

``transitivity`` (faces A, B, C; literals AB, BC, AC)
    Three faces that share a common cell of the overlap arrangement: their order there is
    a total order, so no cycle A > B > C > A. 6 of 8 valid.

Besides these, every M/V crease between faces A and B fixes its pair (a *unit*
constraint): with A showing its front (+z) a valley puts B above A and a mountain below;
with A flipped the opposite. U creases have no unit constraint (the solver picks the
sense); F creases are flat.

Each family is compiled into a lookup table over *partial* assignments, indexed by a
base-3 code of its literals (digit 0 unknown, 1 "above", 2 "below"): whether the partial
assignment has no valid completion (conflict), whether every completion is valid (the
constraint is dead, i.e. satisfied whatever happens), and which unknown literals are
forced. Propagation and checking are table look-ups over numpy arrays.

**Reduced transitivity.** As in Flat-Folder, a transitivity triple is dropped when the
taco constraints already keep it acyclic (all three faces in one taco-taco or
taco-tortilla, or two of them linked by taco-tortillas as "on the same side" of the
third); :attr:`LayerProblem.n_transitivity_all` keeps the full count.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from functools import cache, cached_property, lru_cache
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ..cp.embedding import rotation_system
from ..cp.pattern import CreasePattern
from ..cp.planarize import candidate_pairs as _candidate_pairs
from .flat import FlatGeometry

__all__ = [
    "FOLDED",
    "KINDS",
    "LITERALS",
    "MAX_LITERALS",
    "TACO_TACO",
    "TACO_TORTILLA",
    "TORTILLA_TORTILLA",
    "TRANSITIVITY",
    "Arrangement",
    "Constraint",
    "ConstraintTables",
    "LayerProblem",
    "Violation",
    "build_arrangement",
    "build_layer_problem",
    "constraint_tables",
    "csr_gather",
    "csr_index",
    "join_on",
    "valid_patterns",
]

TACO_TACO, TACO_TORTILLA, TORTILLA_TORTILLA, TRANSITIVITY = 0, 1, 2, 3
#: Family names, indexed by the kind codes above.
KINDS = ("taco_taco", "taco_tortilla", "tortilla_tortilla", "transitivity")
#: Per family, the literals as (x, y) positions into the constraint's face tuple.
LITERALS: tuple[tuple[tuple[int, int], ...], ...] = (
    ((0, 1), (2, 3), (0, 2), (0, 3), (1, 2), (1, 3)),
    ((0, 1), (0, 2), (1, 2)),
    ((0, 2), (1, 3)),
    ((0, 1), (1, 2), (0, 2)),
)
#: Number of faces named by a constraint of each family.
N_FACES = (4, 3, 4, 3)
MAX_LITERALS = 6


@dataclass(frozen=True)
class Constraint:
    """One constraint, for people: its family, faces and the CP edges that produced it.

    ``faces`` follow the family's convention (see the module docstring): taco-taco
    ``(A, B, C, D)`` with creases A|B and C|D; taco-tortilla ``(A, B, C)`` with crease A|B
    and tortilla C; tortilla-tortilla ``(A, B, C, D)`` with flat creases A|B and C|D
    (C = D for a face spanning A|B); transitivity ``(A, B, C)``. ``edges`` are the CP
    edges of the creases involved (empty for transitivity).
    """

    kind: str
    faces: tuple[int, ...]
    edges: tuple[int, ...]


@dataclass(frozen=True)
class Violation:
    """A constraint that a proposed layer order breaks.

    ``kind`` is a family name or ``"crease"`` (a M/V crease whose faces are stacked the
    wrong way round); ``index`` the constraint's (or unit's) index in the problem.
    """

    kind: str
    faces: tuple[int, ...]
    edges: tuple[int, ...]
    index: int


def _interleaved(r: tuple[int, ...]) -> bool:
    lo, hi = min(r[0], r[1]), max(r[0], r[1])
    return (lo < r[2] < hi) != (lo < r[3] < hi)


@cache
def valid_patterns(kind: int) -> tuple[tuple[int, ...], ...]:
    """The valid complete literal patterns (tuples of ±1) of a family, derived from its
    geometric rule by enumerating stack orders of its faces."""
    if kind == TORTILLA_TORTILLA:
        return ((1, 1), (-1, -1))
    lits = LITERALS[kind]
    out = set()
    for rank in itertools.permutations(range(N_FACES[kind])):
        if kind == TACO_TACO and _interleaved(rank):
            continue
        if kind == TACO_TORTILLA and min(rank[0], rank[1]) < rank[2] < max(rank[0], rank[1]):
            continue
        out.add(tuple(1 if rank[x] > rank[y] else -1 for x, y in lits))
    return tuple(sorted(out))


@dataclass(frozen=True)
class ConstraintTables:
    """All families' tables, concatenated: family ``k`` occupies codes
    ``base[k] : base[k] + 3**n_lits[k]``.

    Attributes:
        base: ``(4,)`` offset of each family.
        conflict: ``(N,)`` bool, no valid completion.
        dead: ``(N,)`` bool, every completion valid.
        implied: ``(N, 6)`` int8, the forced value of each unknown literal (0 if free).
        pow3: ``(6,)`` digit weights.
    """

    base: np.ndarray
    conflict: np.ndarray
    dead: np.ndarray
    implied: np.ndarray
    pow3: np.ndarray


def _digit(v: int) -> int:
    return 0 if v == 0 else (1 if v > 0 else 2)


@lru_cache(maxsize=1)
def constraint_tables() -> ConstraintTables:
    """Build (once) the lookup tables of every family."""
    sizes = [3 ** len(LITERALS[k]) for k in range(4)]
    base = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    total = int(sum(sizes))
    conflict = np.zeros(total, dtype=bool)
    dead = np.zeros(total, dtype=bool)
    implied = np.zeros((total, MAX_LITERALS), dtype=np.int8)
    for kind in range(4):
        n = len(LITERALS[kind])
        valid = np.asarray(valid_patterns(kind), dtype=np.int8)  # (m, n)
        codes = np.arange(3**n)
        digits = (codes[:, None] // 3 ** np.arange(n)) % 3  # literal t weighs 3**t
        known = np.where(digits == 2, -1, digits).astype(np.int8)  # (3**n, n)
        # match[c, p]: valid pattern p agrees with every known literal of code c.
        match = ((known[:, None, :] == 0) | (known[:, None, :] == valid[None])).all(axis=2)
        sl = slice(int(base[kind]), int(base[kind]) + 3**n)
        conflict[sl] = ~match.any(axis=1)
        n_free = (known == 0).sum(axis=1)
        # Every completion is valid iff all 2**free completions are among the matches.
        dead[sl] = match.sum(axis=1) == 2**n_free
        can_up = (match[:, :, None] & (valid[None] == 1)).any(axis=1)  # (3**n, n)
        can_down = (match[:, :, None] & (valid[None] == -1)).any(axis=1)
        unknown = known == 0
        imp = np.where(
            unknown & can_up & ~can_down, 1, np.where(unknown & can_down & ~can_up, -1, 0)
        )
        implied[sl, :n] = imp
    pow3 = (3 ** np.arange(MAX_LITERALS)).astype(np.int64)
    for arr in (base, conflict, dead, implied, pow3):
        arr.setflags(write=False)
    return ConstraintTables(base=base, conflict=conflict, dead=dead, implied=implied, pow3=pow3)


# ----------------------------------------------------------------------------- arrangement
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


def csr_gather(
    offsets: np.ndarray, data: np.ndarray, rows: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate ``data[offsets[r]:offsets[r+1]]`` for every r in rows.

    Returns ``(values, owner)`` where ``owner[k]`` is the position in ``rows`` of value k.
    """
    rows = np.asarray(rows, dtype=np.int64)
    starts = offsets[rows]
    lens = offsets[rows + 1] - starts
    total = int(lens.sum())
    if total == 0:
        return data[:0], np.zeros(0, dtype=np.int64)
    owner = np.repeat(np.arange(len(rows)), lens)
    first = np.cumsum(lens) - lens
    idx = starts[owner] + (np.arange(total) - first[owner])
    return data[idx], owner


def csr_index(offsets: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``offsets[r]:offsets[r+1]`` for every r in rows, concatenated, and the
    position in ``rows`` each one came from."""
    rows = np.asarray(rows, dtype=np.int64)
    starts = offsets[rows]
    lens = offsets[rows + 1] - starts
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    owner = np.repeat(np.arange(len(rows)), lens)
    first = np.cumsum(lens) - lens
    return starts[owner] + (np.arange(total) - first[owner]), owner


def join_on(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All index pairs ``(i, j)`` with ``a[i] == b[j]`` (an equi-join of two key arrays)."""
    order = np.argsort(b, kind="stable")
    sb = b[order]
    lo = np.searchsorted(sb, a, side="left")
    hi = np.searchsorted(sb, a, side="right")
    lens = hi - lo
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    i = np.repeat(np.arange(len(a)), lens)
    first = np.cumsum(lens) - lens
    j = order[lo[i] + (np.arange(total) - first[i])]
    return i, j


def _unique(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.unique(a, return_index=True, return_inverse=True)`` of a 1-D integer array,
    without its fixed overhead (which dominates on the small arrays of one fold): the
    sorted unique values, the index of each one's first occurrence and the inverse."""
    a = np.asarray(a)
    n = len(a)
    order = np.argsort(a, kind="stable")
    srt = a[order]
    flag = np.empty(n, dtype=bool)
    if n:
        flag[0] = True
        np.not_equal(srt[1:], srt[:-1], out=flag[1:])
    inverse = np.empty(n, dtype=np.intp)
    inverse[order] = np.cumsum(flag) - 1
    return srt[flag], order[flag], inverse


def _stack(cols: list[np.ndarray]) -> np.ndarray:
    """``np.stack(cols, axis=1)`` of equal-length 1-D arrays, with less overhead."""
    out = np.empty((len(cols[0]), len(cols)), dtype=np.result_type(*cols))
    for t, c in enumerate(cols):
        out[:, t] = c
    return out


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected components of the undirected graph on ``n`` nodes with edges ``a[k]-b[k]``:
    every node is labelled by the smallest node of its component.

    Hook-and-shortcut in numpy (every label points to a smaller or equal node of the same
    component; the loop ends when both ends of every edge share a label and every label is
    its own label, so each component has one label, necessarily its smallest node). Much
    cheaper than a sparse matrix plus ``csgraph`` on the small graphs seen here.
    """
    lab = np.arange(n)
    if len(a) == 0:
        return lab
    while True:
        la, lb = lab[a], lab[b]
        if np.array_equal(la, lb):
            return lab
        m = np.minimum(la, lb)
        np.minimum.at(lab, la, m)
        np.minimum.at(lab, lb, m)
        while True:
            nxt = lab[lab]
            if np.array_equal(nxt, lab):
                break
            lab = nxt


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


@lru_cache(maxsize=64)
def _padded_faces(faces_vertices: tuple[tuple[int, ...], ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(F, K)`` vertex cycles padded by repeating the last vertex (the padded sides have
    zero length and never cross), and the same rolled by one (each side's far end).
    Depends on the CP only, so it is computed once per pattern."""
    k = max(len(f) for f in faces_vertices)
    fv = np.array([list(f) + [f[-1]] * (k - len(f)) for f in faces_vertices], dtype=np.int64)
    nxt = np.roll(fv, -1, axis=1)
    for arr in (fv, nxt):
        arr.setflags(write=False)
    return fv, nxt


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


# ----------------------------------------------------------------------------- problem
#: Assignments whose creases are folded by 180 degrees.
FOLDED = ("M", "V", "U")


@dataclass(frozen=True, eq=False)
class LayerProblem:
    """Variables and constraints of one flat-folded state.

    Attributes:
        n_faces: number of CP faces.
        faces_orientation: ``(F,)`` ±1.
        pairs: ``(P, 2)`` overlapping face pairs ``i < j``, sorted; variable k is
            ``pairs[k]``.
        kinds: ``(C,)`` family code of every constraint (see ``constraints.KINDS``).
        faces: ``(C, 4)`` the faces of every constraint (``-1`` padded).
        lit_var: ``(C, 6)`` variable of each literal (``P``, a dummy always unknown,
            pads shorter families).
        lit_sign: ``(C, 6)`` int8, +1 where the literal "x above y" is the variable
            itself, -1 where it is its negation.
        source_edges: ``(C, 2)`` the CP edges of the creases that produced the constraint
            (``-1`` where none).
        unit_var, unit_value, unit_edge: the M/V crease constraints: variable, forced
            value, the crease.
        n_transitivity_all: transitivity triples before the reduction (Flat-Folder's
            "transitivity" count; the kept ones are its "reduced_trans").
        arrangement: the overlap arrangement the problem was read from.
        eps: geometric tolerance used.
    """

    n_faces: int
    faces_orientation: np.ndarray
    pairs: np.ndarray
    kinds: np.ndarray
    faces: np.ndarray
    lit_var: np.ndarray
    lit_sign: np.ndarray
    source_edges: np.ndarray
    unit_var: np.ndarray
    unit_value: np.ndarray
    unit_edge: np.ndarray
    arrangement: Arrangement
    eps: float
    n_transitivity_all: int = 0
    timings_ms: dict[str, float] = field(default_factory=dict, compare=False)

    @property
    def n_vars(self) -> int:
        return len(self.pairs)

    @property
    def n_constraints(self) -> int:
        return len(self.kinds)

    def counts(self) -> dict[str, int]:
        """Number of variables, constraints per family and unit constraints."""
        out = {"variables": self.n_vars}
        bc = np.bincount(self.kinds, minlength=4)
        for k, name in enumerate(KINDS):
            out[name] = int(bc[k])
        out["transitivity_all"] = self.n_transitivity_all
        out["units"] = len(self.unit_var)
        return out

    def pair_index(self, f: int, g: int) -> tuple[int, int]:
        """``(variable, sign)`` of the literal "f above g"; variable -1 if they don't overlap."""
        k, sign = self.literals(np.array([f]), np.array([g]))
        return int(k[0]), int(sign[0])

    def literals(self, f: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorized :meth:`pair_index`: variables (-1 where f, g do not overlap) and signs
        (+1 where "f above g" is the variable itself, -1 where it is its negation, 0 if none)."""
        f, g = np.asarray(f, dtype=np.int64), np.asarray(g, dtype=np.int64)
        keys = self._pair_keys
        q = np.minimum(f, g) * self.n_faces + np.maximum(f, g)
        if len(keys) == 0:
            return np.full(len(q), -1, dtype=np.int64), np.zeros(len(q), dtype=np.int8)
        k = np.minimum(np.searchsorted(keys, q), len(keys) - 1)
        found = (keys[k] == q) & (f != g)
        sign = np.where(found, np.where(f < g, 1, -1), 0).astype(np.int8)
        return np.where(found, k, -1), sign

    @cached_property
    def _pair_keys(self) -> np.ndarray:
        return self.pairs[:, 0] * self.n_faces + self.pairs[:, 1]

    def constraint(self, c: int) -> Constraint:
        """Constraint ``c`` as a readable record."""
        kind = int(self.kinds[c])
        n = 4 if kind in (TACO_TACO, TORTILLA_TORTILLA) else 3
        return Constraint(
            kind=KINDS[kind],
            faces=tuple(int(f) for f in self.faces[c, :n]),
            edges=tuple(int(e) for e in self.source_edges[c] if e >= 0),
        )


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
