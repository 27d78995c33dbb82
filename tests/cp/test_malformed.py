"""Malformed input: every bad file gets a typed error that names the problem and where.

Policy under test (see ``fold_env.cp.errors``): bad input raises a
:class:`CreasePatternError` subclass whose message names the problem and the place
(file, line, or element such as ``edge 17``); nothing else escapes, nothing hangs,
nothing half-loaded is returned. A FOLD frame *with* ``faces_vertices`` is validated
strictly; a frame *without* faces that is not a clean embedding is line soup and is
planarized, but NaN, dangling indices and wrong types are still errors.
"""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fold_env.cp import CreasePattern, load, save
from fold_env.cp.errors import (
    BoundaryError,
    CreasePatternError,
    DanglingIndexError,
    FormatError,
    GeometryError,
    PlanarityError,
    SizeLimitError,
)
from fold_env.cp.io import atomic
from fold_env.cp.io.fold import cp_from_fold, parse_fold_text, read_fold
from fold_env.cp.limits import DEFAULT_LIMITS, Limits
from learn2fold.cli import main as cli_main

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
FOLD_DIRS = ("flat-folder", "fold", "rabbit-ear-mit")
FOLD_FIXTURES = sorted(p for d in FOLD_DIRS for p in (FIXTURES / d).glob("*.fold"))
FOLD_IDS = [f"{p.parent.name}/{p.name}" for p in FOLD_FIXTURES]
TEXTS = {p: p.read_text(encoding="utf-8") for p in FOLD_FIXTURES}
DICTS = {p: json.loads(t) for p, t in TEXTS.items()}


# ---------------------------------------------------------------------- helpers
def square(**changes: Any) -> dict[str, Any]:
    """A unit square with faces; ``key=...`` drops a key, anything else replaces it."""
    d: dict[str, Any] = {
        "file_spec": 1.2,
        "vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
        "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0]],
        "edges_assignment": ["B", "B", "B", "B"],
        "faces_vertices": [[0, 1, 2, 3]],
    }
    for key, value in changes.items():
        if value is ...:
            d.pop(key, None)
        else:
            d[key] = value
    return d


def load_text(
    text: str | bytes,
    source: str | None = None,
    *,
    limits: Limits = DEFAULT_LIMITS,
    frame: int | None = None,
) -> CreasePattern:
    data = parse_fold_text(text, source=source, limits=limits)
    return cp_from_fold(data, frame=frame, source=source, limits=limits)


def load_dict(d: dict[str, Any], **kw: Any) -> CreasePattern:
    return load_text(json.dumps(d), **kw)


def check_invariants(cp: CreasePattern) -> None:
    """What every returned crease pattern guarantees, whatever the input was."""
    assert isinstance(cp, CreasePattern)
    v, e = cp.vertices_coords, cp.edges_vertices
    assert v.ndim == 2 and v.shape[1] == 2 and v.dtype == np.float64
    assert np.isfinite(v).all()
    assert e.ndim == 2 and e.shape[1] == 2 and e.dtype == np.int64
    if cp.n_edges:
        assert e.min() >= 0 and e.max() < cp.n_vertices
        assert (e[:, 0] != e[:, 1]).all()
    assert len(cp.edges_assignment) == cp.n_edges
    assert len(cp.edges_foldAngle) == cp.n_edges
    assert np.isfinite(cp.edges_foldAngle).all()
    assert (np.abs(cp.edges_foldAngle) <= 180 + 1e-9).all()
    assert set(cp.edges_assignment.tolist()) <= set("BMVFUCJ")
    for face in cp.faces_vertices:
        assert len(face) >= 3
        assert all(0 <= i < cp.n_vertices for i in face)
    if cp.n_faces:
        assert (cp.faces_area > 0).all()


def assert_names(exc: CreasePatternError, kind: str, index: int) -> None:
    assert exc.element == (kind, index)
    assert f"{kind} {index}" in str(exc)


# ---------------------------------------------------------------------- 1. truncated JSON
def _check_truncated(text: str, pos: int, source: str | None) -> None:
    prefix = text[:pos]
    try:
        data = parse_fold_text(prefix, source=source)
    except FormatError as exc:
        # The only prefixes that fail elsewhere than in the JSON decoder are valid JSON.
        assert "not valid JSON" in exc.problem
        assert exc.line is not None
        assert 1 <= exc.line <= prefix.count("\n") + 1
        assert f"line {exc.line}" in str(exc)
        if source:
            assert exc.source == source and str(exc).startswith(source)
        return
    # The prefix happens to be a complete JSON document (e.g. only whitespace was cut).
    try:
        cp = cp_from_fold(data, source=source)
    except CreasePatternError:
        return
    check_invariants(cp)


@pytest.mark.parametrize("path", FOLD_FIXTURES, ids=FOLD_IDS)
@settings(max_examples=12, deadline=None)
@given(frac=st.floats(min_value=0.0, max_value=1.0, exclude_max=True))
def test_truncated_fixture(path: Path, frac: float) -> None:
    text = TEXTS[path]
    _check_truncated(text, int(frac * len(text)), str(path))


