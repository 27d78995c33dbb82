"""Layer-order solver: Flat-Folder's published counts, an independent brute force, the
FOLD conventions, big-little-big, and ``learn2fold check``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import FIXTURES, flat_folder_published
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from reference_layers import reference_count

from fold_env.cp import CreasePattern, load, local_checks
from fold_env.cp.checks import big_little_big_ok, single_vertex_flat_foldable
from fold_env.cp.io.soup import cp_from_segments
from fold_env.sim.flat import flat_geometry
from fold_env.sim.layers import (
    LayerSolver,
    build_layer_problem,
    check_orders,
    solve_layers,
)
from learn2fold.cli import main

ROOT = Path(__file__).resolve().parents[2]
CRANE = ROOT / "fold_env" / "data" / "crane.fold"
FF = FIXTURES / "flat-folder"


# ----------------------------------------------------------------------------- helpers
def problem_of(cp: CreasePattern):
    geom = flat_geometry(cp, cp.folded_edges)
    return build_layer_problem(cp, geom)


PUBLISHED = flat_folder_published()
#: Rows whose files are drawn imprecisely: Flat-Folder's counts need its merge radius
#: (``fold_env.check``; tests/sim/test_check.py), not the exact default used here.
IMPRECISE = ("025_", "072_", "250_")
EXACT_PUBLISHED = [r for r in PUBLISHED if not r[0].startswith(IMPRECISE)]

#: Flat-Folder's variable and constraint counts (examples/instagram_data.csv and
#: grids_data.csv): variables, taco-taco, taco-tortilla, tortilla-tortilla, transitivity,
#: reduced transitivity.
FF_COUNTS = {
    "001_traditional_Sailboat.fold": (158, 42, 116, 0, 724, 444),
    "002_traditional_Kabuto.fold": (117, 21, 88, 0, 420, 214),
    "006_ku_Thirds_Pinwheel.fold": (28, 0, 28, 0, 36, 8),
    "009_ku_Unassigned_Triangle_Pleat.fold": (45, 0, 36, 0, 120, 0),
    "012_ku_4x4_Grid_Unassigned.fold": (120, 68, 0, 0, 560, 324),
    "038_traditionaloripa_Yakko.fold": (190, 36, 153, 0, 429, 152),
    "043_ku_Quad_Overlap.fold": (24, 0, 0, 0, 16, 16),
    "045_traditionaloripa_Pig.fold": (418, 120, 312, 0, 2508, 1646),
    "052_traditionaloripa_House.fold": (20, 4, 8, 0, 16, 0),
    "067_traditionaloripa_damashi_bune.fold": (28, 4, 20, 0, 56, 8),
    "082_traditionaloripa_4_Birdbase.fold": (964, 308, 672, 0, 9864, 7728),
    "102_traditionaloripa_Pinwheel.fold": (20, 0, 16, 0, 16, 0),
    "000_brown_2x2_A1.fold": (0, 0, 0, 0, 0, 0),
    "001_brown_2x2_C1.fold": (64, 8, 44, 0, 76, 16),
    "003_brown_3x3_A2.fold": (12, 0, 4, 0, 4, 0),
    "010_brown_3x3_C1.fold": (64, 8, 44, 0, 76, 16),
}


# ----------------------------------------------------------------------------- published counts
def test_index_table_is_parsed() -> None:
    assert len(PUBLISHED) == 19 and len(EXACT_PUBLISHED) == 16
    assert ("002_traditional_Kabuto.fold", 9, [3, 3], False) in PUBLISHED
    assert ("250_juan_Velociraptor.fold", 2916, [2, 2, 3, 3, 3, 3, 3, 3], False) in PUBLISHED


@pytest.mark.parametrize(
    ("name", "states", "components", "limited"),
    EXACT_PUBLISHED,
    ids=[r[0] for r in EXACT_PUBLISHED],
)
def test_states_match_flat_folder(
    name: str, states: int, components: list[int], limited: bool
) -> None:
    cp = load(FF / name)
    result = LayerSolver(problem_of(cp)).solve(count_limit=10_000)
    assert result.satisfiable and result.reason == "ok"
    assert result.count == states
    assert result.limited == limited
    ours = sorted(c for c in result.components if c > 1)
    if name.startswith("009_"):
        # Flat-Folder lists 9 independent components of 2; the 36 taco-tortillas link all 45
        # pairs here, so we search them as one component of 512 (same product).
        assert ours == [512]
    else:
        assert ours == sorted(c for c in components if c > 1)
    assert check_orders(result.problem, result.orders) == []


@pytest.mark.parametrize("name", sorted(FF_COUNTS))
def test_variables_and_constraints_match_flat_folder(name: str) -> None:
    c = problem_of(load(FF / name)).counts()
    got = (
        c["variables"],
        c["taco_taco"],
        c["taco_tortilla"],
        c["tortilla_tortilla"],
        c["transitivity_all"],
        c["transitivity"],
    )
    assert got == FF_COUNTS[name]


def test_reference_crane_has_5_states_and_flat_folders_counts() -> None:
    cp = load(CRANE)
    problem = problem_of(cp)
    c = problem.counts()
    # models.md section 0: 892 variables, 6392 transitivity, 197 taco-taco, 712 taco-tortilla,
    # 254 tortilla-tortilla (Flat-Folder's Traditional Crane; ours is its mirror image).
    assert (c["variables"], c["taco_taco"], c["taco_tortilla"], c["tortilla_tortilla"]) == (
        892,
        197,
        712,
        254,
    )
    assert (c["transitivity_all"], c["transitivity"]) == (6392, 4630)
    assert c["units"] == int(np.isin(cp.edges_assignment, ("M", "V")).sum())
    result = LayerSolver(problem).solve()
    assert (result.count, result.limited, result.components) == (5, False, [5])
    assert check_orders(problem, result.orders) == []
    assert set(result.timings_ms) == {"setup", "solve"}


def test_count_limit_caps_each_component_and_flags_it() -> None:
    problem = problem_of(load(FF / "009_ku_Unassigned_Triangle_Pleat.fold"))
    r = LayerSolver(problem).solve(count_limit=100)
    assert (r.count, r.limited) == (100, True)
    r1 = LayerSolver(problem).solve(count_limit=1)
    assert r1.satisfiable and r1.count == 1 and check_orders(problem, r1.orders) == []
    assert LayerSolver(problem).solve(count_limit=None).count == 512


# ----------------------------------------------------------------------------- negatives
def test_bad_twist_has_no_layer_order_and_says_where() -> None:
    cp = load(FF / "001_ku_Bad_Twist.fold")
    assert local_checks(cp).ok  # locally flat-foldable
    r = LayerSolver(problem_of(cp)).solve()
    assert not r.satisfiable and r.count == 0 and r.orders is None
    assert r.reason in ("orientation_conflict", "no_layer_order")
    assert r.faces and set(r.faces) <= set(range(cp.n_faces))
    assert r.edges and all(cp.edges_assignment[e] in ("M", "V") for e in r.edges)
    assert r.conflict is not None and set(r.conflict.faces) <= set(r.faces)


def test_tachis_vertex_fails_big_little_big_and_the_global_solver() -> None:
    cp = load(FF / "008_tachioripa_not_foldable.fold")
    lc = local_checks(cp)
    centre = int(np.flatnonzero(lc.interior & (lc.degree == 4))[0])
    assert lc.kawasaki_failures.size == 0 and lc.maekawa_failures.size == 0
    assert lc.big_little_big_failures.tolist() == [centre]
    assert lc.single_vertex_failures.tolist() == [centre]
    assert not lc.ok
    r = solve_layers(cp)
    assert not r.satisfiable and r.faces and r.edges
    assert all(centre in cp.edges_vertices[e] for e in r.edges)


def test_contradicting_fixed_order_is_reported() -> None:
    cp = load(FIXTURES / "fold/diagonal-cp.fold")
    problem = problem_of(cp)
    r = LayerSolver(problem).solve(fixed={(0, 1): +1})  # face 0 above the valley-folded face
    assert not r.satisfiable and r.reason == "fixed_conflict"


# ----------------------------------------------------------------------------- API behaviour
def test_check_orders_flags_flipped_forced_pairs() -> None:
    problem = problem_of(load(FF / "002_traditional_Kabuto.fold"))
    r = LayerSolver(problem).solve()
    orders = r.orders.copy()
    u = int(problem.unit_var[0])
    orders[u] = -orders[u]
    bad = check_orders(problem, orders)
    assert any(v.kind == "crease" and v.edges == (int(problem.unit_edge[0]),) for v in bad)
    # a pair decided by propagation (not a crease) breaks some family constraint when flipped
    solver = LayerSolver(problem)
    solver._assign(problem.unit_var, problem.unit_value, -2 - np.arange(len(problem.unit_var)))
    implied = np.flatnonzero(solver.reason[: problem.n_vars] >= 0)
    orders = r.orders.copy()
    orders[implied[0]] *= -1
    bad = check_orders(problem, orders)
    assert bad and all(v.kind != "crease" for v in bad)
    with pytest.raises(ValueError):
        check_orders(problem, np.zeros(problem.n_vars, dtype=np.int8))


def test_fixed_and_prefer() -> None:
    problem = problem_of(load(FF / "002_traditional_Kabuto.fold"))
    solver = LayerSolver(problem)
    first = solver.solve()
    pairs = [tuple(p) for p in problem.pairs.tolist()]
    flipped = {p: -int(v) for p, v in zip(pairs, first.orders, strict=True)}
    other = solver.solve(prefer=flipped)
    assert other.count == 9 and not np.array_equal(other.orders, first.orders)
    assert check_orders(problem, other.orders) == []
    pinned = solver.solve(fixed={p: int(v) for p, v in zip(pairs, other.orders, strict=True)})
    assert pinned.count == 1 and np.array_equal(pinned.orders, other.orders)
    # pinning written the other way round ((g, f) with the opposite value) is the same
    rev = solver.solve(
        fixed={(q, p): -int(v) for (p, q), v in zip(pairs, other.orders, strict=True)}
    )
    assert np.array_equal(rev.orders, other.orders)
    # pairs that do not overlap are ignored
    assert solver.solve(fixed={(0, 0): 1}).count == 9


def test_face_orders_follow_fold_conventions() -> None:
    cp = load(FIXTURES / "fold/diagonal-cp.fold")
    geom = flat_geometry(cp, cp.folded_edges)
    assert geom.faces_orientation.tolist() == [1, -1]
    problem = build_layer_problem(cp, geom)
    r = LayerSolver(problem).solve()
    # valley fold with the root face 0 showing its front: face 1 comes up on top of it
    assert problem.pairs.tolist() == [[0, 1]] and r.orders.tolist() == [-1]
    # FOLD [f, g, s]: s = +1 when f is on the side g's normal points to. Face 1 is flipped
    # (normal towards -z) and face 0 lies below it, i.e. on that side.
    assert r.face_orders() == [[0, 1, 1]]
    # the same sheet folded as a mountain: face 1 goes underneath
    m = cp.replace(edges_assignment=np.where(cp.edges_assignment == "V", "M", cp.edges_assignment))
    rm = solve_layers(m)
    assert rm.orders.tolist() == [1] and rm.face_orders() == [[0, 1, -1]]


# ----------------------------------------------------------------------------- brute force
BRUTE_FORCE = [
    "fold/diagonal-cp.fold",
    "flat-folder/008_tachioripa_not_foldable.fold",
    "flat-folder/003_brown_3x3_A2.fold",
    "flat-folder/052_traditionaloripa_House.fold",
    "flat-folder/102_traditionaloripa_Pinwheel.fold",
    "oriedita/square.cp",
    "origami-simulator/squareBase.svg",
    "origami-simulator/simpleVertex.svg",
    "origami-simulator/russianTriangle.svg",
]


@pytest.mark.parametrize("name", BRUTE_FORCE)
def test_fast_count_equals_brute_force_on_fixtures(name: str) -> None:
    cp = load(FIXTURES / name)
    assert solve_layers(cp, count_limit=None).count == reference_count(cp, max_pairs=20)


def bent_flat_crease_cp(fold: str = "V") -> CreasePattern:
    """A square folded in half along x = 1/2 whose halves are cut by bent flat-crease
    polylines, so some faces are non-convex (reflex corners where the F creases bend)."""
    segs = [
        ((0, 0), (0.5, 0)),
        ((0.5, 0), (1, 0)),
        ((1, 0), (1, 1)),
        ((1, 1), (0.5, 1)),
        ((0.5, 1), (0, 1)),
        ((0, 1), (0, 0.8)),
        ((0, 0.8), (0, 0.2)),
        ((0, 0.2), (0, 0)),
        ((0.5, 0), (0.5, 1)),
        ((0, 0.2), (0.3, 0.5)),
        ((0.3, 0.5), (0, 0.8)),  # reflex at (0.3, 0.5)
        ((1, 0.1), (0.8, 0.45)),
        ((0.8, 0.45), (1, 0.7)),
    ]
    assign = ["B"] * 8 + [fold] + ["F"] * 4
    return cp_from_segments(np.asarray(segs, float), assign)


def test_cells_and_overlaps_agree_with_shapely_on_non_convex_faces() -> None:
    import shapely
    from shapely.geometry import Point, Polygon
    from shapely.geometry.polygon import orient

    for cp in (
        bent_flat_crease_cp(),
        load(FF / "052_traditionaloripa_House.fold"),
        load(FF / "001_traditional_Sailboat.fold"),
    ):
        geom = flat_geometry(cp, cp.folded_edges)
        problem = build_layer_problem(cp, geom)
        arr = problem.arrangement
        polys = [orient(Polygon(geom.vertices_coords[list(f)])) for f in cp.faces_vertices]
        for c in range(arr.n_cells):
            pt = Point(arr.cells_point[c])
            assert arr.cell_faces(c).tolist() == [f for f, p in enumerate(polys) if p.contains(pt)]
        union = shapely.union_all(polys).area
        assert np.isclose(arr.cells_area.sum(), union, rtol=1e-9)
    cp = bent_flat_crease_cp()
    assert any(
        not Polygon(cp.vertices_coords[list(f)]).convex_hull.equals(
            Polygon(cp.vertices_coords[list(f)])
        )
        for f in cp.faces_vertices
    )


ARRANGEMENT_CASES = [r[0] for r in EXACT_PUBLISHED] + [
    "001_ku_Bad_Twist.fold",
    "008_tachioripa_not_foldable.fold",
]


@pytest.mark.parametrize("name", ARRANGEMENT_CASES)
def test_arrangement_is_planar_and_tiles_the_folded_shape(name: str) -> None:
    import shapely
    from shapely.geometry import Polygon

    from fold_env.cp.planarize import find_defects

    cp = load(FF / name)
    geom = flat_geometry(cp, cp.folded_edges)
    arr = build_layer_problem(cp, geom).arrangement
    assert find_defects(arr.points, arr.segments) == []
    assert (np.diff(arr.cells_offsets) > 0).all()  # every cell is paper
    union = shapely.union_all([Polygon(geom.vertices_coords[list(f)]) for f in cp.faces_vertices])
    assert np.isclose(arr.cells_area.sum(), union.area, rtol=1e-9)
    # every CP edge lies on at least one segment
    assert set(arr.inc_edge.tolist()) == set(range(cp.n_edges))


@pytest.mark.parametrize("name", [r[0] for r in PUBLISHED if r[0].startswith(IMPRECISE)])
def test_imprecise_arrangements_are_planar_at_their_merge_radius(name: str) -> None:
    import shapely
    from shapely.geometry import Polygon

    from fold_env.cp.planarize import find_defects
    from fold_env.sim.check import check

    cp = load(FF / name)
    geom = flat_geometry(cp, cp.folded_edges)
    eps = check(cp).precision.merge_eps
    arr = build_layer_problem(cp, geom, eps=eps).arrangement
    assert find_defects(arr.points, arr.segments, eps=eps) == []
    union = shapely.union_all([Polygon(geom.vertices_coords[list(f)]) for f in cp.faces_vertices])
    assert np.isclose(arr.cells_area.sum(), union.area, rtol=1e-7)
    # gaps between the imprecise faces (cells no face covers) are slivers
    empty = np.diff(arr.cells_offsets) == 0
    assert arr.cells_area[empty].sum() < 1e-8 * union.area
    assert set(arr.inc_edge.tolist()) == set(range(cp.n_edges))


@pytest.mark.parametrize("fold", ["V", "M", "U"])
def test_non_convex_faces_brute_force(fold: str) -> None:
    cp = bent_flat_crease_cp(fold)
    expected = reference_count(cp)
    assert expected >= 1
    assert solve_layers(cp, count_limit=None).count == expected
    assert (
        build_layer_problem(cp, flat_geometry(cp, cp.folded_edges)).counts()["tortilla_tortilla"]
        > 0
    )


def grid_cp(
    nx: int, ny: int, lines: dict[tuple[str, int], str | None], labels: list[str]
) -> CreasePattern:
    """An nx-by-ny grid on the unit square. ``lines[(axis, k)]`` is None for a flat line, or
    "fold"; folded lines take their segments' labels from ``labels`` (cycled)."""
    segs, assign = [], []
    it = iter(labels * 100)
    for i in range(nx + 1):
        for j in range(ny):
            segs.append(((i / nx, j / ny), (i / nx, (j + 1) / ny)))
            edge = i in (0, nx)
            assign.append("B" if edge else (next(it) if lines[("x", i)] else "F"))
    for j in range(ny + 1):
        for i in range(nx):
            segs.append(((i / nx, j / ny), ((i + 1) / nx, j / ny)))
            edge = j in (0, ny)
            assign.append("B" if edge else (next(it) if lines[("y", j)] else "F"))
    return cp_from_segments(np.asarray(segs, float), assign)


