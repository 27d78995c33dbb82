"""Planarization of line soup (SPEC §2): splits, overlaps, merges, snapping."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from fold_env.cp import CreasePattern, planarize
from fold_env.cp.errors import BoundaryError
from fold_env.cp.io.soup import cp_from_segments
from fold_env.cp.planarize import find_defects

SQUARE = [((0, 0), (1, 0)), ((1, 0), (1, 1)), ((1, 1), (0, 1)), ((0, 1), (0, 0))]


def soup(lines, assign=None) -> CreasePattern:
    assign = assign or ["B"] * 4 + ["V"] * (len(lines) - 4)
    return cp_from_segments(np.asarray(lines, dtype=float), assign)


def test_crossing_diagonals_are_split_at_the_centre() -> None:
    cp = soup([*SQUARE, ((0, 0), (1, 1)), ((1, 0), (0, 1))], ["B"] * 4 + ["V", "M"])
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (5, 8, 4)
    centre = np.flatnonzero(np.all(np.isclose(cp.vertices_coords, 0.5), axis=1))
    assert len(centre) == 1
    assert cp.assignment_counts()["V"] == 2 and cp.assignment_counts()["M"] == 2


def test_collinear_overlaps_merge_into_shared_edges() -> None:
    # Two overlapping pieces of the same midline, and a duplicate of the whole.
    lines = [*SQUARE, ((0, 0.5), (0.7, 0.5)), ((0.3, 0.5), (1, 0.5)), ((0, 0.5), (1, 0.5))]
    cp = soup(lines)
    inner = cp.edges_assignment == "V"
    assert inner.sum() == 3  # [0, .3], [.3, .7], [.7, 1]
    assert np.isclose(cp.edges_length[inner].sum(), 1.0)
    assert cp.n_faces == 2


def test_near_vertices_merge_and_endpoints_snap_onto_segments() -> None:
    eps_noise = 1e-6
    lines = [
        *SQUARE,
        ((0.5, 0 + eps_noise), (0.5, 0.5)),  # ends a hair above the bottom edge
        ((0.5, 0.5 + eps_noise), (0.5, 1)),  # starts a hair above the first's end
    ]
    cp = soup(lines)
    assert cp.n_faces == 2
    assert len(find_defects(cp.vertices_coords, cp.edges_vertices)) == 0
    bottom = np.flatnonzero(np.isclose(cp.vertices_coords[:, 1], 0, atol=1e-9))
    assert len(bottom) == 3  # the crease's foot was snapped onto the bottom edge


def test_priority_on_duplicates_boundary_beats_crease() -> None:
    _, _, assign, _, report = planarize(
        np.array([((0, 0), (1, 0)), ((0, 0), (1, 0)), ((0, 0), (1, 0))], float), ["F", "B", "M"]
    )
    assert assign.tolist() == ["B"] and report.n_duplicate_edges == 2


def test_conflicting_mv_duplicates_are_counted() -> None:
    _, _, assign, _, report = planarize(
        np.array([((0, 0), (1, 0)), ((0, 0), (1, 0))], float), ["M", "V"]
    )
    assert assign.tolist() == ["M"] and report.n_assignment_conflicts == 1


def test_eps_follows_flat_folders_rule() -> None:
    lines = np.array([((0, 0), (3, 0)), ((0, 0), (0, 0.3))], float)
    *_, report = planarize(lines, ["B", "B"])
    assert np.isclose(report.eps, 0.3 / 300)


def test_degenerate_segments_are_dropped() -> None:
    lines = np.array([*SQUARE, ((0.2, 0.2), (0.2, 0.2))], float)
    *_, report = planarize(lines, ["B"] * 5)
    assert report.n_dropped_degenerate == 1


def test_outline_edges_become_boundary() -> None:
    # The outline drawn as creases (as some files do) is relabelled B by topology.
    cp = soup([*SQUARE, ((0, 0), (1, 1))], ["M"] * 4 + ["V"])
    assert cp.assignment_counts()["B"] == 4 and cp.assignment_counts()["V"] == 1


grid = st.integers(0, 4).map(lambda k: k / 4)


def _has_floating_loop(lines: list) -> bool:
    """Whether the lines, noded by shapely, hold a cycle in a component that does not
    reach the square's outline (independent of the planarizer)."""
    import networkx as nx
    import shapely
    from shapely.geometry import LineString

    # on a fixed grid (snap rounding), as the planarizer merges points closer than eps
    noded = shapely.unary_union([LineString(s) for s in [*SQUARE, *lines]], grid_size=1e-9)
    g = nx.Graph()
    for part in getattr(noded, "geoms", [noded]):
        pts = [(round(x, 9), round(y, 9)) for x, y in part.coords]
        g.add_edges_from((u, v) for u, v in pairwise(pts) if u != v)  # noding's near-twins
    on_outline = {p for p in g if p[0] in (0.0, 1.0) or p[1] in (0.0, 1.0)}
    return any(
        not (comp & on_outline) and g.subgraph(comp).number_of_edges() >= len(comp)
        for comp in nx.connected_components(g)
    )