@pytest.mark.parametrize("path", FOLD_FIXTURES, ids=FOLD_IDS)
def test_truncated_fixture_at_structural_points(path: Path) -> None:
    """Deterministic cuts right before/after every bracket of the first few hundred."""
    text = TEXTS[path]
    cuts = [i for i, c in enumerate(text) if c in '[]{},:"'][:300]
    for pos in {0, 1, len(text) - 1, *cuts, *(c + 1 for c in cuts)}:
        if pos < len(text):
            _check_truncated(text, pos, None)


def test_fixtures_are_valid() -> None:
    """The truncation tests start from files that load (otherwise they prove nothing)."""
    assert len(FOLD_FIXTURES) >= 20
    for path in FOLD_FIXTURES:
        check_invariants(read_fold(str(path)))


def test_truncated_file_on_disk_names_file_and_line(tmp_path: Path) -> None:
    src = FIXTURES / "rabbit-ear-mit" / "crane.fold"
    text = src.read_text()
    cut = text.index("edges_vertices") + 40
    bad = tmp_path / "crane.fold"
    bad.write_text(text[:cut])
    with pytest.raises(FormatError) as info:
        load(bad)
    exc = info.value
    assert exc.source == str(bad)
    assert exc.line == text[:cut].count("\n") + 1
    assert str(exc).startswith(f"{bad}, line {exc.line}: not valid JSON")


@pytest.mark.parametrize("text", ["", "   ", "{", '{"vertices_coords": [[0, 0]', "\ufeff{}", "nul"])
def test_not_json(text: str) -> None:
    with pytest.raises(FormatError, match="not valid JSON") as info:
        parse_fold_text(text)
    assert info.value.line == 1


def test_truncated_utf8_bytes() -> None:
    raw = json.dumps(square(file_title="Kabuto \u5175"), ensure_ascii=False).encode("utf-8")
    cut = raw.index("\u5175".encode()) + 1  # inside the 3-byte character
    with pytest.raises(FormatError, match="not valid JSON"):
        parse_fold_text(raw[:cut] + b'"}')


def test_deeply_nested_json() -> None:
    with pytest.raises(FormatError, match="not valid JSON"):
        parse_fold_text('{"file_custom": ' + "[" * 100_000 + "]" * 100_000 + "}")


# ---------------------------------------------------------------------- 2. non-finite numbers
@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
@pytest.mark.parametrize("faces", [True, False])
def test_nonstandard_constants(token: str, faces: bool) -> None:
    d = square() if faces else square(faces_vertices=...)
    text = json.dumps(d, indent=1).replace("1\n  ],\n  [\n   0", f"{token}\n  ],\n  [\n   0", 1)
    assert token in text
    line = text[: text.index(token)].count("\n") + 1
    with pytest.raises(FormatError) as info:
        load_text(text, source="x.fold")
    exc = info.value
    assert token in exc.problem
    assert exc.line == line
    assert str(exc).startswith(f"x.fold, line {line}: ")


def test_constant_inside_string_is_fine_and_line_skips_strings() -> None:
    d = square(file_title='NaN "Infinity" -Infinity')
    assert load_dict(d).metadata["file_title"] == d["file_title"]
    text = json.dumps(d, indent=1).replace('"file_spec": 1.2', '"file_spec": NaN')
    with pytest.raises(FormatError) as info:
        parse_fold_text(text)
    assert info.value.line == 2


@pytest.mark.parametrize("number", ["1e400", "-1e400", "1" + "0" * 400, "1e200", "-3e160"])
@pytest.mark.parametrize("faces", [True, False])
def test_huge_coordinates(number: str, faces: bool) -> None:
    d = square() if faces else square(faces_vertices=...)
    d["vertices_coords"][2] = ["@X@", 1]
    text = json.dumps(d).replace('"@X@"', number)
    with pytest.raises(GeometryError) as info:
        load_text(text)
    assert_names(info.value, "vertex", 2)


@pytest.mark.parametrize("angle", ["1e400", "-1e400", "181", "-180.5"])
def test_out_of_range_fold_angle(angle: str) -> None:
    d = square(edges_foldAngle=[0, 0, "@X@", 0])
    with pytest.raises(GeometryError, match=r"outside \[-180, 180\]") as info:
        load_text(json.dumps(d).replace('"@X@"', angle))
    assert_names(info.value, "edge", 2)


def test_nan_coordinates_in_memory() -> None:
    for bad in (np.nan, np.inf, -np.inf):
        coords = np.array([[0, 0], [1, 0], [1, 1], [0, bad]], dtype=float)
        with pytest.raises(GeometryError) as info:
            CreasePattern.from_arrays(coords, [[0, 1], [1, 2], [2, 3], [3, 0]])
        assert_names(info.value, "vertex", 3)


# ---------------------------------------------------------------------- 3. dangling indices
DANGLING = [-1, 4, 10**30, -(10**30), 2**63]
NOT_INTEGER = [1.5, "1", True, False, None, [1], {}, 1e300]


@pytest.mark.parametrize("faces", [True, False])
@pytest.mark.parametrize("bad", DANGLING)
def test_edge_dangling_index(bad: Any, faces: bool) -> None:
    d = square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, bad]])
    if not faces:
        del d["faces_vertices"]
    with pytest.raises(DanglingIndexError) as info:
        load_dict(d)
    assert_names(info.value, "edge", 3)
    assert f"refers to vertex {bad}" in info.value.problem
    assert "only 4 vertices" in info.value.problem


