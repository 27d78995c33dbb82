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

import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..cp.pattern import CreasePattern

__all__ = ["FlatGeometry", "face_cycles", "flat_geometry", "padded_cycles", "reflection_across"]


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

    The walk's tree (which face reaches which, across which edge) depends on the CP and
    the root only, so it is computed once per pair; the transforms are then composed one
    breadth-first level at a time, all faces of a level at once, with the very products
    the face-by-face walk computed (batched ``@``), so the transforms are bit-identical to
    it: later steps read the sign of a zero and the last bit (an arctan2, a sign test).
    Each vertex is placed through the first face (by index) that has it, and the closure
    error is the largest distance of its other placements from that one.
    ``tests/sim/reference_geometry.py`` keeps the face-by-face walk this replaced; the tests
    compare the two bit for bit.
    """
    if not cp.is_sheet:
        raise ValueError("a pattern without faces cannot be folded")
    folded = np.asarray(folded, dtype=bool)
    n_f = cp.n_faces
    levels = _walk(cp, int(root_face))
    coords = cp.vertices_coords
    ev = cp.edges_vertices
    mats = np.zeros((n_f, 2, 2))
    trans = np.zeros((n_f, 2))
    mats[root_face] = np.eye(2)
    for faces, parents, edges in levels:
        # The face-by-face walk's arithmetic, a level at a time: the same ``@`` products
        # (batched over the level's faces, one 2x2 product each, so every entry gets the
        # very bits the walk gave it: the sign of a zero and the last bit reach later
        # steps, an arctan2 or a sign test).
        a_f, t_f = mats[parents], trans[parents]
        p = (a_f @ coords[ev[edges, 0]][:, :, None])[:, :, 0] + t_f
        q = (a_f @ coords[ev[edges, 1]][:, :, None])[:, :, 0] + t_f
        d = q - p
        d = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        r = np.empty((len(faces), 2, 2))
        r[:, 0, 0] = d[:, 0] ** 2 - d[:, 1] ** 2
        r[:, 0, 1] = r[:, 1, 0] = 2 * d[:, 0] * d[:, 1]
        r[:, 1, 1] = d[:, 1] ** 2 - d[:, 0] ** 2
        t = p - (r @ p[:, :, None])[:, :, 0]
        fold = folded[edges]
        mats[faces] = np.where(fold[:, None, None], r @ a_f, a_f)
        trans[faces] = np.where(fold[:, None], (r @ t_f[:, :, None])[:, :, 0] + t, t_f)

    # Every corner placed through its face; a vertex's first placement (face order) is its
    # position, the others measure the closure error.
    fv = face_cycles(cp)
    img = (coords[fv] @ mats.transpose(0, 2, 1) + trans[:, None]).reshape(-1, 2)
    ids = fv.ravel()
    verts, first = np.unique(ids, return_index=True)
    v_pos = np.full((cp.n_vertices, 2), np.nan)
    v_pos[verts] = img[first]
    d = np.hypot(*(img - v_pos[ids]).T)
    err = np.zeros(cp.n_vertices)
    np.maximum.at(err, ids, d)
    worst = int(np.argmax(err)) if err.max(initial=0.0) > 0 else -1
    det = mats[:, 0, 0] * mats[:, 1, 1] - mats[:, 0, 1] * mats[:, 1, 0]
    return FlatGeometry(
        faces_matrix=mats,
        faces_translation=trans,
        faces_orientation=np.sign(det).astype(np.int8),
        vertices_coords=v_pos,
        closure_error=float(err.max(initial=0.0) / cp.scale) if cp.n_vertices else 0.0,
        worst_vertex=worst,
    )


#: Per CP: root face -> the walk's levels (see :func:`_walk`).
_WALKS: weakref.WeakKeyDictionary[CreasePattern, dict[int, list]] = weakref.WeakKeyDictionary()


def _walk(cp: CreasePattern, root: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The breadth-first walk over the faces from ``root``, as levels ``(faces, parents,
    edges)``: each face is reached from its parent across that edge (the first time any
    face of the previous level sees it, in queue order and in each face's edge order)."""
    per_cp = _WALKS.setdefault(cp, {})
    got = per_cp.get(root)
    if got is not None:
        return got
    n_f = cp.n_faces
    done = np.zeros(n_f, dtype=bool)
    done[root] = True
    faces_edges, faces_faces = cp.faces_edges, cp.faces_faces
    levels = []
    current = [root]
    while current:
        nxt: list[int] = []
        parents: list[int] = []
        edges: list[int] = []
        for f in current:
            for e, g in zip(faces_edges[f].tolist(), faces_faces[f].tolist(), strict=True):
                if g < 0 or done[g]:
                    continue
                done[g] = True
                nxt.append(g)
                parents.append(f)
                edges.append(e)
        if nxt:
            levels.append(tuple(np.asarray(x, dtype=np.int64) for x in (nxt, parents, edges)))
        current = nxt
    if not done.all():
        raise ValueError(f"face {int(np.flatnonzero(~done)[0])} is not connected to face {root}")
    per_cp[root] = levels
    return levels


def padded_cycles(faces_vertices: Sequence[Sequence[int]]) -> np.ndarray:
    """``(F, K)`` vertex cycles padded by repeating the first vertex (a zero-length side,
    harmless for projections and plane tests; a vertex placed twice by one face)."""
    k = max((len(f) for f in faces_vertices), default=1)
    return np.array([[*f, *[f[0]] * (k - len(f))] for f in faces_vertices], dtype=np.int64)


_FACE_CYCLES: weakref.WeakKeyDictionary[CreasePattern, np.ndarray] = weakref.WeakKeyDictionary()


def face_cycles(cp: CreasePattern) -> np.ndarray:
    """``padded_cycles(cp.faces_vertices)``, built once per CP (read-only): the 3-D
    checks pose every face's corners on every probe."""
    got = _FACE_CYCLES.get(cp)
    if got is None:
        got = padded_cycles(cp.faces_vertices)
        got.setflags(write=False)
        _FACE_CYCLES[cp] = got
    return got
