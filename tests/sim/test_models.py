"""Whole models folded with simple folds reproduce the reference CPs crease for crease.

The programs are the step-by-step diagrams of ``models.md`` (simple tier) written in
paper points; every intermediate state is re-verified from scratch.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_linefold import REFERENCE, final_cp, same_crease_pattern

from fold_env.cp import load
from fold_env.sim.program import LineStep as S
from fold_env.sim.program import run_line_program
from fold_env.sim.verify import verify_state

R2 = float(np.sqrt(2))

PROGRAMS = {
    "dog": [
        S("valley", ((0, 1), (1, 0)), moving=(0, 0)),
        S("valley", ((0.75, 0.25), (1, 0.5 - R2 / 4)), moving=(1, 0)),
        S("valley", ((0.25, 0.75), (0.5 - R2 / 4, 1)), moving=(0, 1)),
        S("mountain", ((1, 0.75), (0.75, 1)), moving=(1, 1)),
    ],
    "cicada": [
        S("valley", ((1, 0), (0, 1)), moving=(1, 1)),
        S("valley", ((1, 0.5), (0.5, 0.5)), moving=(1, 0)),
        S("valley", ((0, 0.5), (0.5, 0.5)), moving=(0, 1)),
        S(
            "valley",
            ((1, 0.5), (1 - R2 / 4, R2 / 4)),
            moving=(1, 0),
            scope="flap",
            flap=(0.99, 0.01),
        ),
        S(
            "valley",
            ((0, 0.5), (R2 / 4, 1 - R2 / 4)),
            moving=(0, 1),
            scope="flap",
            flap=(0.01, 0.99),
        ),
        S("valley", ((1, 5 / 8), (5 / 8, 1)), moving=(1, 1), scope="flap", flap=(0.99, 0.99)),
        S("valley", ((1 / 4, 0), (0, 1 / 4)), moving=(0, 0), scope="flap", flap=(0.01, 0.01)),
    ],
    "kabuto": [
        S("valley", ((1, 0), (0, 1)), moving=(1, 1)),
        S("valley", ((0.5, 0.5), (0.5, 0)), moving=(1, 0)),
        S("valley", ((0.5, 0.5), (0, 0.5)), moving=(0, 1)),
        S("valley", ((0.75, 0.25), (0.5, 0)), moving=(1, 0), scope="flap", flap=(0.98, 0.01)),
        S("valley", ((0.25, 0.75), (0, 0.5)), moving=(0, 1), scope="flap", flap=(0.01, 0.98)),
        S(
            "valley",
            ((0.75, 0.25), (0.5 + R2 / 4, 0)),
            moving=(1, 0),
            scope="flap",
            flap=(0.98, 0.01),
        ),
        S(
            "valley",
            ((0.25, 0.75), (0, 0.5 + R2 / 4)),
            moving=(0, 1),
            scope="flap",
            flap=(0.01, 0.98),
        ),
        S("valley", ((1, 0.75), (0.75, 1)), moving=(1, 1), scope="flap", flap=(0.99, 0.99)),
        S("valley", ((1, 0.5), (0.5, 1)), moving=(0.8, 0.8), scope="flap", flap=(0.8, 0.8)),
        S("mountain", ((0.5, 0), (0, 0.5)), moving=(0, 0), scope="flap", flap=(0.01, 0.01)),
    ],
    "airplane": [
        S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
        S("valley", ((0, 0.5), (0.5, 1)), moving=(0, 1)),
        S("valley", ((0.5, 1), (1, 0.5)), moving=(1, 1)),
        S("valley", ((0.5, 1), (1.5 - R2, 0)), moving=(0, 0)),
        S("valley", ((0.5, 1), (R2 - 0.5, 0)), moving=(1, 0)),
        S("mountain", ((0.5, 0), (0.5, 1)), moving=(0.45, 0.1)),
        S("valley", ((0.5, 1), (5 / 8, 0)), moving=(0.7, 0.05), scope="flap", flap=(0.7, 0.05)),
        S("mountain", ((0.5, 1), (3 / 8, 0)), moving=(0.3, 0.05), scope="flap", flap=(0.3, 0.05)),
    ],
}


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_program_reproduces_the_reference(name: str) -> None:
    run = run_line_program(PROGRAMS[name])
    assert run.valid, (run.failed_step, run.results[run.failed_step].info)
    assert same_crease_pattern(final_cp(run.final), load(REFERENCE / f"{name}.fold"))
    for state in run.states:
        report = verify_state(state)
        assert report.valid, report


def test_paper_in_the_way_moves_with_the_flap() -> None:
    # Kabuto after step 7: folding the back point towards the viewer swings it through
    # the front layer, so the front layer's flap must move with it.
    prog = [
        *PROGRAMS["kabuto"][:7],
        S("valley", ((0.5, 0), (0, 0.5)), moving=(0, 0), scope="flap", flap=(0.01, 0.01)),
    ]
    run = run_line_program(prog)
    assert run.valid
    assert len(run.results[-1].info["moving_faces"]) == 2
    assert verify_state(run.final).valid
    # After step 9 the front point is out of the way: the back point moves alone.
    prog = [
        *PROGRAMS["kabuto"][:9],
        S("valley", ((0.5, 0), (0, 0.5)), moving=(0, 0), scope="flap", flap=(0.01, 0.01)),
    ]
    run = run_line_program(prog)
    assert run.valid and len(run.results[-1].info["moving_faces"]) == 1


def test_verifier_rejects_a_corrupted_stacking() -> None:
    run = run_line_program(PROGRAMS["kabuto"])
    state = run.final
    for k in range(len(state.pairs)):
        above = state.above.copy()
        above[k] = -above[k]
        report = verify_state(state.evolve(above=above))
        if not report.valid:
            assert report.reason.value == "no_layer_order" and report.attribution.faces
            return
    raise AssertionError("no single flipped pair was caught")
