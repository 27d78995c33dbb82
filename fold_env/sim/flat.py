"""Flat folded geometry: where every face of a crease pattern lands when folded flat.

In a flat-folded state every face is moved by a planar isometry ``x -> A x + t`` (A
orthogonal: a rotation when the face shows its front, a reflection when it shows its
back). Crossing a crease folded by ±180° reflects across the crease's image; crossing a
flat one (0°) changes nothing. Starting from a root face that stays where it is, a
breadth-first walk over the faces gives every transform (FOLD's ``flatFoldedGeometry``,
ORIPA's step 2). On a simply connected sheet this is consistent iff Kawasaki holds at every
vertex; the walk measures the *closure error* directly: every vertex must land on one point
whichever face it is reached through.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..cp.pattern import CreasePattern

__all__ = ["FlatGeometry", "flat_geometry", "reflection_across"]


@dataclass(frozen=True)
class FlatGeometry:
    """Per-face isometries of a flat-folded crease pattern.

    Attributes:
        faces_matrix: ``(F, 2, 2)`` orthogonal parts.
        faces_translation: ``(F, 2)``.
        faces_orientation: ``(F,)`` +1 where the face shows its front (det A = +1), -1 where
            it is flipped.
        vertices_coords: ``(V, 2)`` folded vertex positions (from the first face that
            reached each vertex).
        closure_error: largest distance between two placements of one vertex, in units of
            the pattern's scale (0 for a consistent fold).
        worst_vertex: the vertex with that error (-1 when consistent).
    """

    faces_matrix: np.ndarray
    faces_translation: np.ndarray
    faces_orientation: np.ndarray
    vertices_coords: np.ndarray
    closure_error: float
    worst_vertex: int

    def apply(self, face: int, points: np.ndarray) -> np.ndarray:
        """Folded image of paper points lying on ``face``."""
        return points @ self.faces_matrix[face].T + self.faces_translation[face]


def reflection_across(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Affine reflection ``(R, t)`` across the line through points p and q."""
    d = q - p
    d = d / np.hypot(*d)
    r = np.array(
        [[d[0] ** 2 - d[1] ** 2, 2 * d[0] * d[1]], [2 * d[0] * d[1], d[1] ** 2 - d[0] ** 2]]
    )
    return r, p - r @ p


def flat_geometry(cp: CreasePattern, folded: np.ndarray, *, root_face: int = 0) -> FlatGeometry:
    """Fold ``cp`` flat along the edges where ``folded`` is True (180° creases).

    The root face keeps the identity transform. Raises ValueError for a pattern without
    faces; an inconsistent fold is *not* an error here: read ``closure_error``.
    """
    if not cp.is_sheet:
        raise ValueError("a pattern without faces cannot be folded")
    folded = np.asarray(folded, dtype=bool)
    n_f = cp.n_faces
    mats = np.zeros((n_f, 2, 2))
    trans = np.zeros((n_f, 2))
    done = np.zeros(n_f, dtype=bool)
    coords = cp.vertices_coords
    v_pos = np.full((cp.n_vertices, 2), np.nan)
    err = np.zeros(cp.n_vertices)
    mats[root_face] = np.eye(2)
    done[root_face] = True
    queue = deque([root_face])
    faces_edges = cp.faces_edges
    faces_faces = cp.faces_faces
    ev = cp.edges_vertices
    while queue:
        f = queue.popleft()
        a_f, t_f = mats[f], trans[f]
        for e, g in zip(faces_edges[f].tolist(), faces_faces[f].tolist(), strict=True):
            if g < 0 or done[g]:
                continue
            if folded[e]:
                p = a_f @ coords[ev[e, 0]] + t_f
                q = a_f @ coords[ev[e, 1]] + t_f
                r, t = reflection_across(p, q)
                mats[g] = r @ a_f
                trans[g] = r @ t_f + t
            else:
                mats[g] = a_f
                trans[g] = t_f
            done[g] = True
            queue.append(g)
    if not done.all():
        raise ValueError(
            f"face {int(np.flatnonzero(~done)[0])} is not connected to face {root_face}"
        )
    # Place every vertex through every face that contains it; measure disagreement.
    for f, cyc in enumerate(cp.faces_vertices):
        idx = list(cyc)
        img = coords[idx] @ mats[f].T + trans[f]
        known = ~np.isnan(v_pos[idx, 0])
        if known.any():
            d = np.hypot(*(img[known] - v_pos[idx][known]).T)
            np.maximum.at(err, np.asarray(idx)[known], d)
        unknown = np.asarray(idx)[~known]
        v_pos[unknown] = img[~known]
    worst = int(np.argmax(err)) if err.max() > 0 else -1
    return FlatGeometry(
        faces_matrix=mats,
        faces_translation=trans,
        faces_orientation=np.sign(np.linalg.det(mats)).astype(np.int8),
        vertices_coords=v_pos,
        closure_error=float(err.max() / cp.scale) if cp.n_vertices else 0.0,
        worst_vertex=worst,
    )