def star_cp(folded: list[bool], labels: list[str]) -> CreasePattern:
    """Unit square with its midlines and diagonals: 8 triangles around the centre."""
    c = np.array([0.5, 0.5])
    ring = [(1, 0.5), (1, 1), (0.5, 1), (0, 1), (0, 0.5), (0, 0), (0.5, 0), (1, 0)]
    segs = [(ring[k], ring[(k + 1) % 8]) for k in range(8)]
    assign = ["B"] * 8
    for k, p in enumerate(ring):
        segs.append((tuple(c), p))
        assign.append(labels[k] if folded[k % 4] else "F")
    return cp_from_segments(np.asarray(segs, float), assign)


@st.composite
def small_foldings(draw: st.DrawFn) -> CreasePattern:
    kind = draw(st.sampled_from(["strip", "grid", "star"]))
    labels = draw(st.lists(st.sampled_from(["M", "V", "U"]), min_size=8, max_size=8))
    if kind == "star":
        folded = draw(st.lists(st.booleans(), min_size=4, max_size=4))
        return star_cp(folded, labels)
    if kind == "strip":
        nx, ny = draw(st.integers(2, 6)), 1
    else:
        nx, ny = draw(st.sampled_from([(2, 2), (2, 3), (3, 2), (3, 3)]))
    lines = {("x", i): draw(st.booleans()) for i in range(1, nx)}
    lines |= {("y", j): draw(st.booleans()) for j in range(1, ny)}
    return grid_cp(nx, ny, lines, labels)


@settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow],
)
@given(small_foldings())
def test_fast_count_equals_brute_force_on_random_foldings(cp: CreasePattern) -> None:
    lc = local_checks(cp)
    assume(lc.kawasaki_failures.size == 0 and lc.odd_degree.size == 0)
    assume(flat_geometry(cp, cp.folded_edges).closure_error < 1e-9)
    try:
        expected = reference_count(cp, max_pairs=14)
    except ValueError:
        assume(False)
    assert solve_layers(cp, count_limit=None).count == expected


# ----------------------------------------------------------------------------- single vertex
@pytest.mark.parametrize(
    ("angles", "labels", "blb", "foldable"),
    [
        ([90, 90, 90, 90], "MMMV", True, True),
        ([90, 90, 90, 90], "MMVV", True, False),  # Maekawa
        ([30, 60, 150, 120], "MVVV", True, True),  # the small sector has M|V bounds
        ([30, 60, 150, 120], "VVVM", False, False),  # both bounds of 30 deg are V
        ([60, 60, 60, 60, 60, 60], "MMVMMV", True, True),
        ([60, 60, 60, 60, 60, 60], "MMVMMM", True, False),  # Maekawa
        ([20, 20, 140, 40, 20, 120], "MVMMVM", True, True),
        ([20, 20, 140, 40, 20, 120], "MMMVVM", False, False),  # run of two 20s bounded by MMM
        ([20, 20, 140, 40, 20, 120], "MVMVMM", False, False),  # lone 20 bounded by M, M
        ([40, 40, 140, 140], "MVMM", True, True),  # run of 2 equal minima: |M-V| = 1
        ([40, 40, 140, 140], "VMMM", True, True),
        ([40, 40, 140, 140], "MMMV", False, False),  # the run is bounded by M, M, M
    ],
)
def test_single_vertex(angles: list[float], labels: str, blb: bool, foldable: bool) -> None:
    s = np.radians(angles)
    assert big_little_big_ok(s, labels) == blb
    assert single_vertex_flat_foldable(s, labels) == foldable


