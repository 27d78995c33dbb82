"""Inside and outside reverse folds: the canonical case, the swan, the crane, bad cases.

Canonical case: the square folded in half along the diagonal x + y = 1 (a triangle: a
flap folded in half, spine = the diagonal), then the corner (1, 0) reverse-folded. In the
folded frame the spine point is P = (0.85, 0.15). The swan and the crane are the
``models.md`` programs (S7, C1) in paper points; their final crease patterns must equal
the reference CPs crease for crease, M/V labels included.
"""

from __future__ import annotations

import numpy as np
import pytest
from shapely import contains_xy
from shapely.geometry import Polygon
from test_linefold import REFERENCE, final_cp, same_crease_pattern

from fold_env.cp import CreasePattern, canonicalize, load
from fold_env.sim.flat import flat_geometry
from fold_env.sim.layers import LayerSolver, build_layer_problem
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep as S
from fold_env.sim.program import folded_image, run_line_program
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state

R2 = float(np.sqrt(2))
T16 = float(np.tan(np.pi / 16))  # narrowing: 11.25° to the axis
T3 = float(np.tan(3 * np.pi / 16))  # the narrowing crease's image in the sheet, 33.75°

TRIANGLE = S("valley", ((1, 0), (0, 1)), moving=(1, 1))
# Inside: L is the vertical x = 0.85 of the folded frame; the tip swings into the triangle.
INSIDE_LINE = ((0.85, 0.0), (0.85, 0.15))
# Outside: L through P and (0.55, 0); the tip swings out across the spine.
OUTSIDE_LINE = ((0.55, 0.0), (0.85, 0.15))
TIP = (0.95, 0.02)  # paper point of the lower layer's tip


def face_at(cp: CreasePattern, point: tuple[float, float]) -> int:
    hits = [
        f
        for f, cyc in enumerate(cp.faces_vertices)
        if contains_xy(Polygon(cp.vertices_coords[list(cyc)]), *point)
    ]
    assert len(hits) == 1, (point, hits)
    return hits[0]


def edge_between(cp: CreasePattern, p: tuple[float, float], q: tuple[float, float]) -> int:
    for e, (u, v) in enumerate(cp.edges_vertices.tolist()):
        a, b = cp.vertices_coords[u], cp.vertices_coords[v]
        if (np.allclose(a, p) and np.allclose(b, q)) or (np.allclose(a, q) and np.allclose(b, p)):
            return e
    raise AssertionError(f"no edge {p}–{q}")


def reverse_of_corner(op: str, line: tuple) -> FoldState:
    run = run_line_program([TRIANGLE, S(op, line, moving=TIP, scope="flap", flap=TIP)])
    assert run.valid, run.results[-1].info
    for state in run.states:
        assert verify_state(state).valid
    return run.final


@pytest.mark.parametrize("op", ["inside_reverse", "outside_reverse"])
def test_canonical_reverse_fold_creases(op: str) -> None:
    line = INSIDE_LINE if op == "inside_reverse" else OUTSIDE_LINE
    s = reverse_of_corner(op, line)
    cp = s.cp
    p = (0.85, 0.15)  # the spine point, on the paper diagonal
    # The spine beyond L flips (it was a valley); the rest of the spine stays.
    assert s.z[edge_between(cp, (1, 0), p)] == "M"
    assert s.z[edge_between(cp, p, (0, 1))] == "V"
    # The two mirror copies of L, one per half (the upper half is the mirror image of the
    # lower one in the diagonal): the same label in paper terms (both V inside, both M
    # outside) since the halves face opposite ways — one valley, one mountain as seen.
    lower_end = line[0]  # on the paper edge y = 0 (the lower half lies at the identity)
    upper_end = (1 - lower_end[1], 1 - lower_end[0])
    hinges = [edge_between(cp, lower_end, p), edge_between(cp, upper_end, p)]
    label = "V" if op == "inside_reverse" else "M"
    assert [s.z[e] for e in hinges] == [label, label]
    fa, fb = face_at(cp, (0.3, 0.1)), face_at(cp, (0.6, 0.6))  # their fixed faces
    assert (s.faces_orientation[fa], s.faces_orientation[fb]) == (1, -1)
    seen = [np.sign(s.alpha[hinges[0]]), -np.sign(s.alpha[hinges[1]])]
    assert seen == ([1, -1] if op == "inside_reverse" else [-1, 1])
    # Maekawa at the spine point: three of one kind and one of the other.
    vertex = int(np.flatnonzero(np.hypot(*(cp.vertices_coords - p).T) < 1e-12)[0])
    around = [e for e in range(cp.n_edges) if vertex in cp.edges_vertices[e]]
    assert sorted(s.z[around].tolist()) == (
        ["M", "V", "V", "V"] if label == "V" else ["M"] * 3 + ["V"]
    )


