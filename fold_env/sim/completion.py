"""Token compound ops (collapse, squash, petal, rabbit_ear, sink): minimal-change completion.

A token compound op names one *seed* crease; the simulator derives every other crease that
changes with it by one rule (SPEC §3, ``docs/ops.md``), never by per-model code:

1. **Values.** Every edge has a new crease value x ∈ {−180, 0, +180} (M, flat, V; paper
   sense). Its *domain*: the outline keeps its value; a creased edge (ρ > 0) may take any
   value; an uncreased edge (ρ = 0) stays flat for ``collapse``, ``petal`` and ``sink``
   (diagrams precrease their lines first) and may for ``squash`` and ``rabbit_ear`` fold
   only to the sense the CP's label z₀ gives it (a new crease is made where the pattern
   has one, with its sense; an F or U label gives it nothing to fold to). Letting a petal
   fold new creases too would let it run ahead (on the bird base's CP it also folds the
   back's kite lines, which agree with z₀).
2. **Cost.** d(x, z₀) is the distance of a value to the CP's label on the line
   −180 … 0 … +180 (0 equal, 1 one step, 2 opposite sense; U labels are neutral). A
   completion costs ``(Σ d(x'ₑ, z₀ₑ) − d(αₑ, z₀ₑ), #changed edges)``, compared
   lexicographically: first how much closer to the CP's labels it brings the state, then
   how few edges it changes. On a precreased square whose labels are the preliminary base,
   a diagonal seed so gives the preliminary base (the six half-lines), not "fold in half
   twice" (fewer edges, but two of them against the labels). On the final CP of a longer
   program the labels are the last state's: the preliminary base's outer midline pieces
   are F there (unfolded later by the petal folds) and cost 1 each, still less than any
   other completion from a diagonal.
3. **Propagation.** The seed must change (its values in cost order). Changes spread
   through vertices: each interior vertex reached by a changed edge takes one local
   assignment of all its edges (the decided ones kept) that folds flat on its own — even
   number of folded creases, Kawasaki, and the exact crimp test (Maekawa and
   big-little-big included, :func:`fold_env.cp.checks.single_vertex_flat_foldable`);
   every newly changed edge brings its other end into the frontier. Vertices are visited
   in the order they are reached, local assignments in cost order then by value, so the
   search is deterministic; it is a branch and bound on the cost above (an undecided edge
   can lower the cost at most by its best value). Edges no change reaches keep their value.
4. **Signature.** Each op accepts a completion only if its changes have the op's shape
   (:data:`SIGNATURES`, relative to the current state: which creases fold, unfold or flip,
   on how many lines of the folded model, sharing a vertex or not).
5. **Global check.** The best-cost candidate is refolded by
   :func:`fold_env.sim.compound.refold`: the face on the seed's other side (not ``side``)
   keeps its isometry, the geometry must close, a layer order must exist (old orders fixed
   or preferred as in a line-mode collapse). A candidate that fails is dropped and the
   search goes on with the next one.
   **Reduction.** The best candidate is then reduced to its *sub-completion* (each of its
   changed edges keeps its old value or takes the candidate's; every vertex flat, the
   signature, the refold as above) that moves the fewest creases *away* from their labels
   (Σ of the positive terms of the cost), then is closest to the labels, then changes the
   fewest edges. The cost of step 2 lets a completion trade away-moves for gains elsewhere,
   which a fold needs (the crane's preliminary base folds precreases that end flat) but
   which also lets it *bridge* to an unrelated part of the pattern (pinwheel: three creases
   moved off their labels let the other side's double squash come along). A bridge is a
   set of away-moves that the seed's own fold does not need, so dropping it leaves a
   sub-completion with fewer of them; a completion that moves nothing away from its
   labels is its own reduction (a box-pleated relief's collapse is not cut down to a
   single pleat).
6. **Caps.** At most ``nodes`` local assignments and ``checks`` refolds are tried, and a
   vertex may have at most ``vertex_options`` value combinations; past a cap the op fails
   with ``precondition`` naming the vertices where the search stood (no best-so-far is
   passed off as the minimum).

Speed (the search is unchanged by it): a vertex's local flat-foldability depends only on
its sector angles and edge values, so per CP the sectors are computed once and the
flat-folding value tuples of each vertex are tabulated (odd subsets, Kawasaki and Maekawa
failures never reach the crimp test); within a search a vertex's sorted options are
memoized by the values already decided on its edges.

The result is a :class:`~fold_env.sim.linefold.LineFoldOutcome`; on failure the state is
untouched and the reason typed (``precondition`` with the vertices where no local
assignment was left, or the refold's own reason for the best candidate).
"""

from __future__ import annotations

import itertools
import math
import weakref
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..cp.checks import DEFAULT_KAWASAKI_TOL_DEG, single_vertex_flat_foldable
from ..cp.pattern import CreasePattern
from .actions import Op, Side
from .completion_dfs import run_compiled
from .completion_dfs import supports as supports_compiled
from .compound import refold
from .linefold import LineFoldOutcome
from .reasons import Attribution, Reason
from .state import FoldState

