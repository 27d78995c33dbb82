"""Layer orders of a flat-folded crease pattern (Flat-Folder's constraint formulation).

Folding a crease pattern flat fixes where every face lands (:func:`~fold_env.sim.flat.
flat_geometry`) but not which face lies on top where several overlap. A *layer order*
answers that for every pair of overlapping faces, and it is valid when the paper does not
pass through itself. Following Jason Ku's Flat-Folder:

1. the folded edge images are overlaid (:mod:`fold_env.sim.constraints`); two faces
   overlap iff they cover a common cell, and every such pair ``(i, j)``, ``i < j``, is a
   Boolean variable (+1: ``i`` above ``j``, towards +z of the folded frame);
2. the geometry produces the constraint families of :mod:`fold_env.sim.constraints`:
   taco-taco (two folded creases overlapping, same side), taco-tortilla (a folded crease
   inside a face, or along a flat crease on its side), tortilla-tortilla (two flat creases
   overlapping, or a face across a flat crease) and transitivity (three faces in one cell);
   every M/V crease fixes the order of its two faces (a unit constraint);
3. :class:`LayerSolver` propagates the units, splits the remaining variables into
   independent components (variables linked by constraints not yet satisfied), and
   enumerates each component by backtracking with propagation, up to a count limit.
   The number of valid orders is the product of the components' counts.

Conventions: the root face keeps the identity; "above" is +z; a face with orientation
-1 shows its back. A valley crease between A and B puts B above A when A shows its front
and below it when A is flipped; a mountain the opposite; a U crease is folded with its
sense left to the solver; F/J creases stay flat; B/C edges are raw edges. Orders are
exported as FOLD ``faceOrders`` triples ``[f, g, s]`` with ``s = +1`` when ``f`` lies on
the side that ``g``'s normal points to.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import pairwise
from typing import Any

import numpy as np

from ..cp.components import component_labels
from ..cp.pattern import CreasePattern
from .constraints import (
    FOLDED,
    MAX_LITERALS,
    Constraint,
    LayerProblem,
    Violation,
    build_layer_problem,
    constraint_tables,
    csr_gather,
)
from .flat import FlatGeometry
from .kernels import compiled, helper, kernel

__all__ = [
    "Constraint",
    "LayerProblem",
    "LayerResult",
    "LayerSolver",
    "Violation",
    "build_layer_problem",
    "check_orders",
    "solve_layers",
]


# ----------------------------------------------------------------------------- results
@dataclass
class LayerResult:
    """Outcome of a layer solve.

    Attributes:
        satisfiable: a valid layer order exists.
        count: number of valid layer orders found, the product of the components'
            counts (each capped at the count limit; see ``limited``).
        limited: some component reached the count limit, so ``count`` is a lower bound.
        components: solutions per independent component left after propagation, sorted
            by component size (empty when propagation alone decided everything).
        orders: ``(P,)`` int8 ±1 aligned with ``problem.pairs`` (the first solution found),
            or None.
        reason: ``"ok"``, ``"orientation_conflict"`` (the M/V crease constraints contradict
            under propagation), ``"fixed_conflict"`` (the pinned orders contradict them),
            ``"no_layer_order"`` (a component has no solution).
        faces, edges: where it fails: the faces and CP edges of the constraints that take
            part in the contradiction (the failing component for ``no_layer_order``).
        conflict: the constraint found violated first, if any.
        timings_ms: ``setup`` (problem build) and ``solve``.
    """

    problem: LayerProblem = field(repr=False)
    satisfiable: bool
    count: int
    limited: bool
    components: list[int]
    orders: np.ndarray | None
    reason: str = "ok"
    faces: list[int] = field(default_factory=list)
    edges: list[int] = field(default_factory=list)
    conflict: Constraint | None = None
    timings_ms: dict[str, float] = field(default_factory=dict)

    def face_orders(self) -> list[list[int]]:
        """The chosen order as FOLD ``faceOrders``: ``[f, g, s]`` with ``s = +1`` when f
        lies on the side g's normal points to (s = value * orientation(g))."""
        if self.orders is None:
            return []
        p = self.problem.pairs
        s = self.orders.astype(np.int64) * self.problem.faces_orientation[p[:, 1]]
        return np.column_stack([p, s]).tolist()

    def to_dict(self) -> dict[str, Any]:
        return {
            "satisfiable": self.satisfiable,
            "count": self.count,
            "limited": self.limited,
            "components": list(self.components),
            "reason": self.reason,
            "faces": list(self.faces),
            "edges": list(self.edges),
            "conflict": None if self.conflict is None else self.conflict.__dict__,
            "timings_ms": dict(self.timings_ms),
        }