def test_canonical_inside_reverse_puts_the_tip_between_the_layers() -> None:
    s = reverse_of_corner("inside_reverse", INSIDE_LINE)
    cp = s.cp
    fa, fb = face_at(cp, (0.3, 0.1)), face_at(cp, (0.6, 0.6))  # fixed: lower, upper half
    ma, mb = face_at(cp, TIP), face_at(cp, (0.98, 0.1))  # the tip: lower, upper half
    assert s.order_of(fb, fa) == 1  # the triangle: the folded half lies on top
    assert s.order_of(ma, fa) == 1 and s.order_of(mb, ma) == 1 and s.order_of(fb, mb) == 1
    # Same positions as a valley fold of both layers: the corner is reflected across L.
    assert np.allclose(folded_image(s, (1, 0)), (0.7, 0.0))


def test_canonical_outside_reverse_wraps_the_tip_around() -> None:
    s = reverse_of_corner("outside_reverse", OUTSIDE_LINE)
    cp = s.cp
    fa, fb = face_at(cp, (0.3, 0.1)), face_at(cp, (0.6, 0.6))
    ma, mb = face_at(cp, (0.97, 0.01)), face_at(cp, (0.99, 0.03))
    assert s.faces_orientation[ma] == -1 and s.faces_orientation[mb] == 1
    assert s.order_of(ma, fa) == -1 and s.order_of(ma, fb) == -1  # lower tip below all
    assert s.order_of(mb, fb) == 1 and s.order_of(mb, fa) == 1  # upper tip above all


@pytest.mark.parametrize(
    ("op", "line"), [("inside_reverse", OUTSIDE_LINE), ("outside_reverse", INSIDE_LINE)]
)
def test_the_other_reverse_fold_has_no_layer_order(op: str, line: tuple) -> None:
    # A tip swung into the triangle cannot wrap around it (its spine crease would cut
    # through the fixed layers), and one swung out cannot go between them.
    run = run_line_program([TRIANGLE, S(op, line, moving=TIP, scope="flap", flap=TIP)])
    assert not run.valid and run.results[-1].reason is Reason.NO_LAYER_ORDER
    assert run.results[-1].info["attribution"]["faces"]
    assert run.results[-1].next_state is run.states[-1]


def test_unchecked_reverse_fold_returns_the_rule_stacking() -> None:
    # Without the layer check (verify=False) the impossible fold comes back unchecked, and
    # the from-scratch guard rejects it; a possible one is the same state either way.
    fast = Level0Sim(verify=False)
    bad = S("outside_reverse", INSIDE_LINE, moving=TIP, scope="flap", flap=TIP)
    run = run_line_program([TRIANGLE, bad], sim=fast)
    assert run.valid and not verify_state(run.final).valid
    good = S("inside_reverse", INSIDE_LINE, moving=TIP, scope="flap", flap=TIP)
    assert run_line_program([TRIANGLE, good], sim=fast).final == reverse_of_corner(
        "inside_reverse", INSIDE_LINE
    )


def test_scope_all_moves_both_layers_of_the_corner_too() -> None:
    flap = reverse_of_corner("inside_reverse", INSIDE_LINE)
    run = run_line_program(
        [TRIANGLE, S("inside_reverse", INSIDE_LINE, moving=TIP)]  # scope "all"
    )
    assert run.valid and run.final == flap


# ----------------------------------------------------------------------------- invalid
def test_reverse_fold_on_the_unfolded_sheet_is_a_precondition_failure() -> None:
    step = S("inside_reverse", ((0.5, 0), (0.5, 1)), moving=(1, 0.5), scope="flap", flap=(0.9, 0.5))
    run = run_line_program([step])
    r = run.results[0]
    assert not run.valid and r.reason is Reason.PRECONDITION
    assert r.next_state is run.states[0] and not r.mask.any()
    assert "not folded in half" in r.info["attribution"]["message"]
    # Token form on a fixed CP: the same (the seed: the diagonal, a crease of the CP).
    ref = canonicalize(load(REFERENCE / "swan.fold"))[0]
    s0 = FoldState.initial(ref)
    e, side = seed_edge(ref, (7 / 16, 7 / 16), (1, 1), (1, 0.5))
    for op in ("inside_reverse", "outside_reverse"):
        r = Level0Sim().step(ref, s0, f"{op} e{e} {side} flap -")
        assert not r.valid and r.reason is Reason.PRECONDITION and r.next_state is s0
        assert not r.mask.any() and r.info["attribution"]["faces"]