@pytest.mark.parametrize("faces", [True, False])
@pytest.mark.parametrize("bad", NOT_INTEGER, ids=repr)
def test_edge_index_wrong_type(bad: Any, faces: bool) -> None:
    d = square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, bad]])
    if not faces:
        del d["faces_vertices"]
    with pytest.raises(FormatError, match="must be integers") as info:
        load_dict(d)
    assert_names(info.value, "edge", 3)


def test_edge_index_all_booleans() -> None:
    d = square(edges_vertices=[[True, False]] * 4, faces_vertices=...)
    with pytest.raises(FormatError) as info:
        load_dict(d)
    assert_names(info.value, "edge", 0)


def test_integral_float_index_is_accepted() -> None:
    """``2.0`` is an integer in JSON's number model; the file loads as if it were ``2``."""
    d = square(edges_vertices=[[0.0, 1.0], [1, 2], [2, 3], [3, 0]])
    cp = load_dict(d)
    check_invariants(cp)
    assert cp.edges_vertices.tolist() == [[0, 1], [1, 2], [2, 3], [3, 0]]


@pytest.mark.parametrize("bad", [-1, 4, 10**30])
def test_face_dangling_index(bad: Any) -> None:
    d = square(faces_vertices=[[0, 1, 2, 3], [0, 1, bad]])
    with pytest.raises(DanglingIndexError) as info:
        load_dict(d)
    assert_names(info.value, "face", 1)
    assert f"refers to vertex {bad}" in info.value.problem


@pytest.mark.parametrize("bad", [1.5, 2.0, "2", True, None, [2], {}], ids=repr)
def test_face_index_wrong_type(bad: Any) -> None:
    d = square(faces_vertices=[[0, 1, bad, 3]])
    with pytest.raises(FormatError, match="must be integers") as info:
        load_dict(d)
    assert_names(info.value, "face", 0)


@pytest.mark.parametrize("face", [[0, 1], [], 5, "abc", None], ids=repr)
def test_face_not_a_cycle(face: Any) -> None:
    d = square(faces_vertices=[[0, 1, 2, 3], face])
    with pytest.raises(GeometryError, match="at least 3 vertices") as info:
        load_dict(d)
    assert_names(info.value, "face", 1)


def test_face_side_not_an_edge_and_repeated_vertex() -> None:
    with pytest.raises(GeometryError, match="side 0-2 is not an edge") as info:
        load_dict(square(faces_vertices=[[0, 2, 3]]))
    assert_names(info.value, "face", 0)
    with pytest.raises(GeometryError, match="visits a vertex twice") as info:
        load_dict(square(faces_vertices=[[0, 1, 2, 3, 0, 1]]))
    assert_names(info.value, "face", 0)


def test_mixed_winding_faces() -> None:
    d = square(
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]],
        edges_assignment=["B", "B", "B", "B", "V"],
        faces_vertices=[[0, 1, 2], [0, 3, 2]],  # the second is clockwise
    )
    with pytest.raises(GeometryError, match="clockwise") as info:
        load_dict(d)
    assert info.value.element is not None and info.value.element[0] == "face"


@pytest.mark.parametrize("faces", [True, False])
def test_folded_form_bad_faces(faces: bool) -> None:
    """A folded form (3-D coordinates) is developed; its faces are checked first."""
    d = square(vertices_coords=[[0, 0, 0], [1, 0, 0], [1, 1, 0.5], [0, 1, 0.5]])
    if faces:
        d["faces_vertices"] = [[0, 1, 2, True]]
        with pytest.raises(GeometryError, match="invalid face") as info:
            load_dict(d)
        assert_names(info.value, "face", 0)
    else:
        del d["faces_vertices"]
        with pytest.raises(FormatError, match="folded form without faces"):
            load_dict(d)


@pytest.mark.parametrize("faces", [[], 5, {"0": [0, 1, 2]}, [5]], ids=repr)
def test_folded_form_faces_wrong_type(faces: Any) -> None:
    d = square(frame_classes=["foldedForm"], faces_vertices=faces)
    with pytest.raises((FormatError, GeometryError)):
        load_dict(d)


# ---------------------------------------------------------------------- 4. zero-length, duplicates, loops
ZERO = {
    "vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1], [1, 1]],
    "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [2, 4]],
    "edges_assignment": ["B", "B", "B", "B", "V"],
}


def test_zero_length_edge_with_faces_is_an_error() -> None:
    with pytest.raises(GeometryError, match="zero length") as info:
        load_dict({**ZERO, "faces_vertices": [[0, 1, 2, 3]]})
    assert_names(info.value, "edge", 4)
    assert "vertices 2 and 4 coincide" in info.value.problem


def test_zero_length_edge_on_the_outline_with_faces() -> None:
    d = {
        "vertices_coords": [[0, 0], [1, 0], [1, 1], [1, 1], [0, 1]],
        "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 4], [4, 0]],
        "faces_vertices": [[0, 1, 2, 3, 4]],
    }
    with pytest.raises(GeometryError, match="zero length") as info:
        load_dict(d)
    assert_names(info.value, "edge", 2)


def test_zero_length_edge_without_faces_is_repaired() -> None:
    cp = load_dict(ZERO)
    check_invariants(cp)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (4, 4, 1)
    assert "planarized" in cp.provenance
    assert cp.provenance["planarized"].n_dropped_degenerate == 1


