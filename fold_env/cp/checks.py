"""Local (single-vertex) flat-foldability checks of a crease pattern.

At every interior vertex, the *folding creases* (assignment M, V or U; F and J stay
flat, B is the outline) are taken in CCW order with the sector angles θ1 … θk between
consecutive ones. The checks:

* **degree**: k must be even (an odd number of creases cannot fold flat);
* **Kawasaki–Justin**: θ1 + θ3 + … = 180°. The error reported is
  ``|θ1 − θ2 + θ3 − … | / 2`` in degrees, i.e. the distance of the odd-sector sum from
  180°. Real files carry float noise, so the test uses a tolerance in degrees (one for
  every vertex, or one per vertex) instead of exact equality. The default, 1e-5 rad, is
  this module's own choice for exact data; Flat-Folder uses the Kawasaki error only to
  mark vertices, never for its verdict, and :func:`fold_env.sim.check.check` derives a
  per-vertex tolerance from the file's precision ε;
* **Maekawa–Justin**: |#M − #V| = 2, where every crease is assigned (a vertex with a U
  crease is not judged);
* **big-little-big** (generalized): a maximal run of k equal sectors that is a strict
  local minimum (both neighbouring sectors larger) is bounded by k + 1 creases among which
  |#M − #V| must be 1 for k even and 0 for k odd (k = 1: the two creases of a sector
  smaller than both neighbours have opposite assignments). Tachi's 1M/3V degree-4 vertex
  passes Kawasaki and Maekawa and fails this rule;
* **exact single-vertex test** (:func:`single_vertex_flat_foldable`): the crimp
  reduction of Demaine–O'Rourke (*Geometric Folding Algorithms*, §12.2): repeatedly
  crimp two adjacent creases of opposite assignment around a sector no larger than its
  neighbours (three sectors a, b, c become a − b + c); the vertex folds flat iff this
  ends in two creases of equal assignment. Kawasaki + Maekawa + big-little-big are
  necessary; this is necessary and sufficient for one vertex.

Vertices with no folding crease pass; vertices with a U crease are only judged by
degree and Kawasaki.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .pattern import CreasePattern

__all__ = [
    "DEFAULT_KAWASAKI_TOL_DEG",
    "LocalCheckReport",
    "big_little_big_failures",
    "big_little_big_ok",
    "local_checks",
    "single_vertex_flat_foldable",
]

#: Kawasaki tolerance of exact data, in degrees (1e-5 rad): a vertex within it is exact.
DEFAULT_KAWASAKI_TOL_DEG = float(np.degrees(1e-5))


@dataclass(frozen=True)
class LocalCheckReport:
    """Per-vertex results; arrays are indexed by vertex.

    ``kawasaki_error_deg`` is NaN where it does not apply (boundary vertices, odd
    degree); ``maekawa_ok`` is True where it does not apply. ``kawasaki_tol_deg`` is the
    tolerance the report was made with: one float, or one per vertex.
    """

    interior: np.ndarray
    degree: np.ndarray
    kawasaki_error_deg: np.ndarray
    maekawa_ok: np.ndarray
    kawasaki_tol_deg: float | np.ndarray
    #: generalized big-little-big rule holds (True where not judged)
    big_little_big_ok: np.ndarray | None = None
    #: exact single-vertex flat-foldability by crimps (True where not judged)
    single_vertex_ok: np.ndarray | None = None

    @property
    def odd_degree(self) -> np.ndarray:
        return np.flatnonzero(self.interior & (self.degree % 2 == 1))

    @property
    def kawasaki_failures(self) -> np.ndarray:
        err = np.nan_to_num(self.kawasaki_error_deg, nan=0.0)
        return np.flatnonzero(err > self.kawasaki_tol_deg)

    @property
    def maekawa_failures(self) -> np.ndarray:
        return np.flatnonzero(~self.maekawa_ok)

    @property
    def big_little_big_failures(self) -> np.ndarray:
        """Vertices breaking the generalized big-little-big rule."""
        if self.big_little_big_ok is None:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(~self.big_little_big_ok)

    @property
    def single_vertex_failures(self) -> np.ndarray:
        """Vertices that cannot fold flat on their own (any of the local rules, exact)."""
        if self.single_vertex_ok is None:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(~self.single_vertex_ok)

    @property
    def kawasaki_max_error_deg(self) -> float:
        err = self.kawasaki_error_deg
        return float(np.nanmax(err)) if np.isfinite(err).any() else 0.0

    @property
    def ok(self) -> bool:
        """Every vertex passes degree, Kawasaki, Maekawa and big-little-big."""
        return not (
            len(self.odd_degree)
            or len(self.kawasaki_failures)
            or len(self.maekawa_failures)
            or len(self.big_little_big_failures)
        )

    def summary(self) -> dict[str, object]:
        return {
            "ok": self.ok,
            "interior_vertices": int(self.interior.sum()),
            "kawasaki_max_error_deg": self.kawasaki_max_error_deg,
            "kawasaki_tol_deg": self.kawasaki_tol_deg
            if np.ndim(self.kawasaki_tol_deg) == 0
            else np.asarray(self.kawasaki_tol_deg).tolist(),
            "kawasaki_failures": self.kawasaki_failures.tolist(),
            "maekawa_failures": self.maekawa_failures.tolist(),
            "odd_degree_vertices": self.odd_degree.tolist(),
            "big_little_big_failures": self.big_little_big_failures.tolist(),
            "single_vertex_failures": self.single_vertex_failures.tolist(),
        }


def local_checks(
    cp: CreasePattern,
    *,
    assignment: np.ndarray | None = None,
    kawasaki_tol_deg: float | np.ndarray = DEFAULT_KAWASAKI_TOL_DEG,
) -> LocalCheckReport:
    """Run the local checks on ``cp`` (or on ``cp`` with another assignment).

    ``kawasaki_tol_deg``: one tolerance (degrees) for every vertex, or an array with one
    per vertex; the big-little-big and crimp tests at a vertex count sectors within its
    tolerance (in radians) as equal."""
    assign = cp.edges_assignment if assignment is None else np.asarray(assignment)
    n_v = cp.n_vertices
    interior = np.ones(n_v, dtype=bool)
    if cp.is_sheet:
        interior &= ~cp.vertices_is_boundary
    # Vertices that touch an outline-labelled edge are on the boundary whatever the faces say.
    interior[cp.edges_vertices[assign == "B"].ravel()] = False

    rot = cp.rotation
    he = rot.order  # half-edges grouped by tail vertex, CCW within a group
    tails = np.repeat(np.arange(n_v), np.diff(rot.offsets))
    edge_of = he // 2
    crease = np.isin(assign[edge_of], ("M", "V", "U"))
    he_c, tail_c = he[crease], tails[crease]
    ang = rot.angle[he_c]
    degree = np.bincount(tail_c, minlength=n_v)

    # Sector angles: from each crease to the next one CCW around the same vertex.
    start = np.zeros(n_v + 1, dtype=np.int64)
    np.cumsum(degree, out=start[1:])
    idx = np.arange(len(he_c))
    nxt = np.where(idx + 1 < start[tail_c + 1], idx + 1, start[tail_c])
    sector = np.mod(ang[nxt] - ang, 2 * np.pi)
    sector[nxt == idx] = 2 * np.pi  # a lone crease spans the full turn
    sign = np.where((idx - start[tail_c]) % 2 == 0, 1.0, -1.0)
    alt = np.bincount(tail_c, weights=sign * sector, minlength=n_v)
    kawasaki = np.degrees(np.abs(alt)) / 2.0
    applicable = interior & (degree > 0) & (degree % 2 == 0)
    kawasaki = np.where(applicable, kawasaki, np.nan)

    a = assign[edge_of[crease]]
    n_m = np.bincount(tail_c, weights=(a == "M").astype(float), minlength=n_v)
    n_vv = np.bincount(tail_c, weights=(a == "V").astype(float), minlength=n_v)
    n_u = np.bincount(tail_c, weights=(a == "U").astype(float), minlength=n_v)
    judged = applicable & (n_u == 0)
    maekawa_ok = ~judged | (np.abs(n_m - n_vv) == 2)

    # Big-little-big and the exact crimp test at the fully assigned vertices.
    blb_ok = np.ones(n_v, dtype=bool)
    single_ok = np.ones(n_v, dtype=bool)
    per_vertex = np.ndim(kawasaki_tol_deg) > 0
    if per_vertex:
        tol_deg = np.asarray(kawasaki_tol_deg, dtype=np.float64)
        if tol_deg.shape != (n_v,):
            raise ValueError(f"kawasaki_tol_deg has {tol_deg.size} entries for {n_v} vertices")
        tols = np.radians(tol_deg).tolist()
    else:
        tol = np.radians(kawasaki_tol_deg)
    sec_l, a_l = sector.tolist(), a.tolist()
    for v in np.flatnonzero(judged).tolist():
        lo, hi = int(start[v]), int(start[v + 1])
        sv, av = sec_l[lo:hi], a_l[lo:hi]
        tv = tols[v] if per_vertex else tol
        blb_ok[v] = big_little_big_ok(sv, av, tol=tv)
        single_ok[v] = single_vertex_flat_foldable(sv, av, tol=tv)
    # Odd degree, Kawasaki and Maekawa failures are single-vertex failures too.
    odd = interior & (degree % 2 == 1)
    kaw_bad = np.nan_to_num(kawasaki, nan=0.0) > kawasaki_tol_deg
    single_ok &= ~odd & ~kaw_bad & maekawa_ok
    return LocalCheckReport(
        interior=interior,
        degree=degree,
        kawasaki_error_deg=kawasaki,
        maekawa_ok=maekawa_ok,
        kawasaki_tol_deg=kawasaki_tol_deg,
        big_little_big_ok=blb_ok,
        single_vertex_ok=single_ok,
    )


def big_little_big_ok(
    sectors: Sequence[float], assignment: Sequence[str], *, tol: float = 1e-9
) -> bool:
    """The generalized big-little-big rule at one vertex.

    ``sectors[i]`` (radians) lies between crease ``i`` and crease ``i + 1`` (cyclically);
    ``assignment[i]`` is crease i's "M" or "V". Sectors within ``tol`` count as equal.
    For every maximal run of k equal sectors smaller than both neighbouring sectors, the
    k + 1 creases bounding the run must have |#M − #V| = k + 1 mod 2 (0 or 1).
    """
    n = len(sectors)
    if n < 3:
        return True
    eq = [abs(sectors[i] - sectors[(i + 1) % n]) <= tol for i in range(n)]  # i ~ i+1
    if all(eq):
        return True  # all sectors equal: no strict minimum (Maekawa decides)
    # start at a sector that begins a run (its predecessor differs)
    first = next(i for i in range(n) if not eq[(i - 1) % n])
    i = first
    for _ in range(n):
        j = i
        while eq[j % n]:
            j += 1
        k = j - i + 1  # the run covers sectors i .. j
        run_val = sectors[i % n]
        before, after = sectors[(i - 1) % n], sectors[(j + 1) % n]
        if before > run_val + tol and after > run_val + tol:
            creases = [assignment[(i + t) % n] for t in range(k + 1)]
            diff = abs(creases.count("M") - creases.count("V"))
            if diff != (k + 1) % 2:
                return False
        i = j + 1
        if (i - first) >= n:
            break
    return True


def single_vertex_flat_foldable(
    sectors: Sequence[float], assignment: Sequence[str], *, tol: float = 1e-9
) -> bool:
    """Exact flat-foldability of one vertex with an M/V assignment (crimp reduction).

    ``sectors[i]`` (radians) lies between crease ``i`` and crease ``i + 1``; the sectors
    must close (sum 2π). Kawasaki is checked with tolerance ``tol`` (radians, on the
    half alternating sum); sectors within ``tol`` count as equal.
    """
    s = [float(x) for x in sectors]
    a = list(assignment)
    n = len(s)
    if n == 0:
        return True
    if n % 2:
        return False
    if abs(sum(x if i % 2 == 0 else -x for i, x in enumerate(s))) / 2 > tol:
        return False
    while n > 2:
        for i in range(n):
            if a[i] != a[(i + 1) % n] and s[i] <= s[i - 1] + tol and s[i] <= s[(i + 1) % n] + tol:
                k = (i - 1) % n  # rotate so that the crimped sector is s[1]
                s, a = s[k:] + s[:k], a[k:] + a[:k]
                s = [s[0] - s[1] + s[2], *s[3:]]
                a = [a[0], *a[3:]]
                n -= 2
                break
        else:
            return False
    return a[0] == a[1]


def big_little_big_failures(
    cp: CreasePattern,
    assignment: np.ndarray | None = None,
    *,
    kawasaki_tol_deg: float = DEFAULT_KAWASAKI_TOL_DEG,
) -> np.ndarray:
    """Interior vertices (fully M/V assigned, even degree, Kawasaki within tolerance or
    not) that break the generalized big-little-big rule."""
    return local_checks(
        cp, assignment=assignment, kawasaki_tol_deg=kawasaki_tol_deg
    ).big_little_big_failures
