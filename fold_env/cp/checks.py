"""Local (single-vertex) flat-foldability checks of a crease pattern.

At every interior vertex, the *folding creases* (assignment M, V or U; F and J stay
flat, B is the outline) are taken in CCW order with the sector angles θ1 … θk between
consecutive ones. The checks:

* **degree**: k must be even (an odd number of creases cannot fold flat);
* **Kawasaki–Justin**: θ1 + θ3 + … = 180°. The error reported is
  ``|θ1 − θ2 + θ3 − … | / 2`` in degrees, i.e. the distance of the odd-sector sum from
  180° (Flat-Folder flags 1e-5 rad). Real files carry float noise, so the verdict uses a
  tolerance in degrees instead of exact equality;
* **Maekawa–Justin**: |#M − #V| = 2, where every crease is assigned (a vertex with a U
  crease is not judged).

Vertices with no folding crease pass. The Level-0 simulator adds the exact
single-vertex test (big-little-big) on top of these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pattern import CreasePattern

__all__ = ["DEFAULT_KAWASAKI_TOL_DEG", "LocalCheckReport", "local_checks"]

#: Kawasaki tolerance for verdicts, in degrees (1e-5 rad, as Flat-Folder).
DEFAULT_KAWASAKI_TOL_DEG = float(np.degrees(1e-5))


@dataclass(frozen=True)
class LocalCheckReport:
    """Per-vertex results; arrays are indexed by vertex.

    ``kawasaki_error_deg`` is NaN where it does not apply (boundary vertices, odd
    degree); ``maekawa_ok`` is True where it does not apply.
    """

    interior: np.ndarray
    degree: np.ndarray
    kawasaki_error_deg: np.ndarray
    maekawa_ok: np.ndarray
    kawasaki_tol_deg: float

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
    def kawasaki_max_error_deg(self) -> float:
        err = self.kawasaki_error_deg
        return float(np.nanmax(err)) if np.isfinite(err).any() else 0.0

    @property
    def ok(self) -> bool:
        return not (len(self.odd_degree) or len(self.kawasaki_failures) or len(self.maekawa_failures))

    def summary(self) -> dict[str, object]:
        return {
            "ok": self.ok,
            "interior_vertices": int(self.interior.sum()),
            "kawasaki_max_error_deg": self.kawasaki_max_error_deg,
            "kawasaki_tol_deg": self.kawasaki_tol_deg,
            "kawasaki_failures": self.kawasaki_failures.tolist(),
            "maekawa_failures": self.maekawa_failures.tolist(),
            "odd_degree_vertices": self.odd_degree.tolist(),
        }


def local_checks(
    cp: CreasePattern,
    *,
    assignment: np.ndarray | None = None,
    kawasaki_tol_deg: float = DEFAULT_KAWASAKI_TOL_DEG,
) -> LocalCheckReport:
    """Run the local checks on ``cp`` (or on ``cp`` with another assignment)."""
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
    return LocalCheckReport(
        interior=interior,
        degree=degree,
        kawasaki_error_deg=kawasaki,
        maekawa_ok=maekawa_ok,
        kawasaki_tol_deg=kawasaki_tol_deg,
    )
