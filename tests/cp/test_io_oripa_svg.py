"""ORIPA (.cp/.opx) and SVG import/export against the real fixtures and hand-made inputs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from fold_env.cp.errors import BoundaryError, CreasePatternError, FormatError, SizeLimitError
from fold_env.cp.io import load, save
from fold_env.cp.io.oripa import parse_cp_text, parse_opx_text, read_cp, read_opx
from fold_env.cp.io.svg import (
    classify_color,
    parse_color,
    parse_svg_text,
    read_svg,
    svg_from_cp,
    write_svg,
)
from fold_env.cp.limits import Limits
from fold_env.cp.pattern import CreasePattern

FIXTURES = Path(__file__).parent.parent / "fixtures"
LINE_FIXTURES = sorted(p for ext in ("svg", "cp", "opx") for p in FIXTURES.glob(f"*/*.{ext}"))


def _index_stats() -> dict[str, tuple[int, int, int, dict[str, int]]]:
    """``file -> (V, E, F, assignment counts)`` from the stats column of INDEX.md."""
    out = {}
    text = (FIXTURES / "INDEX.md").read_text(encoding="utf-8")
    section = ""
    for line in text.splitlines():
        if line.startswith("## "):
            section = line.split()[1].rstrip("/")
        m = re.match(
            r"\| (\S+\.(?:svg|cp|opx)) \|.*\| V=(\d+) E=(\d+) F=(\d+) \[([^\]]*)\] \|", line
        )
        if m:
            counts = {a[0]: int(a[1:]) for a in m.group(5).split(",") if a}
            out[f"{section}/{m.group(1)}"] = (
                int(m.group(2)),
                int(m.group(3)),
                int(m.group(4)),
                counts,
            )
    return out


INDEX = _index_stats()

#: Fixtures whose counts differ from INDEX.md for a known reason (tested separately below).
COUNT_DIFFERS = {"origami-simulator/traditionalCrane.svg"}


def _rel(p: Path) -> str:
    return f"{p.parent.name}/{p.name}"


def _counts(cp: CreasePattern) -> dict[str, int]:
    return {k: v for k, v in cp.assignment_counts().items() if v}


# ---------------------------------------------------------------------- fixtures
def test_fixture_set_is_present() -> None:
    names = {_rel(p) for p in LINE_FIXTURES}
    assert {
        "oriedita/birdbase.cp",
        "flat-folder/grid_assigned.opx",
        "origami-simulator/waterbombBase.svg",
    } <= names
    assert set(INDEX) <= names


@pytest.mark.parametrize("path", LINE_FIXTURES, ids=_rel)
def test_every_line_fixture_loads_as_a_sheet(path: Path) -> None:
    cp = load(path)
    assert isinstance(cp, CreasePattern)
    assert cp.is_sheet
    assert (cp.faces_area > 0).all()
    assert cp.metadata["l2f:source_format"] == path.suffix[1:]
    # The outline is relabelled B whatever line type drew it.
    assert (cp.edges_assignment[cp.edges_is_boundary] == "B").all()


@pytest.mark.parametrize(
    "path", [FIXTURES / n for n in sorted(INDEX) if n not in COUNT_DIFFERS], ids=_rel
)
def test_counts_match_index(path: Path) -> None:
    v, e, f, counts = INDEX[_rel(path)]
    cp = load(path)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (v, e, f)
    assert _counts(cp) == counts


def test_traditional_crane_counts_depend_on_the_merge_radius() -> None:
    # The file's approximate coordinates leave 4 endpoint near-misses 0.07-0.094 units
    # apart. Flat-Folder's default eps (shortest line 17.97 / 300 = 0.0599) keeps them
    # apart; INDEX's counts were made with a coarser tolerance: eps = 0.1 reproduces them.
    path = FIXTURES / "origami-simulator/traditionalCrane.svg"
    cp = load(path)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (79, 152, 74)
    assert _counts(cp) == {"B": 14, "F": 10, "M": 72, "V": 56}
    v, e, f, counts = INDEX[_rel(path)]
    coarse = parse_svg_text(path.read_bytes(), eps=0.1)
    assert (coarse.n_vertices, coarse.n_edges, coarse.n_faces) == (v, e, f)
    assert _counts(coarse) == counts


def test_several_sheets_load_as_separate_sheets() -> None:
    cp = load(FIXTURES / "origami-simulator/squaretwistManyAngles.svg")
    assert cp.n_sheets == 9
    with pytest.raises(BoundaryError, match="9 separate sheets"):
        _ = cp.boundary_loop


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("flat-folder/grid_assigned.opx", (25, 40, 16, {"B": 16, "M": 10, "V": 14})),
        ("flat-folder/pinwheel.opx", (12, 20, 9, {"B": 8, "M": 4, "V": 8})),
        ("flat-folder/sailboat.svg", (23, 42, 20, {"B": 14, "M": 12, "V": 16})),
        ("flat-folder/grid_unassigned.svg", (25, 40, 16, {"B": 16, "U": 24})),
        ("flat-folder/triangle_pleats_unassigned.svg", (21, 30, 10, {"B": 21, "U": 9})),
        ("oriedita/birdbase.cp", (13, 26, 14, {"B": 8, "M": 12, "V": 6})),
        ("oriedita/square.cp", (5, 6, 2, {"B": 4, "M": 1, "V": 1})),
    ],
)
def test_named_counts(name: str, expected: tuple[int, int, int, dict[str, int]]) -> None:
    cp = load(FIXTURES / name)
    assert (cp.n_vertices, cp.n_edges, cp.n_faces, _counts(cp)) == expected


def test_cp_coordinates_are_used_as_given() -> None:
    cp = read_cp(FIXTURES / "oriedita" / "birdbase.cp")
    lo, hi = cp.vertices_coords.min(axis=0), cp.vertices_coords.max(axis=0)
    np.testing.assert_allclose(lo, [-200, -200], atol=1e-9)
    np.testing.assert_allclose(hi, [200, 200], atol=1e-9)
    assert cp.metadata == {
        "file_spec": 1.2,
        "frame_classes": ["creasePattern"],
        "l2f:source_format": "cp",
    }
    # square.cp: valley from (200, 200) to the centre, mountain from the centre to (-200, -200).
    sq = read_cp(FIXTURES / "oriedita" / "square.cp")
    mid = sq.vertices_coords[sq.edges_vertices].mean(axis=1)
    v_mid = mid[sq.edges_assignment == "V"][0]
    m_mid = mid[sq.edges_assignment == "M"][0]
    np.testing.assert_allclose(v_mid, [100, 100], atol=1e-9)
    np.testing.assert_allclose(m_mid, [-100, -100], atol=1e-9)


def test_opx_reader_metadata_and_angles() -> None:
    cp = read_opx(FIXTURES / "flat-folder" / "pinwheel.opx")
    assert cp.metadata["l2f:source_format"] == "opx"
    fa = cp.edges_foldAngle
    assert (fa[cp.edges_assignment == "V"] == 180).all()
    assert (fa[cp.edges_assignment == "M"] == -180).all()
    assert (fa[cp.edges_assignment == "B"] == 0).all()


# ---------------------------------------------------------------------- opacity, flip
def test_waterbomb_base_opacity_gives_partial_angles() -> None:
    cp = read_svg(FIXTURES / "origami-simulator" / "waterbombBase.svg")
    assert _counts(cp) == {"B": 8, "M": 4, "V": 4}
    np.testing.assert_allclose(cp.edges_foldAngle[cp.edges_assignment == "V"], 90.0)
    np.testing.assert_allclose(cp.edges_foldAngle[cp.edges_assignment == "M"], -180.0)
    np.testing.assert_allclose(cp.edges_foldAngle[cp.edges_assignment == "B"], 0.0)


def test_bird_base_has_half_opacity_creases() -> None:
    cp = read_svg(FIXTURES / "origami-simulator" / "birdBase.svg")
    angles = set(np.round(np.abs(cp.edges_foldAngle[cp.folded_edges]), 6).tolist())
    assert 90.0 in angles and 180.0 in angles


def test_opacity_composition_and_inheritance() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg">
      <rect x="0" y="0" width="10" height="10" stroke="black" fill="none"/>
      <g stroke="#0000ff" opacity="0.5">
        <line x1="0" y1="0" x2="10" y2="10" stroke-opacity="0.5"/>
      </g>
      <g style="stroke:red;stroke-opacity:0.25"><g><line x1="10" y1="0" x2="0" y2="10"/></g></g>
    </svg>"""
    cp = parse_svg_text(svg)
    assert _counts(cp) == {"B": 4, "M": 2, "V": 2}
    np.testing.assert_allclose(cp.edges_foldAngle[cp.edges_assignment == "V"], 45.0)
    np.testing.assert_allclose(cp.edges_foldAngle[cp.edges_assignment == "M"], -45.0)


