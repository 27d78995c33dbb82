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

__all__ = ["FlatGeometry", "flat_geometry", "padded_cycles", "reflection_across"]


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
    breadth-first level at a time, all faces of a level in one pass of array arithmetic
    (written out per entry: no BLAS call, whose summation order may vary). Each vertex is
    placed through the first face (by index) that has it, and the closure error is the
    largest distance of its other placements from that one. ``tests/sim/reference_geometry.py``
    keeps the face-by-face walk this replaced; the tests compare the two.
    """
    if not cp.is_sheet:
        raise ValueError("a pattern without faces cannot be folded")
    folded = np.asarray(folded, dtype=bool)
    n_f = cp.n_faces
    levels = _walk(cp, int(root_face))
    coords = cp.vertices_coords
    ev = cp.edges_vertices
    # rows a00, a01, a10, a11 and t0, t1 per face
    a = np.zeros((4, n_f))
    t = np.zeros((2, n_f))
    a[0, root_face] = a[3, root_face] = 1.0
    for faces, parents, edges in levels:
        pa, pt = a[:, parents], t[:, parents]
        c0, c1 = coords[ev[edges, 0]].T, coords[ev[edges, 1]].T
        # the crease's image under the parent's transform, p -> q
        px = pa[0] * c0[0] + pa[1] * c0[1] + pt[0]
        py = pa[2] * c0[0] + pa[3] * c0[1] + pt[1]
        qx = pa[0] * c1[0] + pa[1] * c1[1] + pt[0]
        qy = pa[2] * c1[0] + pa[3] * c1[1] + pt[1]
        dx, dy = qx - px, qy - py
        norm = np.hypot(dx, dy)
        dx, dy = dx / norm, dy / norm
        # reflection across that line: R = [[c, s], [s, -c]], t = p - R p
        c, s_ = dx * dx - dy * dy, 2 * dx * dy
        rtx = px - (c * px + s_ * py)
        rty = py - (s_ * px - c * py)
        ra = np.stack(
            [
                c * pa[0] + s_ * pa[2],
                c * pa[1] + s_ * pa[3],
                s_ * pa[0] - c * pa[2],
                s_ * pa[1] - c * pa[3],
            ]
        )
        rt = np.stack([c * pt[0] + s_ * pt[1] + rtx, s_ * pt[0] - c * pt[1] + rty])
        fold = folded[edges]
        a[:, faces] = np.where(fold, ra, pa)
        t[:, faces] = np.where(fold, rt, pt)
    mats = np.ascontiguousarray(a.T).reshape(n_f, 2, 2)
    trans = np.ascontiguousarray(t.T)

    # Every corner placed through its face; a vertex's first placement (face order) is its
    # position, the others measure the closure error.
    fv = _corners(cp)
    x, y = coords[fv, 0], coords[fv, 1]  # (F, K)
    img = np.stack(
        [
            a[0][:, None] * x + a[1][:, None] * y + t[0][:, None],
            a[2][:, None] * x + a[3][:, None] * y + t[1][:, None],
        ],
        axis=-1,
    ).reshape(-1, 2)
    ids = fv.ravel()
    verts, first = np.unique(ids, return_index=True)
    v_pos = np.full((cp.n_vertices, 2), np.nan)
    v_pos[verts] = img[first]
    d = np.hypot(*(img - v_pos[ids]).T)
    err = np.zeros(cp.n_vertices)
    np.maximum.at(err, ids, d)
    worst = int(np.argmax(err)) if err.max(initial=0.0) > 0 else -1
    det = a[0] * a[3] - a[1] * a[2]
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


_CORNERS: weakref.WeakKeyDictionary[CreasePattern, np.ndarray] = weakref.WeakKeyDictionary()


def _corners(cp: CreasePattern) -> np.ndarray:
    got = _CORNERS.get(cp)
    if got is None:
        got = padded_cycles(cp.faces_vertices)
        got.setflags(write=False)
        _CORNERS[cp] = got
    return got