class _ConflictError(Exception):
    """Propagation hit a contradiction: the constraints (or a variable forced both ways)."""

    def __init__(self, constraints: list[int], var: int = -1) -> None:
        super().__init__()
        self.constraints = constraints
        self.var = var


# ----------------------------------------------------------------------------- solver
class LayerSolver:
    """Unit propagation + component splitting + backtracking over a :class:`LayerProblem`.

    The initial propagation (units, pinned orders) is vectorized: every constraint keeps
    its base-3 code up to date, each round looks up the constraints touched by the
    previous round's assignments and assigns every literal they force. Each independent
    component is then enumerated by :class:`_ComponentSearch` (depth-first, branching on
    the component's variables in decreasing order of constraint count, propagating after
    every decision). Variables live in ``self.vals`` (0 unknown, ±1).
    """

    def __init__(self, problem: LayerProblem) -> None:
        self.problem = problem
        tab = constraint_tables()
        self._tab = tab
        n_p = problem.n_vars
        self.n_vars = n_p
        self._base = tab.base[problem.kinds.astype(np.int64)]
        self._lit_var = problem.lit_var
        self._lit_sign = problem.lit_sign
        real = self._lit_var < n_p
        rows = np.repeat(np.arange(problem.n_constraints), MAX_LITERALS)[real.ravel()]
        cols = self._lit_var.ravel()[real.ravel()]
        order = np.argsort(cols)
        self._vc_idx = rows[order]
        self._vc_off = np.zeros(n_p + 1, dtype=np.int64)
        np.cumsum(np.bincount(cols, minlength=n_p), out=self._vc_off[1:])
        # code increments of each occurrence when its variable becomes +1 / -1
        w = np.broadcast_to(tab.pow3, self._lit_var.shape)[real][order]
        sg = self._lit_sign[real][order]
        self._occ_wp = np.where(sg > 0, w, 2 * w)
        self._occ_wm = np.where(sg > 0, 2 * w, w)
        self.degree = np.diff(self._vc_off)
        self.vals = np.zeros(n_p + 1, dtype=np.int8)  # last slot: the padding dummy
        self.reason = np.full(n_p + 1, -1, dtype=np.int64)  # >= 0 constraint, <= -2 unit
        self.code = self._base.copy()  # current base-3 code of every constraint

    # -- propagation
    def _codes(self, cons: np.ndarray) -> np.ndarray:
        return self.code[cons]

    def _set(self, var: np.ndarray, value: np.ndarray) -> np.ndarray:
        """Assign (vectorized) and update the codes; returns the touched constraints."""
        return compiled(_set_codes)(
            self.vals,
            self.code,
            np.asarray(var, dtype=np.int64),
            np.asarray(value, dtype=np.int8),
            self._vc_off,
            self._vc_idx,
            self._occ_wp,
            self._occ_wm,
        )

    def propagate(self, touched: np.ndarray) -> np.ndarray:
        """Propagate from the constraints ``touched`` by the latest assignments; returns
        every variable assigned on the way. Raises :class:`_ConflictError` (state left as
        is: the rounds before the conflict stay assigned).

        Rounds, as a compiled kernel (:func:`_propagate`): every touched constraint is
        looked up at once; a conflict in any of them stops; otherwise every literal they
        force is assigned (the first constraint forcing a variable is its reason; two
        forcing it both ways is a conflict), and the constraints those touch are the next
        round's."""
        tab = self._tab
        out, status, cons, var = _propagate(
            self.vals,
            self.code,
            self.reason,
            np.asarray(touched, dtype=np.int64),
            tab.conflict,
            tab.implied,
            self._lit_var,
            self._lit_sign,
            self._vc_off,
            self._vc_idx,
            self._occ_wp,
            self._occ_wm,
        )
        if status:
            raise _ConflictError(cons.tolist(), var=int(var))
        return out

    def _assign(self, var: np.ndarray, value: np.ndarray, why: np.ndarray) -> np.ndarray:
        """Assign seeds (checking them against each other and the state) and propagate.
        Returns all variables assigned. Raises :class:`_ConflictError`, leaving the partial
        assignment in place for :meth:`explain`."""
        var = np.asarray(var, dtype=np.int64)
        value = np.asarray(value, dtype=np.int8)
        cur = self.vals[var]
        if ((cur != 0) & (cur != value)).any():
            k = int(np.flatnonzero((cur != 0) & (cur != value))[0])
            raise _ConflictError([], var=int(var[k]))
        new = cur == 0
        var, value, why = var[new], value[new], np.asarray(why)[new]
        uv, first = np.unique(var, return_index=True)
        if len(uv) < len(var) and (value != value[first][np.searchsorted(uv, var)]).any():
            k = int(np.flatnonzero(value != value[first][np.searchsorted(uv, var)])[0])
            raise _ConflictError([], var=int(var[k]))
        var, value, why = uv, value[first], why[first]
        self.reason[var] = why
        more = self.propagate(self._set(var, value))
        return np.concatenate([var, more])

    # -- explanation of a contradiction
    def explain(self, conflict: _ConflictError) -> tuple[list[int], list[int], list[int]]:
        """Trace the implication graph back from a conflict: (faces, edges, constraints)."""
        p = self.problem
        cons: set[int] = set(conflict.constraints)
        units: set[int] = set()
        lv = p.lit_var[np.asarray(list(conflict.constraints), dtype=np.int64)].ravel()
        stack = lv[lv < self.n_vars].tolist()  # row by row, as a loop over them would
        if conflict.var >= 0:
            stack.append(conflict.var)
        seen: set[int] = set()
        while stack:
            v = stack.pop()
            if v in seen:
                continue
            seen.add(v)
            if self.vals[v] == 0:
                continue
            r = int(self.reason[v])
            if r >= 0:
                if r not in cons:
                    cons.add(r)
                    stack.extend(int(u) for u in p.lit_var[r] if u < self.n_vars and u != v)
            elif r <= -2:
                units.add(-2 - r)
        faces = set(p.pairs[sorted(seen)].ravel().tolist()) if seen else set()
        rows = np.asarray(sorted(cons), dtype=np.int64)
        fc, ec = p.faces[rows].ravel(), p.source_edges[rows].ravel()
        faces.update(fc[fc >= 0].tolist())
        edges = set(ec[ec >= 0].tolist())
        edges.update(int(p.unit_edge[u]) for u in units)
        return sorted(faces), sorted(edges), sorted(cons)

    # -- components
    def components(self) -> list[np.ndarray]:
        """Unknown variables grouped by the constraints still alive between them."""
        p = self.problem
        unknown = np.flatnonzero(self.vals[: self.n_vars] == 0)
        if len(unknown) == 0:
            return []
        cons, _ = csr_gather(self._vc_off, self._vc_idx, unknown)
        cons = np.unique(cons)
        alive = ~self._tab.dead[self._codes(cons)]
        cons = cons[alive]
        lv = p.lit_var[cons]
        unk = (lv < self.n_vars) & (self.vals[np.minimum(lv, self.n_vars)] == 0)
        firstcol = np.argmax(unk, axis=1)
        head = lv[np.arange(len(cons)), firstcol]
        r, c = np.nonzero(unk)
        a, b = head[r], lv[r, c]
        # scipy's connected_components numbering (by lowest variable), without importing
        # scipy.sparse (tests/cp/test_components.py compares the two)
        lab = component_labels(self.n_vars, a, b)
        lab_u = lab[unknown]
        order = np.argsort(lab_u, kind="stable")
        groups = np.split(unknown[order], np.flatnonzero(np.diff(lab_u[order])) + 1)
        groups.sort(key=len)
        return groups

    # -- search
    def count_component(
        self, comp: np.ndarray, limit: int | None, prefer: Mapping[int, int]
    ) -> tuple[int, np.ndarray | None]:
        """Count the solutions of one component (up to ``limit``) and return the first
        one found (values of ``comp``). The solver's state is left unchanged."""
        if len(comp) == 1 and self.degree[comp[0]] == 0:
            n_sol = 2 if (limit is None or limit >= 2) else 1
            return n_sol, np.array([1 if prefer.get(int(comp[0]), 1) > 0 else -1], dtype=np.int8)
        search = _ComponentSearch(self, comp, prefer)
        return search.run(limit)

    def solve(
        self,
        count_limit: int | None = 10_000,
        fixed: Mapping[tuple[int, int], int] | None = None,
        prefer: Mapping[tuple[int, int], int] | None = None,
    ) -> LayerResult:
        """Find the valid layer orders.

        Args:
            count_limit: stop counting a component at this many solutions (None: count
                all; 1: only decide satisfiability and find one order).
            fixed: pinned orders ``{(f, g): +1 if f above g else -1}`` (pairs that do not
                overlap are ignored), e.g. the previous state's orders.
            prefer: the value to try first when branching on a pair (same format); a
                value of magnitude 2 is a *strong* preference, branched on before the
                others (by constraint count), so that when preferences conflict the strong
                ones win whatever the faces' numbering.
        """
        if count_limit is not None and count_limit < 1:
            raise ValueError("count_limit must be at least 1 (or None for no limit)")
        t0 = time.perf_counter()
        p = self.problem
        self.vals[:] = 0
        self.reason[:] = -1
        self.code[:] = self._base
        result = self._solve(count_limit, fixed or {}, prefer or {})
        result.timings_ms = {
            "setup": float(sum(p.timings_ms.values())),
            "solve": 1e3 * (time.perf_counter() - t0),
        }
        return result

    def _literal_map(self, m: Mapping[tuple[int, int], int]) -> tuple[np.ndarray, np.ndarray]:
        """``{(f, g): ±1}`` as variables and values; pairs that don't overlap are dropped."""
        if not m:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int8)
        fg = np.asarray(list(m.keys()), dtype=np.int64).reshape(-1, 2)
        raw = np.asarray(list(m.values()))
        val = np.where(raw > 0, 1, -1) * np.maximum(np.abs(raw), 1)
        k, sign = self.problem.literals(fg[:, 0], fg[:, 1])
        keep = k >= 0
        return k[keep], (val[keep] * sign[keep]).astype(np.int8)

    def _fail(self, reason: str, conflict: _ConflictError) -> LayerResult:
        faces, edges, cons = self.explain(conflict)
        return LayerResult(
            problem=self.problem,
            satisfiable=False,
            count=0,
            limited=False,
            components=[],
            orders=None,
            reason=reason,
            faces=faces,
            edges=edges,
            conflict=self.problem.constraint(cons[0]) if cons else None,
        )

    def _solve(
        self,
        limit: int | None,
        fixed: Mapping[tuple[int, int], int],
        prefer: Mapping[tuple[int, int], int],
    ) -> LayerResult:
        p = self.problem
        try:
            self._assign(p.unit_var, p.unit_value, -2 - np.arange(len(p.unit_var)))
        except _ConflictError as exc:
            return self._fail("orientation_conflict", exc)
        if fixed:
            fv, fx = self._literal_map(fixed)
            try:
                self._assign(fv, np.sign(fx).astype(np.int8), np.full(len(fv), -1))
            except _ConflictError as exc:
                return self._fail("fixed_conflict", exc)
        pv, px = self._literal_map(prefer)
        pref = dict(zip(pv.tolist(), px.tolist(), strict=True))
        counts: list[int] = []
        limited = False
        total = 1
        orders = self.vals[: self.n_vars].copy()
        for comp in self.components():
            n_sol, first = self.count_component(comp, limit, pref)
            if n_sol == 0:
                faces = sorted(set(p.pairs[comp].ravel().tolist()))
                cons, _ = csr_gather(self._vc_off, self._vc_idx, comp)
                cons = np.unique(cons)
                edges = sorted({int(e) for e in p.source_edges[cons].ravel() if e >= 0})
                touching = np.isin(p.pairs[p.unit_var], faces).all(axis=1)
                edges = sorted(set(edges) | set(p.unit_edge[touching].tolist()))
                return LayerResult(
                    problem=p,
                    satisfiable=False,
                    count=0,
                    limited=False,
                    components=counts,
                    orders=None,
                    reason="no_layer_order",
                    faces=faces,
                    edges=edges,
                    conflict=p.constraint(int(cons[0])) if len(cons) else None,
                )
            counts.append(n_sol)
            limited |= limit is not None and n_sol >= limit
            total *= n_sol
            orders[comp] = first
        return LayerResult(
            problem=p,
            satisfiable=True,
            count=total,
            limited=limited,
            components=counts,
            orders=orders.astype(np.int8),
        )


