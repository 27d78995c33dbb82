"""Compound folds (collapse, squash, petal) on precreased creases: canonical cases, the bird
base from the blank square, the whole crane from the blank square, and invalid cases.

The bird base is the ``models.md`` C1 construction in line mode: precrease both diagonals
and both midlines, collapse to the preliminary base, kite-fold the front flap's lower edges
to the centre and fold the top triangle down (precreases), petal fold the front; turn over;
the same at the back. Its crease pattern must equal ``bird_base.fold`` crease for crease
(M/V/F), every intermediate state passing ``verify_state``.
"""

from __future__ import annotations

import numpy as np
import pytest
from shapely import contains_xy
from shapely.geometry import Polygon
from test_linefold import REFERENCE, final_cp, same_crease_pattern
from test_reverse import bird_base_state, crane_steps, edge_between, face_at

from fold_env.cp import load
from fold_env.sim.layers import LayerSolver, build_layer_problem
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.linefold import geometry_of, layer_assignment
from fold_env.sim.program import LineStep as S
from fold_env.sim.program import folded_image, run_line_program
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state
from fold_env.tasks.catalog._bases import BIRD_BASE, PRECREASES, PRELIMINARY, SOUTH, SW, C, W

# The bird base of models.md C1, as the complex categories use it (one copy, in _bases).
FRONT_PREP = list(BIRD_BASE[5:8])  # kite folds and the top triangle of the front flap
FRONT_PETAL = BIRD_BASE[8]
assert FRONT_PETAL.op == "collapse" and BIRD_BASE[9].op == "turn_over"


def checked(program: list[S], start: FoldState | None = None):  # type: ignore[no-untyped-def]
    run = run_line_program(program, start=start)
    assert run.valid, (run.failed_step, run.results[run.failed_step].info)
    for state in run.states:
        report = verify_state(state)
        assert report.valid, report
    return run


def layer_count(state: FoldState) -> int:
    problem = build_layer_problem(state.cp, geometry_of(state), layer_assignment(state))
    return LayerSolver(problem).solve(count_limit=None).count


# ----------------------------------------------------------------------------- collapse
def test_collapse_to_the_preliminary_base() -> None:
    s = checked([*PRECREASES, PRELIMINARY]).final
    cp = s.cp
    assert cp.n_faces == 8
    assert s.z[edge_between(cp, (0, 1), C)] == "V" and s.z[edge_between(cp, C, (1, 0))] == "V"
    for end in [(0, 0.5), (1, 0.5), (0.5, 0), (0.5, 1)]:
        assert s.z[edge_between(cp, C, end)] == "M"
    assert s.z[edge_between(cp, (0, 0), C)] == "F" and s.z[edge_between(cp, C, (1, 1))] == "F"
    # The held quadrant stays; every corner lands on (0, 0), the centre stays.
    assert np.allclose(folded_image(s, (0.3, 0.1)), (0.3, 0.1))
    for corner in [(0, 0), (1, 0), (1, 1), (0, 1)]:
        assert np.allclose(folded_image(s, corner), (0, 0))
    assert np.allclose(folded_image(s, C), C)
    # Four layers, the held quadrant in front (towards the viewer), the opposite one behind.
    front, back = face_at(cp, (0.3, 0.1)), face_at(cp, (0.9, 0.7))
    assert s.order_of(front, back) == 1
    others = [face_at(cp, p) for p in [(0.9, 0.3), (0.7, 0.1), (0.1, 0.7), (0.3, 0.9)]]
    covering = [f for f in others if s.order_of(front, f) != 0]
    assert all(s.order_of(front, f) == 1 and s.order_of(f, back) == 1 for f in covering)
    assert layer_count(s) == 1  # the preliminary base is unique


