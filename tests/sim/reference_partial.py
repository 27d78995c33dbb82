"""A slow, independent reference for the 3-D intersection check of partial folds.

Written without :mod:`fold_env.sim.partial`'s code: poses from scipy's rotation vectors
applied to each face's corners, planes from corner cross products, chords by a plain loop
over sides, and the "open chord crosses the other face's interior" test by shapely's
DE-9IM relation in that face's plane (interior ∩ interior of dimension 1); departures by
shapely overlap areas of the base polygons and the state's :meth:`order_of`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation
from shapely.geometry import LineString, Polygon

from fold_env.sim.state import FoldState

#: Distances below this (× scale) count as "on the plane" (same role as the fast check's).
ON_PLANE = 1e-9


def face_corners_3d(
    base: FoldState, moving: np.ndarray, point: np.ndarray, axis: np.ndarray, angle: float
) -> list[np.ndarray]:
    """Each face's corners in 3-D: the base isometry applied corner by corner, then (for
    moving faces) a rotation by ``angle`` degrees about the line (point, axis)."""
    rot = Rotation.from_rotvec(np.deg2rad(angle) * np.asarray(axis, dtype=float))
    p = np.array([point[0], point[1], 0.0])
    out = []
    for f, cyc in enumerate(base.cp.faces_vertices):
        pts = []
        for v in cyc:
            x = base.faces_matrix[f] @ base.cp.vertices_coords[v] + base.faces_translation[f]
            q = np.array([x[0], x[1], 0.0])
            if moving[f]:
                q = rot.apply(q - p) + p
            pts.append(q)
        out.append(np.array(pts))
    return out


def _plane(poly: np.ndarray) -> tuple[np.ndarray, float]:
    best = None
    for k in range(1, len(poly) - 1):
        n = np.cross(poly[k] - poly[0], poly[k + 1] - poly[0])
        if best is None or np.linalg.norm(n) > np.linalg.norm(best):
            best = n
    assert best is not None
    n = best / np.linalg.norm(best)
    return n, float(n @ poly[0])


def _chord(poly: np.ndarray, n: np.ndarray, d: float, tol: float) -> list[np.ndarray] | None:
    """Ends of the chord where ``poly`` strictly straddles the plane, or None."""
    s = [float(n @ x - d) for x in poly]
    s = [0.0 if abs(v) <= tol else v for v in s]
    if not (max(s) > 0 and min(s) < 0):
        return None
    pts = []
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        sa, sb = s[k], s[(k + 1) % len(poly)]
        if sa == 0:
            pts.append(a)
        if sa * sb < 0:
            pts.append(a + sa / (sa - sb) * (b - a))
    return pts


def crossing_length(p: np.ndarray, q: np.ndarray, tol: float) -> float:
    """Length of relint(p) ∩ relint(q) for two planar convex polygons in 3-D (0 when
    they are coplanar, parallel or only touch)."""
    nq, dq = _plane(q)
    np_, dp = _plane(p)
    if np.linalg.norm(np.cross(np_, nq)) < 1e-12:
        return 0.0
    chord_p = _chord(p, nq, dq, tol)
    if chord_p is None or _chord(q, np_, dp, tol) is None:
        return 0.0
    # q's plane coordinates
    u = q[1] - q[0]
    u = u / np.linalg.norm(u)
    w = np.cross(nq, u)
    q2 = [((x - q[0]) @ u, (x - q[0]) @ w) for x in q]
    c2 = [((x - q[0]) @ u, (x - q[0]) @ w) for x in chord_p]
    far = max(range(len(c2)), key=lambda k: np.hypot(c2[k][0] - c2[0][0], c2[k][1] - c2[0][1]))
    seg = LineString([c2[0], c2[far]])
    poly = Polygon(q2)
    if seg.length == 0 or not seg.relate_pattern(poly, "1********"):
        return 0.0
    return float(seg.intersection(poly).length)


def reference_check(
    base: FoldState,
    moving: np.ndarray,
    point: np.ndarray,
    axis: np.ndarray,
    towards: int,
    angle: float,
) -> tuple[set[tuple[int, int]], dict[tuple[int, int], float]]:
    """``(departures, crossings)``: the (moving, stationary) pairs where the stationary face
    overlaps the moving one in the base on its swing side, and the crossing length of
    every (moving, stationary) pair at ``angle``."""
    cp = base.cp
    tol = ON_PLANE * cp.scale
    moving = np.asarray(moving, dtype=bool)
    flat = [
        Polygon(
            [base.faces_matrix[f] @ cp.vertices_coords[v] + base.faces_translation[f] for v in c]
        )
        for f, c in enumerate(cp.faces_vertices)
    ]
    departures = set()
    for m in np.flatnonzero(moving).tolist():
        for s in np.flatnonzero(~moving).tolist():
            if flat[m].intersection(flat[s]).area > 1e-9 * cp.scale**2:
                if base.order_of(s, m) * towards > 0:
                    departures.add((m, s))
    corners = face_corners_3d(base, moving, point, axis, angle)
    crossings = {}
    for m in np.flatnonzero(moving).tolist():
        for s in np.flatnonzero(~moving).tolist():
            crossings[(m, s)] = crossing_length(corners[m], corners[s], tol)
    return departures, crossings