class _ComponentSearch:
    """Backtracking over one component with incremental, pure-Python propagation.

    Each constraint keeps its base-3 code up to date as literals are assigned (an
    addition per occurrence), so testing it is one table look-up; small propagations,
    which dominate a search, cost microseconds instead of the fixed overhead of numpy
    calls.
    """

    def __init__(self, solver: LayerSolver, comp: np.ndarray, prefer: Mapping[int, int]) -> None:
        n_p = solver.n_vars
        comp = np.asarray(comp, dtype=np.int64)
        self.comp = comp
        local = np.full(n_p + 1, -1, dtype=np.int64)
        local[comp] = np.arange(len(comp))
        cons, _ = csr_gather(solver._vc_off, solver._vc_idx, comp)
        cons = np.unique(cons)
        codes = solver._codes(cons)
        alive = ~solver._tab.dead[codes]
        cons, codes = cons[alive], codes[alive]
        lv = local[solver._lit_var[cons]]  # (m, 6) local ids, -1 for others
        ls = solver._lit_sign[cons].astype(np.int64)
        w = solver._tab.pow3[None, :]
        wp = np.where(ls > 0, w, 2 * w)  # code increment when the variable becomes +1
        wm = np.where(ls > 0, 2 * w, w)
        r, c = np.nonzero(lv >= 0)
        v = lv[r, c]
        order = np.argsort(v, kind="stable")
        n = len(comp)
        bounds = np.searchsorted(v[order], np.arange(n + 1)).tolist()
        spans = list(pairwise(bounds))
        rl, pl, ml = r[order].tolist(), wp[r, c][order].tolist(), wm[r, c][order].tolist()
        self.occ_r = [rl[x:y] for x, y in spans]
        self.occ_wp = [pl[x:y] for x, y in spans]
        self.occ_wm = [ml[x:y] for x, y in spans]
        self.lit_v = lv.ravel().tolist()  # literal t of constraint r at r * 6 + t
        self.lit_s = ls.ravel().tolist()
        self.code = codes.tolist()
        self.table = _implication_lists()
        self.val = [0] * n
        self.trail: list[int] = []
        deg = np.bincount(v, minlength=n)
        self.prefer = {int(local[g]): int(x) for g, x in prefer.items() if local[g] >= 0}
        # Strong preferences (|x| = 2) are branched on first, so that when preferences
        # conflict the strong ones win whatever the faces' numbering.
        strong = np.zeros(n, dtype=np.int64)
        for g, x in self.prefer.items():
            if abs(x) > 1:
                strong[g] = 1
        self.order = np.lexsort((-deg, -strong)).tolist()
        self.prefer = {g: (1 if x > 0 else -1) for g, x in self.prefer.items()}

    def assign(self, v: int, x: int) -> bool:
        """Set v = x and propagate; on a contradiction undo everything and return False."""
        val, code, table, trail = self.val, self.code, self.table, self.trail
        occ_r, occ_wp, occ_wm, lit_v, lit_s = (
            self.occ_r,
            self.occ_wp,
            self.occ_wm,
            self.lit_v,
            self.lit_s,
        )
        start = len(trail)
        val[v] = x
        trail.append(v)
        head = start
        failed = False
        while head < len(trail) and not failed:
            u = trail[head]
            head += 1
            for r, w in zip(occ_r[u], occ_wp[u] if val[u] > 0 else occ_wm[u], strict=True):
                cr = code[r] + w
                code[r] = cr
                if failed:
                    continue
                st = table[cr]
                if st is None:
                    failed = True
                    continue
                for t, y in st:
                    k = 6 * r + t
                    wv = lit_v[k]
                    need = y * lit_s[k]
                    cur = val[wv]
                    if cur == 0:
                        val[wv] = need
                        trail.append(wv)
                    elif cur != need:
                        failed = True
                        break
        if failed:
            self._undo(start, head)
            return False
        return True

    def _undo(self, mark: int, processed: int | None = None) -> None:
        val, code, trail = self.val, self.code, self.trail
        end = len(trail) if processed is None else processed
        for u in trail[mark:end]:
            for r, w in zip(
                self.occ_r[u], self.occ_wp[u] if val[u] > 0 else self.occ_wm[u], strict=True
            ):
                code[r] -= w
        for u in trail[mark:]:
            val[u] = 0
        del trail[mark:]

    def run(self, limit: int | None) -> tuple[int, np.ndarray | None]:
        val, order, prefer = self.val, self.order, self.prefer
        n = len(order)
        stack: list[list[int]] = []  # [var, alternative (0: none left), trail mark, pos]
        count = 0
        first: list[int] | None = None
        pos = 0

        def backtrack() -> int:
            while stack:
                fr = stack[-1]
                self._undo(fr[2])
                if fr[1] != 0:
                    alt, fr[1] = fr[1], 0
                    if self.assign(fr[0], alt):
                        return fr[3] + 1
                else:
                    stack.pop()
            return -1

        while True:
            while pos < n and val[order[pos]] != 0:
                pos += 1
            if pos == n:
                count += 1
                if first is None:
                    first = list(val)
                if limit is not None and count >= limit:
                    break
                pos = backtrack()
                if pos < 0:
                    break
                continue
            v = order[pos]
            x = prefer.get(v, 1)
            stack.append([v, -x, len(self.trail), pos])
            if self.assign(v, x):
                pos += 1
                continue
            pos = backtrack()
            if pos < 0:
                break
        self._undo(0)
        return count, (None if first is None else np.asarray(first, dtype=np.int8))


