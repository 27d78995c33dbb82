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
merged and a point within ``eps`` of a segment's interior splits it. The arrangement is
built by compiled kernels (:mod:`fold_env.sim.arrangement`); the constraints below are
read off it in numpy (no Python loop over pairs of anything).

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

import numpy as np

from ..cp.pattern import CreasePattern
from .arrangement import Arrangement, _find, build_arrangement
from .flat import FlatGeometry
from .kernels import compiled, helper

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


# ----------------------------------------------------------------------------- helpers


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
    taco constraints already keep acyclic (the kernel's transitivity pass); the solution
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
    codes = np.asarray(assign, dtype="U1").view(np.uint32).astype(np.int64)
    (
        pairs,
        kinds,
        faces,
        lit_var,
        lit_sign,
        source_edges,
        unit_var,
        unit_value,
        unit_edge,
        n_trans_all,
        status,
        bad_x,
        bad_y,
    ) = compiled(_layer_constraints)(
        arr.inc_segment,
        arr.inc_edge,
        arr.inc_side,
        np.ascontiguousarray(ef, dtype=np.int64),
        codes,
        orient,
        arr.segments_cells,
        arr.cells_offsets,
        arr.cells_faces,
        n_f,
        bool(reduce_transitivity),
        _LIT_POS,
        _LIT_N,
        DENSE_KEYS,
    )
    if status:
        raise ValueError(
            f"faces {int(bad_x)} and {int(bad_y)} take part in a constraint but do not "
            "overlap (inconsistent folded geometry?)"
        )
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
        unit_var=unit_var,
        unit_value=unit_value,
        unit_edge=unit_edge,
        arrangement=arr,
        eps=float(eps),
        n_transitivity_all=int(n_trans_all),
        timings_ms={"arrangement": 1e3 * (t1 - t0), "constraints": 1e3 * (t2 - t1)},
    )


# ----------------------------------------------------------------------------- kernel
# The families read off the arrangement in one compiled pass (numba, see
# :mod:`fold_env.sim.kernels`). It makes the constraints of the vectorized numpy code it
# replaced, in the same order (``tests/sim/reference_layer_problem.py`` keeps that code;
# ``tests/sim/test_arrangement.py`` compares them): per family, in the order of the
# numpy passes, rows sorted by their (edge, edge) or (edge, face) key, the first
# incidence of each key standing for it.

#: Literal positions per family, padded: ``(4, MAX_LITERALS, 2)``, and their counts.
_LIT_POS = np.zeros((4, MAX_LITERALS, 2), dtype=np.int64)
for _k, _lits in enumerate(LITERALS):
    _LIT_POS[_k, : len(_lits)] = _lits
_LIT_N = np.array([len(x) for x in LITERALS], dtype=np.int64)


#: Key spaces up to this size get direct tables and marks (numba's sort and many binary
#: searches cost more than filling them); read on every build, so tests can lower it to
#: run the sorted-search paths.
DENSE_KEYS = 1 << 22


@helper
def _combo_keys(offsets: np.ndarray, faces: np.ndarray, r: int, n_f: int, dense: int) -> np.ndarray:
    """Sorted unique r-subsets (r = 2, 3) of the faces sharing a cell, in base n_f."""
    total = 0
    for c in range(len(offsets) - 1):
        n = offsets[c + 1] - offsets[c]
        total += n * (n - 1) // 2 if r == 2 else n * (n - 1) * (n - 2) // 6
    keys = np.empty(total, dtype=np.int64)
    w = 0
    for c in range(len(offsets) - 1):
        lo, hi = offsets[c], offsets[c + 1]
        for x in range(lo, hi):
            for y in range(x + 1, hi):
                if r == 2:
                    keys[w] = faces[x] * n_f + faces[y]
                    w += 1
                else:
                    for z in range(y + 1, hi):
                        keys[w] = (faces[x] * n_f + faces[y]) * n_f + faces[z]
                        w += 1
    space = n_f**r
    if space > dense:
        return np.unique(keys)
    mark = np.zeros(space, dtype=np.bool_)
    n = 0
    for k in keys:
        if not mark[k]:
            mark[k] = True
            n += 1
    out = np.empty(n, dtype=np.int64)
    w = 0
    for k in range(space):
        if mark[k]:
            out[w] = k
            w += 1
    return out