def test_duplicate_edge_with_faces_is_an_error() -> None:
    d = square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [1, 0]], edges_assignment=["B"] * 5)
    with pytest.raises(GeometryError, match="duplicates edge 0") as info:
        load_dict(d)
    assert_names(info.value, "edge", 4)


def test_duplicate_edge_without_faces_is_repaired() -> None:
    d = square(
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [1, 0]],
        edges_assignment=["B"] * 5,
        faces_vertices=...,
    )
    cp = load_dict(d)
    check_invariants(cp)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (4, 4, 1)
    assert cp.provenance["planarized"].n_duplicate_edges == 1


def test_self_loop_with_faces_is_an_error() -> None:
    d = square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [2, 2]], edges_assignment=["B"] * 5)
    with pytest.raises(GeometryError, match="joins a vertex to itself") as info:
        load_dict(d)
    assert_names(info.value, "edge", 4)


def test_self_loop_without_faces_is_repaired() -> None:
    """A loop is a zero-length edge: line soup drops it like any other degenerate line."""
    d = square(
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [2, 2]],
        edges_assignment=["B"] * 5,
        faces_vertices=...,
    )
    cp = load_dict(d)
    check_invariants(cp)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (4, 4, 1)


def test_crossing_edges_with_faces_is_a_planarity_error() -> None:
    d = square(
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]],
        edges_assignment=["B", "B", "B", "B", "V", "V"],
        faces_vertices=[[0, 1, 2], [0, 2, 3]],  # edge 5 crosses edge 4, no vertex there
    )
    with pytest.raises(PlanarityError, match="crosses edge 5") as info:
        load_dict(d)
    assert_names(info.value, "edge", 4)


def test_crossing_edges_without_faces_are_planarized() -> None:
    d = square(
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]],
        edges_assignment=["B", "B", "B", "B", "V", "M"],
        faces_vertices=...,
    )
    cp = load_dict(d)
    check_invariants(cp)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (5, 8, 4)


def test_vertex_on_edge_with_faces_is_a_planarity_error() -> None:
    d = square(
        vertices_coords=[[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0], [0.5, 1]],
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [4, 5]],
        edges_assignment=["B", "B", "B", "B", "V"],
        faces_vertices=[[0, 1, 2, 3]],
    )
    with pytest.raises(PlanarityError, match="ends on the interior of edge") as info:
        load_dict(d)
    assert info.value.element is not None and info.value.element[0] == "edge"


# ---------------------------------------------------------------------- 5. self-crossing boundary
BOW_SYMMETRIC = [[0, 0], [1, 1], [1, 0], [0, 1]]
BOW_LOPSIDED = [[0, 0], [2, 1], [2, 0], [0, 2]]


@pytest.mark.parametrize("coords", [BOW_SYMMETRIC, BOW_LOPSIDED], ids=["symmetric", "lopsided"])
@pytest.mark.parametrize("face", [[0, 1, 2, 3], [3, 2, 1, 0]], ids=["ccw", "cw"])
def test_bow_tie_with_faces(coords: list[list[float]], face: list[int]) -> None:
    d = square(vertices_coords=coords, faces_vertices=[face])
    with pytest.raises((GeometryError, PlanarityError, BoundaryError)) as info:
        load_dict(d)
    exc = info.value
    if isinstance(exc, GeometryError):  # the symmetric one's lobes cancel: zero signed area
        assert_names(exc, "face", 0)
    else:
        assert isinstance(exc, PlanarityError)
        assert exc.element is not None and exc.element[0] == "edge"


@pytest.mark.parametrize("coords", [BOW_SYMMETRIC, BOW_LOPSIDED], ids=["symmetric", "lopsided"])
@pytest.mark.parametrize("assigned", [True, False])
def test_bow_tie_without_faces_is_a_boundary_error(
    coords: list[list[float]], assigned: bool
) -> None:
    """Planarized, the bow tie is two triangles meeting at one vertex: no simple outline."""
    d = square(vertices_coords=coords, faces_vertices=...)
    if not assigned:
        del d["edges_assignment"]
    with pytest.raises(BoundaryError, match="touches itself") as info:
        load_dict(d)
    # The crossing point is the new vertex 4 created by planarization.
    assert_names(info.value, "vertex", 4)


TWO_SQUARES_EDGES = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]]


def test_square_with_a_hole_is_a_boundary_error() -> None:
    d = {
        "vertices_coords": [[0, 0], [3, 0], [3, 3], [0, 3], [1, 1], [2, 1], [2, 2], [1, 2]],
        "edges_vertices": TWO_SQUARES_EDGES,
    }
    with pytest.raises(BoundaryError) as info:
        load_dict(d)
    assert info.value.element is not None and info.value.element[0] == "vertex"


def test_overlapping_sheets_with_faces() -> None:
    d = {
        "vertices_coords": [[0, 0], [2, 0], [2, 2], [0, 2], [1, 1], [3, 1], [3, 3], [1, 3]],
        "edges_vertices": TWO_SQUARES_EDGES,
        "faces_vertices": [[0, 1, 2, 3], [4, 5, 6, 7]],
    }
    with pytest.raises((PlanarityError, BoundaryError)):
        load_dict(d)