@lru_cache(maxsize=1)
def _implication_lists() -> list[tuple[tuple[int, int], ...] | None]:
    """Per table code: None for a conflict, else the forced ``(literal, value)`` pairs."""
    tab = constraint_tables()
    out: list[tuple[tuple[int, int], ...] | None] = []
    for code in range(len(tab.conflict)):
        if tab.conflict[code]:
            out.append(None)
        else:
            row = tab.implied[code]
            out.append(tuple((int(t), int(row[t])) for t in np.flatnonzero(row)))
    return out


# ----------------------------------------------------------------------------- checks
def check_orders(problem: LayerProblem, orders: np.ndarray) -> list[Violation]:
    """Every constraint a complete assignment ``orders`` (``(P,)`` ±1) breaks."""
    orders = np.asarray(orders, dtype=np.int8)
    if orders.shape != (problem.n_vars,) or (orders == 0).any():
        raise ValueError("orders must give +1 or -1 for every variable")
    tab = constraint_tables()
    ext = np.concatenate([orders, np.zeros(1, dtype=np.int8)])
    x = ext[problem.lit_var] * problem.lit_sign
    code = tab.base[problem.kinds.astype(np.int64)] + ((x % 3).astype(np.int64) * tab.pow3).sum(1)
    out: list[Violation] = []
    for u in np.flatnonzero(orders[problem.unit_var] != problem.unit_value).tolist():
        out.append(
            Violation(
                kind="crease",
                faces=tuple(int(f) for f in problem.pairs[problem.unit_var[u]]),
                edges=(int(problem.unit_edge[u]),),
                index=int(u),
            )
        )
    for c in np.flatnonzero(tab.conflict[code]).tolist():
        con = problem.constraint(c)
        out.append(Violation(kind=con.kind, faces=con.faces, edges=con.edges, index=int(c)))
    return out


