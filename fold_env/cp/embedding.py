"""Planar embedding of a straight-line graph: rotation system and faces.

Half-edge ``h`` of edge ``e`` is ``2e`` for ``u -> v`` and ``2e + 1`` for ``v -> u``
(``edges_vertices[e] = (u, v)``). Around every vertex the outgoing half-edges are sorted
counter-clockwise by angle (ties impossible in a valid planar graph). The face to the
left of ``u -> v`` continues with ``v -> w`` where ``w`` is the neighbour of ``v`` that
comes just *clockwise* of ``u``; following those links traces every face boundary with
the face on its left, i.e. bounded faces counter-clockwise and the outer face clockwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Rotation", "polygon_area", "rotation_system", "trace_faces"]


@dataclass(frozen=True)
class Rotation:
    """CCW rotation system in CSR form.

    ``order[offsets[v]:offsets[v + 1]]`` are the half-edges leaving ``v``, CCW by angle.
    ``position[h]`` is the index of half-edge ``h`` inside that slice.
    """

    offsets: np.ndarray
    order: np.ndarray
    position: np.ndarray
    angle: np.ndarray  # angle of every half-edge, radians in (-pi, pi]


def rotation_system(coords: np.ndarray, edges: np.ndarray) -> Rotation:
    """Sort the outgoing half-edges of every vertex counter-clockwise."""
    n_v = len(coords)
    n_e = len(edges)
    tails = np.empty(2 * n_e, dtype=np.int64)
    heads = np.empty(2 * n_e, dtype=np.int64)
    tails[0::2], heads[0::2] = edges[:, 0], edges[:, 1]
    tails[1::2], heads[1::2] = edges[:, 1], edges[:, 0]
    d = coords[heads] - coords[tails]
    angle = np.arctan2(d[:, 1], d[:, 0])
    order = np.lexsort((angle, tails))
    counts = np.bincount(tails, minlength=n_v)
    offsets = np.zeros(n_v + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    position = np.empty(2 * n_e, dtype=np.int64)
    position[order] = np.arange(2 * n_e) - offsets[tails[order]]
    return Rotation(offsets=offsets, order=order, position=position, angle=angle)


def polygon_area(points: np.ndarray) -> float:
    """Signed area (shoelace), positive for counter-clockwise polygons."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def trace_faces(
    coords: np.ndarray, edges: np.ndarray, rot: Rotation | None = None
) -> tuple[list[list[int]], list[list[int]]]:
    """Trace all face cycles of the embedding.

    Returns ``(bounded, outer)``: vertex cycles with positive signed area (the faces,
    CCW) and the remaining cycles (outer boundaries, clockwise or degenerate). Each
    cycle is also returned as half-edge lists by :func:`trace_half_edge_cycles`.
    """
    bounded_h, outer_h = trace_half_edge_cycles(coords, edges, rot)
    tails = np.empty(2 * len(edges), dtype=np.int64)
    tails[0::2], tails[1::2] = edges[:, 0], edges[:, 1]
    return [tails[c].tolist() for c in bounded_h], [tails[c].tolist() for c in outer_h]


def trace_half_edge_cycles(
    coords: np.ndarray, edges: np.ndarray, rot: Rotation | None = None
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Like :func:`trace_faces` but returns half-edge index cycles."""
    n_e = len(edges)
    if n_e == 0:
        return [], []
    rot = rot or rotation_system(coords, edges)
    tails = np.empty(2 * n_e, dtype=np.int64)
    heads = np.empty(2 * n_e, dtype=np.int64)
    tails[0::2], heads[0::2] = edges[:, 0], edges[:, 1]
    tails[1::2], heads[1::2] = edges[:, 1], edges[:, 0]
    h = np.arange(2 * n_e)
    twin = h ^ 1
    # next(h) = the half-edge leaving head(h) just clockwise of twin(h).
    v = heads
    deg = rot.offsets[v + 1] - rot.offsets[v]
    nxt = rot.order[rot.offsets[v] + (rot.position[twin] - 1) % deg]
    # Decompose the permutation `nxt` into cycles.
    seen = np.zeros(2 * n_e, dtype=bool)
    bounded: list[np.ndarray] = []
    outer: list[np.ndarray] = []
    nxt_list = nxt.tolist()
    for start in range(2 * n_e):
        if seen[start]:
            continue
        cyc = []
        cur = start
        while not seen[cur]:
            seen[cur] = True
            cyc.append(cur)
            cur = nxt_list[cur]
        cyc_arr = np.asarray(cyc, dtype=np.int64)
        area = polygon_area(coords[tails[cyc_arr]])
        (bounded if area > 0 else outer).append(cyc_arr)
    return bounded, outer