def test_two_disjoint_sheets_have_no_single_outline() -> None:
    """Several sheets may load (one outline loop each) but never pass as one outline."""
    d = {
        "vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1], [2, 0], [3, 0], [3, 1], [2, 1]],
        "edges_vertices": TWO_SQUARES_EDGES,
        "faces_vertices": [[0, 1, 2, 3], [4, 5, 6, 7]],
    }
    try:
        cp = load_dict(d)
    except BoundaryError:
        return
    check_invariants(cp)
    with pytest.raises(BoundaryError):
        cp.boundary_loop  # noqa: B018


# ---------------------------------------------------------------------- 6. size limits
def _many_edges_text(n_edges: int, *, faces: bool) -> str:
    head = '{"vertices_coords": [[0, 0], [1, 0], [1, 1]], "edges_vertices": ['
    body = ",".join(["[0,1]"] * n_edges)
    tail = '], "faces_vertices": [[0, 1, 2]]}' if faces else "]}"
    return head + body + tail


def test_a_million_edges_is_a_size_limit_error() -> None:
    """Refused at the edge count, before any per-edge work (parsing the JSON dominates)."""
    text = _many_edges_text(1_000_000, faces=False)
    with pytest.raises(SizeLimitError, match="1000000 edges exceed the limit of 200000"):
        load_text(text)


def test_a_million_edges_on_disk(tmp_path: Path) -> None:
    path = tmp_path / "big.fold"
    path.write_text(_many_edges_text(1_000_000, faces=True))
    with pytest.raises(SizeLimitError) as info:
        load(path)
    assert info.value.source == str(path)
    assert str(info.value).startswith(str(path))
    assert "1000000 edges exceed the limit" in str(info.value)


def test_max_bytes_limit(tmp_path: Path) -> None:
    text = json.dumps(square())
    limits = Limits(max_bytes=len(text) - 1)
    with pytest.raises(SizeLimitError, match="bytes exceed the limit"):
        parse_fold_text(text, limits=limits)
    path = tmp_path / "sq.fold"
    path.write_text(text)
    with pytest.raises(SizeLimitError) as info:
        read_fold(str(path), limits=limits)
    assert info.value.source == str(path)
    # Exactly at the limit is fine.
    check_invariants(read_fold(str(path), limits=Limits(max_bytes=len(text))))


def test_other_limits() -> None:
    with pytest.raises(SizeLimitError, match="4 vertices exceed the limit of 3"):
        load_dict(square(), limits=Limits(max_vertices=3))
    with pytest.raises(SizeLimitError, match="4 edges exceed the limit of 3"):
        load_dict(square(), limits=Limits(max_edges=3))
    with pytest.raises(SizeLimitError, match="1 faces exceed the limit of 0"):
        load_dict(square(), limits=Limits(max_faces=0))
    with pytest.raises(SizeLimitError, match="3 frames exceed the limit of 2"):
        load_dict(square(file_frames=[{}, {}, {}]), limits=Limits(max_frames=2))
    # Line soup is held to the same edge limit.
    soup = square(
        edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]],
        faces_vertices=...,
        edges_assignment=...,
    )
    with pytest.raises(SizeLimitError):
        load_dict(soup, limits=Limits(max_edges=5))