def test_a_floating_crease_loop_is_a_typed_error() -> None:
    # A triangle of creases connected to nothing: the face around it would have a hole.
    tri = [((0.25, 0.25), (0.25, 0.5)), ((0.25, 0.25), (0.5, 0.25)), ((0.25, 0.5), (0.5, 0.25))]
    assert _has_floating_loop(tri) and not _has_floating_loop(tri[:2])
    with pytest.raises(BoundaryError, match="closed loop that is not connected to its outline"):
        soup([*SQUARE, *tri], ["B"] * 4 + ["V"] * 3)
    # Joined to the outline by one more crease it is an ordinary pattern.
    cp = soup([*SQUARE, *tri, ((0.0, 0.25), (0.25, 0.25))], ["B"] * 4 + ["V"] * 4)
    assert np.isclose(cp.faces_area.sum(), 1.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(grid, grid, grid, grid), min_size=1, max_size=12))
# found by a CI run: a triangle of creases that touches nothing else
@example(raw=[(0.25, 0.25, 0.25, 0.5), (0.25, 0.25, 0.5, 0.25), (0.25, 0.5, 0.5, 0.25)])
def test_random_soup_planarizes_to_a_defect_free_sheet(raw: list) -> None:
    lines = [((a, b), (c, d)) for a, b, c, d in raw if (a, b) != (c, d)]
    if _has_floating_loop(lines):
        # FOLD faces are simple polygons: a loop of creases that does not reach the
        # outline would leave a face with a hole, and is refused as such
        with pytest.raises(BoundaryError, match="not connected to its outline"):
            soup([*SQUARE, *lines], ["B"] * 4 + ["V"] * len(lines))
        return
    cp = soup([*SQUARE, *lines], ["B"] * 4 + ["V"] * len(lines))
    assert find_defects(cp.vertices_coords, cp.edges_vertices) == []
    assert (cp.faces_area > 0).all()
    # Inner lines lie in the square, so the faces tile it exactly.
    assert np.isclose(cp.faces_area.sum(), 1.0)
    assert len(cp.boundary_loop) == int(cp.edges_is_boundary.sum())
    # Planarizing the result again changes nothing.
    again = soup(cp.vertices_coords[cp.edges_vertices], cp.edges_assignment.tolist())
    assert (again.n_vertices, again.n_edges, again.n_faces) == (
        cp.n_vertices,
        cp.n_edges,
        cp.n_faces,
    )


def test_large_soup_uses_the_tree_path() -> None:
    # 2 x 150 full-length grid lines: > 256 segments takes the STRtree branch.
    k = 150
    ts = np.linspace(0, 1, k + 2)[1:-1]
    lines = [((0, t), (1, t)) for t in ts] + [((t, 0), (t, 1)) for t in ts]
    cp = soup([*SQUARE, *lines], ["B"] * 4 + ["V"] * len(lines))
    assert cp.n_faces == (k + 1) ** 2
    assert cp.n_vertices == (k + 2) ** 2
