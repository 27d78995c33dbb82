"""Partial fold angles: 3-D states and the exact 3-D face–face intersection check.

A valley / mountain with angle θ ∈ {22.5, …, 157.5} on a flat state moves exactly the
faces its 180° fold moves (:func:`~fold_env.sim.linefold.fold_along_line` decides them and
checks every flat rule), but rotates them about the fold line by θ only: the result is a
3-D :class:`~fold_env.sim.state.FoldState` with an :class:`~fold_env.sim.state.OpenFold`.
The semantics and the reasons are in ``docs/ops.md`` ("Partial angles") and
``docs/design/partial-angles.md``.

**The check** (:func:`check_open_fold`), for the moving stack M rotated by φ about L:

1. *Departure* (the limit φ → 0⁺ of paper of infinitesimal thickness): a stationary face
   S that overlaps a moving face m in the base (a pair of the base's layer order) and lies
   on the side m swings towards blocks the fold at every φ > 0 — m would have to rise
   through S. This is how a flap lifted from under a stationary layer is caught, also
   near the hinge: a stationary face above the flap that covers part of the hinge region
   overlaps the flap, so it blocks a valley.
2. *Exact 3-D crossing* for φ = θ and every 22.5° bin below it: every moving face against
   every stationary face (pairs inside M move rigidly, pairs outside M stay coplanar and
   ordered), boxes first, then for the candidates (a compiled kernel, pair by pair) the
   open convex polygons are tested: each polygon that strictly straddles the other's plane
   meets it in an open chord on the planes' common line; the relative interiors meet iff
   both polygons straddle and the two open chords overlap by more than
   :data:`OVERLAP_RTOL`. Faces that only touch — along the hinge, at a shared vertex, an
   edge resting on a face — have no overlap of open chords, so they pass by construction.
   Coplanar pairs (only at 0° and 180°) are the layer order's business.
   *One evaluation covers every bin*: the stationary faces lie in the base plane, the
   moving ones in that plane turned about L, and for 0 < φ < 180° the two planes meet in
   L itself, whose points the rotation does not move. So each pair's common line is L and
   its two chords are the faces' own intersections with L, the same at every φ: the test
   is computed once, at the first bin (the angle a failure reports), instead of once per
   bin with the same outcome.

Tolerances are relative to the crease pattern's scale: :data:`PLANE_RTOL` (a corner that
close to a plane lies on it), :data:`OVERLAP_RTOL` (an overlap of chords up to that long
is a touch).

No torch, no env: numpy and the compiled kernels of :mod:`fold_env.sim.kernels`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cp.pattern import CreasePattern
from .flat import face_cycles
from .kernels import helper, kernel
from .state import FoldState, OpenFold, _layers_checked, _ro, lifted_poses, rotation3d

__all__ = [
    "OVERLAP_RTOL",
    "PARTIAL_BINS",
    "PLANE_RTOL",
    "Intersection",
    "check_open_fold",
    "crossing_pairs",
    "faces_polygons3d",
    "open_fold_state",
    "rigid_poses",
]

#: A polygon corner within this distance (× the CP's scale) of a plane lies on it.
PLANE_RTOL = 1e-9
#: Two open chords on the planes' common line that overlap by at most this length
#: (× the CP's scale) only touch.
OVERLAP_RTOL = 1e-9
#: Angles (degrees) a partial fold may take: the bins of ``ANGLE_BINS`` below 180.
PARTIAL_BINS: tuple[float, ...] = tuple(22.5 * k for k in range(1, 8))


@dataclass(frozen=True)
class Intersection:
    """Why an open fold is refused: the kind (``departure``: m would rise through S;
    ``crossing``: the faces' interiors cross in 3-D), the moving and the stationary
    face, and the angle (degrees; 0 for a departure) where it happens."""

    kind: str
    moving_face: int
    stationary_face: int
    angle: float

    @property
    def message(self) -> str:
        if self.kind == "departure":
            return (
                f"moving face {self.moving_face} lies under stationary face "
                f"{self.stationary_face} on the side it swings to: it would pass through it"
            )
        return (
            f"at {self.angle:g}° moving face {self.moving_face} passes through "
            f"stationary face {self.stationary_face}"
        )


# ----------------------------------------------------------------------------- geometry
def rigid_poses(
    state: FoldState, moving: np.ndarray, point: np.ndarray, axis: np.ndarray, angle: float
) -> tuple[np.ndarray, np.ndarray]:
    """The flat ``state``'s lifted isometries with ``moving`` rotated by ``angle`` degrees
    about the line through ``point`` (model plane) along the unit 3-D ``axis``:
    ``(R (F, 3, 3), T (F, 3))``, as :meth:`FoldState.faces_transform3d` builds them."""
    return lifted_poses(state, moving, point, rotation3d(axis, angle))


def faces_polygons3d(cp: CreasePattern, rot: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """(F, K, 3) corners of every face posed by ``(rot, trans)`` (padded cycles)."""
    xy = cp.vertices_coords[face_cycles(cp)]  # (F, K, 2)
    return np.einsum("fij,fkj->fki", rot[:, :, :2], xy) + trans[:, None, :]


def crossing_pairs(
    cp: CreasePattern,
    rot: np.ndarray,
    trans: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
) -> np.ndarray:
    """Per candidate pair ``(fa[k], fb[k])`` of posed convex faces: the length by which
    their relative interiors cross in 3-D (> ``OVERLAP_RTOL · scale`` means they do;
    0 for pairs whose boxes are apart, coplanar or parallel pairs, and pairs that touch).

    A box filter, then the open-chord test of the module docstring, pair by pair in a
    compiled kernel (:func:`_crossing_depths`; its numpy version is the reference in
    ``tests/sim/reference_crossing.py``)."""
    fa = np.ascontiguousarray(fa, dtype=np.int64)
    fb = np.ascontiguousarray(fb, dtype=np.int64)
    if len(fa) == 0:
        return np.zeros(0)
    poly = faces_polygons3d(cp, rot, trans)  # (F, K, 3)
    return _crossing_depths(
        np.ascontiguousarray(poly),
        np.ascontiguousarray(rot[:, :, 2]),  # unit normals (rotations keep length)
        np.ascontiguousarray(trans, dtype=np.float64),
        fa,
        fb,
        PLANE_RTOL * cp.scale,
    )


@kernel
def _crossing_depths(
    poly: np.ndarray,
    normals: np.ndarray,
    trans: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
    tol: float,
) -> np.ndarray:
    n_f, k_max = poly.shape[0], poly.shape[1]
    lo = np.empty((n_f, 3))
    hi = np.empty((n_f, 3))
    offsets = np.empty(n_f)  # n·x = d of every face's plane (the paper origin lies on it)
    for f in range(n_f):
        for c in range(3):
            lo[f, c] = hi[f, c] = poly[f, 0, c]
            for k in range(1, k_max):
                lo[f, c] = min(lo[f, c], poly[f, k, c])
                hi[f, c] = max(hi[f, c], poly[f, k, c])
        offsets[f] = normals[f, 0] * trans[f, 0] + normals[f, 1] * trans[f, 1]
        offsets[f] += normals[f, 2] * trans[f, 2]
    out = np.zeros(len(fa))
    line = np.empty(3)
    for p in range(len(fa)):
        a, b = fa[p], fb[p]
        apart = False
        for c in range(3):
            if min(hi[a, c], hi[b, c]) - max(lo[a, c], lo[b, c]) < -tol:
                apart = True
        if apart:
            continue
        # the planes' common line; parallel (or coplanar) planes: no crossing of interiors
        line[0] = normals[a, 1] * normals[b, 2] - normals[a, 2] * normals[b, 1]
        line[1] = normals[a, 2] * normals[b, 0] - normals[a, 0] * normals[b, 2]
        line[2] = normals[a, 0] * normals[b, 1] - normals[a, 1] * normals[b, 0]
        length = np.sqrt(line[0] * line[0] + line[1] * line[1] + line[2] * line[2])
        if not length > 1e-12:
            continue
        for c in range(3):
            line[c] = line[c] / length
        ok_a, a_lo, a_hi = _chord(poly[a], normals[b], offsets[b], line, tol)
        if not ok_a:
            continue
        ok_b, b_lo, b_hi = _chord(poly[b], normals[a], offsets[a], line, tol)
        if ok_b:
            out[p] = max(min(a_hi, b_hi) - max(a_lo, b_lo), 0.0)
    return out


@helper
def _chord(
    poly: np.ndarray, n: np.ndarray, d: float, line: np.ndarray, tol: float
) -> tuple[bool, float, float]:
    """Does the polygon strictly straddle the plane n·x = d, and the ends (parameters along
    ``line``) of its open chord there: its sides' crossings and its corners on the plane."""
    k_max = poly.shape[0]
    s = np.empty(k_max)
    above = below = False
    for k in range(k_max):
        x = poly[k, 0] * n[0] + poly[k, 1] * n[1]
        x += poly[k, 2] * n[2]
        x -= d
        if abs(x) <= tol:
            x = 0.0
        s[k] = x
        above |= x > 0
        below |= x < 0
    if not (above and below):
        return False, 0.0, 0.0
    lo, hi = np.inf, -np.inf
    for k in range(k_max):
        s0, s1 = s[k], s[(k + 1) % k_max]
        if s0 == 0.0:
            t = poly[k, 0] * line[0] + poly[k, 1] * line[1]
            t += poly[k, 2] * line[2]
        elif (s0 > 0 and s1 < 0) or (s0 < 0 and s1 > 0):
            w = s0 / (s0 - s1)
            q = (k + 1) % k_max
            px = poly[k, 0] + w * (poly[q, 0] - poly[k, 0])
            py = poly[k, 1] + w * (poly[q, 1] - poly[k, 1])
            pz = poly[k, 2] + w * (poly[q, 2] - poly[k, 2])
            t = px * line[0] + py * line[1]
            t += pz * line[2]
        else:
            continue
        lo = min(lo, t)
        hi = max(hi, t)
    return True, lo, hi


# ----------------------------------------------------------------------------- check
def _departure(base: FoldState, moving: np.ndarray, towards: int) -> tuple[int, int] | None:
    """The first (moving, stationary) pair of the base's layer order in which the
    stationary face lies on the side the moving one swings towards."""
    p = base.pairs
    if len(p) == 0:
        return None
    mi, mj = moving[p[:, 0]], moving[p[:, 1]]
    # above = +1: i above j (model +z). i moving, j stationary: S above m iff above = -1.
    bad = (mi & ~mj & (base.above * towards < 0)) | (~mi & mj & (base.above * towards > 0))
    hit = np.flatnonzero(bad)
    if len(hit) == 0:
        return None
    i, j = (int(f) for f in p[hit[0]])
    return (i, j) if moving[i] else (j, i)


def check_open_fold(
    base: FoldState,
    moving: np.ndarray,
    point: np.ndarray,
    axis: np.ndarray,
    towards: int,
    angle: float,
) -> Intersection | None:
    """The intersection check of the module docstring for the flat ``base`` with the
    faces of ``moving`` rotated about the line through ``point`` along ``axis`` (the
    right-handed sense that lifts them towards ``towards``) by ``angle`` degrees and by
    every 22.5° bin below it. None when it passes."""
    if not base.is_flat:
        raise ValueError("check_open_fold takes the flat base of an open fold")
    if not 0.0 < angle < 180.0:
        raise ValueError(f"an open fold's angle lies strictly between 0 and 180, not {angle}")
    moving = np.asarray(moving, dtype=bool)
    dep = _departure(base, moving, towards)
    if dep is not None:
        return Intersection("departure", dep[0], dep[1], 0.0)
    mov = np.flatnonzero(moving)
    fix = np.flatnonzero(~moving)
    fa = np.repeat(mov, len(fix))
    fb = np.tile(fix, len(mov))
    # The crossing test's outcome is the same at every angle in (0°, 180°) (module
    # docstring, 2.): evaluated at the first bin, it decides them all.
    a = min(PARTIAL_BINS[0], float(angle))
    rot, trans = rigid_poses(base, moving, point, axis, a)
    depth = crossing_pairs(base.cp, rot, trans, fa, fb)
    hit = np.flatnonzero(depth > OVERLAP_RTOL * base.cp.scale)
    if len(hit):
        return Intersection("crossing", int(fa[hit[0]]), int(fb[hit[0]]), float(a))
    return None


def open_fold_state(
    base: FoldState,
    flat: FoldState,
    moving: np.ndarray,
    hinges: np.ndarray,
    normal: np.ndarray,
    offset: float,
    moving_side: int,
    towards: int,
    angle: float,
) -> FoldState:
    """The 3-D state of the open fold at ``angle`` of the flat ``base`` whose 180° fold is
    ``flat`` (moving set, hinges, line n·x = d and sides as that fold chose them): the
    base's geometry and layer order, the hinges at their partial α, ρ = max(ρ, |α|/180)."""
    of = OpenFold(
        moving=_ro(np.asarray(moving, dtype=bool).copy()),
        hinges=_ro(np.asarray(hinges, dtype=np.int64).copy()),
        normal=_ro(np.asarray(normal, dtype=float).copy()),
        offset=float(offset),
        moving_side=int(moving_side),
        towards=int(towards),
        angle=float(angle),
        base_alpha=base.alpha,
        alpha_flat=_ro(flat.alpha[np.asarray(hinges, dtype=np.int64)].copy()),
        base_checked=_layers_checked(base),
    )
    alpha = base.alpha.copy()
    alpha[of.hinges] = of.hinge_alpha()
    rho = np.maximum(base.rho, np.abs(alpha) / 180.0)
    return base.evolve(alpha=alpha, rho=rho, open_fold=of)
