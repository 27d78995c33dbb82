"""Planarization of line soup into a planar straight-line graph.

Real files (ORIPA, SVG exports, hand-written FOLD) are *line soup*: segments that cross
without a vertex, overlap collinearly, end a hair short of another line, or repeat.
:func:`planarize` turns them into a planar graph with Flat-Folder's tolerance rule:

* ε = (shortest input segment) / 300, unless given;
* every segment is split at every intersection with another segment;
* an endpoint within ε of another segment's interior is snapped onto it (the segment is
  split there);
* points closer than ε are merged (single linkage); a cluster is represented by a point
  that lies on a segment (a crossing or a snap target) if it has one, else by its first
  endpoint in input order, so the result is deterministic and snapping moves the loose
  end onto the line, never the line;
* collinear overlaps become shared sub-edges; when several input segments give the same
  sub-edge the assignment with the highest priority wins (B > M = V > F > U > C > J; on
  an M/V tie the first segment wins and the conflict is counted).

The result keeps the segments' assignments and fold angles. All pair work runs on
candidate pairs from a shapely STRtree (bounding-box overlap), vectorized in numpy.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .components import component_labels, near_pairs
from .errors import GeometryError, SizeLimitError
from .limits import DEFAULT_LIMITS, Limits

__all__ = ["PlanarizeReport", "candidate_pairs", "find_defects", "planarize"]

_PRIORITY = {"B": 6, "M": 5, "V": 5, "F": 3, "U": 2, "C": 1, "J": 0}


@dataclass(frozen=True)
class PlanarizeReport:
    """What planarization changed (for ``learn2fold info`` and tests)."""

    eps: float
    n_input: int
    n_dropped_degenerate: int
    n_intersections: int
    n_merged_points: int
    n_duplicate_edges: int
    n_assignment_conflicts: int


@lru_cache(maxsize=64)
def _triu_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """All index pairs i < j of n items (cached: the simulator asks for the same n often)."""
    i, j = np.triu_indices(n, k=1)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def candidate_pairs(
    a: np.ndarray, b: np.ndarray, pad: float, *, max_pairs: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``i < j`` of segments whose bounding boxes (grown by pad) overlap.

    ``max_pairs``: refuse (:class:`SizeLimitError`) more pairs than this, before they
    are all found: a seeded sample of the segments estimates the count first, then the
    pairs are gathered in chunks (the same pairs in the same order as one query)."""
    n = len(a)
    if n < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo = np.minimum(a, b) - pad
    hi = np.maximum(a, b) + pad
    if n <= 256:
        i, j = _triu_pairs(n)
    else:
        import shapely

        boxes = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
        tree = shapely.STRtree(boxes)
        if max_pairs is None:
            i, j = tree.query(boxes, predicate="intersects")
            keep = i < j
            i, j = i[keep], j[keep]
        else:
            i, j = _bounded_query(tree, boxes, max_pairs)
    overlap = (
        (lo[i, 0] <= hi[j, 0])
        & (lo[j, 0] <= hi[i, 0])
        & (lo[i, 1] <= hi[j, 1])
        & (lo[j, 1] <= hi[i, 1])
    )
    return i[overlap].astype(np.int64), j[overlap].astype(np.int64)


def _too_many(count: float, max_pairs: int, how: str) -> SizeLimitError:
    return SizeLimitError(
        f"{how} {count:.3g} pairs of segments with overlapping bounding boxes exceed the "
        f"limit of {max_pairs} (Limits.max_candidate_pairs): too many crossing lines"
    )


