"""The completion search's branch and bound as a compiled, resumable kernel.

:class:`~fold_env.sim.completion._Search` walks the local assignments of the vertices a
change reaches, depth first (the module docstring of :mod:`fold_env.sim.completion`,
step 3). Its pure-Python recursion (``_Search._dfs``) was most of the time of every
compound op; :func:`run_compiled` does the same walk in one numba kernel, with the
recursion as an explicit stack of frames, and hands back to Python only where the
search needs Python:

* **options** (``NEED_OPTIONS``): the first time a vertex is reached with a given pattern
  of decided values on its edges, ``_Search._options`` (memoized, unchanged) computes its
  sorted local assignments; they are added to the kernel's pool and the walk resumes;
* **leaves** (``LEAF``): a complete assignment within the bound whose counts of folds,
  unfolds and flips the op's signature allows (the rest fail in the kernel, as they fail
  ``_change`` in Python) goes to ``_Search._leaf_alpha``: the signature, the refold, the
  new best; the walk resumes with the new bound.

Nodes are counted, caps fall and vertices are recorded as stuck exactly as in ``_dfs``
(the skip past the bound included), so a search gives the same nodes, refolds, caps,
stuck vertices and best completion either way; ``tests/sim/test_completion_dfs.py``
compares the two on every compound search of expert replays and random probes, with
small caps too. ``_dfs`` stays as the path for what the kernel does not take (a vertex of
degree above 31, whose pattern does not fit one integer; values other than 0 and ±180)
and as the reference (``completion.COMPILED_SEARCH = False``).

Patterns are keys of an open-addressing table (vertex, 2 bits per incident edge: not
decided, M, flat, V). ``-0.0`` and ``0.0`` share a pattern, as they are one key of the
Python memo.
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING

import numpy as np

from ..cp.pattern import CreasePattern
from .kernels import compiled, helper

if TYPE_CHECKING:
    from .completion import _Search

__all__ = ["run_compiled", "supports"]

# phases of the walk and what a call of the kernel returns
_ENTER, _LOOP, _RETURN = 0, 1, 2
_DONE, _NEED_OPTIONS, _LEAF = 0, 1, 2
# the control vector's slots
(
    _PHASE,
    _CUR,
    _NODES,
    _CAPPED,
    _HAS_BEST,
    _BEST_DC,
    _BEST_DN,
    _ARG_DC,
    _ARG_DN,
    _ARG_REST,
    _MAX_NODES,
    _SKIP,
    _OP,
    _ON_LINE,
    _FLEN,
    _ALEN,
    _NEED_V,
    _NEED_SLOT,
    _LEAF_DC,
    _LEAF_DN,
    _H_USED,
) = range(21)
_N_CTL = 21

#: the ops' count tests (``completion._COUNTS``) by code
_OP_CODES = {"collapse": 0, "squash": 1, "petal": 2, "rabbit_ear": 3, "sink": 4}
#: the largest vertex degree whose pattern fits one int64 (2 bits per edge)
_MAX_DEGREE = 31


@helper
def _less(a_dc: int, a_dn: int, b_dc: int, b_dn: int) -> bool:
    return a_dc < b_dc or (a_dc == b_dc and a_dn < b_dn)


@helper
def _counts_ok(op: int, f: int, u: int, x: int) -> bool:
    if op == 0:
        return True
    if op == 1 or op == 2:
        return f > 0 and u > 0 and x == 0
    if op == 3:
        return f >= 3 and u == 0 and x == 0
    return x > 0


@helper
def _slot_of(h_v: np.ndarray, h_code: np.ndarray, v: int, code: int) -> int:
    mask = len(h_v) - 1
    s = (code * 1000003 + v * 7919) & mask
    while h_v[s] != -1 and (h_v[s] != v or h_code[s] != code):
        s = (s + 1) & mask
    return s


def _rehash(
    h_v: np.ndarray, h_code: np.ndarray, h_entry: np.ndarray, cap: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n_v = np.full(cap, -1, dtype=np.int64)
    n_code = np.zeros(cap, dtype=np.int64)
    n_entry = np.full(cap, -1, dtype=np.int64)
    for s in range(len(h_v)):
        if h_v[s] != -1:
            t = _slot_of(n_v, n_code, h_v[s], h_code[s])
            n_v[t], n_code[t], n_entry[t] = h_v[s], h_code[s], h_entry[s]
    return n_v, n_code, n_entry


def _walk(
    ctl: np.ndarray,
    a0: np.ndarray,
    neg: np.ndarray,
    inc_ptr: np.ndarray,
    inc_idx: np.ndarray,
    ev: np.ndarray,
    interior: np.ndarray,
    on_line: np.ndarray,
    frontier: np.ndarray,
    in_frontier: np.ndarray,
    assigned: np.ndarray,
    val: np.ndarray,
    astack: np.ndarray,
    stuck: np.ndarray,
    centres: np.ndarray,
    tmp: np.ndarray,
    fr_v: np.ndarray,
    fr_p: np.ndarray,
    fr_idx: np.ndarray,
    fr_dc: np.ndarray,
    fr_dn: np.ndarray,
    fr_rest: np.ndarray,
    fr_pushed: np.ndarray,
    fr_nnew: np.ndarray,
    fr_new: np.ndarray,
    fr_centres: np.ndarray,
    h_v: np.ndarray,
    h_code: np.ndarray,
    h_entry: np.ndarray,
    e_start: np.ndarray,
    e_count: np.ndarray,
    o_dc: np.ndarray,
    o_dn: np.ndarray,
    o_vals: np.ndarray,
) -> int:
    # ``_Search._dfs`` with its recursion unrolled: frame i is the call at frontier index
    # i; ENTER is a call's start, LOOP its option loop, RETURN the end of call ``cur``.
    phase, cur = ctl[_PHASE], ctl[_CUR]
    nodes, capped = ctl[_NODES], ctl[_CAPPED] != 0
    has_best, b_dc, b_dn = ctl[_HAS_BEST] != 0, ctl[_BEST_DC], ctl[_BEST_DN]
    a_dc, a_dn, a_rest = ctl[_ARG_DC], ctl[_ARG_DN], ctl[_ARG_REST]
    max_nodes, skip, op, use_line = ctl[_MAX_NODES], ctl[_SKIP] != 0, ctl[_OP], ctl[_ON_LINE] != 0
    flen, alen = ctl[_FLEN], ctl[_ALEN]
    n_w = len(centres)
    status = -1
    while status < 0:
        if phase == _ENTER:
            i = cur
            if capped or (has_best and not _less(a_dc + a_rest, a_dn, b_dc, b_dn)):
                phase = _RETURN
                continue
            if i == flen:  # a leaf
                if has_best and not _less(a_dc, a_dn, b_dc, b_dn):
                    phase = _RETURN
                    continue
                f = u = x = 0
                for k in range(alen):
                    e = astack[k]
                    xv, av = val[e], a0[e]
                    if xv != av:
                        if av == 0 and xv != 0:
                            f += 1
                        if av != 0 and xv == 0:
                            u += 1
                        if av * xv < 0:
                            x += 1
                phase = _RETURN
                if _counts_ok(op, f, u, x):
                    ctl[_LEAF_DC], ctl[_LEAF_DN] = a_dc, a_dn
                    status = _LEAF
                continue
            v = frontier[i]
            code = 0
            for k in range(inc_ptr[v], inc_ptr[v + 1]):
                e = inc_idx[k]
                code <<= 2
                if assigned[e]:
                    xv = val[e]
                    code |= 1 if xv < 0 else (2 if xv == 0 else 3)
            s = _slot_of(h_v, h_code, v, code)
            if h_v[s] == -1:  # new pattern: Python computes its options, then ENTER again
                h_v[s], h_code[s] = v, code
                ctl[_H_USED] += 1
                ctl[_NEED_V], ctl[_NEED_SLOT] = v, s
                status = _NEED_OPTIONS
                continue
            p = h_entry[s]
            cnt = e_count[p]
            if cnt <= 0:
                if cnt < 0:
                    capped = True
                stuck[v] = True
                phase = _RETURN
                continue
            fr_v[i], fr_p[i], fr_idx[i], fr_dc[i], fr_dn[i] = v, p, 0, a_dc, a_dn
            nn = 0
            drest = 0
            base = inc_ptr[v]
            for k in range(base, inc_ptr[v + 1]):
                e = inc_idx[k]
                if not assigned[e]:
                    fr_new[i, nn] = k - base
                    nn += 1
                    drest += neg[e]
            fr_nnew[i], fr_rest[i] = nn, a_rest - drest
            for w in range(n_w):
                fr_centres[i, w] = centres[w]
            phase = _LOOP
        elif phase == _LOOP:
            i = cur
            v, p, idx = fr_v[i], fr_p[i], fr_idx[i]
            cnt = e_count[p]
            if idx == cnt:
                phase = _RETURN
                continue
            nodes += 1
            if nodes > max_nodes:
                capped = True
                stuck[v] = True
                phase = _RETURN
                continue
            o = e_start[p] + idx
            dc, dn, rest_after = fr_dc[i] + o_dc[o], fr_dn[i] + o_dn[o], fr_rest[i]
            if skip and has_best and not _less(dc + rest_after, dn, b_dc, b_dn):
                # every later option's bound is no better: count them and end the call
                left = cnt - idx - 1
                if nodes + left > max_nodes:
                    nodes = max_nodes + 1
                    capped = True
                    stuck[v] = True
                else:
                    nodes += left
                phase = _RETURN
                continue
            fr_idx[i] = idx + 1
            base, nn = inc_ptr[v], fr_nnew[i]
            if use_line:
                for w in range(n_w):
                    tmp[w] = fr_centres[i, w]
                for q in range(nn):
                    k = fr_new[i, q]
                    e = inc_idx[base + k]
                    if o_vals[o, k] != 0.0 and a0[e] == 0.0:
                        for w in range(n_w):
                            tmp[w] &= on_line[e, w]
                empty = True
                for w in range(n_w):
                    if tmp[w] != 0:
                        empty = False
                if empty:
                    continue  # the new folds have no common vertex: not the op's shape
                for w in range(n_w):
                    centres[w] = tmp[w]
            pushed = 0
            for q in range(nn):
                k = fr_new[i, q]
                e = inc_idx[base + k]
                xv = o_vals[o, k]
                assigned[e] = True
                val[e] = xv
                astack[alen] = e
                alen += 1
                if xv != a0[e]:
                    for end in range(2):
                        w = ev[e, end]
                        if w != v and interior[w] and not in_frontier[w]:
                            frontier[flen] = w
                            flen += 1
                            in_frontier[w] = True
                            pushed += 1
            fr_pushed[i] = pushed
            cur, a_dc, a_dn, a_rest = i + 1, dc, dn, rest_after
            phase = _ENTER
        else:  # _RETURN: call ``cur`` has ended; undo what its parent set for it
            if cur == 0:
                status = _DONE
                continue
            i = cur - 1
            for _ in range(fr_pushed[i]):
                flen -= 1
                in_frontier[frontier[flen]] = False
            for _ in range(fr_nnew[i]):
                alen -= 1
                assigned[astack[alen]] = False
            for w in range(n_w):
                centres[w] = fr_centres[i, w]
            cur = i
            phase = _RETURN if capped else _LOOP
    ctl[_PHASE], ctl[_CUR] = phase, cur
    ctl[_NODES], ctl[_CAPPED] = nodes, 1 if capped else 0
    ctl[_ARG_DC], ctl[_ARG_DN], ctl[_ARG_REST] = a_dc, a_dn, a_rest
    ctl[_FLEN], ctl[_ALEN] = flen, alen
    return status


class _Static:
    """Per-CP arrays of the walk: incident edges (CSR, the CP's order), edge ends, interior
    vertices, and each edge's line as bit words of the vertices on it."""

    def __init__(self, cp: CreasePattern, inc: list[tuple[int, ...]], on_line: list[int]) -> None:
        self.inc_ptr = np.zeros(cp.n_vertices + 1, dtype=np.int64)
        self.inc_ptr[1:] = np.cumsum([len(t) for t in inc])
        self.inc_idx = np.array([e for t in inc for e in t], dtype=np.int64)
        self.ev = np.ascontiguousarray(cp.edges_vertices, dtype=np.int64)
        self.interior = np.ascontiguousarray(~np.asarray(cp.vertices_is_boundary, dtype=bool))
        self.max_degree = max((len(t) for t in inc), default=0)
        n_w = max(1, (cp.n_vertices + 63) // 64)
        words = np.zeros((cp.n_edges, n_w), dtype=np.int64)
        for e, m in enumerate(on_line):
            for w in range(n_w):
                b = (m >> (64 * w)) & 0xFFFFFFFFFFFFFFFF
                words[e, w] = b - (1 << 64) if b >= 1 << 63 else b
        self.on_line = words


_STATIC: weakref.WeakKeyDictionary[CreasePattern, _Static] = weakref.WeakKeyDictionary()


def _static(search: _Search) -> _Static:
    from .completion import _collinear_vertices

    cp = search.state.cp
    got = _STATIC.get(cp)
    if got is None:
        got = _STATIC[cp] = _Static(cp, search.vedges, _collinear_vertices(cp))
    return got


def supports(search: _Search) -> bool:
    """Whether the kernel can run this search (else ``_Search._dfs`` does)."""
    if _static(search).max_degree > _MAX_DEGREE:
        return False
    values = {-180.0, 0.0, 180.0}
    return all(x in values for dom in search.domain for x in dom)


def run_compiled(search: _Search) -> None:
    """``_Search.run`` through the kernel: sets ``nodes``, ``capped``, ``stuck``,
    ``frontier`` and, through ``_Search._leaf_alpha``, ``checks``, ``best``,
    ``best_out``, ``best_alpha`` and ``first_fail`` as the recursion does."""
    walk = compiled(_walk)
    st = _static(search)
    cp = search.state.cp
    n_v, n_e, deg = cp.n_vertices, cp.n_edges, max(st.max_degree, 1)
    n_w = st.on_line.shape[1]
    a0 = np.asarray(search.alpha, dtype=np.float64)
    neg = np.asarray(search.neg, dtype=np.int64)
    frontier = np.zeros(n_v + 1, dtype=np.int64)
    in_frontier = np.zeros(n_v, dtype=np.bool_)
    assigned = np.zeros(n_e, dtype=np.bool_)
    val = np.zeros(n_e, dtype=np.float64)
    astack = np.zeros(n_e, dtype=np.int64)
    stuck = np.zeros(n_v, dtype=np.bool_)
    centres = np.zeros(n_w, dtype=np.int64)
    tmp = np.zeros(n_w, dtype=np.int64)
    depth = n_v + 2
    frames = [np.zeros(depth, dtype=np.int64) for _ in range(8)]
    fr_new = np.zeros((depth, deg), dtype=np.int64)
    fr_centres = np.zeros((depth, n_w), dtype=np.int64)
    h_v = np.full(256, -1, dtype=np.int64)
    h_code = np.zeros(256, dtype=np.int64)
    h_entry = np.full(256, -1, dtype=np.int64)
    e_start = np.zeros(64, dtype=np.int64)
    e_count = np.zeros(64, dtype=np.int64)
    o_dc = np.zeros(256, dtype=np.int64)
    o_dn = np.zeros(256, dtype=np.int64)
    o_vals = np.zeros((256, deg), dtype=np.float64)
    n_entries = n_opts = 0
    ctl = np.zeros(_N_CTL, dtype=np.int64)
    ctl[_MAX_NODES] = search.limits.nodes
    ctl[_SKIP] = 1 if search.skip_ahead else 0
    ctl[_OP] = _OP_CODES[search.op.value]
    ctl[_ON_LINE] = 1 if search.on_line is not None else 0

    seed = search.seed
    rest = sum(search.neg) - search.neg[seed]
    for x in search.domain[seed]:
        if x == search.alpha[seed] or search.capped:
            continue
        search.frontier = [int(v) for v in cp.edges_vertices[seed] if search.interior[v]]
        flen = len(search.frontier)
        frontier[:flen] = search.frontier
        in_frontier[:] = False
        in_frontier[search.frontier] = True
        assigned[:] = False
        assigned[seed], val[seed], astack[0] = True, x, seed
        centres[:] = -1
        if search.on_line is not None and search.alpha[seed] == 0.0:
            centres[:] = st.on_line[seed]
        ctl[_PHASE], ctl[_CUR], ctl[_FLEN], ctl[_ALEN] = _ENTER, 0, flen, 1
        ctl[_ARG_DC], ctl[_ARG_DN], ctl[_ARG_REST] = search.cost[seed][x], 1, rest
        while True:
            best = search.best
            ctl[_HAS_BEST] = best is not None
            if best is not None:
                ctl[_BEST_DC], ctl[_BEST_DN] = best
            ctl[_CAPPED] = search.capped
            ctl[_NODES] = search.nodes
            status = walk(
                ctl, a0, neg, st.inc_ptr, st.inc_idx, st.ev, st.interior, st.on_line,
                frontier, in_frontier, assigned, val, astack, stuck, centres, tmp,
                *frames, fr_new, fr_centres, h_v, h_code, h_entry,
                e_start, e_count, o_dc, o_dn, o_vals,
            )  # fmt: skip
            search.nodes, search.capped = int(ctl[_NODES]), bool(ctl[_CAPPED])
            if status == _DONE:
                break
            if status == _LEAF:
                alpha = a0.copy()
                done = astack[: ctl[_ALEN]]
                alpha[done] = val[done]
                search._leaf_alpha(alpha, int(ctl[_LEAF_DC]), int(ctl[_LEAF_DN]))
                continue
            # _NEED_OPTIONS: the options of vertex v under its decided values
            v = int(ctl[_NEED_V])
            inc = search.vedges[v]
            opts = search._options(v, {e: float(val[e]) for e in inc if assigned[e]})
            if n_entries == len(e_start):
                e_start = np.concatenate([e_start, np.zeros_like(e_start)])
                e_count = np.concatenate([e_count, np.zeros_like(e_count)])
            h_entry[int(ctl[_NEED_SLOT])] = n_entries
            e_start[n_entries] = n_opts
            e_count[n_entries] = -1 if opts is None else len(opts)
            n_entries += 1
            if opts:
                k = len(opts)
                while n_opts + k > len(o_dc):
                    o_dc = np.concatenate([o_dc, np.zeros_like(o_dc)])
                    o_dn = np.concatenate([o_dn, np.zeros_like(o_dn)])
                    o_vals = np.concatenate([o_vals, np.zeros_like(o_vals)])
                o_dc[n_opts : n_opts + k] = [t[0] for t in opts]
                o_dn[n_opts : n_opts + k] = [t[1] for t in opts]
                o_vals[n_opts : n_opts + k, : len(inc)] = [t[2] for t in opts]
                n_opts += k
            if 2 * ctl[_H_USED] > len(h_v):
                h_v, h_code, h_entry = compiled(_rehash)(h_v, h_code, h_entry, 2 * len(h_v))
    search.stuck |= {int(v) for v in np.flatnonzero(stuck)}
