"""Simple folds in line mode and on a fixed CP: canonical cases and two whole models."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fold_env.cp import CreasePattern, canonicalize, load
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep, folded_image, run_line_program, unit_square
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState

REFERENCE = Path(__file__).parent.parent / "reference_models"
R2 = float(np.sqrt(2))


def final_cp(state: FoldState) -> CreasePattern:
    """The state's crease pattern labelled with its current creases (M/V; flat stays as is)."""
    return state.cp.replace(edges_assignment=state.z.tolist(), edges_foldAngle=state.alpha)


def same_crease_pattern(a: CreasePattern, b: CreasePattern) -> bool:
    ca, cb = canonicalize(a)[0], canonicalize(b)[0]
    return (
        ca.n_vertices == cb.n_vertices
        and ca.n_edges == cb.n_edges
        and np.allclose(ca.vertices_coords, cb.vertices_coords, atol=1e-9)
        and np.array_equal(ca.edges_vertices, cb.edges_vertices)
        and np.array_equal(ca.edges_assignment, cb.edges_assignment)
    )


def test_valley_diagonal_from_the_blank_square() -> None:
    run = run_line_program([LineStep("valley", ((1, 0), (0, 1)), moving=(1, 1))])
    assert run.valid
    s = run.final
    assert s.cp.n_faces == 2 and s.z.tolist().count("V") == 1
    moved = int(np.flatnonzero(s.faces_orientation < 0)[0])
    fixed = 1 - moved
    assert s.order_of(moved, fixed) == 1  # a valley lands on top, towards the viewer
    assert np.allclose(folded_image(s, (1, 1)), (0, 0))
    # FOLD faceOrders: the moved face lies on the side the fixed face's normal points to.
    assert [moved, fixed, 1] in s.face_orders() or [
        fixed,
        moved,
        -1 * int(s.faces_orientation[moved]),
    ] in s.face_orders()


def test_mountain_goes_behind() -> None:
    run = run_line_program([LineStep("mountain", ((1, 0), (0, 1)), moving=(1, 1))])
    s = run.final
    moved = int(np.flatnonzero(s.faces_orientation < 0)[0])
    assert s.z.tolist().count("M") == 1 and s.order_of(moved, 1 - moved) == -1


def test_turned_over_valley_is_a_mountain_of_the_front() -> None:
    run = run_line_program(
        [LineStep("turn_over"), LineStep("valley", ((1, 0), (0, 1)), moving=(1, 1))]
    )
    assert run.valid and run.final.z.tolist().count("M") == 1


