"""Compiled kernels of Level-0's hot paths (numba: compiled on first use, cached on disk).

At tens of faces a simple fold's numpy version costs numpy's per-call overhead, not its
arithmetic (a hundred small array calls). A kernel does the same test in one call. Kernels
take and return plain arrays and hold no state. numba is imported and the kernel compiled
(or loaded from numba's cache) on the first call, so importing the simulator stays cheap.
The numpy version each one replaced stays in the tests as its reference
(``tests/sim/test_kernels.py``); ``docs/design/compiled-kernels.md`` says why numba.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["compiled", "lines_cut_faces", "new_overlaps"]

_COMPILED: dict[str, Callable] = {}


def compiled(fn: Callable) -> Callable:
    """``fn`` compiled by numba in nopython mode (cached on disk), built on first use.

    ``fn`` must be a module-level function on plain arrays and numbers (numba's cache
    finds it by its module and name)."""
    key = f"{fn.__module__}.{fn.__qualname__}"
    got = _COMPILED.get(key)
    if got is None:
        from numba import njit

        got = _COMPILED[key] = njit(cache=True, nogil=True)(fn)
    return got


def _new_overlaps(
    vf: np.ndarray,
    fv_t: np.ndarray,
    nx: np.ndarray,
    ny: np.ndarray,
    mats: np.ndarray,
    mov: np.ndarray,
    fix: np.ndarray,
    touch: float,
    clear: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    k_max, n_f = fv_t.shape
    # corners, boxes and every face's own side normals (rotated or mirrored with it), and
    # its own extent along each of them
    px = np.empty((k_max, n_f))
    py = np.empty((k_max, n_f))
    for k in range(k_max):
        for f in range(n_f):
            v = fv_t[k, f]
            px[k, f] = vf[v, 0]
            py[k, f] = vf[v, 1]
    need = np.zeros(n_f, dtype=np.bool_)
    for f in mov:
        need[f] = True
    for f in fix:
        need[f] = True
    lo_x = np.empty(n_f)
    hi_x = np.empty(n_f)
    lo_y = np.empty(n_f)
    hi_y = np.empty(n_f)
    ax = np.empty((k_max, n_f))
    ay = np.empty((k_max, n_f))
    own_lo = np.empty((k_max, n_f))
    own_hi = np.empty((k_max, n_f))
    for f in range(n_f):
        if not need[f]:
            continue
        lx, hx, ly, hy = px[0, f], px[0, f], py[0, f], py[0, f]
        for k in range(1, k_max):
            lx = min(lx, px[k, f])
            hx = max(hx, px[k, f])
            ly = min(ly, py[k, f])
            hy = max(hy, py[k, f])
        lo_x[f], hi_x[f], lo_y[f], hi_y[f] = lx, hx, ly, hy
        a00, a01, a10, a11 = mats[f, 0, 0], mats[f, 0, 1], mats[f, 1, 0], mats[f, 1, 1]
        for k in range(k_max):
            x = a00 * nx[k, f] + a01 * ny[k, f]
            y = a10 * nx[k, f] + a11 * ny[k, f]
            ax[k, f], ay[k, f] = x, y
            lo = hi = x * px[0, f] + y * py[0, f]
            for j in range(1, k_max):
                p = x * px[j, f] + y * py[j, f]
                lo = min(lo, p)
                hi = max(hi, p)
            own_lo[k, f], own_hi[k, f] = lo, hi
    out_a = np.empty(len(mov) * len(fix), dtype=np.int64)
    out_b = np.empty(len(mov) * len(fix), dtype=np.int64)
    n_out = 0
    for a in mov:
        for b in fix:
            if min(hi_x[a], hi_x[b]) - max(lo_x[a], lo_x[b]) <= touch:
                continue
            if min(hi_y[a], hi_y[b]) - max(lo_y[a], lo_y[b]) <= touch:
                continue
            # least overlap over a's axes, then (if it is more than a touch) over b's
            depth = np.inf
            for side in range(2):
                x_, y_ = (a, b) if side == 0 else (b, a)
                d = np.inf
                for k in range(k_max):
                    x, y = ax[k, x_], ay[k, x_]
                    lo = hi = x * px[0, y_] + y * py[0, y_]
                    for j in range(1, k_max):
                        p = x * px[j, y_] + y * py[j, y_]
                        lo = min(lo, p)
                        hi = max(hi, p)
                    d = min(d, min(own_hi[k, x_], hi) - max(own_lo[k, x_], lo))
                    if d <= touch:
                        break  # a separating axis: the pair does not overlap, whatever the rest
                depth = min(depth, d)
                if depth <= touch:
                    break
            if depth > touch and depth < clear:
                return out_a[:0], out_b[:0], 1  # a sliver: the rebuild decides
            if depth >= clear:
                out_a[n_out] = a
                out_b[n_out] = b
                n_out += 1
    return out_a[:n_out], out_b[:n_out], 0


def new_overlaps(
    vf: np.ndarray,
    fv_t: np.ndarray,
    nx: np.ndarray,
    ny: np.ndarray,
    mats: np.ndarray,
    mov: np.ndarray,
    fix: np.ndarray,
    touch: float,
    clear: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The pairs (moved face, fixed face) of convex folded faces that overlap by at least
    ``clear`` (in the order of ``mov`` then ``fix``), by the separating-axis test: their
    boxes overlap by more than ``touch`` in x and y, and on every side normal of both faces
    their projections overlap by at least ``clear``. None when some pair overlaps by a
    sliver (more than ``touch``, less than ``clear``).

    ``vf``: folded vertices ``(V, 2)``; ``fv_t``: padded face cycles ``(K, F)``; ``nx``,
    ``ny``: the sides' unit normals in paper coordinates ``(K, F)``; ``mats``: the faces'
    folded orthogonal parts ``(F, 2, 2)``; ``mov``, ``fix``: face ids."""
    fa, fb, status = compiled(_new_overlaps)(
        np.ascontiguousarray(vf, dtype=np.float64),
        fv_t,
        nx,
        ny,
        np.ascontiguousarray(mats, dtype=np.float64),
        np.ascontiguousarray(mov, dtype=np.int64),
        np.ascontiguousarray(fix, dtype=np.int64),
        float(touch),
        float(clear),
    )
    return None if status else (fa, fb)


