"""A slow, independent reference for counting valid layer orders (tests only).

It shares nothing with :mod:`fold_env.sim.layers`: the folded geometry comes from the
plain face-by-face walk of ``reference_geometry.py``, overlaps and cells come from shapely polygon operations, the rules
are written directly from their physical statement, and every one of the 2^P sign
vectors of the P overlapping pairs is tested (vectorized over all of them at once).

A sign vector ``x`` (x[k] = +1: the first face of pair k is above the second, towards
+z) is a valid layer order iff

1. **creases**: every M/V crease stacks its faces as FOLD says (with A showing its front,
   a valley puts B above A, a mountain below; reversed when A is flipped);
2. **cells**: in every cell of the overlay (a region covered by a fixed set of faces), the
   faces are totally ordered: no three of them form a cycle;
3. **no face inside a fold**: along a folded crease A|B, no face C lying on the crease's
   side of it (covering the paper next to the crease) is stacked between A and B, unless
   C itself folds along that line (rule 4) or ends there with a raw edge;
4. **folds don't interleave**: two folded creases A|B and C|D along a common segment
   with all four faces on the same side are stacked nested or disjoint (not A<C<B<D);
5. **flat creases keep layers together**: across a flat crease A|B the paper continues,
   so every face C covering both sides of it is on the same side of A and of B, and for
   two overlapping flat creases A|B, C|D (A, C on one side) A vs C equals B vs D.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np
import shapely
from reference_geometry import reference_flat_geometry
from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient
from shapely.ops import polygonize

from fold_env.cp import CreasePattern

FOLDED = ("M", "V", "U")


class _Crease(NamedTuple):
    a: int  # left face
    b: int  # right face
    line: LineString  # folded image
    p: np.ndarray
    q: np.ndarray
    side_a: int  # side of p -> q on which the face lies (+1 left)
    side_b: int
    folded: bool


def _band(p: np.ndarray, q: np.ndarray, side: int, width: float) -> Polygon:
    d = q - p
    n = np.array([-d[1], d[0]]) / np.hypot(*d) * side * width
    # shrink along the segment a little so neighbours at the ends do not count
    t = d * 1e-3
    return Polygon([p + t, q - t, q - t + n, p + t + n])


def _shared_length(a: LineString, b: LineString, grid: float) -> float:
    """Length of the common part of two segments, robust to float noise (snap rounding)."""
    return float(shapely.intersection(a, b, grid_size=grid).length)


def reference_count(
    cp: CreasePattern, assignment: np.ndarray | None = None, max_pairs: int = 18
) -> int:
    """Number of valid layer orders of ``cp`` folded along its M/V/U creases (brute force)."""
    assign = cp.edges_assignment if assignment is None else np.asarray(assignment)
    geom = reference_flat_geometry(cp, np.isin(assign, FOLDED))
    scale = cp.scale
    tiny_area = 1e-9 * scale * scale
    polys = [orient(Polygon(geom.vertices_coords[list(f)])) for f in cp.faces_vertices]
    n_f = len(polys)
    pairs = [
        (i, j)
        for i in range(n_f)
        for j in range(i + 1, n_f)
        if polys[i].intersection(polys[j]).area > tiny_area
    ]
    n_p = len(pairs)
    if n_p > max_pairs:
        raise ValueError(f"{n_p} overlapping pairs: too many for brute force")
    index = {p: k for k, p in enumerate(pairs)}
    # all sign vectors, one per row
    rows = np.arange(2**n_p, dtype=np.int64)[:, None]
    x = (1 - 2 * ((rows >> np.arange(n_p)) & 1)).astype(np.int8)
    ok = np.ones(len(x), dtype=bool)

    def above(f: int, g: int) -> np.ndarray:
        """Rows' value of "f above g" (+1/-1); f and g must overlap."""
        if f < g:
            return x[:, index[(f, g)]]
        return -x[:, index[(g, f)]]

    def overlap(f: int, g: int) -> bool:
        return (min(f, g), max(f, g)) in index

    orient_ = geom.faces_orientation
    width = 1e-6 * scale
    ef = cp.edges_faces
    # 1. creases
    for e in range(cp.n_edges):
        a, b = int(ef[e, 0]), int(ef[e, 1])
        if a < 0 or b < 0 or assign[e] not in ("M", "V"):
            continue
        want = orient_[a] * (1 if assign[e] == "V" else -1)  # value of "b above a"
        ok &= above(b, a) == want
    # 2. cells
    grid = 1e-9 * scale
    cells = list(polygonize(shapely.union_all([p.exterior for p in polys], grid_size=grid)))
    for cell in cells:
        if cell.area <= tiny_area:
            continue
        pt = cell.representative_point()
        inside = [f for f in range(n_f) if polys[f].contains(pt)]
        for f, g, h in itertools.combinations(inside, 3):
            ab, bc, ca = above(f, g), above(g, h), above(h, f)
            ok &= ~((ab == bc) & (bc == ca))
    # creases as folded segments
    segs = []
    for e in range(cp.n_edges):
        a, b = int(ef[e, 0]), int(ef[e, 1])
        if a < 0 or b < 0:
            continue
        p, q = geom.vertices_coords[cp.edges_vertices[e]]
        line = LineString([p, q])

        def side_of(f: int, p: np.ndarray = p, q: np.ndarray = q) -> int:
            # the side of p -> q on which face f touches the segment (faces may be non-convex)
            left = polys[f].intersection(_band(p, q, 1, width)).area
            right = polys[f].intersection(_band(p, q, -1, width)).area
            return 1 if left > right else -1

        segs.append(_Crease(a, b, line, p, q, side_of(a), side_of(b), assign[e] in FOLDED))
    # edges of each face lying along a segment (to exclude faces that end/fold there)
    edge_lines = {
        e: LineString(geom.vertices_coords[cp.edges_vertices[e]]) for e in range(cp.n_edges)
    }
    faces_edges = cp.faces_edges

    def has_edge_along(f: int, line: LineString) -> bool:
        return any(
            _shared_length(edge_lines[int(e)], line, grid) > 1e-9 * scale for e in faces_edges[f]
        )

    for cr in segs:
        a, b, line, p, q, sa, sb = cr.a, cr.b, cr.line, cr.p, cr.q, cr.side_a, cr.side_b
        if cr.folded:
            assert sa == sb, "a folded crease must have both faces on one side"
            band = _band(p, q, sa, width)
            for c in range(n_f):
                if c in (a, b) or not overlap(a, c) or not overlap(b, c):
                    continue
                if polys[c].intersection(band).area <= 1e-6 * band.area:
                    continue
                if has_edge_along(c, line):
                    # C ends or folds here: a flat crease of C still makes it a tortilla
                    along = [
                        int(g)
                        for g in faces_edges[c]
                        if _shared_length(edge_lines[int(g)], line, grid) > 1e-9 * scale
                    ]
                    if not all(assign[g] in ("F", "J") for g in along):
                        continue
                # 3. C not between A and B
                ok &= above(c, a) == above(c, b)
        else:
            # 5a. a face spanning the flat crease
            for c in range(n_f):
                if c in (a, b) or not overlap(a, c) or not overlap(b, c):
                    continue
                pos = (
                    polys[c].intersection(_band(p, q, sa, width)).area > 1e-6 * width * line.length
                )
                neg = (
                    polys[c].intersection(_band(p, q, sb, width)).area > 1e-6 * width * line.length
                )
                if pos and neg and not has_edge_along(c, line):
                    ok &= above(a, c) == above(b, c)
    # 4 / 5b: pairs of creases along a common segment
    for c1, c2 in itertools.combinations(segs, 2):
        if _shared_length(c1.line, c2.line, grid) <= 1e-9 * scale:
            continue
        a, b, c, d, sa1 = c1.a, c1.b, c2.a, c2.b, c1.side_a
        # the side of c2's first face, relative to c1's direction
        flip = 1 if np.dot(c1.q - c1.p, c2.q - c2.p) > 0 else -1
        sc = c2.side_a * flip
        if c1.folded and c2.folded:
            if sa1 == sc:  # same side: 4. no interleaving
                c_in = above(c, a) != above(c, b)
                d_in = above(d, a) != above(d, b)
                ok &= c_in == d_in
        elif not c1.folded and not c2.folded:
            # 5b. A with the face of e2 on its side, B with the other
            cc, dd = (c, d) if sc == sa1 else (d, c)
            if overlap(a, cc) and overlap(b, dd):
                ok &= above(a, cc) == above(b, dd)
    return int(ok.sum())


def overlapping_pairs(cp: CreasePattern, assignment: np.ndarray | None = None) -> int:
    """Number of face pairs whose folded images overlap (shapely)."""
    assign = cp.edges_assignment if assignment is None else np.asarray(assignment)
    geom = reference_flat_geometry(cp, np.isin(assign, FOLDED))
    polys = [orient(Polygon(geom.vertices_coords[list(f)])) for f in cp.faces_vertices]
    tiny = 1e-9 * cp.scale**2
    tree = shapely.STRtree(polys)
    i, j = tree.query(polys, predicate="intersects")
    return sum(
        1
        for a, b in zip(i.tolist(), j.tolist(), strict=True)
        if a < b and polys[a].intersection(polys[b]).area > tiny
    )