# ---------------------------------------------------------------------- 7. wrong shapes and types
WRONG = [
    # (changes to the square, error class, element or None, message fragment)
    ({"vertices_coords": 5}, FormatError, None, "vertices_coords must be a list"),
    ({"vertices_coords": "0,0 1,0"}, FormatError, None, "vertices_coords must be a list"),
    ({"vertices_coords": {"0": [0, 0]}}, FormatError, None, "vertices_coords must be a list"),
    ({"vertices_coords": None}, FormatError, None, "vertices_coords must be a list"),
    ({"vertices_coords": [[0, 0], [1, 0], [1], [0, 1]]}, FormatError, ("vertex", 2), "[x, y]"),
    (
        {"vertices_coords": [[0, 0], [1, 0], [1, 1, 0, 0], [0, 1]]},
        FormatError,
        ("vertex", 2),
        "[x, y]",
    ),
    ({"vertices_coords": [[0, 0], [1, 0], 7, [0, 1]]}, FormatError, ("vertex", 2), "[x, y]"),
    (
        {"vertices_coords": [[0, 0], [1, 0], ["1", 1], [0, 1]]},
        FormatError,
        ("vertex", 2),
        "numbers",
    ),
    (
        {"vertices_coords": [[0, 0], [1, 0], [True, 1], [0, 1]]},
        FormatError,
        ("vertex", 2),
        "numbers",
    ),
    (
        {"vertices_coords": [[0, 0], [1, 0], [None, 1], [0, 1]]},
        FormatError,
        ("vertex", 2),
        "numbers",
    ),
    (
        {"vertices_coords": [[0, 0], [1, 0], [[1], 1], [0, 1]]},
        FormatError,
        ("vertex", 2),
        "numbers",
    ),
    ({"vertices_coords": ...}, FormatError, None, "missing required key 'vertices_coords'"),
    ({"edges_vertices": ...}, FormatError, None, "missing required key 'edges_vertices'"),
    ({"edges_vertices": 5}, FormatError, None, "edges_vertices must be a list"),
    ({"edges_vertices": {"0": [0, 1]}}, FormatError, None, "edges_vertices must be a list"),
    ({"edges_vertices": "0110"}, FormatError, None, "edges_vertices must be a list"),
    ({"edges_vertices": [[0, 1], [1, 2, 3], [2, 3], [3, 0]]}, FormatError, ("edge", 1), "[u, v]"),
    ({"edges_vertices": [[0, 1], 2, [2, 3], [3, 0]]}, FormatError, ("edge", 1), "[u, v]"),
    (
        {"edges_vertices": [[0, 1], [[1], [2]], [2, 3], [3, 0]]},
        FormatError,
        ("edge", 1),
        "integers",
    ),
    (
        {"edges_assignment": ["B", "B", "X", "B"]},
        FormatError,
        ("edge", 2),
        "unknown assignment 'X'",
    ),
    ({"edges_assignment": ["B", "B", 3, "B"]}, FormatError, ("edge", 2), "unknown assignment 3"),
    ({"edges_assignment": ["B", "B", "BB", "B"]}, FormatError, ("edge", 2), "unknown assignment"),
    ({"edges_assignment": ["B", "B", "B"]}, FormatError, None, "3 entries for 4 edges"),
    ({"edges_assignment": ["B"] * 5}, FormatError, None, "5 entries for 4 edges"),
    ({"edges_assignment": "BBBB"}, FormatError, None, "edges_assignment must be a list"),
    ({"edges_assignment": 4}, FormatError, None, "edges_assignment must be a list"),
    ({"edges_assignment": {"B": 4}}, FormatError, None, "edges_assignment must be a list"),
    ({"edges_foldAngle": [0, 0, 181, 0]}, GeometryError, ("edge", 2), "outside [-180, 180]"),
    ({"edges_foldAngle": [0, 0, -1000, 0]}, GeometryError, ("edge", 2), "outside [-180, 180]"),
    ({"edges_foldAngle": [0, 0, "90", 0]}, FormatError, ("edge", 2), "must be a number"),
    ({"edges_foldAngle": [0, 0, True, 0]}, FormatError, ("edge", 2), "must be a number"),
    ({"edges_foldAngle": [0, 0, [90], 0]}, FormatError, ("edge", 2), "must be a number"),
    ({"edges_foldAngle": [0, 0]}, FormatError, None, "2 entries for 4 edges"),
    ({"edges_foldAngle": 0}, FormatError, None, "edges_foldAngle must be a list"),
    ({"faces_vertices": 5}, FormatError, None, "faces_vertices must be a list"),
    ({"faces_vertices": {"0": [0, 1, 2, 3]}}, FormatError, None, "faces_vertices must be a list"),
    ({"file_frames": 5}, FormatError, None, "file_frames must be a list of objects"),
    ({"file_frames": {"1": {}}}, FormatError, None, "file_frames must be a list of objects"),
    ({"file_frames": [{}, 3]}, FormatError, None, "file_frames must be a list of objects"),
]


@pytest.mark.parametrize(
    ("changes", "cls", "element", "fragment"), WRONG, ids=lambda x: repr(x)[:60]
)
def test_wrong_shapes_and_types(
    changes: dict[str, Any], cls: type[CreasePatternError], element: Any, fragment: str
) -> None:
    for faces in (True, False):
        d = square(**changes)
        if not faces:
            if "faces_vertices" in changes:
                continue
            d.pop("faces_vertices", None)
        with pytest.raises(cls) as info:
            load_dict(d)
        exc = info.value
        assert type(exc) is cls, (faces, exc)
        assert fragment in exc.problem, (faces, exc)
        if element is not None:
            assert_names(exc, *element)


@pytest.mark.parametrize("top", ["[1, 2, 3]", "[]", "3", '"fold"', "null", "true"])
def test_top_level_not_an_object(top: str) -> None:
    with pytest.raises(FormatError, match="must be a JSON object"):
        parse_fold_text(top)


def _frames(*frames: dict[str, Any]) -> dict[str, Any]:
    return square(file_frames=list(frames))


FRAME_ERRORS = [
    (
        _frames(
            {"frame_inherit": True, "frame_parent": 2}, {"frame_inherit": True, "frame_parent": 1}
        ),
        "cycle",
    ),
    (_frames({"frame_inherit": True, "frame_parent": 1}), "frame_parent 1 does not exist"),
    (_frames({"frame_inherit": True, "frame_parent": 7}), "frame_parent 7 does not exist"),
    (_frames({"frame_inherit": True, "frame_parent": -1}), "frame_parent -1 does not exist"),
    (_frames({"frame_inherit": True, "frame_parent": "0"}), "frame_parent '0' does not exist"),
    (_frames({"frame_inherit": True, "frame_parent": 0.5}), "does not exist"),
    # A long chain (frame i inherits from i+1) and a long cycle: no RecursionError escapes.
    (
        _frames(*[{"frame_inherit": True, "frame_parent": i + 2} for i in range(3000)], {}),
        "too deep",
    ),
    (
        _frames(
            *[
                {"frame_inherit": True, "frame_parent": i + 2 if i < 2999 else 1}
                for i in range(3000)
            ]
        ),
        "frame_parent",
    ),
]


@pytest.mark.parametrize(("doc", "fragment"), FRAME_ERRORS, ids=range(len(FRAME_ERRORS)))
def test_frame_parent_errors(doc: dict[str, Any], fragment: str) -> None:
    with pytest.raises(FormatError, match=fragment):
        load_dict(doc)