def test_y_flip_gives_ccw_faces_and_keeps_up_down_placement() -> None:
    # Drawn in SVG (y down): the right angle at the top-left corner (0, 0) of the screen.
    svg = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 20 20">
      <polygon points="0,0 10,0 0,10" stroke="#000" fill="none"/>
      <line x1="0" y1="2" x2="8" y2="2" stroke="red"/>
    </svg>"""
    cp = parse_svg_text(svg)
    assert cp.n_faces == 2
    assert (cp.faces_area > 0).all()  # CCW in the y-up frame
    pts = {tuple(np.round(p, 9)) for p in cp.vertices_coords.tolist()}
    # Flipped about the bounding box (y' = 0 + 10 - y): the screen-top edge is at y' = 10.
    assert pts == {(0.0, 10.0), (10.0, 10.0), (0.0, 0.0), (0.0, 8.0), (8.0, 8.0)}
    m = cp.edges_vertices[cp.edges_assignment == "M"][0]
    np.testing.assert_allclose(cp.vertices_coords[m][:, 1], [8.0, 8.0])


# ---------------------------------------------------------------------- SVG features
def _segments(cp: CreasePattern, kind: str) -> set[tuple[float, ...]]:
    out = set()
    for u, v in cp.edges_vertices[cp.edges_assignment == kind].tolist():
        a, b = sorted(
            [
                tuple(np.round(cp.vertices_coords[u], 6) + 0.0),
                tuple(np.round(cp.vertices_coords[v], 6) + 0.0),
            ]
        )
        out.add(a + b)
    return out


def test_transforms_compose_down_the_tree() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg">
      <g transform="translate(100, 50)">
        <g transform="scale(2)">
          <rect width="10" height="10" stroke="black"/>
          <line x1="0" y1="0" x2="10" y2="10" stroke="red" transform="rotate(90 5 5)"/>
        </g>
      </g>
    </svg>"""
    cp = parse_svg_text(svg)
    lo, hi = cp.vertices_coords.min(axis=0), cp.vertices_coords.max(axis=0)
    np.testing.assert_allclose(lo, [100, 50])
    np.testing.assert_allclose(hi, [120, 70])
    # rotate(90 about the centre) maps the (0,0)-(10,10) diagonal to (10,0)-(0,10) (y down),
    # i.e. after scale/translate (120,50)-(100,70), and after the y flip (120,70)-(100,50).
    assert _segments(cp, "M") == {(100.0, 50.0, 120.0, 70.0)}