@helper
def _key_table(keys: np.ndarray, space: int, dense: int) -> np.ndarray:
    """For sorted distinct keys below ``space``: a direct table key -> index (-1: none),
    or an empty array when the space is too large for one (:func:`_key_at` searches)."""
    if space > dense:
        return np.empty(0, dtype=np.int64)
    table = np.full(space, -1, dtype=np.int64)
    for k in range(len(keys)):
        table[keys[k]] = k
    return table


@helper
def _key_at(table: np.ndarray, keys: np.ndarray, x: int) -> int:
    """The index of ``x`` among the sorted ``keys`` (-1: absent), by :func:`_key_table`'s
    table or, without one, binary search."""
    if len(table):
        return table[x]
    k = _lower_bound(keys, x)
    return k if k < len(keys) and keys[k] == x else -1


@helper
def _first_per_key(keys: np.ndarray) -> np.ndarray:
    """Positions of the first occurrence of each distinct key, in increasing key order."""
    order = np.argsort(keys, kind="mergesort")
    out = np.empty(len(keys), dtype=np.int64)
    n = 0
    for s in range(len(keys)):
        if s == 0 or keys[order[s]] != keys[order[s - 1]]:
            out[n] = order[s]
            n += 1
    return out[:n]


@helper
def _lower_bound(a: np.ndarray, x: int) -> int:
    """``np.searchsorted(a, x)`` of a sorted array (numba's is much slower per call)."""
    lo, hi = 0, len(a)
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@helper
def _sorted3(a: int, b: int, c: int, n_f: int) -> int:
    """The key of the triple of faces (a, b, c), sorted, in base n_f."""
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
    if a > b:
        a, b = b, a
    return (a * n_f + b) * n_f + c