def test_missing_key_in_selected_frame() -> None:
    doc = _frames({"frame_classes": ["creasePattern"], "vertices_coords": [[0, 0]]})
    with pytest.raises(FormatError, match="missing required key 'edges_vertices' in frame 1"):
        load_dict(doc)
    with pytest.raises(FormatError, match="there is no frame 5"):
        load_dict(square(), frame=5)


# ---------------------------------------------------------------------- 8. mutation fuzzing
JSON_SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-5, max_value=60)
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.sampled_from([float("nan"), float("inf"), float("-inf")])
    | st.sampled_from(["B", "M", "V", "F", "U", "C", "J", "X", "", "creasePattern", "foldedForm"])
    | st.text(max_size=4)
)
JSON_VALUES = st.recursive(
    JSON_SCALARS,
    lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=3), c, max_size=3),
    max_leaves=8,
)
MUTATIONS = ("replace", "delete", "duplicate", "wrap", "to_dict", "to_string", "swap", "keep")


def _children(node: Any) -> list[Any]:
    if isinstance(node, dict):
        return list(node)
    if isinstance(node, list):
        return list(range(len(node)))
    return []


def _mutate(data: st.DataObject, doc: Any) -> None:
    """Walk to a random container and change one of its children."""
    node = doc
    while True:
        keys = _children(node)
        if not keys:
            return
        key = data.draw(st.sampled_from(keys))
        child = node[key]
        if _children(child) and data.draw(st.booleans()):
            node = child
            continue
        op = data.draw(st.sampled_from(MUTATIONS))
        if op == "replace":
            node[key] = data.draw(JSON_VALUES)
        elif op == "delete":
            del node[key]
        elif op == "duplicate" and isinstance(node, list):
            node.insert(key, copy.deepcopy(child))
        elif op == "wrap":
            node[key] = [child]
        elif op == "to_dict" and isinstance(child, list):
            node[key] = {str(i): v for i, v in enumerate(child)}
        elif op == "to_string":
            node[key] = json.dumps(child)
        elif op == "swap" and isinstance(node, list) and len(node) > 1:
            other = data.draw(st.sampled_from(keys))
            node[key], node[other] = node[other], child
        return


def _check_load_or_typed_error(doc: Any) -> None:
    text = json.dumps(doc)  # NaN/Infinity from the garbage are written as bare tokens
    try:
        cp = load_text(text, source="fuzz.fold")
    except CreasePatternError as exc:
        assert exc.source == "fuzz.fold"
        assert str(exc).startswith("fuzz.fold")
        assert exc.problem
        return
    check_invariants(cp)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(FOLD_FIXTURES), n=st.integers(1, 3), data=st.data())
def test_mutated_fixtures_load_or_raise_typed_errors(
    path: Path, n: int, data: st.DataObject
) -> None:
    doc = copy.deepcopy(DICTS[path])
    for _ in range(n):
        _mutate(data, doc)
    _check_load_or_typed_error(doc)


PRIMARY = (
    "vertices_coords",
    "edges_vertices",
    "edges_assignment",
    "edges_foldAngle",
    "faces_vertices",
)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    path=st.sampled_from(FOLD_FIXTURES),
    key=st.sampled_from(PRIMARY),
    how=st.sampled_from(["drop", "element", "value", "inner"]),
    data=st.data(),
)
def test_primary_key_mutations(path: Path, key: str, how: str, data: st.DataObject) -> None:
    """Targeted: break one primary array of the crease-pattern frame."""
    doc = copy.deepcopy(DICTS[path])
    frame = doc
    if key not in frame:
        frame = next((f for f in doc.get("file_frames", []) if key in f), doc)
    if how == "drop":
        frame.pop(key, None)
    elif how == "value":
        frame[key] = data.draw(JSON_VALUES)
    elif isinstance(frame.get(key), list) and frame[key]:
        i = data.draw(st.integers(0, len(frame[key]) - 1))
        item = frame[key][i]
        if how == "inner" and isinstance(item, list) and item:
            j = data.draw(st.integers(0, len(item) - 1))
            item[j] = data.draw(JSON_SCALARS)
        else:
            frame[key][i] = data.draw(JSON_VALUES)
    _check_load_or_typed_error(doc)


@settings(max_examples=100, deadline=None)
@given(
    coords=st.lists(st.lists(st.integers(-3, 3), min_size=2, max_size=2), min_size=1, max_size=7),
    edges=st.lists(st.lists(st.integers(-1, 7), min_size=2, max_size=2), max_size=10),
    with_faces=st.booleans(),
    faces=st.lists(st.lists(st.integers(0, 6), min_size=3, max_size=5), max_size=3),
)
def test_random_small_graphs(
    coords: list[list[int]], edges: list[list[int]], with_faces: bool, faces: list[list[int]]
) -> None:
    """Random graphs on a small grid: collinear overlaps, crossings, loops, dangling ends."""
    doc: dict[str, Any] = {"vertices_coords": coords, "edges_vertices": edges}
    if with_faces:
        doc["faces_vertices"] = faces
    _check_load_or_typed_error(doc)


