"""Line mode: add the creases a fold line needs, splitting the faces it crosses.

A fold line L in the folded (model) frame crosses some faces' folded images. Each such
face f is cut in *paper* coordinates by the pre-image of L under f's isometry, giving a
new flat crease; all faces hit by L are cut (Rabbit Ear's and Line-Folder's "fold through
all layers" behaviour — whether those layers then move is the fold's business). The cut
segments and the old edges are planarized into the new crease pattern, and the state is
carried over: split edges keep α and ρ, new creases start flat and unmarked, split faces
keep their isometry and their place in the stack.

Faces must be convex (every face of a flat-foldable CP is: Kawasaki bounds each sector by
180°); a non-convex face crossed by L is reported by ``ValueError`` naming it.
"""

from __future__ import annotations

import numpy as np

from ..cp.io.soup import cp_from_segments
from ..cp.pattern import CreasePattern
from .linefold import _TOUCH, convex_overlap
from .state import FoldState

__all__ = ["split_along_line"]


def _cut_segment(poly: np.ndarray, n: np.ndarray, d: float, tol: float) -> np.ndarray | None:
    """The chord of a convex polygon along n·x = d, or None if the line misses its interior."""
    s = poly @ n - d
    s[np.abs(s) <= tol] = 0.0
    if s.max() <= 0 or s.min() >= 0:
        return None
    pts = [poly[k] for k in np.flatnonzero(s == 0)]
    k = len(poly)
    for a in range(k):
        b = (a + 1) % k
        if s[a] * s[b] < 0:
            pts.append(poly[a] + (s[a] / (s[a] - s[b])) * (poly[b] - poly[a]))
    if len(pts) != 2:
        raise ValueError(f"the fold line meets a non-convex face {len(pts)} times")
    return np.asarray(pts)


def split_along_line(
    state: FoldState, n: np.ndarray, d: float, faces: np.ndarray | None = None
) -> tuple[FoldState, np.ndarray, np.ndarray]:
    """Split the faces crossed by L (only those in the ``faces`` mask, if given).

    Returns the new state, per new edge its parent edge in the old CP (−1 for the new
    creases), and per new face its parent face.
    """
    cp = state.cp
    tol = 1e-9 * cp.scale
    segs = []
    for f, cyc in enumerate(cp.faces_vertices):
        if faces is not None and not faces[f]:
            continue
        a, t = state.faces_matrix[f], state.faces_translation[f]
        poly = cp.vertices_coords[list(cyc)]
        n_p = a.T @ n
        d_p = d - float(n @ t)
        try:
            chord = _cut_segment(poly, n_p, d_p, tol)
        except ValueError as exc:
            raise ValueError(f"face {f}: {exc}") from None
        if chord is not None:
            segs.append(chord)
    if not segs:
        return state, np.arange(cp.n_edges), np.arange(cp.n_faces)
    old = cp.vertices_coords[cp.edges_vertices]
    all_segs = np.concatenate([old, np.asarray(segs)])
    assign = [*cp.edges_assignment.tolist(), *(["U"] * len(segs))]
    angles = np.concatenate([cp.edges_foldAngle, np.zeros(len(segs))])
    new_cp = cp_from_segments(all_segs, assign, angles, metadata=dict(cp.metadata), eps=tol)
    return _carry_state(state, cp, new_cp)


def _carry_state(
    state: FoldState, cp: CreasePattern, new_cp: CreasePattern
) -> tuple[FoldState, np.ndarray]:
    from shapely import contains_xy
    from shapely.geometry import Polygon

    # Edges: a new edge lies on the old edge whose segment contains its midpoint.
    mid = new_cp.vertices_coords[new_cp.edges_vertices].mean(axis=1)
    a = cp.vertices_coords[cp.edges_vertices[:, 0]]
    b = cp.vertices_coords[cp.edges_vertices[:, 1]]
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    tpar = np.einsum("kij,ij->ki", mid[:, None, :] - a[None], ab) / ll
    proj = a[None] + tpar[..., None] * ab[None]
    dist = np.hypot(*(mid[:, None, :] - proj).transpose(2, 0, 1))
    tol = 1e-9 * cp.scale
    on = (dist <= tol) & (tpar > 0) & (tpar < 1)
    parent_edge = np.where(on.any(axis=1), on.argmax(axis=1), -1)
    # Faces: a new face lies inside the old face containing an interior point of it.
    inner = np.array(
        [_interior_point(new_cp.vertices_coords[list(c)]) for c in new_cp.faces_vertices]
    )
    parent_face = np.full(new_cp.n_faces, -1, dtype=np.int64)
    for f, cyc in enumerate(cp.faces_vertices):
        hit = contains_xy(Polygon(cp.vertices_coords[list(cyc)]), inner[:, 0], inner[:, 1])
        parent_face[hit & (parent_face < 0)] = f
    if (parent_face < 0).any():
        raise ValueError("internal: a split face has no parent")
    known = parent_edge >= 0
    alpha = np.where(known, state.alpha[np.maximum(parent_edge, 0)], 0.0)
    rho = np.where(known, state.rho[np.maximum(parent_edge, 0)], 0.0)
    # Pairs: children of an overlapping pair inherit its order (non-overlapping ones are
    # dropped by the next layer build).
    children: dict[int, list[int]] = {}
    for g, p in enumerate(parent_face.tolist()):
        children.setdefault(p, []).append(g)
    pairs, above = [], []
    mats, trans = state.faces_matrix[parent_face], state.faces_translation[parent_face]
    folded = [
        new_cp.vertices_coords[list(c)] @ mats[g].T + trans[g]
        for g, c in enumerate(new_cp.faces_vertices)
    ]
    touch = _TOUCH * cp.scale
    for (i, j), s in zip(state.pairs.tolist(), state.above.tolist(), strict=True):
        for ci in children[i]:
            for cj in children[j]:
                # a separating-axis test, not a polygon overlay: see convex_overlap
                if len(children[i]) * len(children[j]) > 1 and (
                    convex_overlap(folded[ci], folded[cj]) <= touch
                ):
                    continue
                if ci < cj:
                    pairs.append((ci, cj))
                    above.append(s)
                else:
                    pairs.append((cj, ci))
                    above.append(-s)
    new_state = FoldState(
        cp=new_cp,
        alpha=alpha,
        rho=rho,
        faces_matrix=mats.copy(),
        faces_translation=trans.copy(),
        pairs=np.asarray(pairs, dtype=np.int64).reshape(-1, 2),
        above=np.asarray(above, dtype=np.int8),
        psi=state.psi,
        flipped=state.flipped,
        t=state.t,
    )
    for arr in ("alpha", "rho", "faces_matrix", "faces_translation", "pairs", "above"):
        getattr(new_state, arr).setflags(write=False)
    return new_state, parent_edge, parent_face


def _interior_point(poly: np.ndarray) -> np.ndarray:
    """A point strictly inside a convex polygon (its vertex centroid)."""
    return poly.mean(axis=0)