@pytest.mark.parametrize(
    ("line", "moving", "scope"),
    [
        (((0.3, 0), (0, 0.3)), (0.05, 0.04), "flap"),  # cuts the free corner: raw edges
        (((0.3, 0), (0, 0.3)), (0.05, 0.04), "all"),
        (((0.9, 0), (0, 0.9)), TIP, "flap"),  # parallel to the spine: does not cross it
    ],
)
def test_reverse_fold_whose_line_misses_the_spine(line: tuple, moving: tuple, scope: str) -> None:
    run = run_line_program([TRIANGLE, S("inside_reverse", line, moving=moving, scope=scope)])
    r = run.results[-1]
    assert not run.valid and r.reason is Reason.PRECONDITION
    assert r.info["attribution"]["faces"] and "spine" in r.info["attribution"]["message"]
    assert r.next_state is run.states[-1]


# ----------------------------------------------------------------------------- swan
SWAN = [
    S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
    S("valley", ((0, 0), (R2 - 1, 1)), moving=(0, 1)),  # kite
    S("valley", ((0, 0), (1, R2 - 1)), moving=(1, 0)),
    S("turn_over"),
    S("valley", ((0, 0), (1, T16)), moving=(1, 0.3)),  # narrow again, all layers
    S("valley", ((0, 0), (T16, 1)), moving=(0.3, 1)),
    S("mountain", ((0, 0), (1, 1)), moving=(1, 0.01)),  # in half along the axis
    S(
        "inside_reverse",  # neck: L at 45° to the spine through paper (7/16, 7/16)
        ((7 / 16, 7 / 16), (7 / 16, 7 / 16 * T3)),
        moving=(0.05, 0.04),
        scope="flap",
        flap=(0.05, 0.04),
    ),
    S(
        "inside_reverse",  # head: the same through the neck-spine point (1/16, 1/16)
        ((1 / 16, 1 / 16), (1 / 16, 1 / 16 * T3)),
        moving=(0.01, 0.008),
        scope="flap",
        flap=(0.01, 0.008),
    ),
]


def test_swan_reproduces_the_reference() -> None:
    run = run_line_program(SWAN)
    assert run.valid, (run.failed_step, run.results[run.failed_step].info)
    for state in run.states:
        report = verify_state(state)
        assert report.valid, report
    s = run.final
    assert s.cp.n_faces == 24
    assert same_crease_pattern(final_cp(s), load(REFERENCE / "swan.fold"))
    # The reverse folds' signature: the spine (diagonal) beyond each fold point flipped.
    diag = [
        ((0, 0), (1 / 16, 1 / 16), "V"),
        ((1 / 16, 1 / 16), (7 / 16, 7 / 16), "M"),
        ((7 / 16, 7 / 16), (1, 1), "V"),
    ]
    for p, q, z in diag:
        assert s.z[edge_between(s.cp, p, q)] == z


def seed_edge(
    cp: CreasePattern, p: tuple[float, float], q: tuple[float, float], point: tuple[float, float]
) -> tuple[int, str]:
    """The longest CP edge on segment p–q and the side of u -> v holding the paper point."""
    p_, q_ = np.asarray(p, float), np.asarray(q, float)
    v = q_ - p_
    n = np.array([-v[1], v[0]]) / np.hypot(*v)
    best, length = -1, 0.0
    for e, (a, b) in enumerate(cp.vertices_coords[cp.edges_vertices]):
        t = [(x - p_) @ v / (v @ v) for x in (a, b)]
        on = abs(n @ (a - p_)) < 1e-9 and abs(n @ (b - p_)) < 1e-9
        if on and min(t) > -1e-9 and max(t) < 1 + 1e-9 and np.hypot(*(b - a)) > length:
            best, length = e, float(np.hypot(*(b - a)))
    assert best >= 0
    a, b = cp.vertices_coords[cp.edges_vertices[best]]
    d, w = b - a, np.asarray(point) - a
    return best, "left" if d[0] * w[1] - d[1] * w[0] > 0 else "right"