def test_collapse_changes_only_the_listed_creases() -> None:
    run = checked([*PRECREASES, PRELIMINARY])
    before, after = run.states[-2], run.final
    mask = run.results[-1].mask
    assert np.array_equal(mask, before.alpha != after.alpha)
    assert (after.rho == before.rho).all()  # precreased already
    assert sorted(after.z[mask].tolist()) == ["M"] * 4 + ["V"] * 2


def test_collapse_with_free_senses_finds_a_valid_flat_state() -> None:
    # Label U: fold, the sense from the stacking. Nothing is held in place from before
    # (the flat sheet has no layers), so the first of the several flat states of this
    # geometry comes out: the preliminary base's positions, its own M/V senses or others.
    free = S(
        "collapse",
        creases=(((0, 1), (1, 0), "U"), ((0, 0.5), (1, 0.5), "U"), ((0.5, 0), (0.5, 1), "U")),
        hold=(0.3, 0.1),
    )
    s = checked([*PRECREASES, free]).final
    base = checked([*PRECREASES, PRELIMINARY]).final
    assert np.array_equal(s.faces_matrix, base.faces_matrix)
    folded = base.alpha != 0
    assert (np.abs(s.alpha[folded]) == 180).all() and (s.alpha[~folded] == 0).all()


# ----------------------------------------------------------------------------- petal
def test_petal_fold_of_the_preliminary_base() -> None:
    run = checked([*PRECREASES, PRELIMINARY, *FRONT_PREP, FRONT_PETAL])
    before, s = run.states[-2], run.final
    cp = s.cp
    for tip, a in [((0, 0), W), ((0, 1), W), ((0, 0), SOUTH), ((1, 0), SOUTH)]:
        assert s.z[edge_between(cp, tip, a)] == "M"  # kite creases
    assert s.z[edge_between(cp, W, SW)] == "V" and s.z[edge_between(cp, SW, SOUTH)] == "V"
    assert s.z[edge_between(cp, (0, 0.5), W)] == "F" and s.z[edge_between(cp, W, C)] == "M"
    # The petal tip swings up: corner (0,0)'s image is reflected across the hinge H.
    h_a, h_b = folded_image(before, W), folded_image(before, SOUTH)
    u = (h_b - h_a) / np.hypot(*(h_b - h_a))
    p = folded_image(before, (0.1, 0.1)) - h_a
    mirrored = h_a + 2 * (p @ u) * u - p
    assert np.allclose(folded_image(s, (0.1, 0.1)), mirrored)
    # The lifted flap turned over the hinge (it now shows its back, orientation −1); the
    # folded-in sides lie on that back, i.e. under the flap in the flap's own frame and
    # towards the viewer in the model frame: their raw edges meet on the petal's centre
    # line, as in every diagram (and the layer order is the only one).
    centre = np.array([np.mean(cp.vertices_coords[list(c)], axis=0) for c in cp.faces_vertices])
    petal_quad = Polygon([(0, 0), SOUTH, SW, W])
    sides = [
        Polygon(t)
        for t in [
            ((0, 0), (0.5, 0), SOUTH),
            ((0, 0), (0, 0.5), W),
            ((1, 0), (0.5, 0), SOUTH),
            ((0, 1), (0, 0.5), W),
        ]
    ]
    lifted = [f for f, p in enumerate(centre) if contains_xy(petal_quad, *p)]
    folded_in = [f for f, p in enumerate(centre) if any(contains_xy(t, *p) for t in sides)]
    assert len(lifted) == 2 and len(folded_in) == 4
    orders = [s.order_of(f, g) for f in lifted for g in folded_in]
    assert -1 in orders and 1 not in orders
    assert all(s.faces_orientation[f] == -1 for f in lifted)
    assert all(s.faces_orientation[g] == 1 for g in folded_in)
    assert layer_count(s) == 1


