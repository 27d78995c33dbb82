"""Every FOLD fixture loads with the counts INDEX.md gives, and round-trips exactly."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import FIXTURES, fixture_rows, parse_stats

from fold_env.cp import CreasePattern, load, local_checks
from fold_env.cp.io.fold import dumps_fold, parse_fold_text

ROWS = fixture_rows()
FOLD_FILES = sorted(k for k in ROWS if k.endswith(".fold"))
# Files whose data are not a CP in FOLD's conventions; their CP is derived on load.
DEVELOPED = {
    "fold/box.fold",
    "fold/simple.fold",
    "fold/squaretwist.fold",
    "fold/diagonal-folded.fold",
}
REORIENTED = {"rabbit-ear-mit/bird-base-3d.fold"}  # all faces clockwise in the file
PLANARIZED = {"rabbit-ear-mit/two-line.fold"}  # a zero-length edge and coincident vertices


def test_every_fixture_is_indexed() -> None:
    on_disk = {
        f"{p.parent.name}/{p.name}"
        for p in FIXTURES.glob("*/*")
        if p.suffix in (".fold", ".svg", ".cp", ".opx")
    }
    assert on_disk == set(ROWS)


@pytest.mark.parametrize("name", FOLD_FILES)
def test_fold_fixture_loads_with_index_counts(name: str) -> None:
    cp = load(FIXTURES / name)
    stats = parse_stats(ROWS[name]["stats"])
    if name in PLANARIZED:
        # Rabbit Ear's degenerate test graph: vertices 1 and 3 coincide, edge 2 has no length.
        assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (3, 2, 0)
        assert "planarized" in cp.provenance
        return
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (stats["V"], stats["E"], stats["F"])
    counts = {k: v for k, v in cp.assignment_counts().items() if v}
    if name == "rabbit-ear-mit/panels.fold":
        # No edges_assignment in the file: the outline defaults to B, the rest to U.
        assert counts == {"B": 12, "U": 4}
    else:
        assert counts == stats["assign"]
    if cp.is_sheet:
        assert (cp.faces_area > 0).all()
        assert len(cp.boundary_loop) == int(cp.edges_is_boundary.sum())
    if name in DEVELOPED:
        assert "developed" in cp.provenance


@pytest.mark.parametrize(
    "name", [n for n in FOLD_FILES if n not in DEVELOPED | REORIENTED | PLANARIZED]
)
def test_fold_round_trip_is_exact(name: str) -> None:
    text = (FIXTURES / name).read_text()
    original = json.loads(text)
    cp = load(FIXTURES / name)
    again = json.loads(dumps_fold(cp.to_fold()))
    assert again == original
    # And a second pass through CreasePattern changes nothing.
    cp2 = CreasePattern.from_arrays(
        again["vertices_coords"],
        again["edges_vertices"],
        again.get("edges_assignment"),
        again.get("edges_foldAngle"),
        again.get("faces_vertices"),
    )
    assert np.array_equal(cp2.vertices_coords, cp.vertices_coords)
    assert cp2.faces_vertices == cp.faces_vertices


def test_reoriented_fixture_round_trips_except_winding() -> None:
    name = "rabbit-ear-mit/bird-base-3d.fold"
    original = json.loads((FIXTURES / name).read_text())
    out = load(FIXTURES / name).to_fold()
    assert [list(reversed(f)) for f in out["faces_vertices"]] == original["faces_vertices"]
    for key in ("vertices_coords", "edges_vertices", "edges_assignment", "edges_foldAngle"):
        assert out[key] == original[key]


def test_derived_arrays_match_the_file_where_it_has_them() -> None:
    # kite.fold carries Rabbit Ear's derived arrays; ours must describe the same incidences.
    data = json.loads((FIXTURES / "rabbit-ear-mit/kite.fold").read_text())
    cp = load(FIXTURES / "rabbit-ear-mit/kite.fold")
    for v, ring in enumerate(data["vertices_vertices"]):
        assert sorted(ring) == sorted(cp.vertices_vertices[v].tolist())
    for f, fe in enumerate(data["faces_edges"]):
        assert sorted(fe) == sorted(cp.faces_edges[f].tolist())
    # vertices_vertices is CCW in ours: consecutive neighbours turn left.
    for v in range(cp.n_vertices):
        ring = cp.vertices_vertices[v]
        d = cp.vertices_coords[ring] - cp.vertices_coords[v]
        ang = np.arctan2(d[:, 1], d[:, 0])
        gaps = np.mod(np.diff(np.r_[ang, ang[0]]), 2 * np.pi)
        if len(ring) > 1:
            assert (gaps > 0).all() and np.isclose(gaps.sum(), 2 * np.pi)


def test_edges_faces_left_right_convention() -> None:
    cp = load(FIXTURES / "fold/diagonal-cp.fold")
    for e, (u, v) in enumerate(cp.edges_vertices.tolist()):
        left, right = cp.edges_faces[e]
        d = cp.vertices_coords[v] - cp.vertices_coords[u]
        normal_left = np.array([-d[1], d[0]])
        mid = (cp.vertices_coords[u] + cp.vertices_coords[v]) / 2
        for face, sign in ((left, 1), (right, -1)):
            if face < 0:
                continue
            centroid = cp.vertices_coords[list(cp.faces_vertices[face])].mean(axis=0)
            assert sign * np.dot(centroid - mid, normal_left) > 0


def test_multi_frame_file_picks_the_crease_pattern_frame() -> None:
    cp_dict = json.loads((FIXTURES / "fold/diagonal-cp.fold").read_text())
    doc = {
        "file_spec": 1.2,
        "frame_classes": ["foldedForm"],
        "vertices_coords": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
        "faces_vertices": [[0, 1, 2]],
        "edges_vertices": [[0, 1], [1, 2], [2, 0]],
        "file_frames": [
            {k: v for k, v in cp_dict.items() if not k.startswith("file_")}
            | {"frame_classes": ["creasePattern"]},
            {"frame_parent": 1, "frame_inherit": True, "frame_title": "inherits frame 1"},
        ],
    }
    from fold_env.cp.io.fold import cp_from_fold, fold_frames

    text = dumps_fold(doc)
    data = parse_fold_text(text)
    assert len(fold_frames(data)) == 3
    cp = cp_from_fold(data)
    assert (cp.n_vertices, cp.n_faces) == (4, 2)
    inherited = cp_from_fold(data, frame=2)
    assert inherited.n_faces == 2 and inherited.metadata["frame_title"] == "inherits frame 1"


@pytest.mark.parametrize(
    "name",
    [n for n in FOLD_FILES if n.startswith("flat-folder/") and ROWS[n]["claim"].startswith("yes")],
)
def test_flat_foldable_flat_folder_cps_pass_kawasaki_within_005_deg(name: str) -> None:
    report = local_checks(load(FIXTURES / name))
    assert report.kawasaki_max_error_deg <= 0.05
    assert len(report.maekawa_failures) == 0
    assert len(report.odd_degree) == 0


def test_developed_folded_form_keeps_the_sheet_shape() -> None:
    # diagonal-folded: the unit square folded along its diagonal; developed, it is the
    # unit square again (up to a rigid motion), with the same face areas.
    cp = load(FIXTURES / "fold/diagonal-folded.fold")
    ref = load(FIXTURES / "fold/diagonal-cp.fold")
    assert np.allclose(sorted(cp.faces_area), sorted(ref.faces_area))
    assert np.allclose(sorted(cp.edges_length), sorted(ref.edges_length))
    assert abs(cp.faces_area.sum() - 1.0) < 1e-12


def test_networkx_views() -> None:
    cp = load(FIXTURES / "flat-folder/002_traditional_Kabuto.fold")
    g = cp.to_networkx()
    assert (g.number_of_nodes(), g.number_of_edges()) == (cp.n_vertices, cp.n_edges)
    u, v = cp.edges_vertices[3]
    assert g.edges[int(u), int(v)]["assignment"] == cp.edges_assignment[3]
    dual = cp.face_dual_graph()
    interior = int(((cp.edges_faces >= 0).all(axis=1)).sum())
    assert (dual.number_of_nodes(), dual.number_of_edges()) == (cp.n_faces, interior)
    import networkx as nx

    assert nx.is_connected(dual)