def _bounded_query(tree: Any, boxes: np.ndarray, max_pairs: int) -> tuple[np.ndarray, np.ndarray]:
    # Without a predicate the tree answers by envelopes, which for boxes is the overlap
    # test itself (touching included, as "intersects"), in the same order, and fast.
    n = len(boxes)
    sample = np.random.default_rng(0).choice(n, size=min(n, 256), replace=False)
    hits = len(tree.query(boxes[sample])[0]) - len(sample)
    estimate = hits / len(sample) * n / 2  # ordered pairs without the box itself, halved
    if estimate > 4 * max_pairs:
        raise _too_many(estimate, max_pairs, "about")
    parts_i, parts_j, total = [], [], 0
    step = 2048
    for s in range(0, n, step):
        qi, qj = tree.query(boxes[s : s + step])
        qi = qi + s
        keep = qi < qj
        qi, qj = qi[keep], qj[keep]
        total += len(qi)
        if total > max_pairs:
            raise _too_many(total, max_pairs, "more than")
        parts_i.append(qi)
        parts_j.append(qj)
    return np.concatenate(parts_i), np.concatenate(parts_j)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points p to segments a-b and the projection parameter t in [0, 1]."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.einsum("ij,ij->i", p - a, d) / np.where(dd > 0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    proj = a + t[:, None] * d
    return np.hypot(*(p - proj).T), t


def _split_params(
    a: np.ndarray, b: np.ndarray, eps: float, limits: Limits
) -> tuple[list[list[float]], int]:
    """Per segment, the parameters t in (0, 1) where it must be split."""
    n = len(a)
    params: list[list[float]] = [[] for _ in range(n)]
    max_intersections = limits.max_intersections
    i, j = candidate_pairs(a, b, eps, max_pairs=limits.max_candidate_pairs)
    n_int = 0
    if len(i) == 0:
        return params, 0
    lengths = np.hypot(*(b - a).T)
    # (1) endpoints of one segment lying on (within eps of) the other's interior.
    for src, dst in ((i, j), (j, i)):
        for end in (a, b):
            p = end[src]
            dist, t = _point_segment(p, a[dst], b[dst])
            # Snap unless the point is close enough to an endpoint of dst to merge with it.
            far_a = np.hypot(*(p - a[dst]).T) > eps
            far_b = np.hypot(*(p - b[dst]).T) > eps
            inner = (dist <= eps) & (t > 0) & (t < 1) & far_a & far_b
            for k in np.flatnonzero(inner):
                params[dst[k]].append(float(t[k]))
    # (2) proper crossings.
    p, r = a[i], b[i] - a[i]
    q, s = a[j], b[j] - a[j]
    denom = _cross(r, s)
    # Parallel test relative to the lengths: collinear segments with rounding noise have
    # |r x s| ~ 1e-12 |r||s|, and their "crossing" parameter would be garbage.
    ok = np.abs(denom) > 1e-9 * np.hypot(*r.T) * np.hypot(*s.T)
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross(qp, s) / denom
        u = _cross(qp, r) / denom
    li, lj = lengths[i], lengths[j]
    inside = ok & (t * li > eps) & ((1 - t) * li > eps) & (u * lj > eps) & ((1 - u) * lj > eps)
    hits = np.flatnonzero(inside)
    if len(hits) > max_intersections:
        raise SizeLimitError(
            f"{len(hits)} crossings exceed the limit of {max_intersections} (Limits.max_intersections)"
        )
    for k in hits:
        params[i[k]].append(float(t[k]))
        params[j[k]].append(float(u[k]))
        n_int += 1
    return params, n_int