def test_matrix_and_skew_transforms() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg">
      <g transform="matrix(1 0 0 1 5 0) skewX(45)">
        <path d="M0 0 H10 V10 H0 Z" stroke="#000"/>
      </g>
    </svg>"""
    cp = parse_svg_text(svg)
    pts = sorted(tuple(np.round(p, 9) + 0.0) for p in cp.vertices_coords.tolist())
    # skewX(45): x += y. Corners (0,0),(10,0),(10,10),(0,10) -> +5 in x: 5,15,25,15.
    # After the y flip about [0, 10]: y' = 10 - y.
    assert pts == [(5.0, 10.0), (15.0, 0.0), (15.0, 10.0), (25.0, 0.0)]


def test_path_commands_relative_and_implicit() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg">
      <path d="m0,0 10,0 0,10 -10,0 z m5,0 v10" stroke="red"/>
      <path d="M0 5H10" stroke="#00f"/>
    </svg>"""
    cp = parse_svg_text(svg)
    # The closed square (first m absolute, then implicit relative linetos); after z the
    # current point is the subpath start, so "m5,0 v10" is the vertical midline.
    assert (cp.n_vertices, cp.n_edges, cp.n_faces) == (9, 12, 4)
    assert _counts(cp) == {"B": 8, "M": 2, "V": 2}