def test_precrease_marks_rho_and_leaves_the_paper_flat() -> None:
    run = run_line_program([LineStep("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5))])
    s = run.final
    assert run.valid and (s.alpha == 0).all()
    crease = np.flatnonzero(~s.cp.edges_is_boundary)
    assert len(crease) == 1 and s.rho[crease[0]] == 1.0 and s.z[crease[0]] == "F"
    assert np.allclose(s.faces_matrix, np.eye(2))


def test_two_diagonal_folds_give_a_maekawa_vertex() -> None:
    run = run_line_program(
        [
            LineStep("valley", ((1, 0), (0, 1)), moving=(1, 1)),
            LineStep("valley", ((0, 0), (0.5, 0.5)), moving=(1, 0)),
        ]
    )
    assert run.valid
    z = run.final.z
    assert sorted(z[~run.final.cp.edges_is_boundary].tolist()) == ["M", "V", "V", "V"]


def test_cp_grounded_replay_of_the_dog_face() -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    sim = Level0Sim()
    s = FoldState.initial(ref)
    # Edge on the main diagonal, oriented so that its left side holds corner (0, 0).
    diag = [
        e
        for e in range(ref.n_edges)
        if np.allclose(ref.vertices_coords[ref.edges_vertices[e]].sum(axis=1), 1.0)
        and not ref.edges_is_boundary[e]
    ]
    e = diag[0]
    u, v = ref.vertices_coords[ref.edges_vertices[e]]
    d, w = v - u, -u
    left_has_origin = d[0] * w[1] - d[1] * w[0] > 0
    side = "left" if left_has_origin else "right"
    r = sim.step(
        ref, s, {"op": "valley", "edge": int(e), "side": side, "scope": "all", "angle": 180}
    )
    assert r.valid, r.info
    folded = r.next_state
    # All three diagonal pieces fold, as valleys, in one step.
    assert set(np.flatnonzero(r.mask).tolist()) == set(diag)
    assert (folded.z[diag] == "V").all()


def test_invalid_actions_leave_the_state_untouched() -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    sim = Level0Sim()
    s = FoldState.initial(ref)
    boundary = int(np.flatnonzero(ref.edges_is_boundary)[0])
    r = sim.step(
        ref, s, {"op": "valley", "edge": boundary, "side": "left", "scope": "all", "angle": 180}
    )
    assert not r.valid and r.reason is Reason.EDGE_NOT_CREASE and r.next_state is s
    r = sim.step(ref, s, "valley e999 left all 180")
    assert not r.valid and r.reason is Reason.BAD_TOKEN and not r.mask.any()
    # An ear crease: its line crosses the unfolded sheet where the CP has no crease.
    ear = next(
        e
        for e in range(ref.n_edges)
        if ref.edges_assignment[e] == "M"
        and not np.allclose(ref.vertices_coords[ref.edges_vertices[e]].sum(axis=1), 1.0)
    )
    r = sim.step(
        ref, s, {"op": "valley", "edge": int(ear), "side": "left", "scope": "all", "angle": 180}
    )
    assert not r.valid and r.reason is Reason.LINE_CUTS_FACE and r.info["attribution"]["faces"]
    assert r.next_state is s


def test_state_fold_frame_round_trip() -> None:
    run = run_line_program(
        [
            LineStep("valley", ((1, 0), (0, 1)), moving=(1, 1)),
            LineStep("rotate", angle=90),
            LineStep("valley", ((0, 0), (0.5, 0.5)), moving=(1, 0)),
        ]
    )
    s = run.final
    frame = json.loads(json.dumps(s.to_fold_frame()))
    again = FoldState.from_fold_frame(s.cp, frame)
    assert again == s
    assert hash(again) == hash(s)


@pytest.mark.parametrize("point", [(2.0, 2.0), (-1.0, 0.5)])
def test_program_with_a_point_off_the_paper_fails_cleanly(point: tuple[float, float]) -> None:
    run = run_line_program([LineStep("valley", ((1, 0), point), moving=(1, 1))])
    assert not run.valid and run.results[0].reason is Reason.PRECONDITION
    assert len(run.states) == 1


def test_unit_square_is_one_sheet() -> None:
    sq = unit_square()
    assert (sq.n_vertices, sq.n_edges, sq.n_faces) == (4, 4, 1) and sq.n_sheets == 1


def _diagonal_edge(cp: CreasePattern) -> tuple[int, str]:
    """A main-diagonal piece of the dog CP and the side that holds corner (0, 0)."""
    for e in range(cp.n_edges):
        seg = cp.vertices_coords[cp.edges_vertices[e]]
        if np.allclose(seg.sum(axis=1), 1.0) and not cp.edges_is_boundary[e]:
            d, w = seg[1] - seg[0], -seg[0]
            return e, "left" if d[0] * w[1] - d[1] * w[0] > 0 else "right"
    raise AssertionError("no diagonal")


def test_unfold_returns_the_fold_and_refuses_a_flat_edge() -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    sim = Level0Sim()
    s0 = FoldState.initial(ref)
    e, side = _diagonal_edge(ref)
    r = sim.step(ref, s0, f"unfold e{e} {side} all -")
    assert not r.valid and r.reason is Reason.PRECONDITION
    folded = sim.step(ref, s0, f"valley e{e} {side} all 180").next_state
    back = sim.step(ref, folded, f"unfold e{e} {side} all -")
    assert back.valid, back.info
    assert (back.next_state.alpha == 0).all()
    assert np.allclose(back.next_state.faces_matrix, s0.faces_matrix)
    assert back.next_state.t == 2 and (back.next_state.rho[back.mask] == 0).sum() == 0


def test_precrease_then_fold_on_a_fixed_cp() -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    sim = Level0Sim()
    e, side = _diagonal_edge(ref)
    r = sim.step(ref, FoldState.initial(ref), f"precrease e{e} {side} all 180")
    assert r.valid and (r.next_state.alpha == 0).all()
    assert set(np.flatnonzero(r.next_state.rho == 1).tolist()) == set(
        np.flatnonzero(r.mask).tolist()
    )
    assert (r.next_state.z[r.mask] == "F").all()


def test_turn_over_and_rotate_change_only_the_view() -> None:
    ref = canonicalize(load(REFERENCE / "dog.fold"))[0]
    sim = Level0Sim()
    s = FoldState.initial(ref)
    t = sim.step(ref, s, "turn_over - - - -").next_state
    assert t.flipped and np.array_equal(t.faces_matrix, s.faces_matrix)
    r = sim.step(ref, t, "rotate - - - 90").next_state
    assert r.psi == 6  # seen from the back, a quarter turn counter-clockwise is -2 eighths
    assert np.allclose(r.vertices_view, s.vertices_folded @ r.view.T)
    stop = sim.step(ref, r, "stop - - - -")
    assert stop.valid and stop.done and stop.next_state.t == 3


def test_a_flap_point_on_a_crease_is_refused_with_a_clear_message() -> None:
    run = run_line_program(
        [
            LineStep("valley", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
            LineStep(
                "valley", ((0, 0.5), (0.5, 0.5)), moving=(0.75, 0.9), scope="flap", flap=(0.5, 0.9)
            ),
        ]
    )
    r = run.results[-1]
    assert not r.valid and r.reason is Reason.PRECONDITION
    assert "lies on a crease" in r.info["attribution"]["message"]