def solve_layers(
    cp: CreasePattern,
    geometry: FlatGeometry | None = None,
    assignment: np.ndarray | None = None,
    **solve_kwargs: Any,
) -> LayerResult:
    """Fold ``cp`` (its M/V/U creases) from face 0, build the layer problem and solve it."""
    from .flat import flat_geometry

    assign = cp.edges_assignment if assignment is None else np.asarray(assignment)
    if geometry is None:
        geometry = flat_geometry(cp, np.isin(assign, FOLDED))
    problem = build_layer_problem(cp, geometry, assign)
    return LayerSolver(problem).solve(**solve_kwargs)


# ----------------------------------------------------------------------------- kernels
# Propagation rounds compiled (numba, :mod:`fold_env.sim.kernels`): the numpy rounds they
# replaced cost a dozen array calls each; ``tests/sim/reference_propagation.py`` keeps
# those as the reference and ``test_propagation.py`` compares states, results and
# conflicts.


@helper
def _set_codes(
    vals: np.ndarray,
    code: np.ndarray,
    var: np.ndarray,
    value: np.ndarray,
    vc_off: np.ndarray,
    vc_idx: np.ndarray,
    occ_wp: np.ndarray,
    occ_wm: np.ndarray,
) -> np.ndarray:
    """Assign ``var`` (distinct) their values, add each occurrence's code increment, and
    return the touched constraints, sorted."""
    mark = np.zeros(len(code), dtype=np.bool_)
    n = 0
    for k in range(len(var)):
        v = var[k]
        vals[v] = value[k]
        for x in range(vc_off[v], vc_off[v + 1]):
            c = vc_idx[x]
            code[c] += occ_wp[x] if value[k] > 0 else occ_wm[x]
            if not mark[c]:
                mark[c] = True
                n += 1
    out = np.empty(n, dtype=np.int64)
    w = 0
    for c in range(len(code)):
        if mark[c]:
            out[w] = c
            w += 1
    return out


