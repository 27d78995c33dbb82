"""Develop a folded form back into its crease pattern.

A folded form (FOLD ``"foldedForm"`` frame, 2-D or 3-D coordinates) is an isometric
image of the paper, face by face. Walking the faces breadth-first across shared sides
and laying each one flat beside the last recovers the paper coordinates: each face
keeps its shape, and its winding (CCW with respect to its own normal) becomes CCW in
the plane, so faces that were seen from the back come out the right way round. Face 0
is laid down first, in its own plane's frame. If two faces put one vertex in different
places the surface does not develop to a flat sheet (it was cut, stretched, or is not
one sheet), and a GeometryError names the vertex.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from .errors import FormatError, GeometryError

__all__ = ["develop_folded_form"]


def _newell_normal(p: np.ndarray) -> np.ndarray:
    q = np.roll(p, -1, axis=0)
    n = np.array(
        [
            np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
            np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
            np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])),
        ]
    )
    norm = np.linalg.norm(n)
    return n / norm if norm > 0 else n


def develop_folded_form(
    vertices_coords: Sequence[Sequence[float]], faces_vertices: Sequence[Sequence[int]]
) -> np.ndarray:
    """Paper coordinates ``(V, 2)`` of a folded form with the given faces."""
    try:
        pts = np.array([list(p) + [0.0] * (3 - len(p)) for p in vertices_coords], dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise FormatError("vertices_coords must be lists of 2 or 3 numbers") from exc
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        raise GeometryError("vertices_coords must be finite 2-D or 3-D points")
    if not isinstance(faces_vertices, (list, tuple)) or not faces_vertices:
        raise FormatError("a folded form needs a non-empty faces_vertices list")
    n_v = len(pts)
    for f, cyc in enumerate(faces_vertices):
        if (
            not isinstance(cyc, (list, tuple))
            or len(cyc) < 3
            or any(isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < n_v for v in cyc)
        ):
            raise GeometryError("invalid face", element=("face", f))
    faces = [list(f) for f in faces_vertices]
    scale = float(np.linalg.norm(np.ptp(pts, axis=0))) or 1.0
    tol = 1e-4 * scale  # real files carry ~1e-5 relative noise
    side_faces: dict[tuple[int, int], list[int]] = {}
    for f, cyc in enumerate(faces):
        for i in range(len(cyc)):
            a, b = cyc[i], cyc[(i + 1) % len(cyc)]
            side_faces.setdefault((min(a, b), max(a, b)), []).append(f)
    out = np.full((n_v, 2), np.nan)
    placed_face = np.zeros(len(faces), dtype=bool)

    def place(f: int, anchor: tuple[int, int] | None) -> None:
        cyc = faces[f]
        p = pts[cyc]
        n = _newell_normal(p)
        if anchor is None:
            a, b = cyc[0], cyc[1]
            origin2 = np.zeros(2)
        else:
            a, b = anchor
            origin2 = out[a]
        e1 = pts[b] - pts[a]
        length = np.linalg.norm(e1)
        if length <= tol or np.linalg.norm(n) == 0:
            raise GeometryError("has a zero-length side or no area", element=("face", f))
        e1 /= length
        e2 = np.cross(n, e1)
        if anchor is None:
            d1 = np.array([1.0, 0.0])
        else:
            d1 = out[b] - out[a]
            norm = np.linalg.norm(d1)
            if norm <= tol:
                raise GeometryError("has a zero-length side", element=("face", f))
            d1 /= norm
        d2 = np.array([-d1[1], d1[0]])
        rel = p - pts[a]
        flat = origin2 + np.outer(rel @ e1, d1) + np.outer(rel @ e2, d2)
        for v, xy in zip(cyc, flat, strict=True):
            if np.isnan(out[v, 0]):
                out[v] = xy
            elif np.hypot(*(out[v] - xy)) > tol:
                raise GeometryError(
                    "the folded form does not develop into one flat sheet here",
                    element=("vertex", v),
                )
        placed_face[f] = True

    queue: deque[int] = deque()
    place(0, None)
    queue.append(0)
    while queue:
        f = queue.popleft()
        cyc = faces[f]
        for i in range(len(cyc)):
            a, b = cyc[i], cyc[(i + 1) % len(cyc)]
            for g in side_faces[(min(a, b), max(a, b))]:
                if not placed_face[g]:
                    place(g, (a, b) if _orientation_of(faces[g], a, b) else (b, a))
                    queue.append(g)
    if not placed_face.all():
        f = int(np.flatnonzero(~placed_face)[0])
        raise GeometryError("is not connected to face 0 (several sheets?)", element=("face", f))
    loose = np.flatnonzero(np.isnan(out[:, 0]))
    if len(loose):
        raise GeometryError("lies on no face of the folded form", element=("vertex", int(loose[0])))
    return out


def _orientation_of(cyc: list[int], a: int, b: int) -> bool:
    """True if the face's cycle contains a -> b (rather than b -> a)."""
    k = len(cyc)
    return any(cyc[i] == a and cyc[(i + 1) % k] == b for i in range(k))