def test_style_precedence_and_stylesheet() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg">
      <style>/* Illustrator-like */ .st0{stroke:#0000FF} line.mt { stroke: crimson }</style>
      <rect width="10" height="10" style="stroke:#000;fill:none"/>
      <line x1="0" y1="5" x2="10" y2="5" stroke="red" style="stroke:blue"/>
      <line x1="5" y1="0" x2="5" y2="5" class="st0" stroke="red"/>
      <line x1="5" y1="5" x2="5" y2="10" class="mt"/>
    </svg>"""
    cp = parse_svg_text(svg)
    assert _counts(cp) == {"B": 8, "M": 1, "V": 3}


def test_unstroked_hidden_and_defs_elements_are_ignored() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg" xmlns:x="urn:other">
      <title> Two   halves </title>
      <defs><line x1="0" y1="0" x2="10" y2="10" stroke="red"/></defs>
      <clipPath><rect width="3" height="3" stroke="black"/></clipPath>
      <x:line x1="0" y1="0" x2="10" y2="10" stroke="red"/>
      <rect width="10" height="10" stroke="black" fill="white"/>
      <line x1="0" y1="0" x2="10" y2="10" fill="red"/>
      <line x1="0" y1="0" x2="10" y2="10" stroke="none"/>
      <line x1="10" y1="0" x2="0" y2="10" stroke="red" display="none"/>
      <g style="display:none"><line x1="10" y1="0" x2="0" y2="10" stroke="red"/></g>
      <line x1="0" y1="10" x2="10" y2="0" stroke="blue" visibility="hidden"/>
      <circle cx="5" cy="5" r="1" stroke="red"/>
      <line x1="0" y1="5" x2="10" y2="5" stroke="#00f"/>
    </svg>"""
    cp = parse_svg_text(svg)
    assert _counts(cp) == {"B": 6, "V": 1}
    assert cp.metadata["frame_title"] == "Two halves"
    assert cp.metadata["l2f:source_format"] == "svg"


def test_units_are_converted_to_user_units() -> None:
    svg = """<svg xmlns="http://www.w3.org/2000/svg">
      <rect x="0" y="0" width="1in" height="96px" stroke="black"/>
      <line x1="0" y1="0" x2="25.4mm" y2="2.54cm" stroke="red"/>
    </svg>"""
    cp = parse_svg_text(svg)
    np.testing.assert_allclose(cp.vertices_coords.max(axis=0), [96, 96])
    assert _counts(cp) == {"B": 4, "M": 1}


@pytest.mark.parametrize(
    ("color", "auto", "flat_folder", "simulator"),
    [
        ("red", "M", "M", "M"),
        ("#ff0000", "M", "M", "M"),
        ("#F00", "M", "M", "M"),
        ("rgb(255, 0, 0)", "M", "M", "M"),
        ("rgb(100%,0%,0%)", "M", "M", "M"),
        ("crimson", "M", "U", "M"),
        ("#dc143c", "M", "U", "M"),
        ("darkred", "M", "U", "M"),
        ("blue", "V", "V", "V"),
        ("royalblue", "V", "U", "V"),
        ("#4169e1", "V", "U", "V"),
        ("navy", "V", "U", "V"),
        ("black", "B", "B", "B"),
        ("#111111", "B", "U", "B"),
        ("#808080", "F", "F", "F"),
        ("grey", "F", "F", "F"),
        ("lightgray", "F", "U", "F"),
        ("#d3d3d3", "F", "U", "F"),
        ("#ffff00", "F", "U", "F"),
        ("#00ff00", "U", "U", "C"),
        ("lime", "U", "U", "C"),
        ("green", "U", "U", "C"),
        ("#ff00ff", "U", "U", "U"),
        ("orange", "U", "U", "U"),
        ("pink", "U", "U", "U"),
        ("white", "U", "U", "U"),
        ("papayawhip-ish", "U", "U", "U"),
        ("url(#gradient)", "U", "U", "U"),
        ("url(#gradient) blue", "V", "V", "V"),
    ],
)
def test_color_classification(color: str, auto: str, flat_folder: str, simulator: str) -> None:
    paint = parse_color(color)
    assert paint is not None
    rgb = paint[0]
    assert classify_color(rgb, "auto") == auto
    assert classify_color(rgb, "flat-folder") == flat_folder
    assert classify_color(rgb, "origami-simulator") == simulator


def test_no_paint_values() -> None:
    assert parse_color("none") is None
    assert parse_color("transparent") is None
    assert parse_color("currentColor", "red") == ((255.0, 0.0, 0.0), 1.0)


def test_conventions_on_a_fixture() -> None:
    path = FIXTURES / "flat-folder" / "grid_unassigned.svg"
    assert _counts(read_svg(path)) == {"B": 16, "U": 24}
    assert _counts(read_svg(path, convention="flat-folder")) == {"B": 16, "U": 24}
    assert _counts(read_svg(path, convention="origami-simulator")) == {"B": 16, "C": 24}
    with pytest.raises(ValueError, match="convention"):
        read_svg(path, convention="rabbit-ear")


# ---------------------------------------------------------------------- round trip
def _normalized_midpoints(cp: CreasePattern) -> np.ndarray:
    c = cp.vertices_coords
    lo = c.min(axis=0)
    span = float((c.max(axis=0) - lo).max())
    return ((c - lo) / span)[cp.edges_vertices].mean(axis=1)


ROUND_TRIP = [
    "flat-folder/sailboat.svg",
    "flat-folder/grid_assigned.opx",
    "flat-folder/quad_overlap.svg",
    "oriedita/birdbase.cp",
    "origami-simulator/waterbombBase.svg",
    "origami-simulator/flat_crane.svg",
    "origami-simulator/hypar.svg",
    "origami-simulator/miura-ori.svg",
    "flat-folder/001_traditional_Sailboat.fold",
    "rabbit-ear-mit/crane.fold",
]


@pytest.mark.parametrize("name", ROUND_TRIP)
def test_svg_round_trip(name: str) -> None:
    cp = load(FIXTURES / name)
    cp2 = parse_svg_text(svg_from_cp(cp))
    assert (cp2.n_vertices, cp2.n_edges, cp2.n_faces) == (cp.n_vertices, cp.n_edges, cp.n_faces)
    assert _counts(cp2) == _counts(cp)
    a, b = _normalized_midpoints(cp), _normalized_midpoints(cp2)
    dist, match = cKDTree(b).query(a)
    assert dist.max() < 1e-7
    assert sorted(match.tolist()) == list(range(cp.n_edges))
    assert (cp2.edges_assignment[match] == cp.edges_assignment).all()
    folded = np.isin(cp.edges_assignment, ["M", "V"])
    np.testing.assert_allclose(
        cp2.edges_foldAngle[match][folded], cp.edges_foldAngle[folded], atol=1e-6
    )
    # The sorted rounded midpoint lists agree too.
    ra = sorted(map(tuple, np.round(a, 5).tolist()))
    rb = sorted(map(tuple, np.round(b, 5).tolist()))
    assert np.allclose(ra, rb, atol=2e-5)


def test_export_format_details(tmp_path: Path) -> None:
    cp = load(FIXTURES / "origami-simulator" / "waterbombBase.svg")
    text = svg_from_cp(cp, size=200.0, stroke_width=1.5)
    assert text.startswith("<?xml")
    assert text.count("<line ") == cp.n_edges
    assert 'class="mountain" data-assignment="M"' in text
    assert 'class="valley" data-assignment="V"' in text
    assert 'class="boundary" data-assignment="B"' in text
    assert text.count('stroke-opacity="0.5"') == 4  # the four 90-degree valleys only
    assert 'stroke-width="1.5"' in text
    m = re.search(r'viewBox="0 0 ([\d.]+) ([\d.]+)"', text)
    assert m and float(m.group(1)) == pytest.approx(210.0) and float(m.group(2)) == 210.0
    path = tmp_path / "wb.svg"
    write_svg(cp, path)
    assert path.read_text(encoding="utf-8") == svg_from_cp(cp)
    save(cp, tmp_path / "wb2.svg")
    back = load(tmp_path / "wb2.svg")
    assert _counts(back) == _counts(cp)
    assert list(tmp_path.iterdir()) and not any(
        p.name.startswith(".tmp-") for p in tmp_path.iterdir()
    )


def test_export_writes_the_title_and_all_colours() -> None:
    from fold_env.cp.io.svg import EXPORT_COLORS

    cp = parse_svg_text("""<svg xmlns="http://www.w3.org/2000/svg"><title>a &amp; b</title>
      <rect width="10" height="10" stroke="black"/>
      <line x1="0" y1="0" x2="10" y2="10" stroke="magenta"/>
      <line x1="10" y1="0" x2="0" y2="10" stroke="lightgray"/></svg>""")
    text = svg_from_cp(cp)
    assert "<title>a &amp; b</title>" in text
    for kind in ("B", "U", "F"):
        assert f'stroke="{EXPORT_COLORS[kind][0]}"' in text
    back = parse_svg_text(text)
    assert _counts(back) == _counts(cp) == {"B": 4, "F": 2, "U": 2}
    assert back.metadata["frame_title"] == "a & b"


# ---------------------------------------------------------------------- errors
def _raises(exc_type: type[CreasePatternError], fn, *args, **kw) -> CreasePatternError:
    with pytest.raises(exc_type) as info:
        fn(*args, **kw)
    assert isinstance(info.value, CreasePatternError)
    return info.value


SQUARE_CP = "1 0 0 1 0\n1 1 0 1 1\n1 1 1 0 1\n1 0 1 0 0\n"


def test_cp_small_and_aux_lines_dropped() -> None:
    cp = parse_cp_text(SQUARE_CP + "\n  \n2 0 0 1 1\n4 1 0 0 1\n0 0 0.5 1 0.5\r\n")
    # Types 4 and 0 are auxiliary: dropped, so the half-way line does not split the square.
    assert _counts(cp) == {"B": 4, "M": 1}
    assert cp.n_faces == 2


@pytest.mark.parametrize(
    ("body", "line", "what"),
    [
        (SQUARE_CP + "\n2 0 0 1\n", 6, "5 fields"),
        (SQUARE_CP + "2 0 0 1 1 7\n", 5, "5 fields"),
        ("1 0 0 1 0\n2 a 0 1 1\n", 2, "not a finite number"),
        ("1 0 0 1 0\n1 1 0 1 1\n2 NaN 0 1 1\n", 3, "not a finite number"),
        ("1 0 0 1 0\n2 0 0 inf 1\n", 2, "not a finite number"),
        ("1 0 0 1 0\n2 0 0 1_0 1\n", 2, "not a finite number"),
        ("1.5 0 0 1 0\n", 1, "not an integer"),
    ],
)
def test_cp_malformed_lines(body: str, line: int, what: str) -> None:
    err = _raises(FormatError, parse_cp_text, body, source="x.cp")
    assert err.line == line
    assert err.source == "x.cp"
    assert what in str(err) and f"line {line}" in str(err)


@pytest.mark.parametrize("body", ["", "   \n\n", "4 0 0 1 1\n0 0 0 1 0\n"])
def test_cp_empty(body: str) -> None:
    _raises(FormatError, parse_cp_text, body)


def test_cp_file_errors_name_the_file(tmp_path: Path) -> None:
    p = tmp_path / "bad.cp"
    p.write_text("1 0 0 1 0\n1 0 0 1 x\n")
    err = _raises(FormatError, load, p)
    assert err.source == str(p) and err.line == 2
    empty = tmp_path / "empty.cp"
    empty.write_bytes(b"")
    assert _raises(FormatError, load, empty).source == str(empty)


def test_size_limits() -> None:
    path = FIXTURES / "oriedita" / "birdbase.cp"
    _raises(SizeLimitError, read_cp, path, limits=Limits(max_bytes=100))
    _raises(SizeLimitError, read_cp, path, limits=Limits(max_edges=10))
    svg = FIXTURES / "origami-simulator" / "miura-ori.svg"
    _raises(SizeLimitError, read_svg, svg, limits=Limits(max_bytes=1000))
    _raises(SizeLimitError, read_svg, svg, limits=Limits(max_edges=50))
    opx = FIXTURES / "flat-folder" / "grid_assigned.opx"
    _raises(SizeLimitError, read_opx, opx, limits=Limits(max_edges=5))
    _raises(SizeLimitError, parse_cp_text, SQUARE_CP, limits=Limits(max_bytes=10))


def _opx(lines: list[tuple[int | None, float, float, float, float]]) -> str:
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<java version="1.8.0" class="java.beans.XMLDecoder">',
        ' <object class="oripa.DataSet" id="DataSet0">',
        '  <void class="oripa.DataSet" method="getField"><string>lines</string>',
        '   <void method="set"><object idref="DataSet0"/>',
        f'    <array class="oripa.OriLineProxy" length="{len(lines)}">',
    ]
    for i, (t, x0, y0, x1, y1) in enumerate(lines):
        out.append(f'     <void index="{i}"><object class="oripa.OriLineProxy">')
        if t is not None:
            out.append(f'      <void property="type"><int>{t}</int></void>')
        for name, val in (("x0", x0), ("x1", x1), ("y0", y0), ("y1", y1)):
            if val != 0.0:  # XMLDecoder leaves default (0.0) properties out
                out.append(f'      <void property="{name}"><double>{val}</double></void>')
        out.append("     </object></void>")
    out += ["    </array>", "   </void>", "  </void>", " </object>", "</java>"]
    return "\n".join(out) + "\n"


