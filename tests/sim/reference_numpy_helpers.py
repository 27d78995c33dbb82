"""Small numpy array helpers that only the numpy references use now (the simulator's
versions are compiled kernels): moved here unchanged from ``fold_env/sim/constraints.py``
in December 2026."""

from __future__ import annotations

import numpy as np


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