# ----------------------------------------------------------------------------- bird base
def test_bird_base_from_the_blank_square() -> None:
    run = checked(BIRD_BASE)
    s = run.final
    ref = load(REFERENCE / "bird_base.fold")
    assert s.cp.n_faces == ref.n_faces == 24
    assert same_crease_pattern(final_cp(s), ref)
    assert layer_count(s) == 1
    # The same folded state as the reference's own (its unique layer order), up to a
    # rigid motion of the whole model (and the viewer's side).
    r = bird_base_state()
    f_s, f_r = face_at(s.cp, (0.3, 0.05)), face_at(r.cp, (0.3, 0.05))
    g = r.faces_matrix[f_r] @ s.faces_matrix[f_s].T
    assert np.linalg.det(g) == pytest.approx(1.0)


def test_crane_from_the_blank_square() -> None:
    crane = load(REFERENCE / "crane.fold")
    # The crane steps of test_reverse.py start from the bird base seen from the front; the
    # bird base above was last seen from the back, so turn it over first.
    steps = [S("turn_over"), *crane_steps()]
    run = checked([*BIRD_BASE, *steps])
    assert run.final.cp.n_faces == crane.n_faces == 72
    folded = final_cp(run.final)
    assert same_crease_pattern(folded, crane)
    # Its M/V assignment has Flat-Folder's 5 layer orders; the one the simulator reached
    # is one of them (every state above passed verify_state).
    from fold_env.sim.layers import solve_layers

    assert solve_layers(folded, count_limit=None).count == 5


# ----------------------------------------------------------------------------- invalid
@pytest.fixture(scope="module")
def precreased() -> FoldState:
    return checked(PRECREASES).final


def collapse_result(state: FoldState, creases: tuple, hold=(0.3, 0.1)):  # type: ignore[no-untyped-def]
    r = Level0Sim().collapse_line(state, creases, hold=hold)
    assert not r.valid and r.next_state is state and not r.mask.any()
    return r


def test_collapse_on_a_crease_the_paper_does_not_have(precreased: FoldState) -> None:
    # The quarter line x = 1/4 is not on the paper at all; the blank square has no creases.
    r = collapse_result(precreased, (((0.25, 0), (0.25, 1), "V"),))
    assert r.reason is Reason.PRECONDITION and "no crease" in r.info["attribution"]["message"]
    blank = FoldState.initial(precreased.cp)  # same CP, nothing creased yet
    r = collapse_result(blank, (((0, 1), (1, 0), "V"),))
    assert r.reason is Reason.PRECONDITION and r.info["attribution"]["edges"]


def test_collapse_that_does_not_close(precreased: FoldState) -> None:
    # Folding only one half-midline: the sheet would have to tear at the centre.
    r = collapse_result(precreased, ((C, (0.5, 1), "M"),))
    assert r.reason is Reason.KAWASAKI and r.info["attribution"]["vertices"]


def test_collapse_with_no_layer_order(precreased: FoldState) -> None:
    # Both diagonals V and both midlines M: Kawasaki holds at the centre, Maekawa does not
    # (4 M, 4 V), so no stacking exists (the "wrong preliminary base" of models.md §1b).
    creases = (
        ((0, 0), (1, 1), "V"),
        ((0, 1), (1, 0), "V"),
        ((0, 0.5), (1, 0.5), "M"),
        ((0.5, 0), (0.5, 1), "M"),
    )
    r = collapse_result(precreased, creases)
    assert r.reason is Reason.NO_LAYER_ORDER and r.info["attribution"]["faces"]


@pytest.mark.parametrize("hold", [(0.3, 0.1), (0.1, 0.3), (0.9, 0.6), (0.6, 0.9), (0.2, 0.7)])
def test_collapse_holds_the_face_under_the_hold_point(precreased: FoldState, hold) -> None:
    # Whichever face holds, the collapse is the preliminary base up to a rigid motion, and
    # the face under the hold point (shapely's point in polygon) keeps its place.
    r = Level0Sim().collapse_line(precreased, PRELIMINARY.creases, hold=hold)
    assert r.valid
    cp = precreased.cp
    (face,) = [
        f
        for f, cyc in enumerate(cp.faces_vertices)
        if contains_xy(Polygon(cp.vertices_coords[list(cyc)]), *hold)
    ]
    np.testing.assert_array_equal(r.next_state.faces_matrix[face], np.eye(2))
    np.testing.assert_array_equal(r.next_state.faces_translation[face], np.zeros(2))
    moved = ~np.all(r.next_state.faces_matrix == np.eye(2), axis=(1, 2))
    assert moved.any()


