"""Two graph primitives in plain numpy: connected components and pairs of near points.

They replace ``scipy.sparse.csgraph.connected_components`` and ``scipy.spatial.cKDTree``
on the paths that load and check a crease pattern, because importing those scipy modules
costs more than the whole check of a crane (``docs/design/fast-first-call.md``). Both give
the scipy answers exactly (``tests/cp/test_components.py`` compares them):

* :func:`component_labels` numbers components in the order of their lowest vertex, as
  ``connected_components(..., directed=False)`` does;
* :func:`near_pairs` finds every pair of points whose squared distance is at most eps²
  (the comparison a k-d tree's ``query_pairs`` makes), as sorted ``(i, j)`` rows, i < j.
"""

from __future__ import annotations

import numpy as np

from .errors import SizeLimitError

__all__ = ["component_labels", "near_pairs"]


def component_labels(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Component number of each of ``n`` vertices of the undirected graph with edges
    ``a[k] - b[k]``, components numbered by their lowest vertex (0 holds vertex 0).

    Min-label hooking of tree roots with full pointer jumping: every round, the root of a
    tree adjacent to a tree with a smaller root points to the smallest such root, so the
    number of trees at least halves each round (O(log n) rounds of array operations)."""
    lab = np.arange(n, dtype=np.int64)
    a = np.asarray(a, dtype=np.int64).ravel()
    b = np.asarray(b, dtype=np.int64).ravel()
    if n == 0 or len(a) == 0:
        return lab
    while True:
        la, lb = lab[a], lab[b]
        differ = la != lb
        if not differ.any():
            break
        la, lb = la[differ], lb[differ]
        low = np.minimum(la, lb)
        np.minimum.at(lab, np.maximum(la, lb), low)
        while True:  # pointer jumping until every vertex points at its root
            nxt = lab[lab]
            if np.array_equal(nxt, lab):
                break
            lab = nxt
    # lab[v] is now the lowest vertex of v's component (a root: lab[r] == r); number the
    # roots in order (no np.unique: it imports numpy.ma, slower than a check)
    roots = np.flatnonzero(lab == np.arange(n))
    rank = np.empty(n, dtype=np.int64)
    rank[roots] = np.arange(len(roots))
    return rank[lab]


def near_pairs(points: np.ndarray, eps: float, *, max_pairs: int | None = None) -> np.ndarray:
    """``(K, 2)`` int64 rows ``(i, j)``, i < j, sorted, of the points at most ``eps``
    apart (``dx*dx + dy*dy <= eps*eps``). Grid hashing with cells of side ``eps``: only
    points in the same or neighbouring cells are compared. ``max_pairs``: refuse
    (:class:`~fold_env.cp.errors.SizeLimitError`) more candidate pairs than this before
    comparing any (a file of many coincident points)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = len(pts)
    empty = np.zeros((0, 2), dtype=np.int64)
    if n < 2 or not np.isfinite(eps) or eps < 0:
        return empty
    e2 = eps * eps
    # Sweep along x first: the candidates are the points within eps in x, and for exact
    # data (a tiny radius) they are few; a grid takes over where they are many.
    order = np.argsort(pts[:, 0], kind="stable")
    xs = pts[order, 0]
    end = np.searchsorted(xs, xs + eps, side="right")
    width = end - np.arange(1, n + 1)
    n_cand = int(width.sum())
    if n_cand <= 8 * n:
        if n_cand == 0:
            return empty
        s = np.repeat(np.arange(n), width)
        t = np.arange(n_cand) - np.repeat(np.cumsum(width) - width, width) + s + 1
        i, j = order[s], order[t]
        d = pts[j] - pts[i]
        close = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= e2
        rows = np.column_stack([np.minimum(i, j), np.maximum(i, j)])[close].astype(np.int64)
        return rows[np.lexsort((rows[:, 1], rows[:, 0]))]
    if eps > 0:
        scaled = pts / eps
        lo = np.floor(scaled.min(axis=0))
        span = np.floor(scaled.max(axis=0)) - lo
    if eps == 0 or not np.isfinite(span).all() or (span[0] + 3) * (span[1] + 3) > 2.0**62:
        return _sweep_pairs(pts, e2)
    cell = (np.floor(scaled) - lo).astype(np.int64)
    width = int(span[1]) + 3
    key = cell[:, 0] * width + (cell[:, 1] + 1)
    order = np.argsort(key, kind="stable")
    skey = key[order]
    ukey, start = np.unique(skey, return_index=True)
    count = np.diff(np.append(start, n))
    blocks = []  # per neighbour offset: (same cell?, source cells, their partner cells)
    total = 0
    for dx, dy in ((0, 0), (0, 1), (1, -1), (1, 0), (1, 1)):
        other = ukey + dx * width + dy
        pos = np.minimum(np.searchsorted(ukey, other), len(ukey) - 1)
        hit = ukey[pos] == other
        src, dst = np.flatnonzero(hit), pos[hit]
        blocks.append((dx == 0 and dy == 0, src, dst))
        total += int((count[src].astype(np.float64) * count[dst]).sum())
    if max_pairs is not None and total > max_pairs:
        raise SizeLimitError(
            f"{total} pairs of points closer than the merge radius to compare exceed the "
            f"limit of {max_pairs} (Limits.max_candidate_pairs): too many coincident points"
        )
    out_i, out_j = [], []
    for same, src, dst in blocks:
        if len(src) == 0:
            continue
        # every pair (member of src cell, member of dst cell)
        ns, nd = count[src], count[dst]
        n_pairs = ns * nd
        total = int(n_pairs.sum())
        if total == 0:
            continue
        block = np.repeat(np.arange(len(src)), n_pairs)
        within = np.arange(total) - np.repeat(np.cumsum(n_pairs) - n_pairs, n_pairs)
        si = start[src][block] + within // nd[block]
        di = start[dst][block] + within % nd[block]
        i, j = order[si], order[di]
        if same:
            keep = si < di
            i, j = i[keep], j[keep]
        d = pts[j] - pts[i]
        close = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= e2
        out_i.append(i[close])
        out_j.append(j[close])
    if not out_i:
        return empty
    i = np.concatenate(out_i)
    j = np.concatenate(out_j)
    lo_, hi_ = np.minimum(i, j), np.maximum(i, j)
    rows = np.column_stack([lo_, hi_]).astype(np.int64)
    if len(rows) == 0:
        return empty
    rows = rows[np.lexsort((rows[:, 1], rows[:, 0]))]
    return rows


def _sweep_pairs(pts: np.ndarray, e2: float) -> np.ndarray:
    """The same pairs by a sweep along x (for a radius too small to grid the points)."""
    n = len(pts)
    order = np.argsort(pts[:, 0], kind="stable")
    xs = pts[order, 0]
    rows = []
    for s in range(n):
        i = order[s]
        t = s + 1
        while t < n:
            dx = xs[t] - xs[s]
            if dx * dx > e2:
                break
            j = order[t]
            d = pts[j] - pts[i]
            if d[0] * d[0] + d[1] * d[1] <= e2:
                rows.append((min(i, j), max(i, j)))
            t += 1
    if not rows:
        return np.zeros((0, 2), dtype=np.int64)
    out = np.asarray(rows, dtype=np.int64)
    return out[np.lexsort((out[:, 1], out[:, 0]))]
