"""Compiled kernels of Level-0's hot paths (numba: compiled on first use, cached on disk).

At tens of faces a simple fold's numpy version costs numpy's per-call overhead, not its
arithmetic (a hundred small array calls). A kernel does the same test in one call. Kernels
take and return plain arrays and hold no state. numba is imported and the kernel compiled
(or loaded from numba's cache) on the first call (:func:`kernel`), so importing the
simulator stays cheap; a few kernels have a thin wrapper that adapts their arguments.
Functions that kernels share are marked :func:`helper` and compiled with them. This
module holds the simple fold's kernels; the layer build's, the solver's and the 3-D
check's live beside their numpy-facing code (:mod:`~fold_env.sim.arrangement`,
:mod:`~fold_env.sim.constraints`, :mod:`~fold_env.sim.layers`,
:mod:`~fold_env.sim.partial`). The numpy version each one replaced stays in the tests as
its reference (``tests/sim/test_kernels.py`` and ``tests/sim/reference_*.py``);
``docs/design/compiled-kernels.md`` says why numba.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import types
from collections.abc import Callable, Iterator

import numpy as np

__all__ = [
    "ahead_of_time",
    "compiled",
    "components",
    "faces_in_the_way",
    "fold_finish",
    "helper",
    "hinges_clear",
    "kernel",
    "lines_cut_faces",
    "moving_parts",
    "new_overlaps",
    "place_vertices",
    "side_of_faces",
]

_COMPILED: dict[Callable, Callable] = {}

#: Set inside :func:`ahead_of_time`: kernels with an ahead-of-time compiled copy use it.
_AHEAD_OF_TIME: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "fold_env_ahead_of_time", default=False
)


@contextlib.contextmanager
def ahead_of_time() -> Iterator[None]:
    """Within this block, a kernel that has an ahead-of-time compiled copy
    (:mod:`fold_env.sim.aot`: the check path's kernels, built by ``scripts/setup.sh``)
    runs that copy, which needs neither numba's import nor its compiler; kernels without
    one, or called with argument types the copy was not built for, are compiled by numba
    as usual. Outside the block nothing changes (the simulator's steps never use the
    copies). ``fold_env.sim.check.check`` runs in such a block."""
    token = _AHEAD_OF_TIME.set(True)
    try:
        yield
    finally:
        _AHEAD_OF_TIME.reset(token)


def _aot_copy(fn: Callable) -> Callable | None:
    if not _AHEAD_OF_TIME.get():
        return None
    from .aot import ahead_of_time_copy

    return ahead_of_time_copy(fn)


def kernel(fn: Callable) -> Callable:
    """``fn`` (plain arrays and numbers in, out) as a kernel: compiled by numba on its
    first call, then called directly (:func:`compiled`)."""
    dispatcher: Callable | None = None

    @functools.wraps(fn)
    def call(*args: object) -> object:
        nonlocal dispatcher  # held here: a hot kernel is called thousands of times a second
        if dispatcher is None:
            aot = _aot_copy(fn)
            if aot is not None:
                return aot(*args)
            dispatcher = compiled(fn)
        return dispatcher(*args)

    return call


def compiled(fn: Callable) -> Callable:
    """``fn`` compiled by numba in nopython mode (cached on disk), built on first use.

    ``fn`` must be a module-level function on plain arrays and numbers (numba's cache
    finds it by its module and name). Inside :func:`ahead_of_time`, its ahead-of-time
    copy where there is one."""
    if not isinstance(fn, types.FunctionType):
        return fn  # a helper's module name already refers to its compiled version
    if _AHEAD_OF_TIME.get():
        aot = _aot_copy(fn)
        if aot is not None:
            return aot
    return jit_compiled(fn)


def jit_compiled(fn: Callable) -> Callable:
    """``fn`` compiled by numba (never the ahead-of-time copy)."""
    got = _COMPILED.get(fn)
    if got is None:
        from numba import njit

        # the helpers it calls must be compiled first: their module names then refer to
        # the compiled versions (which Python callers may use just the same)
        for name in fn.__code__.co_names:
            dep = fn.__globals__.get(name)
            if isinstance(dep, types.FunctionType) and getattr(dep, "_kernel_helper", False):
                fn.__globals__[name] = jit_compiled(dep)
        got = _COMPILED[fn] = njit(cache=True, nogil=True)(fn)
    return got


def helper(fn: Callable) -> Callable:
    """Mark ``fn`` as a function that kernels call: it stays a plain function until a
    kernel that names it is compiled (:func:`compiled` compiles it first)."""
    fn._kernel_helper = True  # type: ignore[attr-defined]
    return fn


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


@kernel
def lines_cut_faces(
    vf: np.ndarray, ev0: np.ndarray, ev1: np.ndarray, fv_t: np.ndarray, margin: float
) -> np.ndarray:
    """Per segment ``vf[ev0[i]] -> vf[ev1[i]]``: does the line through it have a face with
    a corner more than ``margin`` on each side (``fv_t``: padded face cycles ``(K, F)``)?"""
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


@kernel
def fold_finish(
    old_p: np.ndarray,
    old_a: np.ndarray,
    moving: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
    n_f: int,
    towards: int,
    hinges: np.ndarray,
    ef0: np.ndarray,
    ef1: np.ndarray,
    alpha: np.ndarray,
    rho: np.ndarray,
    orient: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rest of a simple fold's new state from its new overlaps ``fa`` (moved) × ``fb``
    (fixed): the sorted pair keys and their orders (pairs inside one part kept, the moving
    part's turned over; a new pair's moved face on top iff it swings towards +z), the
    pairs, the angles (each hinge ±180 by its fixed face's side, or 0 if it was folded),
    the crease memory ρ = max(ρ, |α|/180) and the orientations (moved faces turned over).
    """
    # kept pairs (both faces in one part; M's turned over) and the new ones, sorted by key
    n_keep = 0
    for k in range(len(old_p)):
        if moving[old_p[k, 0]] == moving[old_p[k, 1]]:
            n_keep += 1
    keys = np.empty(n_keep + len(fa), dtype=np.int64)
    vals = np.empty(n_keep + len(fa), dtype=np.int8)
    j = 0
    for k in range(len(old_p)):
        i0, i1 = old_p[k, 0], old_p[k, 1]
        if moving[i0] == moving[i1]:
            keys[j] = i0 * n_f + i1
            vals[j] = -old_a[k] if moving[i0] else old_a[k]
            j += 1
    for k in range(len(fa)):
        lo, hi = min(fa[k], fb[k]), max(fa[k], fb[k])
        keys[j] = lo * n_f + hi
        vals[j] = towards if moving[lo] else -towards
        j += 1
    order = np.argsort(keys, kind="mergesort")
    keys, vals = keys[order], vals[order]
    pairs = np.empty((len(keys), 2), dtype=np.int64)
    for k in range(len(keys)):
        pairs[k, 0] = keys[k] // n_f
        pairs[k, 1] = keys[k] % n_f
    # a reflection turns each moved face over; the hinges' new angles follow the stacking
    new_orient = orient.copy()
    for f in range(len(moving)):
        if moving[f]:
            new_orient[f] = -orient[f]
    new_alpha = alpha.copy()
    for h in hinges:
        if abs(alpha[h]) >= 180.0 - 1e-9:
            new_alpha[h] = 0.0
        else:
            a = ef0[h]
            fixed = ef1[h] if moving[a] else a
            new_alpha[h] = new_orient[fixed] * (180.0 * towards)
    new_rho = np.empty_like(rho)
    for e in range(len(rho)):
        new_rho[e] = max(rho[e], abs(new_alpha[e]) * (1.0 / 180.0))
    return keys, vals, pairs, new_alpha, new_rho, new_orient


def _side_of_faces(
    vf: np.ndarray, nx: float, ny: float, d: float, tol: float, fv_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n_v = vf.shape[0]
    s = np.empty(n_v)
    for v in range(n_v):
        x = vf[v, 0] * nx + vf[v, 1] * ny
        x -= d
        s[v] = 0.0 if abs(x) <= tol else x
    k_max, n_f = fv_t.shape
    side = np.zeros(n_f, dtype=np.int8)
    for f in range(n_f):
        lo = hi = s[fv_t[0, f]]
        for k in range(1, k_max):
            x = s[fv_t[k, f]]
            lo = min(lo, x)
            hi = max(hi, x)
        side[f] = (1 if lo >= 0 else 0) - (1 if hi <= 0 else 0)
    return side, s


def side_of_faces(
    vf: np.ndarray, n: np.ndarray, d: float, tol: float, fv_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per face +1 / −1 / 0 (on the positive side, the negative one, crossed) of the line
    n·x = d, and per vertex its signed distance (0 within ``tol``)."""
    return compiled(_side_of_faces)(
        np.ascontiguousarray(vf, dtype=np.float64),
        float(n[0]),
        float(n[1]),
        float(d),
        float(tol),
        fv_t,
    )


@kernel
def place_vertices(
    first: np.ndarray, xy: np.ndarray, mats: np.ndarray, trans: np.ndarray
) -> np.ndarray:
    """``A x + t`` of each vertex through its face ``first[v]`` (``xy``: ``(2, V)`` paper
    coordinates), written out per coordinate in the order ``a0 x + a1 y + t``."""
    n_v = len(first)
    out = np.empty((n_v, 2))
    for v in range(n_v):
        f = first[v]
        x, y = xy[0, v], xy[1, v]
        out[v, 0] = mats[f, 0, 0] * x + mats[f, 0, 1] * y + trans[f, 0]
        out[v, 1] = mats[f, 1, 0] * x + mats[f, 1, 1] * y + trans[f, 1]
    return out


def _hinges_clear(
    on_l: np.ndarray,
    vf: np.ndarray,
    nx: float,
    ny: float,
    ev0: np.ndarray,
    ev1: np.ndarray,
    side: np.ndarray,
    touch: float,
) -> bool:
    for f in range(len(side)):
        if side[f] == 0:
            return False
    m = 0
    for e in range(len(on_l)):
        if on_l[e]:
            m += 1
    t0 = np.empty(m)
    t1 = np.empty(m)
    j = 0
    for e in range(len(on_l)):
        if on_l[e]:
            tu = vf[ev0[e], 0] * -ny + vf[ev0[e], 1] * nx
            tv = vf[ev1[e], 0] * -ny + vf[ev1[e], 1] * nx
            t0[j], t1[j] = min(tu, tv), max(tu, tv)
            j += 1
    for a in range(m):
        for b in range(a + 1, m):
            if min(t1[a], t1[b]) - max(t0[a], t0[b]) > touch:
                return False
    return True


def hinges_clear(
    on_l: np.ndarray,
    vf: np.ndarray,
    n: np.ndarray,
    ev0: np.ndarray,
    ev1: np.ndarray,
    side: np.ndarray,
    touch: float,
) -> bool:
    """True when a simple fold's hinges have nothing to run into: no face is crossed by the
    fold line (``side`` has no 0) and no two of the edges ``on_l`` (interior, on the line)
    overlap along it by more than ``touch`` (positions along the line n⊥·x)."""
    return compiled(_hinges_clear)(
        np.ascontiguousarray(on_l, dtype=np.bool_),
        np.ascontiguousarray(vf, dtype=np.float64),
        float(n[0]),
        float(n[1]),
        ev0,
        ev1,
        np.ascontiguousarray(side, dtype=np.int8),
        float(touch),
    )


# ------------------------------------------------------------- a flap's "paper in the way"
@kernel
def moving_parts(
    vf: np.ndarray,
    fv_t: np.ndarray,
    n_corners: np.ndarray,
    side: np.ndarray,
    nx: float,
    ny: float,
    d: float,
    keep: int,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every face's part on side ``keep`` (+1 / −1) of the line n·x = d, as corner rows
    ``(px, py)`` of ``(F, 2K)`` and a corner count per face (0: no part with area there).

    A face on that side (``side``) is its whole cycle, one on the other side has none, a
    crossed one is clipped by one Sutherland-Hodgman pass: corners within ``tol`` of the
    line count as on it, a clip with fewer than three corners is no part."""
    k_max, n_f = fv_t.shape
    px = np.zeros((n_f, 2 * k_max))
    py = np.zeros((n_f, 2 * k_max))
    cnt = np.zeros(n_f, dtype=np.int64)
    s = np.empty(k_max)
    for f in range(n_f):
        if side[f] == -keep:
            continue
        k = n_corners[f]
        if side[f] == keep:
            for a in range(k):
                v = fv_t[a, f]
                px[f, a] = vf[v, 0]
                py[f, a] = vf[v, 1]
            cnt[f] = k
            continue
        inside = False
        for a in range(k):
            v = fv_t[a, f]
            x = vf[v, 0] * nx + vf[v, 1] * ny
            x = keep * (x - d)
            s[a] = 0.0 if abs(x) <= tol else x
            inside = inside or s[a] > 0
        if not inside:
            continue
        m = 0
        for a in range(k):
            b = (a + 1) % k
            va, vb = fv_t[a, f], fv_t[b, f]
            if s[a] >= 0:
                px[f, m] = vf[va, 0]
                py[f, m] = vf[va, 1]
                m += 1
            if s[a] * s[b] < 0:
                t = s[a] / (s[a] - s[b])
                px[f, m] = vf[va, 0] + t * (vf[vb, 0] - vf[va, 0])
                py[f, m] = vf[va, 1] + t * (vf[vb, 1] - vf[va, 1])
                m += 1
        if m >= 3:
            cnt[f] = m
    return px, py, cnt


@helper
def sat_depth(px: np.ndarray, py: np.ndarray, cnt: np.ndarray, a: int, b: int) -> float:
    """How deep polygons ``a`` and ``b`` (rows of :func:`moving_parts`) overlap: the least
    overlap of their projections on every side normal of both (<= 0: apart or touching);
    the separating-axis test of :func:`~fold_env.sim.linefold.convex_overlap`."""
    best = np.inf
    for which in range(2):
        p = a if which == 0 else b
        k = cnt[p]
        for e in range(k):
            f = (e + 1) % k
            ex = px[p, f] - px[p, e]
            ey = py[p, f] - py[p, e]
            length = np.hypot(ex, ey)
            if not length > 0:
                continue
            ax = -ey / length
            ay = ex / length
            lo_a = hi_a = px[a, 0] * ax + py[a, 0] * ay
            for j in range(1, cnt[a]):
                x = px[a, j] * ax + py[a, j] * ay
                lo_a = min(lo_a, x)
                hi_a = max(hi_a, x)
            lo_b = hi_b = px[b, 0] * ax + py[b, 0] * ay
            for j in range(1, cnt[b]):
                x = px[b, j] * ax + py[b, j] * ay
                lo_b = min(lo_b, x)
                hi_b = max(hi_b, x)
            best = min(best, min(hi_a, hi_b) - max(lo_a, lo_b))
    return best


@kernel
def faces_in_the_way(
    cand: np.ndarray,
    flap: np.ndarray,
    pi: np.ndarray,
    pj: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    cnt: np.ndarray,
    tol: float,
) -> np.ndarray:
    """Per candidate face g: whether its part (:func:`moving_parts`) overlaps by more than
    ``tol`` the part of some face of ``flap`` that it is paired with (``(pi, pj)``: the
    state's overlapping pairs)."""
    out = np.zeros(len(cand), dtype=np.bool_)
    for c in range(len(cand)):
        g = cand[c]
        if cnt[g] == 0:
            continue
        for k in range(len(pi)):
            if pi[k] == g:
                f = pj[k]
            elif pj[k] == g:
                f = pi[k]
            else:
                continue
            if flap[f] and cnt[f] > 0 and sat_depth(px, py, cnt, g, f) > tol:
                out[c] = True
                break
    return out


@kernel
def components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected components of the undirected graph on ``n`` nodes with edges
    ``a[k]-b[k]``: every node labelled by the smallest node of its component (union-find,
    each root the smallest node of its set)."""
    parent = np.arange(n)
    for k in range(len(a)):
        x, y = a[k], b[k]
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        while parent[y] != y:
            parent[y] = parent[parent[y]]
            y = parent[y]
        if x < y:
            parent[y] = x
        elif y < x:
            parent[x] = y
    for v in range(n):  # a parent is never larger than its child: one pass resolves
        parent[v] = parent[parent[v]]
    return parent