def test_collapse_bad_arguments(precreased: FoldState) -> None:
    assert collapse_result(precreased, (((0, 1), (1, 0), "X"),)).reason is Reason.BAD_TOKEN
    assert collapse_result(precreased, "nonsense").reason is Reason.BAD_TOKEN
    # the hold point off the paper, on a crease (the midline), on a vertex, on the outline
    for hold in ((2, 2), (0.5, 0.3), (0.5, 0.5), (0.3, 0.0), (0.3, 1e-14)):
        r = collapse_result(precreased, (((0, 1), (1, 0), "V"),), hold=hold)
        assert r.reason is Reason.PRECONDITION and "hold" in r.info["attribution"]["message"]
    r = collapse_result(precreased, (((0, 1), (1, 0), "F"),))
    assert r.reason is Reason.NOTHING_MOVES
    run = run_line_program([*PRECREASES, S("collapse", hold=(0.3, 0.1))])
    assert not run.valid and run.results[-1].reason is Reason.PRECONDITION


@pytest.mark.parametrize("op", ["collapse", "squash", "petal", "rabbit_ear", "sink"])
def test_token_flap_scope_is_still_unsupported(op: str) -> None:
    # The token compound ops run with scope "all" (tests/sim/test_completion.py); "flap"
    # is not implemented and answers unsupported, leaving the state untouched.
    ref = load(REFERENCE / "bird_base.fold")
    s0 = FoldState.initial(ref)
    r = Level0Sim().step(ref, s0, f"{op} e8 left flap -")
    assert not r.valid and r.reason is Reason.UNSUPPORTED and r.next_state is s0


def numpy_edges_on_segment(state: FoldState, p, q) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The numpy version of ``compound.edges_on_segment`` (its reference)."""
    cp = state.cp
    tol = 1e-9 * cp.scale
    p_, q_ = np.asarray(p, float), np.asarray(q, float)
    v = q_ - p_
    length = float(np.hypot(*v))
    if length <= tol:
        return np.zeros(0, dtype=np.int64)
    u = v / length
    nrm = np.array([-u[1], u[0]])
    ends = cp.vertices_coords[cp.edges_vertices]  # (E, 2, 2)
    off = np.abs((ends - p_) @ nrm)
    along = (ends - p_) @ u
    on = (
        (off <= tol).all(axis=1) & (along >= -tol).all(axis=1) & (along <= length + tol).all(axis=1)
    )
    return np.flatnonzero(on & ~cp.edges_is_boundary)


def test_edges_on_segment_equals_numpy() -> None:
    """The kernel against its numpy version on the crane CP: every crease's own segment,
    segments between random vertex pairs (many run along creases), a degenerate one and
    random ones."""
    from fold_env.sim.compound import edges_on_segment

    cp = load(REFERENCE / "crane.fold")
    state = FoldState.initial(cp)
    xy = cp.vertices_coords
    rng = np.random.default_rng(4)
    segs = [(xy[u], xy[v]) for u, v in cp.edges_vertices]
    segs += [(xy[u], xy[v]) for u, v in rng.integers(0, len(xy), size=(300, 2))]
    segs += [((0.5, 0.5), (0.5, 0.5))]
    segs += [tuple(rng.uniform(0, 1, size=(2, 2))) for _ in range(50)]
    found = 0
    for p, q in segs:
        got, ref = edges_on_segment(state, p, q), numpy_edges_on_segment(state, p, q)
        assert np.array_equal(got, ref)
        found += len(ref)
    assert found > len(cp.edges_vertices)  # most segments lie on creases