SQUARE_OPX = [(1, 0, 0, 1, 0), (1, 1, 0, 1, 1), (1, 1, 1, 0, 1), (1, 0, 1, 0, 0)]


def test_opx_types_and_defaults() -> None:
    text = _opx([*SQUARE_OPX, (4, 0, 0, 1, 1), (0, 1, 0, 0, 1), (None, 0, 0.5, 1, 0.5)])
    cp = parse_opx_text(text)
    # Type 4 -> U; type 0 and the proxy without a type (default 0) are aux lines: dropped.
    assert _counts(cp) == {"B": 4, "U": 1}
    assert cp.n_faces == 2
    cp = parse_opx_text(
        _opx([(9, *s[1:]) for s in SQUARE_OPX] + [(2, 0, 0, 1, 1), (3, 1, 0, 0, 1)])
    )
    assert _counts(cp) == {"B": 4, "M": 2, "V": 2}  # type 9 (cut model) -> B
    assert cp.n_faces == 4


def test_opx_bad_number() -> None:
    text = _opx(SQUARE_OPX).replace("<double>1</double>", "<double>NaN</double>", 1)
    text = text.replace("<double>1.0</double>", "<double>NaN</double>", 1)
    err = _raises(FormatError, parse_opx_text, text)
    assert "not a finite number" in str(err)