def vertex_cp(angles_deg: np.ndarray, labels: list[str]) -> CreasePattern:
    """Creases from the centre of a square to its outline at the given angles."""
    c = np.array([0.5, 0.5])
    segs = [((0, 0), (1, 0)), ((1, 0), (1, 1)), ((1, 1), (0, 1)), ((0, 1), (0, 0))]
    for a in np.radians(angles_deg):
        d = np.array([np.cos(a), np.sin(a)])
        t = min(
            0.5 / abs(d[0]) if abs(d[0]) > 1e-12 else np.inf,
            0.5 / abs(d[1]) if abs(d[1]) > 1e-12 else np.inf,
        )
        segs.append((tuple(c), tuple(c + t * d)))
    return cp_from_segments(np.asarray(segs, float), ["B"] * 4 + list(labels))


@st.composite
def flat_vertices(draw: st.DrawFn) -> tuple[np.ndarray, list[str]]:
    n = draw(st.sampled_from([2, 3]))  # degree 2n

    # odd and even sectors each sum to 180 degrees (Kawasaki), on a 5-degree lattice so
    # that equal sectors (runs) are common
    def parts() -> list[int]:
        cuts = sorted(
            draw(st.lists(st.integers(1, 35), min_size=n - 1, max_size=n - 1, unique=True))
        )
        b = [0, *cuts, 36]
        return [5 * (b[k + 1] - b[k]) for k in range(n)]

    odd, even = parts(), parts()
    sectors = [x for pair in zip(odd, even, strict=True) for x in pair]
    start = draw(st.integers(0, 89))
    angles = start + np.concatenate([[0], np.cumsum(sectors)[:-1]])
    labels = draw(st.lists(st.sampled_from(["M", "V"]), min_size=2 * n, max_size=2 * n))
    return angles.astype(float), labels


