"""The 3-D crossing test in plain numpy, vectorized over pairs: the reference of the
compiled :func:`fold_env.sim.partial.crossing_pairs` (compared bit for bit in
``test_partial.py``). This is the numpy code the simulator ran until December 2026,
unchanged.
"""

from __future__ import annotations

import numpy as np

from fold_env.cp.pattern import CreasePattern
from fold_env.sim.partial import PLANE_RTOL, faces_polygons3d


def _chords(
    poly: np.ndarray, n_other: np.ndarray, d_other: np.ndarray, line: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pair: does polygon ``poly[p]`` strictly straddle the plane ``n·x = d`` of the
    other face, and the ends (parameters along ``line[p]``) of its open chord there."""
    s = np.einsum("pkj,pj->pk", poly, n_other) - d_other[:, None]
    s[np.abs(s) <= tol] = 0.0
    straddle = (s.max(axis=1) > 0) & (s.min(axis=1) < 0)
    nxt = np.roll(poly, -1, axis=1)
    s1 = np.roll(s, -1, axis=1)
    cross = (s > 0) & (s1 < 0) | (s < 0) & (s1 > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(cross, s / (s - s1), np.nan)
    pts = poly + w[..., None] * (nxt - poly)  # NaN where the side does not cross
    t = np.einsum("pkj,pj->pk", pts, line)
    t_on = np.einsum("pkj,pj->pk", poly, line)
    t = np.where(s == 0, t_on, t)  # corners on the plane are chord ends too
    t = np.where(cross | (s == 0), t, np.nan)
    with np.errstate(all="ignore"):
        lo = np.where(straddle, np.nanmin(np.where(straddle[:, None], t, 0.0), axis=1), 0.0)
        hi = np.where(straddle, np.nanmax(np.where(straddle[:, None], t, 0.0), axis=1), 0.0)
    return straddle, lo, hi


def numpy_crossing_pairs(
    cp: CreasePattern,
    rot: np.ndarray,
    trans: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
) -> np.ndarray:
    """Per candidate pair ``(fa[k], fb[k])`` of posed convex faces: the length by which
    their relative interiors cross in 3-D (> ``OVERLAP_RTOL · scale`` means they do;
    0 for pairs whose boxes are apart, coplanar or parallel pairs, and pairs that touch).

    Vectorized over pairs: a box filter, then the open-chord test of the module
    docstring on the survivors."""
    fa = np.asarray(fa, dtype=np.int64)
    fb = np.asarray(fb, dtype=np.int64)
    out = np.zeros(len(fa))
    if len(fa) == 0:
        return out
    tol = PLANE_RTOL * cp.scale
    poly = faces_polygons3d(cp, rot, trans)  # (F, K, 3)
    lo, hi = poly.min(axis=1), poly.max(axis=1)
    boxes = (np.minimum(hi[fa], hi[fb]) - np.maximum(lo[fa], lo[fb]) >= -tol).all(axis=1)
    k = np.flatnonzero(boxes)
    if len(k) == 0:
        return out
    a, b = fa[k], fb[k]
    normals = rot[:, :, 2]  # unit normals (rotations keep length)
    offsets = np.einsum("fj,fj->f", normals, trans)  # the paper origin lies on the face
    na, nb = normals[a], normals[b]
    line = np.cross(na, nb)
    length = np.linalg.norm(line, axis=1)
    ok = length > 1e-12  # parallel (or coplanar) planes: no crossing of interiors
    line = line / np.where(ok, length, 1.0)[:, None]
    sa, a_lo, a_hi = _chords(poly[a], nb, offsets[b], line, tol)
    sb, b_lo, b_hi = _chords(poly[b], na, offsets[a], line, tol)
    depth = np.minimum(a_hi, b_hi) - np.maximum(a_lo, b_lo)
    out[k] = np.where(ok & sa & sb, np.maximum(depth, 0.0), 0.0)
    return out