# ---------------------------------------------------------------------- 9. CLI
def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("learn2fold info: error: ")
    return lines[0]


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        ('{"vertices_coords": [[0, 0], [1, 0]', "not valid JSON"),
        (
            json.dumps(square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 9]])),
            "edge 3: refers to vertex 9",
        ),
        (json.dumps(square(edges_assignment=["B", "B", "Q", "B"])), "edge 2: unknown assignment"),
        ("[]", "must be a JSON object"),
        (json.dumps(square(vertices_coords=...)), "missing required key"),
        (json.dumps(square()).replace("[1, 1]", "[1, NaN]"), "line 1: NaN"),
    ],
    ids=["truncated", "dangling", "assignment", "array", "missing", "nan"],
)
def test_cli_info_malformed_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, fragment: str
) -> None:
    path = tmp_path / "bad.fold"
    path.write_text(content)
    assert cli_main(["info", str(path)]) == 2
    line = _one_error_line(capsys)
    assert str(path) in line
    assert fragment in line


def test_cli_info_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "nope.fold"
    assert cli_main(["info", str(path)]) == 2
    line = _one_error_line(capsys)
    assert str(path) in line


def test_cli_info_directory_and_unknown_suffix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "dir.fold"
    folder.mkdir()
    assert cli_main(["info", str(folder)]) == 2
    assert str(folder) in _one_error_line(capsys)
    other = tmp_path / "pattern.txt"
    other.write_text("hello")
    assert cli_main(["info", str(other)]) == 2
    assert "unknown file type '.txt'" in _one_error_line(capsys)


def test_cli_info_good_file_still_works(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["info", str(FIXTURES / "fold" / "diagonal-cp.fold")]) == 0
    out, err = capsys.readouterr()
    assert "vertices 4" in out and err == ""


# ---------------------------------------------------------------------- 10. nothing half-loaded
@pytest.mark.parametrize(
    "doc",
    [
        square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 4]]),
        square(edges_foldAngle=[0, 0, 0, 999]),
        square(faces_vertices=[[0, 1, 2, 3], [0, 1, 5]]),
        _frames({"frame_classes": ["creasePattern"], "frame_inherit": True, "frame_parent": 9}),
    ],
    ids=["edge", "angle", "face", "frame"],
)
def test_failed_load_returns_nothing_and_writes_nothing(
    tmp_path: Path, doc: dict[str, Any]
) -> None:
    path = tmp_path / "bad.fold"
    path.write_text(json.dumps(doc))
    before = sorted(os.listdir(tmp_path))
    result: Any = "sentinel"
    with pytest.raises(CreasePatternError) as info:
        result = load(path)
    assert result == "sentinel"  # load raised; no partial object was handed out
    assert info.value.source == str(path)
    assert sorted(os.listdir(tmp_path)) == before
    assert path.read_text() == json.dumps(doc)


def test_failed_load_does_not_touch_the_parsed_document() -> None:
    doc = square(edges_vertices=[[0, 1], [1, 2], [2, 3], [3, 0], [0, 0]])
    snapshot = copy.deepcopy(doc)
    with pytest.raises(GeometryError):
        cp_from_fold(doc)
    assert doc == snapshot


def _temp_files(folder: Path) -> list[str]:
    return [n for n in os.listdir(folder) if n.startswith(".tmp-")]


def test_save_onto_a_directory_leaves_no_temp_file(tmp_path: Path) -> None:
    cp = load_dict(square())
    target = tmp_path / "out.fold"
    target.mkdir()
    with pytest.raises(OSError):
        save(cp, target)
    assert _temp_files(tmp_path) == []
    assert target.is_dir()


def test_save_into_missing_directory(tmp_path: Path) -> None:
    cp = load_dict(square())
    with pytest.raises(FileNotFoundError):
        save(cp, tmp_path / "no" / "such" / "dir" / "out.fold")
    assert os.listdir(tmp_path) == []


def test_save_with_unknown_suffix_writes_nothing(tmp_path: Path) -> None:
    cp = load_dict(square())
    with pytest.raises(FormatError, match=r"cannot write '\.png'"):
        save(cp, tmp_path / "out.png")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    "failure",
    [OSError(28, "No space left on device"), KeyboardInterrupt()],
    ids=["disk-full", "interrupt"],
)
@pytest.mark.parametrize("where", ["fsync", "replace"])
def test_failing_save_keeps_old_file_and_removes_temp(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, failure: BaseException, where: str
) -> None:
    cp = load_dict(square())
    target = tmp_path / "out.fold"
    target.write_text("previous contents")

    def boom(*args: Any, **kwargs: Any) -> None:
        raise failure

    monkeypatch.setattr(atomic.os, where, boom)
    with pytest.raises(type(failure)):
        save(cp, target)
    monkeypatch.undo()
    assert _temp_files(tmp_path) == []
    assert target.read_text() == "previous contents"
    # And a save that works replaces it completely.
    save(cp, target)
    assert _temp_files(tmp_path) == []
    check_invariants(load(target))


def test_save_under_a_file_instead_of_a_directory(tmp_path: Path) -> None:
    # Fails for root too (unlike a read-only directory): the parent is a regular file.
    cp = load_dict(square())
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("x")
    with pytest.raises(NotADirectoryError):
        save(cp, blocker / "out.fold")
    assert blocker.read_text() == "x"
    assert _temp_files(tmp_path) == []
