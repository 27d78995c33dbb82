"""``fold_env.check``: a verdict that follows the geometry.

Imprecise files drawn by people fold within their own precision and are judged by their
layer orders (Flat-Folder's published counts, the imprecise fixtures included); a
Kawasaki error within the file's precision is a warning; exact files, and the locally
valid but unsatisfiable fixtures, keep their exact verdicts; the report is typed."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import FIXTURES, flat_folder_published

import fold_env
from fold_env.cp import CreasePattern, load
from fold_env.sim.check import EXACT_KAWASAKI_TOL_DEG, CheckReport, Finding, Precision, check
from fold_env.sim.flat import flat_geometry
from fold_env.sim.layers import LayerSolver, build_layer_problem

FF = FIXTURES / "flat-folder"
OS = FIXTURES / "origami-simulator"


PUBLISHED = flat_folder_published()


def test_the_table_has_the_imprecise_fixtures() -> None:
    names = {r[0] for r in PUBLISHED}
    assert len(PUBLISHED) == 19
    assert {
        "025_lang_Golden_Weave.fold",
        "250_juan_Velociraptor.fold",
        "072_tanakaoripa_Infinity_2.fold",
    } <= names


@pytest.mark.parametrize(
    ("name", "states", "components", "limited"), PUBLISHED, ids=[r[0] for r in PUBLISHED]
)
def test_counts_match_flat_folders_published_ones(
    name: str, states: int, components: list[int], limited: bool
) -> None:
    r = check(load(FF / name), count_layer_orders=True, limit=10_000)
    assert r.flat_foldable and r.reason == "ok" and r.violations == ()
    assert r.layer_orders == states
    assert r.layer_orders_limited == limited
    ours = sorted(c for c in r.components if c > 1)
    if name.startswith("009_"):
        assert ours == [512]  # one component of 512 where Flat-Folder lists nine of 2
    else:
        assert ours == sorted(c for c in components if c > 1)


# ----------------------------------------------------------------------------- imprecise
def test_golden_weave_warns_about_kawasaki_and_folds() -> None:
    cp = load(FF / "025_lang_Golden_Weave.fold")
    r = check(cp)
    assert r.flat_foldable and r.reason == "ok"
    p = r.precision
    assert not p.exact and 0.003 < p.kawasaki_max_error_deg < 0.0032
    # every interior vertex above the exact tolerance is a warning within its tolerance
    assert len(r.warnings) == 160
    for w in r.warnings:
        assert w.check == "kawasaki" and w.edges
        assert EXACT_KAWASAKI_TOL_DEG < w.detail["error_deg"] <= w.detail["tol_deg"]
    # it closes within the file's precision, far above exact closure
    assert 1e-6 * cp.scale < p.closure_error < p.eps
    # the old rule (one exact tolerance for every vertex) refuses it, naming the vertices
    strict = check(cp, kawasaki_tol_deg=EXACT_KAWASAKI_TOL_DEG)
    assert strict.reason == "kawasaki" and len(strict.violations) == 160


def test_a_kawasaki_error_beyond_the_files_precision_is_still_the_verdict() -> None:
    # The flapping bird's coordinates are off by degrees (INDEX: up to ~2.8 deg).
    r = check(load(OS / "flappingBird.svg"))
    assert r.reason == "kawasaki" and not r.flat_foldable
    v = r.violations[0]
    assert v.detail["error_deg"] > v.detail["tol_deg"] and v.vertex is not None


def test_velociraptor_needs_the_folded_merge_radius() -> None:
    cp = load(FF / "250_juan_Velociraptor.fold")
    geom = flat_geometry(cp, cp.folded_edges)
    with pytest.raises(ValueError, match="do not overlap"):
        build_layer_problem(cp, geom)  # the exact default radius: slivers
    r = check(cp, count_layer_orders=True)
    assert (r.layer_orders, r.components) == (2916, (2, 2, 3, 3, 3, 3, 3, 3))
    assert r.precision.merge_exponent == 8


def test_infinity_2_count_is_flat_folders_on_the_whole_plateau() -> None:
    """Flat-Folder's 1 is right; the exact default's 66 came from one sliver cell.

    The folded arrangement has the same points, segments and layer problem for every merge
    radius from d/8 down to d/2^14 (d the shortest folded edge); below about 1e-7 (the
    fold's closure error is 1.7e-7) the file's float error appears as new features. The
    exact default radius (twice the closure error, 3.4e-7) sits at the plateau's edge:
    one extra point splits off a cell of area 9e-10 (the smallest real cell: 1.2e-5),
    covered by 26 faces, which adds 76 overlap variables that exist only in that sliver,
    and 66 layer orders."""
    cp = load(FF / "072_tanakaoripa_Infinity_2.fold")
    geom = flat_geometry(cp, cp.folded_edges)
    v, ev = geom.vertices_coords, cp.edges_vertices
    d = float(np.hypot(*(v[ev[:, 1]] - v[ev[:, 0]]).T).min())
    counts = set()
    for k in (3, 8, 14):
        problem = build_layer_problem(cp, geom, eps=d / 2**k)
        counts.add((problem.n_vars, LayerSolver(problem).solve(count_limit=1000).count))
    assert counts == {(15700, 1)}
    exact = build_layer_problem(cp, geom)
    assert exact.n_vars == 15776
    assert LayerSolver(exact).solve(count_limit=1000).count == 66
    arr = exact.arrangement
    sliver = int(np.argmin(arr.cells_area))
    assert arr.cells_area[sliver] < 1e-8 < np.sort(arr.cells_area)[1]
    assert len(arr.cell_faces(sliver)) == 26
    assert check(cp, count_layer_orders=True).layer_orders == 1


def _snapped(cp: CreasePattern) -> CreasePattern:
    """``cp`` with every coordinate replaced by its rank among the distinct values (the
    exact grid the rounded file was drawn on)."""
    out = np.empty_like(cp.vertices_coords)
    for axis in (0, 1):
        values = np.unique(np.round(cp.vertices_coords[:, axis], 2))
        out[:, axis] = np.argmin(np.abs(cp.vertices_coords[:, axis, None] - values), axis=1)
    return CreasePattern.from_arrays(
        out, cp.edges_vertices, cp.edges_assignment, cp.edges_foldAngle, cp.faces_vertices
    )


@pytest.mark.parametrize(("name", "orders"), [("brochurefold.svg", 5), ("cubeunwrapping.svg", 52)])
def test_rounded_coordinates_give_the_exact_grids_count(name: str, orders: int) -> None:
    """Illustrator's 3-decimal coordinates make panel widths differ by 0.001; at the exact
    default radius the folded creases then miss each other (the brochure gets no layer
    order, the cube net 32). The check's merge radius counts what the exact grid counts."""
    cp = load(OS / name)
    assert check(cp, count_layer_orders=True).layer_orders == orders
    exact = _snapped(cp)
    geom = flat_geometry(exact, exact.folded_edges)
    assert LayerSolver(build_layer_problem(exact, geom)).solve(count_limit=1000).count == orders


# ----------------------------------------------------------------------------- exact
#: The verdict on every crease-pattern fixture: (flat-foldable, reason, layer orders).
#: Exact files keep their exact verdicts and counts; the files whose verdict follows the
#: geometry now (they used to be refused on a local rule or counted at a radius inside
#: their rounding error) are marked "imprecise".
VERDICTS = {
    "flat-folder/001_ku_Bad_Twist.fold": (False, "no_layer_order", 0),
    "flat-folder/008_tachioripa_not_foldable.fold": (False, "big_little_big", None),
    "flat-folder/grid_assigned.opx": (True, "ok", 12),
    "flat-folder/grid_unassigned.svg": (True, "ok", 10000),
    "flat-folder/kabuto.fold": (True, "ok", 9),
    "flat-folder/pinwheel.opx": (True, "ok", 1),
    "flat-folder/quad_overlap.svg": (True, "ok", 65536),
    "flat-folder/sailboat.svg": (True, "ok", 4),
    "flat-folder/triangle_pleats_assigned.svg": (True, "ok", 1),
    "flat-folder/triangle_pleats_unassigned.svg": (True, "ok", 512),
    "fold/box.fold": (False, "odd_degree", None),
    "fold/diagonal-cp.fold": (True, "ok", 1),
    "fold/diagonal-folded.fold": (True, "ok", 1),
    "fold/simple.fold": (True, "ok", 1),
    "fold/squaretwist.fold": (True, "ok", 1),  # imprecise (developed 3-D state): was closure
    "oriedita/birdbase.cp": (True, "ok", 1),
    "oriedita/solution_sample_1.cp": (True, "ok", 16),
    "oriedita/square.cp": (False, "maekawa", None),
    "origami-simulator/airplane.svg": (False, "no_layer_order", 0),
    "origami-simulator/birdBase.svg": (False, "maekawa", None),
    "origami-simulator/boatBase.svg": (True, "ok", 1),
    "origami-simulator/brochurefold.svg": (True, "ok", 5),  # imprecise: was no_layer_order
    "origami-simulator/cubeunwrapping.svg": (True, "ok", 52),  # imprecise: was 32
    "origami-simulator/flappingBird.svg": (False, "kawasaki", None),
    "origami-simulator/flat_crane.svg": (False, "no_layer_order", 0),  # imprecise: was kawasaki
    "origami-simulator/frogBase.svg": (False, "maekawa", None),  # imprecise: was kawasaki
    "origami-simulator/hypar.svg": (False, "odd_degree", None),
    "origami-simulator/mapfold.svg": (True, "ok", 1),
    "origami-simulator/miura-ori.svg": (True, "ok", 1),  # imprecise: was kawasaki
    "origami-simulator/openSinkBase.svg": (True, "ok", 1),  # imprecise: was closure
    "origami-simulator/pinwheelBase.svg": (True, "ok", 1),  # imprecise: was closure
    "origami-simulator/russianTriangle.svg": (True, "ok", 11),
    "origami-simulator/simpleVertex.svg": (True, "ok", 1),
    "origami-simulator/singlesquaretwist.svg": (True, "ok", 1),
    "origami-simulator/squareBase.svg": (True, "ok", 1),
    "origami-simulator/squaretwistManyAngles.svg": (False, "not_a_sheet", None),  # 9 sheets
    "origami-simulator/traditionalCrane.svg": (False, "odd_degree", None),
    "origami-simulator/waterbomb.svg": (True, "ok", 1),  # imprecise: was kawasaki
    "origami-simulator/waterbombBase.svg": (False, "maekawa", None),
    "rabbit-ear-mit/bird-base-3d.fold": (False, "maekawa", None),
    "rabbit-ear-mit/crane.fold": (True, "ok", 3),
    "rabbit-ear-mit/kite.fold": (True, "ok", 1),
    "rabbit-ear-mit/panels.fold": (True, "ok", 50),
    "rabbit-ear-mit/two-line.fold": (False, "not_a_sheet", None),
}


@pytest.mark.parametrize("name", sorted(VERDICTS))
def test_verdict_of_every_fixture(name: str) -> None:
    want_ok, want_reason, want_orders = VERDICTS[name]
    r = check(load(FIXTURES / name), count_layer_orders=True)
    assert (r.flat_foldable, r.reason) == (want_ok, want_reason)
    if want_orders is not None:
        assert r.layer_orders == want_orders


def test_locally_valid_unsatisfiable_fixtures_stay_unsatisfiable() -> None:
    twist = check(load(FF / "001_ku_Bad_Twist.fold"))
    assert twist.reason == "no_layer_order" and twist.precision.exact
    (v,) = twist.violations
    assert v.check == "layer_order" and v.faces and v.edges
    tachi = check(load(FF / "008_tachioripa_not_foldable.fold"))
    assert tachi.reason == "big_little_big" and tachi.violations[0].edges
    assert tachi.warnings == ()


def test_exact_files_are_exact_and_warn_about_nothing() -> None:
    for name in ("002_traditional_Kabuto.fold", "045_traditionaloripa_Pig.fold"):
        r = check(load(FF / name))
        assert r.precision.exact and r.warnings == ()
        assert r.precision.eps_exponent == 3  # counts settle at once: eps = shortest / 8


def test_several_sheets_are_not_a_sheet() -> None:
    r = check(load(OS / "squaretwistManyAngles.svg"))
    assert r.reason == "not_a_sheet" and "9 separate pieces" in r.violations[0].detail["message"]


# ----------------------------------------------------------------------------- the report
def test_report_is_typed_and_json_ready() -> None:
    cp = load(FF / "002_traditional_Kabuto.fold")
    r = fold_env.check(cp, count_layer_orders=True)
    assert isinstance(r, CheckReport) and isinstance(r.precision, Precision) and bool(r)
    assert r.components == (3, 3) and r.layer_problem["variables"] == 117
    d = json.loads(json.dumps(r.to_dict()))
    assert d["flat_foldable"] is True and d["layer_orders"] == 9 and d["warnings"] == []
    assert set(d["precision"]) >= {"eps", "merge_eps", "closure_error", "exact"}
    assert {"precision", "local_checks", "fold", "layer_setup", "layer_solve"} <= set(
        d["timings_ms"]
    )
    f = Finding("maekawa", 3, (1, 2), detail={"mountains": 3, "valleys": 1})
    assert f.to_dict() == {
        "check": "maekawa",
        "vertex": 3,
        "mountains": 3,
        "valleys": 1,
        "edges": [1, 2],
    }


def test_arguments_are_validated() -> None:
    cp = load(FF / "002_traditional_Kabuto.fold")
    with pytest.raises(ValueError, match="limit"):
        check(cp, limit=0)
    for bad in (-1.0, 0.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="kawasaki_tol_deg"):
            check(cp, kawasaki_tol_deg=bad)


def test_fold_env_check_is_the_library_function() -> None:
    from fold_env import CheckReport as Exported

    assert fold_env.check is check and Exported is CheckReport
