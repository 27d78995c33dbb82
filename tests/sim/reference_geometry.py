"""The face-by-face walk that :func:`fold_env.sim.flat.flat_geometry` replaced (tests only).

A breadth-first walk over the faces with one small matrix product per face, and every
vertex placed face by face: slow, plainly written, and the reference the vectorized walk is
compared with (``tests/sim/test_flat_geometry.py``). The slow layer-order reference
(``reference_layers.py``) folds with it, so it shares no geometry code with the simulator.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from fold_env.cp.pattern import CreasePattern
from fold_env.sim.flat import FlatGeometry, reflection_across


def reference_flat_geometry(
    cp: CreasePattern, folded: np.ndarray, *, root_face: int = 0
) -> FlatGeometry:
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