def test_swan_in_token_form_on_its_own_crease_pattern() -> None:
    ref = canonicalize(load(REFERENCE / "swan.fold"))[0]
    sim = Level0Sim()
    s = FoldState.initial(ref)
    neck_spine = [
        edge_between(ref, (0, 0), (1 / 16, 1 / 16)),
        edge_between(ref, (1 / 16, 1 / 16), (7 / 16, 7 / 16)),
    ]
    for k, step in enumerate(SWAN):
        if step.op == "turn_over":
            token = "turn_over - - - -"
        else:
            assert step.through is not None and step.moving is not None
            e, side = seed_edge(ref, *step.through, step.moving)
            token = f"{step.op} e{e} {side} {step.scope} {'-' if 'reverse' in step.op else 180}"
        r = sim.step(ref, s, token)
        assert r.valid, (token, r.info)
        assert verify_state(r.next_state).valid
        if k == 7:  # the neck: its eight creases and the two spine pieces beyond L
            assert set(np.flatnonzero(r.mask)) >= set(neck_spine) and r.mask.sum() == 10
            assert (r.next_state.z[neck_spine] == "M").all()
        s = r.next_state
    inner = ~ref.edges_is_boundary
    assert (s.z[inner] == ref.edges_assignment[inner]).all()
    # Line mode gives the same crease angles.
    line = run_line_program(SWAN).final
    assert same_crease_pattern(final_cp(s), final_cp(line))


# ----------------------------------------------------------------------------- crane
def bird_base_state() -> FoldState:
    """The reference bird base folded flat, with its unique layer order."""
    cp = load(REFERENCE / "bird_base.fold")
    assign = cp.edges_assignment
    geometry = flat_geometry(cp, np.isin(assign, ["M", "V"]))
    problem = build_layer_problem(cp, geometry, assign)
    result = LayerSolver(problem).solve(count_limit=None)
    assert result.count == 1 and result.orders is not None
    return FoldState(
        cp=cp,
        alpha=np.where(assign == "V", 180.0, np.where(assign == "M", -180.0, 0.0)),
        rho=np.isin(assign, ["M", "V", "F"]).astype(float),
        faces_matrix=geometry.faces_matrix,
        faces_translation=geometry.faces_translation,
        pairs=np.asarray(problem.pairs, dtype=np.int64).reshape(-1, 2),
        above=result.orders.astype(np.int8),
    )


def crane_steps() -> list[S]:
    """The crane from the bird base (models.md C1 steps 1-9), bird base seen from the front."""
    crane = load(REFERENCE / "crane.fold")
    q = float(np.sqrt(2 + R2) / 4)
    # The head's spine point (≈ (0.8853, 0.1147)) as the reference stores it.
    k = int(np.argmin(np.hypot(*(crane.vertices_coords - (0.885299025, 0.114700975)).T)))
    hx, hy = crane.vertices_coords[k]
    return [
        # Narrow both legs, front layers then back ones (from each leg tip at 11.25°).
        S("valley", ((1, 0), (0.9, 0.1 * T16)), moving=(0.7, 0.1), scope="flap", flap=(0.7, 0.1)),
        S("valley", ((0, 1), (0.1 * T16, 0.9)), moving=(0.1, 0.7), scope="flap", flap=(0.1, 0.7)),
        S(
            "mountain",
            ((0, 1), (0.1, 1 - 0.1 * T16)),
            moving=(0.3, 0.9),
            scope="flap",
            flap=(0.3, 0.9),
        ),
        S(
            "mountain",
            ((1, 0), (1 - 0.1 * T16, 0.1)),
            moving=(0.9, 0.3),
            scope="flap",
            flap=(0.9, 0.3),
        ),
        # Neck and tail: inside reverse folds through the hinge centre.
        S(
            "inside_reverse",
            ((0.5, 0), (1 - q, T16 * q)),
            moving=(0.97, 0.015),
            scope="flap",
            flap=(0.97, 0.015),
        ),
        S(
            "inside_reverse",
            ((0.5, 1), (q, 1 - T16 * q)),
            moving=(0.015, 0.97),
            scope="flap",
            flap=(0.015, 0.97),
        ),
        # Head: an inside reverse fold of the neck's tip.
        S(
            "inside_reverse",
            ((hx, hy), (hx, hy - 0.02)),
            moving=(0.99, 0.005),
            scope="flap",
            flap=(0.99, 0.005),
        ),
    ]


def test_crane_from_the_bird_base() -> None:
    crane = load(REFERENCE / "crane.fold")
    program = crane_steps()
    run = run_line_program(program, start=bird_base_state())
    assert run.valid, (run.failed_step, run.results[run.failed_step].info)
    for state in run.states:
        report = verify_state(state)
        assert report.valid, report
    assert run.final.cp.n_faces == crane.n_faces == 72
    assert same_crease_pattern(final_cp(run.final), crane)