__all__ = [
    "COMPOUND_OPS",
    "SIGNATURES",
    "Change",
    "SearchLimits",
    "changes_between",
    "clear_caches",
    "complete",
]

#: The token ops this module runs.
COMPOUND_OPS: tuple[Op, ...] = (Op.COLLAPSE, Op.SQUASH, Op.PETAL, Op.RABBIT_EAR, Op.SINK)

#: Ops that fold only creased edges (ρ > 0), as diagrams precrease before a collapse,
#: a petal fold or a sink; squash and rabbit_ear may also fold new creases.
PRECREASED_ONLY_OPS = frozenset({Op.COLLAPSE, Op.PETAL, Op.SINK})

_TOL = float(np.radians(DEFAULT_KAWASAKI_TOL_DEG))

#: Run the branch and bound as the compiled kernel (:mod:`fold_env.sim.completion_dfs`)
#: where it applies; False runs ``_Search._dfs``, the pure-Python recursion, everywhere
#: (the reference the tests compare the kernel with).
COMPILED_SEARCH = True


@dataclass(frozen=True)
class SearchLimits:
    """Caps of the completion search (see the module docstring, step 6).

    The bound prunes little on a long program's final CP (many edges are away from their
    labels), so proving the best completion is close to enumerating the reachable local
    assignments, and their number depends on the order the vertices are reached in, i.e.
    on the CP's indexing: the crane's petal fold needs about 13 000 – 29 000 of them
    depending on the symmetry. ``nodes`` leaves room above that (a symmetric instance must
    not fail where the identity succeeds). Refolds: after the first valid completion the
    search still refolds every cheaper candidate, and on a tessellation most of those
    bridge to another part of the pattern and have no layer order — the 5×4 Miura-ori's
    final collapse refolds 42 from every seed before its best is proven; ``checks``
    leaves room above that."""

    nodes: int = 60_000
    checks: int = 64
    vertex_options: int = 3**9


@dataclass(frozen=True)
class Change:
    """What a crease change does relative to a state (the input of a signature)."""

    folds: tuple[int, ...]  # flat -> ±180
    unfolds: tuple[int, ...]  # ±180 -> flat
    flips: tuple[int, ...]  # ±180 -> ∓180
    lines: int  # distinct lines of the changed edges in the folded model (before the op)
    folds_share_vertex: bool  # the newly folded edges have a common end

    @property
    def edges(self) -> tuple[int, ...]:
        return tuple(sorted((*self.folds, *self.unfolds, *self.flips)))


def changes_between(state: FoldState, alpha: np.ndarray) -> Change:
    """Classify the change from ``state.alpha`` to ``alpha`` (see :data:`SIGNATURES`)."""
    change = _change(state, alpha, None)
    assert change is not None
    return change


#: The ops whose signature reads ``Change.folds_share_vertex`` (the others never do, so a
#: search for them need not walk the fold lines: ``_change`` with their op skips it).
_READS_SHARE = frozenset({Op.SQUASH, Op.PETAL, Op.RABBIT_EAR})

#: Per op, a test on (#folds, #unfolds, #flips) that its signature implies (checked before
#: the lines are counted; most leaves of a search fail here).
_COUNTS: dict[Op, Callable[[int, int, int], bool]] = {
    Op.COLLAPSE: lambda f, u, x: True,
    Op.SQUASH: lambda f, u, x: f > 0 and u > 0 and x == 0,
    Op.PETAL: lambda f, u, x: f > 0 and u > 0 and x == 0,
    Op.RABBIT_EAR: lambda f, u, x: f >= 3 and u == 0 and x == 0,
    Op.SINK: lambda f, u, x: x > 0,
}


def _change(state: FoldState, alpha: np.ndarray, op: Op | None) -> Change | None:
    """:func:`changes_between`, or for a search of ``op`` (not None) only as much of it as
    the op's signature needs: None when the counts or the lines already rule the
    signature out (every signature needs at least two lines, so lines are counted up to
    two), and ``folds_share_vertex`` left False when the op's signature does not read it.
    The search uses it only as ``SIGNATURES[op](...)`` and for the changed edges, so the
    search's result is the same as with :func:`changes_between`."""
    a0 = state.alpha
    changed = np.flatnonzero(alpha != a0)
    folds = changed[(a0[changed] == 0) & (alpha[changed] != 0)]
    unfolds = changed[(a0[changed] != 0) & (alpha[changed] == 0)]
    flips = changed[a0[changed] * alpha[changed] < 0]
    if op is not None and not _COUNTS[op](len(folds), len(unfolds), len(flips)):
        return None
    cp = state.cp
    ends = state.vertices_folded[cp.edges_vertices[changed]]  # (k, 2, 2)
    lines: list[tuple[float, float, float]] = []
    tol = 1e-7 * cp.scale
    for p, q in ends:
        d = q - p
        n = np.array([-d[1], d[0]]) / np.hypot(*d)
        if n[0] < -1e-12 or (abs(n[0]) <= 1e-12 and n[1] < 0):
            n = -n
        c = float(n @ p)
        if not any(
            abs(n[0] - m0) <= 1e-7 and abs(n[1] - m1) <= 1e-7 and abs(c - c1) <= tol
            for m0, m1, c1 in lines
        ):
            lines.append((float(n[0]), float(n[1]), c))
            if op is not None and len(lines) == _MIN_LINES:
                break
    if op is not None and len(lines) < _MIN_LINES:
        return None
    need_share = op is None or op in _READS_SHARE
    share = need_share and bool(len(folds)) and _rays_from_one_vertex(cp, folds.tolist())
    return Change(
        folds=tuple(int(e) for e in folds),
        unfolds=tuple(int(e) for e in unfolds),
        flips=tuple(int(e) for e in flips),
        lines=len(lines),
        folds_share_vertex=share,
    )


