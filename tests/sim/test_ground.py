"""Grounding line-mode programs into token actions on the final canonical CP."""

from __future__ import annotations

import pytest
from test_linefold import REFERENCE, same_crease_pattern
from test_models import PROGRAMS

from fold_env.cp import load
from fold_env.sim.actions import FoldAction
from fold_env.sim.ground import GroundingError, ground_program
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep, run_line_program
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_grounded_program_replays_on_the_final_canonical_cp(name: str) -> None:
    run = run_line_program(PROGRAMS[name])
    g = ground_program(run)
    # The grounded CP is the reference model's CP, labels included.
    assert same_crease_pattern(g.cp, load(REFERENCE / f"{name}.fold"))
    assert len(g.actions) == len(PROGRAMS[name])
    # Replaying the tokens from the flat sheet gives the same states, each verified.
    sim = Level0Sim()
    state = FoldState.initial(g.cp)
    for action, expected in zip(g.actions, g.states[1:], strict=True):
        text = action.to_text()
        assert FoldAction.from_text(text) == action
        result = sim.step(g.cp, state, text)
        assert result.valid, (text, result.info)
        state = result.next_state
        assert state == expected
        assert verify_state(state).valid


def test_grounding_is_deterministic() -> None:
    a = ground_program(run_line_program(PROGRAMS["kabuto"]))
    b = ground_program(run_line_program(PROGRAMS["kabuto"]))
    assert a.actions == b.actions


def test_an_invalid_run_is_refused() -> None:
    run = run_line_program([LineStep("valley", ((1, 0), (2, 2)), moving=(1, 1))])
    with pytest.raises(GroundingError):
        ground_program(run)


def _first_match_unpruned(sim: Level0Sim, cp, state: FoldState, target: FoldState):
    """The documented trial order with no candidate ruled out (the reference the pruned
    search must agree with): changed edge, op, side, scope; then compound ops (the
    traditional move first)."""
    import numpy as np

    from fold_env.sim.completion import COMPOUND_OPS

    changed = np.flatnonzero(target.alpha != state.alpha)
    if len(changed):
        edges, ops = changed, ("valley", "mountain", "unfold", "inside_reverse", "outside_reverse")
    else:
        edges, ops = np.flatnonzero(target.rho != state.rho), ("precrease",)
    for e in edges.tolist():
        for op in ops:
            for side in ("left", "right"):
                for scope in ("all", "flap"):
                    angle = 180.0 if op in ("valley", "mountain", "precrease") else None
                    a = FoldAction.make(op, e, side, scope, angle, n_edges=cp.n_edges)
                    r = sim.step(cp, state, a)
                    if r.valid and r.next_state.evolve(t=0) == target.evolve(t=0):
                        return a
    # The traditional move the change is comes first, then collapse, then the others.
    from fold_env.sim.actions import Op
    from fold_env.sim.traditional import traditional_op

    first = traditional_op(state, target.alpha)
    compound = [first, *(op for op in (Op.COLLAPSE, *COMPOUND_OPS) if op is not first)]
    for op in dict.fromkeys(compound) if len(changed) else ():
        for e in changed.tolist():
            for side in ("left", "right"):
                a = FoldAction.make(op.value, e, side, "all", None, n_edges=cp.n_edges)
                r = sim.step(cp, state, a)
                if r.valid and r.next_state.evolve(t=0) == target.evolve(t=0):
                    return a
    return None


@pytest.mark.parametrize("name", ["kabuto", "airplane", "bird_base"])
def test_pruned_grounding_finds_the_first_match_of_the_full_order(name: str) -> None:
    # Candidate pruning only skips trials that cannot reproduce the step: each step's
    # action is the first match of the unpruned trial order (the bird base has reverse
    # candidates and three compound steps).
    from test_compound import BIRD_BASE

    g = ground_program(run_line_program(BIRD_BASE if name == "bird_base" else PROGRAMS[name]))
    sim = Level0Sim()
    for k, action in enumerate(g.actions):
        if action.op.value in ("turn_over", "rotate"):
            continue
        assert _first_match_unpruned(sim, g.cp, g.states[k], g.states[k + 1]) == action, k
