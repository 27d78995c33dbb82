"""Is a crease pattern flat-foldable? The check behind ``fold_env.check`` and ``learn2fold check``.

:func:`check` folds the pattern with its M/V assignment (U creases fold with their sense
left to the layer solver; F and J creases stay flat) and returns a :class:`CheckReport`.
The first failing step gives the verdict's ``reason``:

* ``not_a_sheet``: the pattern has no faces (a graph, not a sheet of paper);
* ``odd_degree``, ``kawasaki``, ``maekawa``, ``big_little_big``: a vertex cannot fold flat
  on its own (``big_little_big`` covers the generalized rule and the exact crimp test);
* ``closure``: folding every M/V/U crease from face 0 does not close up within the file's
  precision ε (the vertex whose placements disagree most is reported);
* ``no_layer_order``: no stacking of the overlapping faces avoids self-intersection
  (Flat-Folder's taco-taco / taco-tortilla / tortilla-tortilla / transitivity constraints);
  the faces and edges of the contradiction are reported.

**Precision** (``docs/design/check-precision.md``). Files drawn by people are imprecise,
so the verdict follows the geometry, as Flat-Folder's does, rather than a local rule:

* the file's ε is Flat-Folder's merge distance: the shortest crease-pattern edge over
  2^k, with k the first exponent from which the feature counts (points, segments) of the
  pattern's arrangement stay the same for three more halvings;
* a vertex may carry a Kawasaki error up to ε / (2 ℓ) radians, ℓ its longest crease (the
  paper around it then closes within ε at the far ends of its creases). An error above
  the exact tolerance (1e-5 rad) but within that is a *warning*, not the verdict; above it
  the verdict is ``kawasaki``. ``kawasaki_tol_deg=`` replaces the per-vertex tolerance
  with one value;
* the fold must close within ε; then the layer problem is read off the folded state with
  the merge radius Flat-Folder uses there (the shortest folded edge over 2^k, k where the
  folded arrangement's counts settle), and the layer solver decides.

An exact file passes the local checks at the exact tolerance, so its verdict is the one
the exact rules give. ``count_layer_orders=True`` counts the valid layer orders (each
independent component up to ``limit``; the total is their product, flagged ``limited``
when a component hit the limit).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..cp.checks import DEFAULT_KAWASAKI_TOL_DEG, local_checks
from ..cp.components import component_labels
from ..cp.pattern import CreasePattern

__all__ = [
    "EXACT_CLOSURE",
    "EXACT_KAWASAKI_TOL_DEG",
    "CheckReport",
    "Finding",
    "Precision",
    "check",
    "settled_eps",
]

#: Kawasaki error (degrees) below which a vertex counts as exact: no warning.
EXACT_KAWASAKI_TOL_DEG = DEFAULT_KAWASAKI_TOL_DEG
#: Closure error (relative to the sheet's size) of an exact fold.
EXACT_CLOSURE = 1e-6
#: Flat-Folder's ε search: exponents 3 … 52, settled after 3 repeats of the counts.
_FIRST_EXPONENT, _LAST_EXPONENT, _REPEATS = 3, 52, 3


@dataclass(frozen=True)
class Finding:
    """One violation or warning: the check, where it is, and its figures.

    ``detail`` holds the check's own figures (``error_deg``, ``tol_deg``, ``degree``,
    ``mountains``, ``valleys``, ``test``, ``error``, ``message``, ``constraint``...)."""

    check: str
    vertex: int | None = None
    edges: tuple[int, ...] | None = None
    faces: tuple[int, ...] | None = None
    detail: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"check": self.check}
        if self.vertex is not None:
            out["vertex"] = self.vertex
        out.update(self.detail)
        if self.faces is not None:
            out["faces"] = list(self.faces)
        if self.edges is not None:
            out["edges"] = list(self.edges)
        return out


@dataclass(frozen=True)
class Precision:
    """The tolerances a check used, all in the pattern's own units.

    Attributes:
        shortest_edge: the shortest crease-pattern edge.
        eps: the file's ε, ``shortest_edge / 2**eps_exponent``.
        merge_eps: the merge radius of the folded arrangement (None before the fold).
        merge_exponent: its exponent over the shortest folded edge (None when the folded
            counts never settled and the exact default was used).
        kawasaki_max_error_deg: the largest Kawasaki error of an interior vertex.
        closure_error: the fold's largest disagreement between two placements of a vertex
            (None before the fold).
        exact: every vertex within the exact Kawasaki tolerance and the fold (if reached)
            closing within ``EXACT_CLOSURE`` of the sheet's size.
    """

    shortest_edge: float
    eps: float
    eps_exponent: int
    kawasaki_max_error_deg: float
    merge_eps: float | None = None
    merge_exponent: int | None = None
    closure_error: float | None = None
    exact: bool = True

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class CheckReport:
    """The verdict on one crease pattern (:func:`check`).

    ``violations`` are the findings behind a negative verdict (empty when flat-foldable);
    ``warnings`` what the verdict tolerated (Kawasaki errors within the file's precision).
    ``layer_orders`` is set when counted (0 when no order exists); ``components`` lists the
    orders of each independent component; ``layer_problem`` the variable and constraint
    counts. :meth:`to_dict` is the JSON form ``learn2fold check --json`` prints.
    """

    flat_foldable: bool
    reason: str
    violations: tuple[Finding, ...] = ()
    warnings: tuple[Finding, ...] = ()
    layer_orders: int | None = None
    layer_orders_limited: bool = False
    components: tuple[int, ...] | None = None
    layer_problem: Mapping[str, int] | None = None
    precision: Precision | None = None
    timings_ms: Mapping[str, float] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.flat_foldable

    def to_dict(self) -> dict[str, Any]:
        return {
            "flat_foldable": self.flat_foldable,
            "reason": self.reason,
            "violations": [v.to_dict() for v in self.violations],
            "warnings": [w.to_dict() for w in self.warnings],
            "layer_orders": self.layer_orders,
            "layer_orders_limited": self.layer_orders_limited,
            "components": None if self.components is None else list(self.components),
            "layer_problem": None if self.layer_problem is None else dict(self.layer_problem),
            "precision": None if self.precision is None else self.precision.to_dict(),
            "timings_ms": dict(self.timings_ms),
        }


# ----------------------------------------------------------------------------- precision
def settled_eps(
    vertices: np.ndarray,
    edges: np.ndarray,
    edges_faces: np.ndarray,
    faces_orientation: np.ndarray,
) -> tuple[float, int, bool]:
    """Flat-Folder's merge radius for the segments ``vertices[edges]``: ``(eps, k,
    settled)`` with ``eps = d / 2**k``, d the shortest segment.

    Flat-Folder's loop (``X.L_2_V_EV_EL``): for k = 3, 4, … the arrangement is built with
    radius d / 2^k and its point and segment counts compared with the previous k's; the
    first run of counts that repeats three more times wins (failing that, the longest
    run of at least two repeats), and k is where that run starts. ``settled`` is False
    when no run repeated twice: the counts change at every scale (eps is then the
    smallest radius tried)."""
    from .arrangement import arrangement_size

    coords = np.asarray(vertices, dtype=np.float64)
    ev = np.asarray(edges, dtype=np.int64)
    lengths = np.hypot(*(coords[ev[:, 1]] - coords[ev[:, 0]]).T) if len(ev) else np.zeros(0)
    lengths = lengths[lengths > 0]
    if len(lengths) == 0:
        return 0.0, _FIRST_EXPONENT, False
    d = float(lengths.min())
    span = coords.max(axis=0) - coords.min(axis=0)
    floor = 1e-16 * max(float(np.hypot(*span)), d)
    n_prev: tuple[int, int] | None = None
    count, best_run, best_start = 0, 1, None
    k = _FIRST_EXPONENT
    for k in range(_FIRST_EXPONENT, _LAST_EXPONENT + 1):
        eps = d / 2.0**k
        if eps < floor:
            break
        try:
            size = arrangement_size(coords, ev, edges_faces, faces_orientation, eps=eps)
        except ValueError:
            n_prev, count = None, 0
            continue
        if size == n_prev:
            count += 1
            if count <= best_run:
                continue
            best_run, best_start = count, k - count
            if count == _REPEATS:
                break
        else:
            n_prev, count = size, 0
    if best_start is None:
        return d / 2.0**k, k, False
    return d / 2.0**best_start, best_start, True


def _longest_crease(cp: CreasePattern, creases: np.ndarray) -> np.ndarray:
    ev = cp.edges_vertices
    xy = cp.vertices_coords
    length = np.hypot(*(xy[ev[:, 1]] - xy[ev[:, 0]]).T)
    out = np.zeros(cp.n_vertices)
    for col in (0, 1):
        np.maximum.at(out, ev[creases, col], length[creases])
    return out


# ----------------------------------------------------------------------------- the check
def _creases_at(cp: CreasePattern, v: int) -> tuple[int, ...]:
    return tuple(int(e) for e in cp.vertices_edges[v] if cp.edges_assignment[e] in ("M", "V", "U"))


def check(
    cp: CreasePattern,
    *,
    count_layer_orders: bool = False,
    limit: int = 10_000,
    kawasaki_tol_deg: float | None = None,
) -> CheckReport:
    """Is ``cp`` flat-foldable with its assignment? (See the module docstring.)

    Args:
        cp: the crease pattern.
        count_layer_orders: count the valid layer orders (else find one).
        limit: stop counting a component at this many orders (at least 1).
        kawasaki_tol_deg: one Kawasaki tolerance (degrees, > 0) for every vertex instead of
            the per-vertex one the file's precision gives.
    """
    if not limit >= 1:
        raise ValueError(f"limit must be at least 1, got {limit!r}")
    if kawasaki_tol_deg is not None and not (
        np.isfinite(kawasaki_tol_deg) and kawasaki_tol_deg > 0
    ):
        raise ValueError(f"kawasaki_tol_deg must be a positive number, got {kawasaki_tol_deg!r}")
    from .kernels import ahead_of_time

    with ahead_of_time():
        return _check(cp, count_layer_orders, int(limit), kawasaki_tol_deg)


def _check(
    cp: CreasePattern, count_layer_orders: bool, limit: int, kawasaki_tol_deg: float | None
) -> CheckReport:
    timings: dict[str, float] = {}
    if not cp.is_sheet:
        return CheckReport(
            flat_foldable=False,
            reason="not_a_sheet",
            violations=(Finding("not_a_sheet", detail={"message": "the pattern has no faces"}),),
            timings_ms=timings,
        )
    ef = cp.edges_faces
    inner = (ef[:, 0] >= 0) & (ef[:, 1] >= 0)
    piece = component_labels(cp.n_faces, ef[inner, 0], ef[inner, 1])
    if piece.max(initial=0) > 0:
        other = int(np.flatnonzero(piece != 0)[0])
        message = (
            f"the pattern is {int(piece.max()) + 1} separate pieces of paper (faces 0 and "
            f"{other} are not connected); check each piece on its own"
        )
        return CheckReport(
            flat_foldable=False,
            reason="not_a_sheet",
            violations=(Finding("not_a_sheet", faces=(0, other), detail={"message": message}),),
            timings_ms=timings,
        )
    from .constraints import FOLDED

    assign = cp.edges_assignment
    creases = np.isin(assign, FOLDED)

    # -- precision: the file's ε and the Kawasaki tolerance it gives each vertex
    t = time.perf_counter()
    ones = np.ones(cp.n_faces, dtype=np.int64)
    eps, k, _ = settled_eps(cp.vertices_coords, cp.edges_vertices, cp.edges_faces, ones)
    ev = cp.edges_vertices
    shortest = float(
        np.hypot(*(cp.vertices_coords[ev[:, 1]] - cp.vertices_coords[ev[:, 0]]).T).min()
    )
    if kawasaki_tol_deg is None:
        reach = _longest_crease(cp, creases)
        with np.errstate(divide="ignore"):
            implied = np.degrees(eps / (2.0 * reach))
        tol = np.maximum(EXACT_KAWASAKI_TOL_DEG, np.where(reach > 0, implied, 0.0))
    else:
        tol = np.full(cp.n_vertices, float(kawasaki_tol_deg))
    timings["precision"] = 1e3 * (time.perf_counter() - t)

    # -- local checks
    t = time.perf_counter()
    lc = local_checks(cp, kawasaki_tol_deg=tol)
    timings["local_checks"] = 1e3 * (time.perf_counter() - t)
    err = np.nan_to_num(lc.kawasaki_error_deg, nan=0.0)
    precision = Precision(
        shortest_edge=shortest,
        eps=float(eps),
        eps_exponent=int(k),
        kawasaki_max_error_deg=lc.kawasaki_max_error_deg,
        exact=bool((err <= EXACT_KAWASAKI_TOL_DEG).all()),
    )
    warnings = tuple(
        Finding(
            "kawasaki",
            vertex=v,
            edges=_creases_at(cp, v),
            detail={"error_deg": float(err[v]), "tol_deg": float(tol[v])},
        )
        for v in np.flatnonzero((err > EXACT_KAWASAKI_TOL_DEG) & (err <= tol)).tolist()
    )
    violations: list[Finding] = []
    for v in lc.odd_degree.tolist():
        violations.append(
            Finding("odd_degree", v, _creases_at(cp, v), detail={"degree": int(lc.degree[v])})
        )
    for v in lc.kawasaki_failures.tolist():
        violations.append(
            Finding(
                "kawasaki",
                v,
                _creases_at(cp, v),
                detail={"error_deg": float(err[v]), "tol_deg": float(tol[v])},
            )
        )
    for v in lc.maekawa_failures.tolist():
        es = _creases_at(cp, v)
        violations.append(
            Finding(
                "maekawa",
                v,
                es,
                detail={
                    "mountains": int(sum(assign[e] == "M" for e in es)),
                    "valleys": int(sum(assign[e] == "V" for e in es)),
                },
            )
        )
    earlier = (
        set(lc.odd_degree.tolist())
        | set(lc.kawasaki_failures.tolist())
        | set(lc.maekawa_failures.tolist())
    )
    blb = set(lc.big_little_big_failures.tolist())
    for v in sorted(blb | (set(lc.single_vertex_failures.tolist()) - earlier)):
        violations.append(
            Finding(
                "big_little_big",
                v,
                _creases_at(cp, v),
                detail={"test": "generalized rule" if v in blb else "crimp reduction"},
            )
        )

    def report(**kw: Any) -> CheckReport:
        return CheckReport(warnings=warnings, timings_ms=timings, **kw)

    if violations:
        return report(
            flat_foldable=False,
            reason=violations[0].check,
            violations=tuple(violations),
            precision=precision,
        )

    # -- global: fold from face 0 (within ε), then stack
    from .flat import flat_geometry
    from .layers import LayerSolver, build_layer_problem

    t = time.perf_counter()
    geometry = flat_geometry(cp, creases, root_face=0)
    closure = float(geometry.closure_error * cp.scale)
    timings["fold"] = 1e3 * (time.perf_counter() - t)
    exact_fold = geometry.closure_error <= EXACT_CLOSURE
    precision = Precision(
        **{**precision.to_dict(), "closure_error": closure, "exact": precision.exact and exact_fold}
    )
    if not exact_fold and closure > eps:
        return report(
            flat_foldable=False,
            reason="closure",
            violations=(
                Finding(
                    "closure",
                    int(geometry.worst_vertex),
                    detail={"error": float(geometry.closure_error), "eps": float(eps)},
                ),
            ),
            precision=precision,
        )
    t = time.perf_counter()
    orient = np.asarray(geometry.faces_orientation, dtype=np.int64)
    merge, merge_k, settled = settled_eps(
        geometry.vertices_coords, cp.edges_vertices, cp.edges_faces, orient
    )
    if not settled:  # counts change at every scale: the exact default
        merge, merge_k = max(1e-9 * cp.scale, 2.0 * closure), None
    precision = Precision(
        **{**precision.to_dict(), "merge_eps": float(merge), "merge_exponent": merge_k}
    )
    timings["merge_eps"] = 1e3 * (time.perf_counter() - t)
    t = time.perf_counter()
    try:
        problem = build_layer_problem(cp, geometry, assign, eps=merge)
    except ValueError as exc:  # the fold closes within ε but its layers are inconsistent
        return report(
            flat_foldable=False,
            reason="closure",
            violations=(Finding("closure", detail={"message": str(exc)}),),
            precision=precision,
        )
    timings["layer_setup"] = 1e3 * (time.perf_counter() - t)
    t = time.perf_counter()
    result = LayerSolver(problem).solve(count_limit=limit if count_layer_orders else 1)
    timings["layer_solve"] = 1e3 * (time.perf_counter() - t)
    if not result.satisfiable:
        return report(
            flat_foldable=False,
            reason="no_layer_order",
            violations=(
                Finding(
                    "layer_order",
                    faces=tuple(result.faces),
                    edges=tuple(result.edges),
                    detail={
                        "detail": result.reason,
                        "constraint": None
                        if result.conflict is None
                        else dict(result.conflict.__dict__),
                    },
                ),
            ),
            layer_orders=0,
            layer_problem=problem.counts(),
            precision=precision,
        )
    return report(
        flat_foldable=True,
        reason="ok",
        layer_orders=int(result.count) if count_layer_orders else None,
        layer_orders_limited=bool(result.limited) if count_layer_orders else False,
        components=tuple(int(c) for c in result.components) if count_layer_orders else None,
        layer_problem=problem.counts(),
        precision=precision,
    )