def _cross2(u: np.ndarray, v: np.ndarray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def _rays_from_one_vertex(cp: CreasePattern, folds: list[int]) -> bool:
    """Whether some vertex v starts every folded crease: each folded edge lies on a straight
    run of folded edges from v (in the CP). A crease line is often cut into several edges
    by the lines crossing it (a rabbit ear's bisector crossed by other precreases), so
    "the folds share a vertex" must follow each line back to its end, not only its first
    edge."""
    xy = cp.vertices_coords
    ev = cp.edges_vertices
    tol = 1e-9 * cp.scale * cp.scale
    by_vertex: dict[int, list[int]] = {}
    for e in folds:
        for w in ev[e].tolist():
            by_vertex.setdefault(int(w), []).append(e)

    def reaches(v: int, e: int) -> bool:
        # Walk from e's end nearer v towards v along collinear folded edges.
        pv = xy[v]
        a, b = (int(w) for w in ev[e])
        for _ in range(len(folds) + 1):
            if v in (a, b):
                return True
            if abs(_cross2(xy[a] - pv, xy[b] - pv)) > tol:
                return False
            near = a if np.hypot(*(xy[a] - pv)) < np.hypot(*(xy[b] - pv)) else b
            nxt = None
            for f in by_vertex.get(near, []):
                c, d = (int(w) for w in ev[f])
                other = d if c == near else c
                if f != e and np.hypot(*(xy[other] - pv)) < np.hypot(*(xy[near] - pv)):
                    if abs(_cross2(xy[other] - pv, xy[near] - pv)) <= tol:
                        nxt = f
                        break
            if nxt is None:
                return False
            e, (a, b) = nxt, (int(w) for w in ev[nxt])
        return False

    candidates = sorted(by_vertex)
    return any(all(reaches(v, e) for e in folds) for v in candidates)


#: Ops whose signature needs the new folds to share a vertex (``folds_share_vertex``).
_ONE_VERTEX_OPS = frozenset({Op.SQUASH, Op.RABBIT_EAR})

_COLLINEAR: weakref.WeakKeyDictionary[CreasePattern, list[int]] = weakref.WeakKeyDictionary()


def _collinear_vertices(cp: CreasePattern) -> list[int]:
    """Per edge, the vertices on its line as a bitmask (bit v set: vertex v)."""
    got = _COLLINEAR.get(cp)
    if got is None:
        xy = cp.vertices_coords
        a, b = xy[cp.edges_vertices[:, 0]], xy[cp.edges_vertices[:, 1]]
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        rel = xy[None, :, :] - a[:, None, :]  # (E, V, 2)
        off = np.abs(d[:, None, 0] * rel[..., 1] - d[:, None, 1] * rel[..., 0])
        on = off <= 1e-9 * cp.scale * np.maximum(length, 1e-300)[:, None]
        weights = [1 << v for v in range(cp.n_vertices)]
        got = [sum(w for w, hit in zip(weights, row, strict=True) if hit) for row in on.tolist()]
        _COLLINEAR[cp] = got
    return got


#: Every signature below needs the changed edges on at least this many lines of the
#: folded model (a change along one line is a simple fold); ``_change`` relies on it.
_MIN_LINES = 2

#: Per op, which changes it accepts (documented with the canonical cases in docs/ops.md).
SIGNATURES: dict[Op, Callable[[Change], bool]] = {
    # Only precreased edges change (the domain), and not along one line: not a simple fold.
    Op.COLLAPSE: lambda c: c.lines >= 2,
    # A flap opened and flattened: new creases meeting at one vertex fold, the spine and a
    # hinge unfold, nothing flips (house: V, V at (1/4, 1/2); x = 1/4 below and y = 1/2 F).
    Op.SQUASH: lambda c: (
        c.lines >= 2 and bool(c.folds) and bool(c.unfolds) and not c.flips and c.folds_share_vertex
    ),
    # Two squashes at once: kite creases and hinge fold (no common vertex), outer pieces
    # of the old folds unfold, nothing flips (bird base).
    Op.PETAL: lambda c: (
        c.lines >= 2
        and bool(c.folds)
        and bool(c.unfolds)
        and not c.flips
        and not c.folds_share_vertex
    ),
    # A triangle's bisectors and the ear's spine: only folds, at least three, at one vertex.
    Op.RABBIT_EAR: lambda c: (
        c.lines >= 2
        and len(c.folds) >= 3
        and not c.unfolds
        and not c.flips
        and c.folds_share_vertex
    ),
    # A point pushed in: the creases inside the ring flip.
    Op.SINK: lambda c: c.lines >= 2 and bool(c.flips),
}


def _zval(z: str) -> float | None:
    return {"V": 180.0, "M": -180.0, "F": 0.0, "B": 0.0}.get(z)


def _dist(x: float, zv: float | None) -> int:
    """d(x, z₀): steps between a value and the label on M – flat – V (U: neutral)."""
    return 0 if zv is None else round(abs(x - zv) / 180.0)


@dataclass
class _VertexTables:
    """Per-CP data of the local test (geometry only, shared by every search on the CP)."""

    inc: list[tuple[int, ...]]  # incident edges, in the CP's (angular) order
    angles: list[list[float]]  # direction of each incident edge from the vertex
    flat: dict[tuple[int, tuple[float, ...]], bool]  # (vertex, values) -> folds flat
    tables: dict[int, list[tuple[float, ...]]]  # vertex -> every value tuple folding flat
    #: vertex -> ``tables[v]`` as a (n, degree) array (filtered by domain in numpy)
    arrays: dict[int, np.ndarray] = field(default_factory=dict)
    #: :meth:`_Search._options` results shared by every search on the CP, keyed by all
    #: they depend on (see there)
    options: dict[tuple, list | None] = field(default_factory=dict)


#: Per CP: its :class:`_VertexTables`. A vertex's local flat-foldability depends only on
#: its sector angles and the values of its edges, so the memo is valid for every state and
#: op on the CP (grounding and the data engine run many searches on one CP).
_TABLES: weakref.WeakKeyDictionary[CreasePattern, _VertexTables] = weakref.WeakKeyDictionary()


def _tables(cp: CreasePattern) -> _VertexTables:
    got = _TABLES.get(cp)
    if got is None:
        coords = cp.vertices_coords
        ev = cp.edges_vertices
        inc_all: list[tuple[int, ...]] = []
        angles: list[list[float]] = []
        for v in range(cp.n_vertices):
            inc = cp.vertices_edges[v]
            other = np.where(ev[inc, 0] == v, ev[inc, 1], ev[inc, 0])
            d = coords[other] - coords[v]
            inc_all.append(tuple(int(e) for e in inc))
            angles.append(np.arctan2(d[:, 1], d[:, 0]).tolist())
        got = _TABLES[cp] = _VertexTables(inc_all, angles, {}, {})
    return got


#: Vertices of higher degree enumerate their local assignments from the product of their
#: edges' domains (a table over all 3^degree values would be too large to build).
_TABLE_MAX_DEGREE = 12

_MISS = object()


def _flat_table(tab: _VertexTables, v: int) -> list[tuple[float, ...]]:
    """Every value tuple of ``v``'s edges (−180 / 0 / +180 each) that folds flat at ``v``.

    Built from the subsets of folded edges: an odd subset never folds flat, and a labelling
    of an even one can only pass the crimp test if |#M − #V| = 2 (each crimp removes one M
    and one V and two equal labels remain), so only those labellings are tested, with the
    same :func:`single_vertex_flat_foldable` call (same sectors) as :meth:`_Search._flat_ok`
    — the table holds exactly the tuples it accepts."""
    got = tab.tables.get(v)
    if got is not None:
        return got
    ang = tab.angles[v]
    deg = len(ang)
    out: list[tuple[float, ...]] = [tuple(0.0 for _ in range(deg))]
    for k in range(2, deg + 1, 2):
        for folded in itertools.combinations(range(deg), k):
            sectors = [(ang[folded[(i + 1) % k]] - ang[folded[i]]) % (2 * np.pi) for i in range(k)]
            s = [float(x) for x in sectors]
            if abs(sum(x if i % 2 == 0 else -x for i, x in enumerate(s))) / 2 > _TOL:
                continue  # Kawasaki fails whatever the labels (the test's first check)
            for n_m in (k // 2 - 1, k // 2 + 1):
                for ms in itertools.combinations(range(k), n_m):
                    labels = ["V"] * k
                    for i in ms:
                        labels[i] = "M"
                    if single_vertex_flat_foldable(sectors, labels, tol=_TOL):
                        values = [0.0] * deg
                        for i, lab in zip(folded, labels, strict=True):
                            values[i] = 180.0 if lab == "V" else -180.0
                        out.append(tuple(values))
    tab.tables[v] = out
    tab.arrays[v] = np.asarray(out, dtype=float).reshape(len(out), deg)
    return out


#: What :func:`_domains` gives: every edge's value, domain and costs, the least costs, and
#: an empty memo of :meth:`_Search._local_key` (which reads only those).
_Domains = tuple[list[float], list[tuple[float, ...]], list[dict[float, int]], list[int], dict]


def _within_domains(state: FoldState, within: np.ndarray) -> _Domains:
    """The reduction pass's values and costs (module docstring, step 5): each edge keeps
    its value or takes ``within``'s; away-moves first, then the label cost, as one
    integer (|Σ label cost| < away_weight)."""
    cp = state.cp
    alpha, z0, w = state.alpha.tolist(), cp.edges_assignment.tolist(), within.tolist()
    away_weight = 4 * cp.n_edges + 1  # > the largest difference of two label costs
    domain, cost = [], []
    for e in range(cp.n_edges):
        a = float(alpha[e])
        zv = _zval(z0[e])
        dom_w = (a, float(w[e])) if w[e] != a else (a,)
        domain.append(dom_w)
        base = {x: _dist(x, zv) - _dist(a, zv) for x in dom_w}
        cost.append({x: away_weight * max(0, c) + c for x, c in base.items()})
    return alpha, domain, cost, [min(0, min(c.values())) for c in cost], {}


#: :func:`_domains` of the last few states, by state identity (the entry holds the state,
#: so its id cannot be reused while the entry lives): the env's probes and the data
#: engine search many seeds and ops on one state, and the values and costs depend only on
#: the state and on whether the op folds precreased creases only. The lists are read
#: only; the dict is :meth:`_Search._local_key`'s memo.
_DOMAINS: OrderedDict[tuple[int, bool], tuple[FoldState, _Domains]] = OrderedDict()
_DOMAIN_STATES = 8


def _domains(state: FoldState, precreased_only: bool) -> _Domains:
    """Every edge's current value, its domain in cost order, the cost of each value and
    the least (most negative) cost (module docstring, steps 1 and 2)."""
    key = (id(state), precreased_only)
    hit = _DOMAINS.get(key)
    if hit is not None and hit[0] is state:
        return hit[1]
    cp = state.cp
    alpha, rho, z0 = state.alpha.tolist(), state.rho.tolist(), cp.edges_assignment.tolist()
    boundary = cp.edges_is_boundary.tolist()
    domain, cost = [], []
    # an edge's domain and costs depend only on these (its value with its sign: a -0.0
    # is carried into the domain as it is), so edges alike share one computation
    alike: dict[tuple, tuple[tuple[float, ...], dict[float, int]]] = {}
    for e in range(cp.n_edges):
        a = float(alpha[e])
        kind = (a, math.copysign(1.0, a), boundary[e], rho[e] > 0, z0[e])
        same = alike.get(kind)
        if same is None:
            zv = _zval(z0[e])
            if boundary[e] or z0[e] == "B":
                dom: tuple[float, ...] = (a,)
            elif rho[e] > 0:
                dom = (-180.0, 0.0, 180.0)
            elif precreased_only or zv is None or zv == 0.0:
                dom = (a,)
            else:
                dom = (a, zv) if a != zv else (a,)
            c = {x: _dist(x, zv) - _dist(a, zv) for x in dom}
            same = alike[kind] = (tuple(sorted(dom, key=lambda x, c=c, a=a: (c[x], x != a, x))), c)
        domain.append(same[0])
        cost.append(same[1])
    got = (alpha, domain, cost, [min(0, min(c.values())) for c in cost], {})
    _DOMAINS[key] = (state, got)
    while len(_DOMAINS) > _DOMAIN_STATES:
        try:
            _DOMAINS.popitem(last=False)
        except KeyError:  # emptied meanwhile by another thread
            break
    return got


#: Past this many entries a CP's shared options memo is cleared (a bound on memory; the
#: memo only saves time).
_OPTIONS_MEMO_MAX = 200_000


@dataclass
class _Search:
    state: FoldState
    op: Op
    seed: int
    root: int
    limits: SearchLimits
    verify: bool
    #: the reduction pass (step 5b): each edge keeps its value or takes this one, at no cost
    within: np.ndarray | None = None
    domain: list[tuple[float, ...]] = field(default_factory=list)
    cost: list[dict[float, int]] = field(default_factory=list)
    nodes: int = 0
    checks: int = 0
    capped: bool = False
    stuck: set[int] = field(default_factory=set)
    best: tuple[int, int] | None = None
    best_out: LineFoldOutcome | None = None
    best_alpha: np.ndarray | None = None
    first_fail: LineFoldOutcome | None = None
    frontier: list[int] = field(default_factory=list)
    #: stop a vertex's option loop at the first option past the bound (the same nodes,
    #: counts and result as trying them all; False only in the test that checks that)
    skip_ahead: bool = True

    def __post_init__(self) -> None:
        st, cp = self.state, self.state.cp
        if self.within is None:
            got = _domains(st, self.op in PRECREASED_ONLY_OPS)
        else:
            got = _within_domains(st, self.within)
        # _vkeys: _local_key's memo, shared by the searches that share these values
        self.alpha, self.domain, self.cost, self.neg, self._vkeys = got
        self.interior = (~cp.vertices_is_boundary).tolist()
        self.ends = cp.edges_vertices.tolist()
        self.tab = _tables(cp)
        self.vedges = self.tab.inc
        self.angles = self.tab.angles
        self._local = self.tab.flat
        self._opts: dict[tuple[int, tuple[float | None, ...]], list | None] = {}
        self._in_frontier: set[int] = set()
        # Ops whose signature needs every new fold on a ray from one vertex prune a branch
        # as soon as no vertex lies on the lines of all its new folds (exact: the folds of
        # a branch only grow). Without it a rabbit ear on a busy CP enumerates completions
        # that also fold unrelated labelled lines and hits the node cap before any passes.
        self.on_line: list[int] | None = (
            _collinear_vertices(cp) if self.op in _ONE_VERTEX_OPS else None
        )
        self.centres = -1  # bitmask of the vertices still possible (all)

    # -------------------------------------------------------------- local test
    def _flat_ok(self, v: int, values: tuple[float, ...]) -> bool:
        key = (v, values)
        hit = self._local.get(key)
        if hit is not None:
            return hit
        folded = [i for i, x in enumerate(values) if x != 0.0]
        ok = True
        if folded:
            if len(folded) % 2:
                ok = False
            else:
                ang = self.angles[v]
                sectors = [
                    (ang[folded[(k + 1) % len(folded)]] - ang[folded[k]]) % (2 * np.pi)
                    for k in range(len(folded))
                ]
                labels = ["V" if values[i] > 0 else "M" for i in folded]
                ok = single_vertex_flat_foldable(sectors, labels, tol=_TOL)
        self._local[key] = ok
        return ok

    def _options(
        self, v: int, assign: dict[int, float]
    ) -> list[tuple[int, int, tuple[float, ...]]] | None:
        """The local assignments of ``v`` that fold flat, keep the decided edges, in cost
        order (then fewer changes, more folded, by value); None past the size cap.
        Memoized by the decided values of ``v``'s edges (costs count undecided edges only,
        so they depend on nothing else)."""
        inc = self.vedges[v]
        pattern = tuple(map(assign.get, inc))
        key = (v, pattern)
        hit = self._opts.get(key, _MISS)
        if hit is not _MISS:
            return hit  # type: ignore[return-value]
        # The result depends only on the vertex, the decided values, and its edges'
        # domains, costs and current values (and the size cap): with those as the key it
        # is shared by every search on the CP — the data engine and grounding run many
        # searches on one state (other seeds, sides, ops) and on its successors.
        shared = (v, pattern, self._local_key(v), self.limits.vertex_options)
        hit = self.tab.options.get(shared, _MISS)
        if hit is not _MISS:
            self._opts[key] = hit  # type: ignore[assignment]
            return hit  # type: ignore[return-value]
        doms = [
            (p,) if p is not None else self.domain[e] for e, p in zip(inc, pattern, strict=True)
        ]
        size = 1
        for d in doms:
            size *= len(d)
        out: list[tuple[int, int, tuple[float, ...]]] | None = []
        if size > self.limits.vertex_options:
            out = None
        else:
            assert out is not None
            if len(inc) <= _TABLE_MAX_DEGREE and size > 16:
                # the table's tuples whose every value lies in its edge's domain, in
                # table order (a numpy filter of the same test)
                table = _flat_table(self.tab, v)
                arr = self.tab.arrays[v]
                ok = np.ones(len(table), dtype=bool)
                for j, d in enumerate(doms):
                    if len(d) < 3:
                        ok &= np.isin(arr[:, j], d)
                combos = (table[i] for i in np.flatnonzero(ok).tolist())
            else:
                combos = (t for t in itertools.product(*doms) if self._flat_ok(v, t))
            cost, alpha = self.cost, self.alpha
            for values in combos:
                dc = dn = 0
                for e, x, p in zip(inc, values, pattern, strict=True):
                    if p is None:
                        dc += cost[e][x]
                        dn += x != alpha[e]
                out.append((dc, dn, values))
            out.sort(key=lambda t: (t[0], t[1], tuple(-abs(x) for x in t[2]), t[2]))
        self._opts[key] = out
        if len(self.tab.options) > _OPTIONS_MEMO_MAX:
            self.tab.options.clear()
        self.tab.options[shared] = out
        return out

    def _local_key(self, v: int) -> tuple:
        """What :meth:`_options` reads about ``v``'s edges besides the decided values:
        their domains, costs and current values (memoized per search)."""
        got = self._vkeys.get(v)
        if got is None:
            inc = self.vedges[v]
            got = self._vkeys[v] = (
                tuple(self.domain[e] for e in inc),
                tuple(tuple(sorted(self.cost[e].items())) for e in inc),
                # as bytes: -0.0 and 0.0 are equal as tuple items but must not share
                # an entry (a value may be carried into the result's α)
                np.asarray([self.alpha[e] for e in inc], dtype=float).tobytes(),
            )
        return got

    # -------------------------------------------------------------- search
    def run(self) -> None:
        if COMPILED_SEARCH and supports_compiled(self):
            run_compiled(self)  # the same walk as _dfs below, compiled
            return
        cp = self.state.cp
        seed = self.seed
        rest = sum(self.neg) - self.neg[seed]
        for x in self.domain[seed]:
            if x == self.alpha[seed] or self.capped:
                continue
            assign = {seed: x}
            self.frontier = [int(v) for v in cp.edges_vertices[seed] if self.interior[v]]
            self._in_frontier = set(self.frontier)
            self.centres = -1
            if self.on_line is not None and self.alpha[seed] == 0.0:
                self.centres = self.on_line[seed]
            self._dfs(assign, 0, self.cost[seed][x], 1, rest)

    def _dfs(self, assign: dict[int, float], i: int, dc: int, dn: int, rest: int) -> None:
        # The hot loop of every compound op (the data engine's perturbations and the env's
        # probes spend most of their time here): attributes read once into locals, node
        # counting and visiting order exactly as written in the module docstring.
        if self.capped:
            return
        best = self.best
        if best is not None and (dc + rest, dn) >= best:
            return
        frontier = self.frontier
        if i == len(frontier):
            self._leaf(assign, dc, dn)
            return
        v = frontier[i]
        opts = self._options(v, assign)
        if not opts:
            if opts is None:
                self.capped = True
            self.stuck.add(v)
            return
        inc = self.vedges[v]
        ends, interior, alpha, neg = self.ends, self.interior, self.alpha, self.neg
        in_frontier = self._in_frontier
        new = [k for k, e in enumerate(inc) if e not in assign]
        new_edges = [inc[k] for k in new]
        on_line, centres = self.on_line, self.centres
        max_nodes = self.limits.nodes
        drest = 0
        for e in new_edges:
            drest += neg[e]
        rest_after = rest - drest
        dfs = self._dfs
        i1 = i + 1
        skip = self.skip_ahead
        for idx, (odc, odn, values) in enumerate(opts):
            self.nodes += 1
            if self.nodes > max_nodes:
                self.capped = True
                self.stuck.add(v)
                return
            best = self.best
            if skip and best is not None and (dc + odc + rest_after, dn + odn) >= best:
                # The child would return at its bound, and so would every later one: the
                # options come in cost order, so their bounds only grow. Count them as
                # the plain loop does (one node each, the cap as it would fall) and stop.
                left = len(opts) - idx - 1
                if self.nodes + left > max_nodes:
                    self.nodes = max_nodes + 1
                    self.capped = True
                    self.stuck.add(v)
                    return
                self.nodes += left
                break
            if on_line is not None:
                mask = centres
                for k in new:
                    e = inc[k]
                    if values[k] != 0.0 and alpha[e] == 0.0:
                        mask &= on_line[e]
                if mask == 0:
                    continue  # the new folds have no common vertex: not the op's shape
                self.centres = mask
            pushed = 0
            for k in new:
                e = inc[k]
                x = values[k]
                assign[e] = x
                if x != alpha[e]:
                    for w in ends[e]:
                        if w != v and interior[w] and w not in in_frontier:
                            frontier.append(w)
                            in_frontier.add(w)
                            pushed += 1
            dfs(assign, i1, dc + odc, dn + odn, rest_after)
            for _ in range(pushed):
                in_frontier.discard(frontier.pop())
            for e in new_edges:
                del assign[e]
            self.centres = centres
            if self.capped:
                return

    def _leaf(self, assign: dict[int, float], dc: int, dn: int) -> None:
        if self.best is not None and (dc, dn) >= self.best:
            return  # the bound let it through (unreached edges count in it), the cost not
        alpha = np.asarray(self.alpha, dtype=float).copy()
        for e, x in assign.items():
            alpha[e] = x
        self._leaf_alpha(alpha, dc, dn)

    def _leaf_alpha(self, alpha: np.ndarray, dc: int, dn: int) -> None:
        """A complete assignment within the bound (``alpha``: every edge's new value):
        the op's signature, then the refold; a valid one is the new best."""
        change = _change(self.state, alpha, self.op)
        if change is None or not SIGNATURES[self.op](change):
            return
        self.checks += 1
        if self.checks > self.limits.checks:
            self.capped = True
            return
        out = _refold_memo(
            self.state, alpha, self.root, np.asarray(change.edges, dtype=np.int64), self.verify
        )
        if out.valid:
            self.best, self.best_out, self.best_alpha = (dc, dn), out, alpha
        elif self.first_fail is None:
            self.first_fail = out


#: Refold results of the last few states searched from, by state identity (the entry
#: holds the state, so its id cannot be reused while the entry lives). Searches from one
#: state refold the same candidates again: the sub-completion pass (5b) re-checks the best
#: one, and other seeds, sides and ops at that state (the data engine's perturbations,
#: grounding's trials) reach the same completions. ``refold`` is deterministic and its
#: outcome an immutable value, so a repeat is looked up.
_REFOLDS: OrderedDict[int, tuple[FoldState, dict[tuple, LineFoldOutcome]]] = OrderedDict()
_REFOLD_STATES = 8
_REFOLDS_PER_STATE = 4096


def clear_caches() -> None:
    """Drop the memoized refolds and every CP's shared search options (they only save
    time: results are the same with them or without; tests compare both)."""
    _REFOLDS.clear()
    _DOMAINS.clear()
    for tab in list(_TABLES.values()):
        tab.options.clear()


def _refold_memo(
    state: FoldState, alpha: np.ndarray, root: int, hinges: np.ndarray, verify: bool
) -> LineFoldOutcome:
    entry = _REFOLDS.get(id(state))
    if entry is None or entry[0] is not state:
        entry = (state, {})
        _REFOLDS[id(state)] = entry
        while len(_REFOLDS) > _REFOLD_STATES:
            _REFOLDS.popitem(last=False)
    else:
        try:
            _REFOLDS.move_to_end(id(state))
        except KeyError:  # evicted meanwhile by another thread: the entry still works
            pass
    memo = entry[1]
    key = (alpha.tobytes(), root, hinges.tobytes(), verify)
    out = memo.get(key)
    if out is None:
        out = refold(state, alpha, root=root, hinges=hinges, verify=verify)
        if len(memo) < _REFOLDS_PER_STATE:
            memo[key] = out
    return out


def complete(
    state: FoldState,
    seed: int,
    op: Op,
    side: Side,
    *,
    limits: SearchLimits | None = None,
    verify: bool = True,
) -> LineFoldOutcome:
    """Run the token compound op ``op`` from crease ``seed`` (see the module docstring).

    ``side`` names the paper that moves: the face of the seed on the other side keeps its
    isometry. Deterministic and side-effect free; the outcome's ``hinges`` are the changed
    edges."""
    cp = state.cp
    if op not in SIGNATURES:
        return _fail(Reason.BAD_TOKEN, f"{op} is not a compound op")
    if cp.edges_is_boundary[seed] or cp.edges_assignment[seed] == "B":
        return _fail(Reason.EDGE_NOT_CREASE, "the seed edge is the paper's outline", edges=(seed,))
    if op in PRECREASED_ONLY_OPS and state.rho[seed] <= 0:
        return _fail(
            Reason.PRECONDITION,
            f"{op} folds only precreased creases: the seed is not creased",
            edges=(seed,),
        )
    root = int(cp.edges_faces[seed, 1 if side is Side.LEFT else 0])
    search = _Search(state, op, seed, root, limits or SearchLimits(), verify)
    if len(search.domain[seed]) < 2:
        return _fail(
            Reason.PRECONDITION,
            "the seed cannot change: it is not creased and the pattern gives it no sense",
            edges=(seed,),
        )
    search.run()
    if search.capped:
        return _fail(
            Reason.PRECONDITION,
            f"{op}: the completion search reached its cap ({search.nodes} local assignments, "
            f"{search.checks} refolds) before proving the best completion",
            vertices=tuple(sorted(search.stuck | set(search.frontier))),
            edges=(seed,),
        )
    if search.best_out is not None:
        assert search.best_alpha is not None
        # Step 5, reduction: the sub-completion of the best one (same values on a subset
        # of its changed edges) with the fewest away-moves, then the lowest cost, then
        # the fewest changes; the best one itself if no smaller one is as good.
        sub = _Search(state, op, seed, root, limits or SearchLimits(), verify, search.best_alpha)
        sub.run()
        if sub.capped:
            return _fail(
                Reason.PRECONDITION,
                f"{op}: the search for the smallest sub-completion reached its cap "
                f"({sub.nodes} local assignments, {sub.checks} refolds)",
                vertices=tuple(sorted(sub.stuck | set(sub.frontier))),
                edges=(seed,),
            )
        return sub.best_out if sub.best_out is not None else search.best_out
    if search.first_fail is not None:
        att = search.first_fail.attribution or Attribution()
        return LineFoldOutcome(
            False,
            search.first_fail.reason,
            attribution=Attribution(
                vertices=att.vertices,
                edges=att.edges,
                faces=att.faces,
                message=f"{op}: no completion of the seed refolds ({att.message})",
            ),
        )
    return _fail(
        Reason.PRECONDITION,
        f"{op}: no completion of the seed has the op's signature and folds flat at every "
        "vertex it reaches",
        vertices=tuple(sorted(search.stuck)),
        edges=(seed,),
    )


def _fail(
    reason: Reason,
    message: str,
    *,
    vertices: tuple[int, ...] = (),
    edges: tuple[int, ...] = (),
) -> LineFoldOutcome:
    return LineFoldOutcome(
        False,
        reason,
        attribution=Attribution(vertices=vertices, edges=edges, message=message),
    )
