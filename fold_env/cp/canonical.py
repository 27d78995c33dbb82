"""Canonicalization Φ and the dihedral symmetries of the square.

Φ (paper §3.1) gives every crease pattern one index order, so that the same pattern
read from two files, or built by two programs, has the same vertex, edge and face ids:

1. vertices sorted lexicographically by ``(x, y)``, rounded to ``decimals`` digits of the
   pattern's scale (so float noise from a symmetry does not change the order);
2. every edge oriented from its lower to its higher vertex id, edges sorted by
   ``(u, v)``;
3. every face cycle rotated to start at its smallest vertex (CCW kept), faces sorted by
   their sorted vertex lists.

Coordinates are not changed, only the order, so Φ is idempotent. The 8 symmetries act
about the centre of the bounding box; reflections reverse face cycles to keep them
CCW and keep M/V labels (a mirrored pattern folds the mirror-image model). Every
function returns :class:`IndexMap` s so that per-element data (actions, masks, targets)
can follow a pattern through Φ and through a symmetry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pattern import CreasePattern

__all__ = [
    "SYMMETRIES",
    "IndexMap",
    "apply_symmetry",
    "canonical_orbit",
    "canonicalize",
    "symmetry_map",
]

#: The dihedral group D4 as 2x2 matrices acting on (x - c, y - c).
SYMMETRIES: dict[str, np.ndarray] = {
    "identity": np.array([[1, 0], [0, 1]]),
    "rot90": np.array([[0, -1], [1, 0]]),
    "rot180": np.array([[-1, 0], [0, -1]]),
    "rot270": np.array([[0, 1], [-1, 0]]),
    "flip_x": np.array([[-1, 0], [0, 1]]),  # mirror in the vertical axis: x -> -x
    "flip_y": np.array([[1, 0], [0, -1]]),  # mirror in the horizontal axis: y -> -y
    "flip_diag": np.array([[0, 1], [1, 0]]),  # mirror in y = x
    "flip_antidiag": np.array([[0, -1], [-1, 0]]),  # mirror in y = -x
}


@dataclass(frozen=True)
class IndexMap:
    """Where every element of a source pattern went in a target pattern.

    ``vertices[i]``, ``edges[i]``, ``faces[i]``: the target index of source element
    ``i``. ``edges_flipped[i]``: the target edge runs the other way (``v -> u``), so a
    "left" side in the source is "right" in the target.
    """

    vertices: np.ndarray
    edges: np.ndarray
    edges_flipped: np.ndarray
    faces: np.ndarray

    def inverse(self) -> IndexMap:
        def inv(p: np.ndarray) -> np.ndarray:
            out = np.empty_like(p)
            out[p] = np.arange(len(p))
            return out

        e_inv = inv(self.edges)
        return IndexMap(inv(self.vertices), e_inv, self.edges_flipped[e_inv], inv(self.faces))

    def then(self, other: IndexMap) -> IndexMap:
        """The map of applying ``self`` and then ``other``."""
        return IndexMap(
            other.vertices[self.vertices],
            other.edges[self.edges],
            self.edges_flipped ^ other.edges_flipped[self.edges],
            other.faces[self.faces],
        )

    @staticmethod
    def identity(cp: CreasePattern) -> IndexMap:
        return IndexMap(
            np.arange(cp.n_vertices),
            np.arange(cp.n_edges),
            np.zeros(cp.n_edges, dtype=bool),
            np.arange(cp.n_faces),
        )


def _unindexed_metadata(cp: CreasePattern) -> dict:
    from .io.fold import INDEXED_PREFIXES

    return {k: v for k, v in cp.metadata.items() if not k.startswith(INDEXED_PREFIXES)}


def canonicalize(cp: CreasePattern, *, decimals: int = 8) -> tuple[CreasePattern, IndexMap]:
    """Φ(cp) and the map from ``cp`` 's indices to Φ(cp) 's."""
    coords = cp.vertices_coords
    origin = coords.min(axis=0) if cp.n_vertices else np.zeros(2)
    key = np.round((coords - origin) / cp.scale, decimals)
    v_order = np.lexsort((key[:, 1], key[:, 0]))  # old ids in new order
    v_new = np.empty(cp.n_vertices, dtype=np.int64)
    v_new[v_order] = np.arange(cp.n_vertices)

    e = v_new[cp.edges_vertices]
    flipped = e[:, 0] > e[:, 1]
    e_sorted = np.sort(e, axis=1)
    e_order = np.lexsort((e_sorted[:, 1], e_sorted[:, 0]))
    e_new = np.empty(cp.n_edges, dtype=np.int64)
    e_new[e_order] = np.arange(cp.n_edges)

    cycles = []
    for cyc in cp.faces_vertices:
        c = [int(v_new[v]) for v in cyc]
        lo = min(c)
        # The smallest rotation starting at the smallest vertex (a face walking out and
        # back along a dangling crease visits a vertex twice).
        cycles.append(min(tuple(c[k:] + c[:k]) for k in range(len(c)) if c[k] == lo))
    f_order = sorted(range(cp.n_faces), key=lambda f: (sorted(cycles[f]), cycles[f]))
    f_new = np.empty(cp.n_faces, dtype=np.int64)
    f_new[np.asarray(f_order, dtype=np.int64)] = np.arange(cp.n_faces)

    out = CreasePattern(
        vertices_coords=_ro(coords[v_order].copy()),
        edges_vertices=_ro(e_sorted[e_order].copy()),
        edges_assignment=_ro(cp.edges_assignment[e_order].copy()),
        edges_foldAngle=_ro(cp.edges_foldAngle[e_order].copy()),
        faces_vertices=tuple(cycles[f] for f in f_order),
        metadata=_unindexed_metadata(cp),
        given=cp.given | {"faces_vertices", "edges_assignment", "edges_foldAngle"},
        provenance=dict(cp.provenance),
    )
    return out, IndexMap(v_new, e_new, flipped, f_new)


def apply_symmetry(cp: CreasePattern, name: str) -> CreasePattern:
    """The pattern moved by one of :data:`SYMMETRIES` (indices unchanged)."""
    if name not in SYMMETRIES:
        raise KeyError(f"unknown symmetry {name!r}; expected one of {', '.join(SYMMETRIES)}")
    m = SYMMETRIES[name].astype(np.float64)
    coords = cp.vertices_coords
    lo, hi = coords.min(axis=0), coords.max(axis=0)
    c = (lo + hi) / 2.0
    moved = (coords - c) @ m.T + c
    reflect = np.linalg.det(m) < 0
    faces = tuple(tuple(reversed(f)) for f in cp.faces_vertices) if reflect else cp.faces_vertices
    return CreasePattern(
        vertices_coords=_ro(moved),
        edges_vertices=cp.edges_vertices,
        edges_assignment=cp.edges_assignment,
        edges_foldAngle=cp.edges_foldAngle,
        faces_vertices=faces,
        metadata=_unindexed_metadata(cp),
        given=cp.given,
        provenance=dict(cp.provenance),
    )


def symmetry_map(cp: CreasePattern, name: str) -> tuple[CreasePattern, IndexMap]:
    """Φ(g(cp)) and the map from Φ(cp) 's indices to Φ(g(cp)) 's.

    Element ``i`` of Φ(cp) is carried by the symmetry ``g`` onto element
    ``map.vertices[i]`` (etc.) of Φ(g(cp)).
    """
    _, to_canon = canonicalize(cp)
    gcp, to_gcanon = canonicalize(apply_symmetry(cp, name))
    return gcp, to_canon.inverse().then(to_gcanon)


def canonical_orbit(cp: CreasePattern) -> dict[str, tuple[CreasePattern, IndexMap]]:
    """All 8 symmetric images, each canonical, with maps from Φ(cp)."""
    return {name: symmetry_map(cp, name) for name in SYMMETRIES}


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