def _merge_points(
    points: np.ndarray, eps: float, rank: np.ndarray, max_pairs: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Single-linkage clusters of points closer than eps.

    Returns ``(labels, representatives)``; each cluster is represented by its member of
    smallest ``rank`` (so a point that lies on a segment wins over a loose endpoint).
    """
    n = len(points)
    pairs = near_pairs(points, eps, max_pairs=max_pairs)
    if len(pairs) == 0:
        order = np.argsort(rank, kind="stable")
        labels = np.empty(n, dtype=np.int64)
        labels[order] = np.arange(n)
        return labels, points[order]
    root = component_labels(n, pairs[:, 0], pairs[:, 1])
    best = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(best, root, rank)
    # rank is a permutation, so the cluster's representative is the point of rank best[root].
    point_of_rank = np.empty(n, dtype=np.int64)
    point_of_rank[rank] = np.arange(n)
    first = point_of_rank[best[root]]
    uniq, labels = np.unique(first, return_inverse=True)
    return labels, points[uniq]


def planarize(
    segments: np.ndarray,
    assignments: list[str] | np.ndarray,
    fold_angles: np.ndarray | None = None,
    *,
    eps: float | None = None,
    limits: Limits = DEFAULT_LIMITS,
    _round: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, PlanarizeReport]:
    """Planarize line soup.

    Merging points can make two edges cross again (a moved endpoint swings its edges);
    the result is then planarized again with the same ε, up to a few rounds.

    Args:
        segments: ``(N, 2, 2)`` endpoints.
        assignments: ``N`` FOLD assignments.
        fold_angles: ``N`` fold angles in degrees (default from the assignment).
        eps: merge radius; default Flat-Folder's shortest-segment / 300.

    Returns:
        ``(vertices_coords, edges_vertices, edges_assignment, edges_foldAngle, report)``.
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    n_in = len(seg)
    if n_in > limits.max_edges:
        raise SizeLimitError(f"{n_in} segments exceed the limit of {limits.max_edges}")
    if not np.isfinite(seg).all():
        bad = int(np.flatnonzero(~np.isfinite(seg).reshape(n_in, -1).all(axis=1))[0])
        raise GeometryError("segment has NaN or infinite coordinates", element=("edge", bad))
    assign = np.asarray(assignments, dtype="<U1")
    if fold_angles is None:
        angles = np.where(assign == "V", 180.0, np.where(assign == "M", -180.0, 0.0))
    else:
        angles = np.asarray(fold_angles, dtype=np.float64)
    a, b = seg[:, 0], seg[:, 1]
    lengths = np.hypot(*(b - a).T)
    scale = float(np.hypot(*np.ptp(seg.reshape(-1, 2), axis=0))) if n_in else 1.0
    keep = lengths > 1e-12 * max(scale, 1e-300)
    n_drop = int(n_in - keep.sum())
    a, b, assign, angles, lengths = a[keep], b[keep], assign[keep], angles[keep], lengths[keep]
    if len(a) == 0:
        empty = np.zeros((0, 2))
        rep = PlanarizeReport(0.0, n_in, n_drop, 0, 0, 0, 0)
        return empty, np.zeros((0, 2), np.int64), np.zeros(0, "<U1"), np.zeros(0), rep
    if eps is None:
        eps = float(lengths.min()) / 300.0

    params, n_int = _split_params(a, b, eps, limits)
    # Points: all endpoints first (segment order), then split points.
    pts = [a, b]
    seg_pts: list[list[tuple[float, int]]] = []
    n = len(a)
    extra = []
    base = 2 * n
    for s in range(n):
        lst = [(0.0, s), (1.0, n + s)]
        for t in sorted(set(params[s])):
            lst.append((t, base + len(extra)))
            extra.append(a[s] + t * (b[s] - a[s]))
        lst.sort()
        seg_pts.append(lst)
    if extra:
        pts.append(np.asarray(extra))
    points = np.concatenate(pts)
    # Points on a segment's interior (crossings, snap targets) represent their cluster
    # before loose endpoints, so "snap onto a segment" moves the endpoint, not the line.
    n_extra = len(points) - base
    rank = np.concatenate([np.arange(base) + n_extra, np.arange(n_extra)])
    labels, reps = _merge_points(points, eps, rank, limits.max_candidate_pairs)

    best: dict[tuple[int, int], tuple[int, int]] = {}  # key -> (edge slot, segment)
    out_edges: list[tuple[int, int]] = []
    out_assign: list[str] = []
    out_angle: list[float] = []
    n_dup = 0
    n_conflict = 0
    for s in range(n):
        chain = [int(labels[p]) for _, p in seg_pts[s]]
        for u, v in itertools.pairwise(chain):
            if u == v:
                continue
            key = (u, v) if u < v else (v, u)
            if key in best:
                n_dup += 1
                slot, _ = best[key]
                pa, na = out_assign[slot], str(assign[s])
                if _PRIORITY[na] > _PRIORITY[pa]:
                    out_assign[slot], out_angle[slot] = na, float(angles[s])
                    best[key] = (slot, s)
                elif _PRIORITY[na] == _PRIORITY[pa] and na != pa:
                    n_conflict += 1
                continue
            best[key] = (len(out_edges), s)
            out_edges.append((u, v))
            out_assign.append(str(assign[s]))
            out_angle.append(float(angles[s]))
    # Drop vertices no edge uses and renumber.
    edges = np.asarray(out_edges, dtype=np.int64).reshape(-1, 2)
    used = np.unique(edges)
    remap = np.full(len(reps), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    report = PlanarizeReport(
        eps=eps,
        n_input=n_in,
        n_dropped_degenerate=n_drop,
        n_intersections=n_int,
        n_merged_points=int(len(points) - len(reps)),
        n_duplicate_edges=n_dup,
        n_assignment_conflicts=n_conflict,
    )
    result = (
        reps[used],
        remap[edges],
        np.asarray(out_assign, dtype="<U1"),
        np.asarray(out_angle, dtype=np.float64),
        report,
    )
    if _round < 4 and find_defects(result[0], result[1], max_pairs=limits.max_candidate_pairs):
        again = planarize(
            result[0][result[1]], result[2], result[3], eps=eps, limits=limits, _round=_round + 1
        )
        merged = PlanarizeReport(
            eps=eps,
            n_input=n_in,
            n_dropped_degenerate=n_drop + again[4].n_dropped_degenerate,
            n_intersections=n_int + again[4].n_intersections,
            n_merged_points=report.n_merged_points + again[4].n_merged_points,
            n_duplicate_edges=n_dup + again[4].n_duplicate_edges,
            n_assignment_conflicts=n_conflict + again[4].n_assignment_conflicts,
        )
        return (*again[:4], merged)
    return result


def find_defects(
    coords: np.ndarray, edges: np.ndarray, eps: float | None = None, *, max_pairs: int | None = None
) -> list[tuple[str, int, int]]:
    """Why a graph is not a planar embedding: ``(kind, i, j)`` triples.

    Kinds: ``"cross"`` (edges i and j cross), ``"touch"`` (an endpoint of edge i lies on
    the interior of edge j), ``"near"`` (vertices i and j closer than eps). The default
    eps is a tiny relative tolerance: this is a check of exact data, not a cleanup.
    """
    coords = np.asarray(coords, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.int64)
    if len(edges) == 0:
        return []
    scale = float(np.hypot(*np.ptp(coords, axis=0))) or 1.0
    if eps is None:
        eps = 1e-9 * scale
    a, b = coords[edges[:, 0]], coords[edges[:, 1]]
    i, j = candidate_pairs(a, b, eps, max_pairs=max_pairs)
    defects: list[tuple[str, int, int]] = []
    if len(i):
        shared = (
            (edges[i, 0] == edges[j, 0])
            | (edges[i, 0] == edges[j, 1])
            | (edges[i, 1] == edges[j, 0])
            | (edges[i, 1] == edges[j, 1])
        )
        lengths = np.hypot(*(b - a).T)
        for src, dst in ((i, j), (j, i)):
            for end_col, end in ((0, a), (1, b)):
                dist, t = _point_segment(end[src], a[dst], b[dst])
                own = (edges[src, end_col] == edges[dst, 0]) | (
                    edges[src, end_col] == edges[dst, 1]
                )
                inner = (
                    ~own & (dist <= eps) & (t * lengths[dst] > eps) & ((1 - t) * lengths[dst] > eps)
                )
                defects += [("touch", int(src[k]), int(dst[k])) for k in np.flatnonzero(inner)]
        p, r = a[i], b[i] - a[i]
        q, s = a[j], b[j] - a[j]
        denom = _cross(r, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _cross(q - p, s) / denom
            u = _cross(q - p, r) / denom
        li, lj = lengths[i], lengths[j]
        crossing = (
            ~shared
            & (np.abs(denom) > 1e-9 * np.hypot(*r.T) * np.hypot(*s.T))
            & (t * li > eps)
            & ((1 - t) * li > eps)
            & (u * lj > eps)
            & ((1 - u) * lj > eps)
        )
        defects += [("cross", int(i[k]), int(j[k])) for k in np.flatnonzero(crossing)]
    for x, y in near_pairs(coords, eps, max_pairs=max_pairs).tolist():
        defects.append(("near", int(x), int(y)))
    return defects