@settings(max_examples=120, deadline=None)
@given(flat_vertices())
def test_single_vertex_test_agrees_with_the_layer_solver(
    vertex: tuple[np.ndarray, list[str]],
) -> None:
    angles, labels = vertex
    cp = vertex_cp(angles, labels)
    lc = local_checks(cp)
    (v,) = np.flatnonzero(lc.interior & (lc.degree == len(labels)))
    assert lc.kawasaki_failures.size == 0
    local = bool(lc.single_vertex_ok[v])
    assert local == solve_layers(cp, count_limit=1).satisfiable
    if lc.maekawa_ok[v] and not local:
        # every vertex that passes Maekawa but cannot fold breaks big-little-big here
        # (degree <= 6); the crimp test is the exact one
        assert not lc.big_little_big_ok[v] or len(labels) == 6


# ----------------------------------------------------------------------------- CLI
def check_json(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict]:
    code = main(["check", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_cli_check_kabuto(capsys: pytest.CaptureFixture[str]) -> None:
    code, r = check_json(capsys, str(FF / "002_traditional_Kabuto.fold"), "--count-layer-orders")
    assert code == 0
    assert r["flat_foldable"] is True and r["reason"] == "ok" and r["violations"] == []
    assert (r["layer_orders"], r["layer_orders_limited"], r["components"]) == (9, False, [3, 3])
    assert {"parse", "local_checks", "layer_setup", "layer_solve"} <= set(r["timings_ms"])
    assert r["layer_problem"]["variables"] == 117
    code, r = check_json(capsys, str(FF / "002_traditional_Kabuto.fold"))
    assert code == 0 and r["layer_orders"] is None


def test_cli_check_bad_twist(capsys: pytest.CaptureFixture[str]) -> None:
    code, r = check_json(capsys, str(FF / "001_ku_Bad_Twist.fold"))
    assert code == 1
    assert r["flat_foldable"] is False and r["reason"] == "no_layer_order"
    (v,) = r["violations"]
    assert v["check"] == "layer_order" and v["faces"] and v["edges"]
    assert r["layer_orders"] == 0


def test_cli_check_maekawa(capsys: pytest.CaptureFixture[str]) -> None:
    code, r = check_json(capsys, str(FIXTURES / "oriedita/square.cp"))
    assert code == 1 and r["reason"] == "maekawa"
    assert r["violations"][0]["check"] == "maekawa" and isinstance(
        r["violations"][0]["vertex"], int
    )
    assert r["layer_orders"] is None


def test_cli_check_tachi(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "tachi.png"
    code, r = check_json(capsys, str(FF / "008_tachioripa_not_foldable.fold"), "--png", str(png))
    assert code == 1 and r["reason"] in ("big_little_big", "no_layer_order")
    assert r["violations"][0]["edges"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_check_limit_text_and_not_a_sheet(capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(
            [
                "check",
                str(FF / "009_ku_Unassigned_Triangle_Pleat.fold"),
                "--count-layer-orders",
                "--limit",
                "50",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "flat-foldable" in out and "50 (limited)" in out
    code, r = check_json(capsys, str(FIXTURES / "rabbit-ear-mit/two-line.fold"))
    assert code == 2 and r["reason"] == "not_a_sheet"
