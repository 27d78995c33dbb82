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