@pytest.mark.parametrize(
    "prolog",
    [
        '<!DOCTYPE java [<!ENTITY a "aaaaaaaaaa">]>',
        '<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;">]>',
        '<!DOCTYPE java SYSTEM "file:///etc/passwd">',
    ],
)
def test_opx_refuses_doctype_and_entities(prolog: str) -> None:
    text = _opx(SQUARE_OPX).replace("?>\n", "?>\n" + prolog + "\n", 1)
    err = _raises(FormatError, parse_opx_text, text, source="bomb.opx")
    assert err.line == 2
    assert "not allowed" in str(err)


def test_opx_truncated_and_empty(tmp_path: Path) -> None:
    full = (FIXTURES / "flat-folder" / "pinwheel.opx").read_text(encoding="utf-8")
    cut = full[: len(full) // 2]
    err = _raises(FormatError, parse_opx_text, cut)
    assert err.line is not None and err.line >= cut.count("\n")
    assert "not valid XML" in str(err)
    _raises(FormatError, parse_opx_text, "")
    _raises(FormatError, parse_opx_text, "<java/>")
    p = tmp_path / "t.opx"
    p.write_text(cut)
    assert _raises(FormatError, load, p).source == str(p)


SVG_HEAD = '<svg xmlns="http://www.w3.org/2000/svg">\n'


@pytest.mark.parametrize(
    "cmd", ["C 1 1 2 2 3 3", "q1 1 2 2", "A 5 5 0 0 1 10 10", "S1 1 2 2", "T 3 3"]
)
def test_svg_curved_path_is_an_error(cmd: str) -> None:
    text = (
        SVG_HEAD + '<rect width="10" height="10" stroke="black"/>\n'
        f'<path id="curly" d="M0 0 L 5 5 {cmd}" stroke="red"/>\n</svg>'
    )
    err = _raises(FormatError, parse_svg_text, text, source="c.svg")
    assert "curved path segments" in str(err)
    assert err.line == 3 and err.source == "c.svg"
    assert "'curly'" in str(err) and "element 2" in str(err)


@pytest.mark.parametrize(
    ("body", "what"),
    [
        ('<path d="L 1 1" stroke="red"/>', "moveto"),
        ('<path d="M 1" stroke="red"/>', "needs 2 numbers"),
        ('<path d="M 0 0 L 1 x" stroke="red"/>', "cannot read path data"),
        ('<polyline points="0 0 1" stroke="red"/>', "odd number"),
        ('<line x1="0" x2="5%" stroke="red"/>', "unit"),
        ('<line x1="zero" stroke="red"/>', "not a length"),
        ('<line x2="1" stroke="red" transform="rotate(1 2)"/>', "bad transform"),
        ('<line x2="1" stroke="red" transform="spin(3)"/>', "transform"),
        ('<rect width="-1" height="2" stroke="red"/>', "negative"),
        ('<rect width="1" height="2" rx="0.1" stroke="red"/>', "rounded"),
        ('<line x2="1" stroke="red" opacity="half"/>', "not a number"),
    ],
)
def test_svg_malformed_elements(body: str, what: str) -> None:
    err = _raises(FormatError, parse_svg_text, SVG_HEAD + body + "\n</svg>")
    assert what in str(err)
    assert err.line == 2


def test_svg_refuses_entities_but_accepts_a_plain_doctype() -> None:
    plain = (
        '<?xml version="1.0"?>\n<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
        '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">\n'
        + SVG_HEAD
        + '<rect width="1" height="1" stroke="#000"/></svg>'
    )
    assert parse_svg_text(plain).n_faces == 1
    bomb = (
        '<?xml version="1.0"?>\n<!DOCTYPE svg [\n <!ENTITY a "red">\n]>\n'
        + SVG_HEAD
        + '<rect width="1" height="1" stroke="&a;"/></svg>'
    )
    err = _raises(FormatError, parse_svg_text, bomb)
    assert "not allowed" in str(err) and err.line is not None
    subset = "<!DOCTYPE svg [ ]>\n" + SVG_HEAD + '<rect width="1" height="1" stroke="#000"/></svg>'
    assert "internal subset" in str(_raises(FormatError, parse_svg_text, subset))


def test_svg_truncated_empty_and_not_svg(tmp_path: Path) -> None:
    full = (FIXTURES / "flat-folder" / "sailboat.svg").read_bytes()
    err = _raises(FormatError, parse_svg_text, full[: len(full) // 2])
    assert err.line is not None and "not valid XML" in str(err)
    _raises(FormatError, parse_svg_text, "")
    _raises(FormatError, parse_svg_text, b"  \n")
    _raises(FormatError, parse_svg_text, "<html><line x2='1' stroke='red'/></html>")
    nolines = _raises(FormatError, parse_svg_text, SVG_HEAD + '<rect width="1" height="1"/></svg>')
    assert "no stroked lines" in str(nolines)
    p = tmp_path / "empty.svg"
    p.write_text("")
    assert _raises(FormatError, load, p).source == str(p)


def test_svg_latin1_encoding_declaration_is_honoured() -> None:
    text = (
        '<?xml version="1.0" encoding="ISO-8859-1"?>\n'
        + SVG_HEAD
        + '<title>Caf\u00e9</title><rect width="1" height="1" stroke="#000"/></svg>'
    )
    cp = parse_svg_text(text.encode("latin-1"))
    assert cp.metadata["frame_title"] == "Caf\u00e9"


def test_svg_doctype_subset_is_caught_by_the_parser_too() -> None:
    # A '>' inside the system id hides the '[' from the text pre-check; expat still sees it.
    body = SVG_HEAD + '<rect width="1" height="1" stroke="black"/></svg>'
    sneaky = '<!DOCTYPE svg SYSTEM "a>b.dtd" [ <!ELEMENT svg ANY> ]>\n' + body
    assert "internal subset" in str(_raises(FormatError, parse_svg_text, sneaky))
    assert parse_svg_text('<!DOCTYPE svg SYSTEM "a>b.dtd">\n' + body).n_faces == 1


def test_deeply_nested_groups_do_not_recurse() -> None:
    n = 20000
    text = (
        SVG_HEAD + "<g>" * n + '<rect width="1" height="1" stroke="black"/>' + "</g>" * n + "</svg>"
    )
    assert parse_svg_text(text).n_faces == 1
    _raises(SizeLimitError, parse_svg_text, text, limits=Limits(max_edges=1000))


@settings(max_examples=40, deadline=None)
@given(
    tx=st.floats(-1e3, 1e3),
    ty=st.floats(-1e3, 1e3),
    scale=st.floats(0.05, 20),
    mirror=st.booleans(),
)
def test_translate_scale_mirror_keep_the_pattern(
    tx: float, ty: float, scale: float, mirror: bool
) -> None:
    cp = load(FIXTURES / "oriedita" / "birdbase.cp")
    sy = -scale if mirror else scale
    text = svg_from_cp(cp).replace(
        "  <g ", f'  <g transform="translate({tx!r} {ty!r}) scale({scale!r},{sy!r})" ', 1
    )
    cp2 = parse_svg_text(text)
    assert (cp2.n_vertices, cp2.n_edges, cp2.n_faces) == (cp.n_vertices, cp.n_edges, cp.n_faces)
    assert _counts(cp2) == _counts(cp)
    la = np.sort(cp.edges_length) / cp.edges_length.sum()
    lb = np.sort(cp2.edges_length) / cp2.edges_length.sum()
    np.testing.assert_allclose(la, lb, rtol=1e-7, atol=1e-10)


def test_collinear_segments_sharing_an_endpoint_are_not_split() -> None:
    text = (
        SVG_HEAD + '<line x1="681.3038951537146" y1="1351.318314800769" x2="673.6688751431611" '
        'y2="1082.1877772245039" stroke="blue"/>\n'
        + '<line x1="662.8713262942186" y1="701.5797208991602" x2="673.6688751431611" '
        'y2="1082.1877772245039" stroke="red"/>\n</svg>'
    )
    cp = parse_svg_text(text)
    assert (cp.n_vertices, cp.n_edges) == (3, 2)


@pytest.mark.parametrize("name", ["oriedita/birdbase.cp", "flat-folder/grid_assigned.opx"])
def test_rotated_export_keeps_the_pattern(name: str) -> None:
    cp = load(FIXTURES / name)
    text = svg_from_cp(cp).replace("  <g ", '  <g transform="rotate(1.625) scale(3.25)" ', 1)
    cp2 = parse_svg_text(text)
    assert (cp2.n_vertices, cp2.n_edges, cp2.n_faces) == (cp.n_vertices, cp.n_edges, cp.n_faces)