def _lines_cut_faces(
    vf: np.ndarray, ev0: np.ndarray, ev1: np.ndarray, fv_t: np.ndarray, margin: float
) -> np.ndarray:
    k_max, n_f = fv_t.shape
    n_v = vf.shape[0]
    out = np.zeros(len(ev0), dtype=np.bool_)
    s = np.empty(n_v)
    for i in range(len(ev0)):
        px, py = vf[ev0[i], 0], vf[ev0[i], 1]
        dx, dy = vf[ev1[i], 0] - px, vf[ev1[i], 1] - py
        norm = np.hypot(dx, dy)
        nx, ny = -dy / norm, dx / norm
        d = nx * px + ny * py
        for v in range(n_v):
            s[v] = nx * vf[v, 0] + ny * vf[v, 1] - d
        for f in range(n_f):
            above = below = False
            for k in range(k_max):
                x = s[fv_t[k, f]]
                above |= x > margin
                below |= x < -margin
            if above and below:
                out[i] = True
                break
    return out


def lines_cut_faces(
    vf: np.ndarray, ev0: np.ndarray, ev1: np.ndarray, fv_t: np.ndarray, margin: float
) -> np.ndarray:
    """Per segment ``vf[ev0[i]] -> vf[ev1[i]]``: does the line through it have a face with
    a corner more than ``margin`` on each side (``fv_t``: padded face cycles ``(K, F)``)?"""
    return compiled(_lines_cut_faces)(
        np.ascontiguousarray(vf, dtype=np.float64),
        np.ascontiguousarray(ev0, dtype=np.int64),
        np.ascontiguousarray(ev1, dtype=np.int64),
        fv_t,
        float(margin),
    )