def _layer_constraints(
    inc_s: np.ndarray,
    inc_e: np.ndarray,
    side: np.ndarray,
    ef: np.ndarray,
    assign: np.ndarray,
    orient: np.ndarray,
    segments_cells: np.ndarray,
    cells_offsets: np.ndarray,
    cells_faces: np.ndarray,
    n_f: int,
    reduce_transitivity: bool,
    lit_pos: np.ndarray,
    lit_n: np.ndarray,
    dense_limit: int,
):
    """The variables, the four families, their literals and the M/V unit constraints.
    ``assign``: the edges' assignment letters as code points. Returns the arrays of
    :class:`LayerProblem`, the full transitivity count, and (status, x, y): status 1 when
    faces x, y take part in a constraint but do not overlap (2: in a unit constraint)."""
    n_e = ef.shape[0]
    pair_keys = _combo_keys(cells_offsets, cells_faces, 2, n_f, dense_limit)
    n_p = len(pair_keys)
    pair_of = _key_table(pair_keys, n_f * n_f, dense_limit)
    pairs = np.empty((n_p, 2), dtype=np.int64)
    for k in range(n_p):
        pairs[k, 0], pairs[k, 1] = pair_keys[k] // n_f, pair_keys[k] % n_f

    # interior incidences (outline B and cut C edges join nothing); sorted by segment
    keep = np.empty(len(inc_s), dtype=np.int64)
    n_i = 0
    for r in range(len(inc_s)):
        e = inc_e[r]
        if ef[e, 0] >= 0 and ef[e, 1] >= 0 and assign[e] != 66 and assign[e] != 67:
            keep[n_i] = r
            n_i += 1
    s_ = np.empty(n_i, dtype=np.int64)
    e_ = np.empty(n_i, dtype=np.int64)
    s0 = np.empty(n_i, dtype=np.int64)
    fa = np.empty(n_i, dtype=np.int64)
    fb = np.empty(n_i, dtype=np.int64)
    taco = np.empty(n_i, dtype=np.bool_)
    for x in range(n_i):
        r = keep[x]
        s_[x], e_[x], s0[x] = inc_s[r], inc_e[r], side[r, 0]
        fa[x], fb[x] = ef[e_[x], 0], ef[e_[x], 1]
        taco[x] = side[r, 0] == side[r, 1]

    # edge x edge on a common segment: the first incidence pair of each edge pair. The
    # incidences come sorted by (segment, edge), so one segment's are a run in which the
    # edges ascend: the pairs e_[i] < e_[j] of a run are those with j after i.
    run_end = np.empty(n_i, dtype=np.int64)
    for x in range(n_i - 1, -1, -1):
        run_end[x] = run_end[x + 1] if x + 1 < n_i and s_[x + 1] == s_[x] else x + 1
    n_pp = 0
    for i in range(n_i):
        n_pp += run_end[i] - i - 1
    pi = np.empty(n_pp, dtype=np.int64)
    pj = np.empty(n_pp, dtype=np.int64)
    pk = np.empty(n_pp, dtype=np.int64)
    n_pp = 0
    for i in range(n_i):
        for j in range(i + 1, run_end[i]):
            pi[n_pp], pj[n_pp], pk[n_pp] = i, j, e_[i] * n_e + e_[j]
            n_pp += 1
    first = _first_per_key(pk[:n_pp])
    ii = pi[first]
    jj = pj[first]
    n_ee = len(ii)

    # edge x face: faces covering both cells of a segment the edge lies on
    n_s = segments_cells.shape[0]
    sp_off = np.zeros(n_s + 1, dtype=np.int64)
    cap = 0
    for s in range(n_s):
        cl = segments_cells[s, 0]
        if cl >= 0 and segments_cells[s, 1] >= 0:
            cap += cells_offsets[cl + 1] - cells_offsets[cl]
    sp_face = np.empty(cap, dtype=np.int64)
    w = 0
    for s in range(n_s):
        cl, cr = segments_cells[s, 0], segments_cells[s, 1]
        if cl >= 0 and cr >= 0:
            y = cells_offsets[cr]
            for x in range(cells_offsets[cl], cells_offsets[cl + 1]):
                f = cells_faces[x]
                while y < cells_offsets[cr + 1] and cells_faces[y] < f:
                    y += 1
                if y < cells_offsets[cr + 1] and cells_faces[y] == f:
                    sp_face[w] = f
                    w += 1
        sp_off[s + 1] = w
    n_ef = 0
    for x in range(n_i):
        n_ef += sp_off[s_[x] + 1] - sp_off[s_[x]]
    qi = np.empty(n_ef, dtype=np.int64)
    qf = np.empty(n_ef, dtype=np.int64)
    qk = np.empty(n_ef, dtype=np.int64)
    n_ef = 0
    for x in range(n_i):
        for y in range(sp_off[s_[x]], sp_off[s_[x] + 1]):
            f3 = sp_face[y]
            if f3 != fa[x] and f3 != fb[x]:
                qi[n_ef], qf[n_ef], qk[n_ef] = x, f3, e_[x] * n_f + f3
                n_ef += 1
    first = _first_per_key(qk[:n_ef])
    q_inc = qi[first]
    q_face = qf[first]

    # the family rows, in the numpy passes' order: taco-taco (edge x edge), taco-tortilla
    # (edge x edge, taco first; then flat first; then edge x face), tortilla-tortilla
    # (edge x edge; edge x face), transitivity
    cap = 3 * n_ee + len(q_inc)
    rows = np.full((cap, 4), -1, dtype=np.int64)
    rows_e = np.full((cap, 2), -1, dtype=np.int64)
    kind = np.empty(cap, dtype=np.int8)
    block = np.empty(cap, dtype=np.int64)  # the numpy pass that made the row (add order)
    n_c = 0
    for k in range(n_ee):
        i, j = ii[k], jj[k]
        if taco[i] and taco[j] and s0[i] == s0[j]:
            rows[n_c, 0], rows[n_c, 1], rows[n_c, 2], rows[n_c, 3] = fa[i], fb[i], fa[j], fb[j]
            rows_e[n_c, 0], rows_e[n_c, 1] = e_[i], e_[j]
            kind[n_c], block[n_c] = 0, 0
            n_c += 1
    n_tt = n_c
    for p in range(2):
        for k in range(n_ee):
            tk, fl = (ii[k], jj[k]) if p == 0 else (jj[k], ii[k])
            if taco[tk] and not taco[fl]:
                c = fa[fl] if s0[fl] == s0[tk] else fb[fl]
                rows[n_c, 0], rows[n_c, 1], rows[n_c, 2] = fa[tk], fb[tk], c
                rows_e[n_c, 0], rows_e[n_c, 1] = e_[tk], e_[fl]
                kind[n_c], block[n_c] = 1, 1 + p
                n_c += 1
    for k in range(len(q_inc)):
        x = q_inc[k]
        if taco[x]:
            rows[n_c, 0], rows[n_c, 1], rows[n_c, 2] = fa[x], fb[x], q_face[k]
            rows_e[n_c, 0] = e_[x]
            kind[n_c], block[n_c] = 1, 4
            n_c += 1
    n_ttort = n_c - n_tt
    for k in range(n_ee):
        i, j = ii[k], jj[k]
        if not taco[i] and not taco[j]:
            same = s0[j] == s0[i]
            rows[n_c, 0], rows[n_c, 1] = fa[i], fb[i]
            rows[n_c, 2] = fa[j] if same else fb[j]
            rows[n_c, 3] = fb[j] if same else fa[j]
            rows_e[n_c, 0], rows_e[n_c, 1] = e_[i], e_[j]
            kind[n_c], block[n_c] = 2, 3
            n_c += 1
    for k in range(len(q_inc)):
        x = q_inc[k]
        if not taco[x]:
            rows[n_c, 0], rows[n_c, 1] = fa[x], fb[x]
            rows[n_c, 2], rows[n_c, 3] = q_face[k], q_face[k]
            rows_e[n_c, 0] = e_[x]
            kind[n_c], block[n_c] = 2, 5
            n_c += 1

    # transitivity: triples sharing a cell, less those the taco constraints keep acyclic
    # (all three in one taco-taco or taco-tortilla; or, for some member X, the other two
    # linked in X's graph of taco-tortillas (A, B, X): "A and B on the same side of X")
    tri = _combo_keys(cells_offsets, cells_faces, 3, n_f, dense_limit)
    n_trans_all = len(tri)
    red = np.zeros(len(tri), dtype=np.bool_)
    if reduce_transitivity and len(tri):
        sub = np.empty(4 * n_tt + n_ttort, dtype=np.int64)
        w = 0
        for c in range(n_tt):
            a, b, cc, d = rows[c, 0], rows[c, 1], rows[c, 2], rows[c, 3]
            sub[w] = _sorted3(a, b, cc, n_f)
            sub[w + 1] = _sorted3(a, b, d, n_f)
            sub[w + 2] = _sorted3(a, cc, d, n_f)
            sub[w + 3] = _sorted3(b, cc, d, n_f)
            w += 4
        for c in range(n_tt, n_tt + n_ttort):
            sub[w] = _sorted3(rows[c, 0], rows[c, 1], rows[c, 2], n_f)
            w += 1
        sub = np.unique(sub)
        dense = n_f**3 <= dense_limit  # a mark of the triples, else binary search in sub
        in_sub = np.zeros(n_f**3 if dense else 0, dtype=np.bool_)
        if dense:
            for k in sub:
                in_sub[k] = True
        no_table = np.empty(0, dtype=np.int64)
        nodes = np.empty(2 * n_ttort, dtype=np.int64)
        for c in range(n_ttort):
            r = n_tt + c
            nodes[2 * c] = rows[r, 2] * n_f + rows[r, 0]
            nodes[2 * c + 1] = rows[r, 2] * n_f + rows[r, 1]
        uniq = np.unique(nodes)
        node_of = _key_table(uniq, n_f * n_f, dense_limit)
        root = np.arange(len(uniq))
        for c in range(n_ttort):
            u = _find(root, _key_at(node_of, uniq, nodes[2 * c]))
            v = _find(root, _key_at(node_of, uniq, nodes[2 * c + 1]))
            if u != v:
                root[max(u, v)] = min(u, v)
        for t in range(len(tri)):
            f0 = tri[t] // (n_f * n_f)
            f1 = (tri[t] // n_f) % n_f
            f2 = tri[t] % n_f
            # tri[t] is the key of a sorted triple
            if in_sub[tri[t]] if dense else _key_at(no_table, sub, tri[t]) >= 0:
                red[t] = True
                continue
            for perm in range(3):
                x, y, z = (f0, f1, f2) if perm == 0 else (f1, f0, f2) if perm == 1 else (f2, f0, f1)
                py = _key_at(node_of, uniq, x * n_f + y)
                pz = _key_at(node_of, uniq, x * n_f + z)
                if py >= 0 and pz >= 0 and _find(root, py) == _find(root, pz):
                    red[t] = True
                    break
    n_tri = len(tri) - int(red.sum())

    # merged arrays, grouped by family (stable)
    n_all = n_c + n_tri
    kinds = np.empty(n_all, dtype=np.int8)
    faces = np.full((n_all, 4), -1, dtype=np.int64)
    source = np.full((n_all, 2), -1, dtype=np.int64)
    row_block = np.empty(n_all, dtype=np.int64)
    row_at = np.empty(n_all, dtype=np.int64)
    w = 0
    for want in range(3):
        for c in range(n_c):
            if kind[c] == want:
                kinds[w] = want
                faces[w] = rows[c]
                source[w] = rows_e[c]
                row_block[w], row_at[w] = block[c], c
                w += 1
    for t in range(len(tri)):
        if not red[t]:
            row_block[w], row_at[w] = 6, n_c + t
            kinds[w] = 3
            faces[w, 0] = tri[t] // (n_f * n_f)
            faces[w, 1] = (tri[t] // n_f) % n_f
            faces[w, 2] = tri[t] % n_f
            w += 1
    # literals; a missing pair is reported for the first one in the numpy order (family
    # block, then literal, then row)
    lit_var = np.full((n_all, 6), n_p, dtype=np.int64)
    lit_sign = np.ones((n_all, 6), dtype=np.int8)
    bad_at = np.int64(-1)
    bad_x = np.int64(-1)
    bad_y = np.int64(-1)
    for r in range(n_all):
        kd = kinds[r]
        for t in range(lit_n[kd]):
            x, y = faces[r, lit_pos[kd, t, 0]], faces[r, lit_pos[kd, t, 1]]
            k = _key_at(pair_of, pair_keys, min(x, y) * n_f + max(x, y))
            if k >= 0 and x != y:
                lit_var[r, t] = k
                lit_sign[r, t] = 1 if x < y else -1
            else:
                # the numpy order: the pass's block, then the literal, then the row
                at = (row_block[r] * 6 + t) * (n_c + len(tri) + 1) + row_at[r]
                if bad_at < 0 or at < bad_at:
                    bad_at, bad_x, bad_y = at, x, y
    status = np.int64(1 if bad_at >= 0 else 0)

    # unit constraints of M/V creases: B above A iff (V and A up) or (M and A flipped)
    unit_var = np.empty(n_e, dtype=np.int64)
    unit_value = np.empty(n_e, dtype=np.int8)
    unit_edge = np.empty(n_e, dtype=np.int64)
    w = 0
    for e in range(n_e):
        if (assign[e] == 77 or assign[e] == 86) and ef[e, 0] >= 0 and ef[e, 1] >= 0:
            a, b = ef[e, 0], ef[e, 1]
            val = orient[a] * (1 if assign[e] == 86 else -1)
            k = _key_at(pair_of, pair_keys, min(a, b) * n_f + max(a, b))
            if k < 0 and status == 0:
                status, bad_x, bad_y = 2, b, a
            unit_var[w], unit_edge[w] = k, e
            unit_value[w] = val * (1 if b < a else -1)
            w += 1
    return (
        pairs,
        kinds,
        faces,
        lit_var,
        lit_sign,
        source,
        unit_var[:w].copy(),
        unit_value[:w].copy(),
        unit_edge[:w].copy(),
        n_trans_all,
        status,
        bad_x,
        bad_y,
    )