@kernel
def _propagate(
    vals: np.ndarray,
    code: np.ndarray,
    reason: np.ndarray,
    touched: np.ndarray,
    conflict: np.ndarray,
    implied: np.ndarray,
    lit_var: np.ndarray,
    lit_sign: np.ndarray,
    vc_off: np.ndarray,
    vc_idx: np.ndarray,
    occ_wp: np.ndarray,
    occ_wm: np.ndarray,
) -> tuple[np.ndarray, int, np.ndarray, int]:
    """The rounds of :meth:`LayerSolver.propagate`: ``(assigned, status, constraints,
    var)``; status 1: the constraints of a round in conflict; 2: two constraints forcing
    ``var`` both ways (the first to force it, then the first to disagree)."""
    n_var = len(vals)
    out = np.empty(n_var, dtype=np.int64)
    n_out = 0
    cons = touched
    first_of = np.full(n_var, -1, dtype=np.int64)  # per variable: its entry this round
    while len(cons):
        n_bad = 0
        for c in cons:
            if conflict[code[c]]:
                n_bad += 1
        if n_bad:
            bad = np.empty(n_bad, dtype=np.int64)
            w = 0
            for c in cons:
                if conflict[code[c]]:
                    bad[w] = c
                    w += 1
            return out[:n_out].copy(), 1, bad, -1
        # the forced literals, row by row (the order numpy's nonzero gives)
        m = 0
        for c in cons:
            for t in range(implied.shape[1]):
                if implied[code[c], t] != 0:
                    m += 1
        if m == 0:
            break
        ev = np.empty(m, dtype=np.int64)
        eval_ = np.empty(m, dtype=np.int8)
        ec = np.empty(m, dtype=np.int64)
        m = 0
        for c in cons:
            for t in range(implied.shape[1]):
                x = implied[code[c], t]
                if x != 0:
                    ev[m], eval_[m], ec[m] = lit_var[c, t], x * lit_sign[c, t], c
                    m += 1
        # the first entry of each variable decides; a later one disagreeing is a conflict
        for k in range(m):
            v = ev[k]
            f = first_of[v]
            if f < 0:
                first_of[v] = k
            elif eval_[f] != eval_[k]:
                return out[:n_out].copy(), 2, np.array([ec[k], ec[f]]), v
        uv = np.unique(ev)
        uval = np.empty(len(uv), dtype=np.int8)
        for k in range(len(uv)):
            f = first_of[uv[k]]
            uval[k] = eval_[f]
            reason[uv[k]] = ec[f]
            first_of[uv[k]] = -1
            out[n_out] = uv[k]
            n_out += 1
        cons = _set_codes(vals, code, uv, uval, vc_off, vc_idx, occ_wp, occ_wm)
    return out[:n_out].copy(), 0, np.empty(0, dtype=np.int64), -1
