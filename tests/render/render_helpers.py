"""Shared states for the rendering tests: the dog face and the crane, folded by the
whole-model programs of ``tests/sim`` (imported from there, not copied), and whether a GL
context can be made here. Plain cached functions rather than fixtures in a
``conftest.py``: a second ``conftest`` module would shadow ``tests/conftest.py`` for the
tests that import it by name.

Reference images live in ``reference/``; ``L2F_UPDATE_REFERENCE=1 pytest tests/render``
rewrites them (look at them before committing).
"""

from __future__ import annotations

import os
import sys
from functools import cache
from pathlib import Path

import numpy as np

SIM_TESTS = Path(__file__).parent.parent / "sim"
if str(SIM_TESTS) not in sys.path:
    sys.path.insert(0, str(SIM_TESTS))

from test_compound import PRECREASES, PRELIMINARY  # noqa: E402
from test_models import PROGRAMS  # noqa: E402
from test_reverse import bird_base_state, crane_steps  # noqa: E402

from fold_env.sim.program import ProgramRun, run_line_program  # noqa: E402
from fold_env.sim.state import FoldState  # noqa: E402

REFERENCE = Path(__file__).parent / "reference"
UPDATE = os.environ.get("L2F_UPDATE_REFERENCE") == "1"


def gl_error() -> str | None:
    """Why no GL context can be made here (None: it can)."""
    from fold_env.render import view3d

    try:
        view3d._renderer(16, 16)
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


@cache
def gl_available() -> bool:
    return gl_error() is None


@cache
def dog_run() -> ProgramRun:
    run = run_line_program(PROGRAMS["dog"])
    assert run.valid
    return run


@cache
def dog_state() -> FoldState:
    """The dog face turned upright (chin down, ears at the sides): the rotate op's state."""
    return dog_run().final.evolve(psi=5)


@cache
def crane_run() -> ProgramRun:
    run = run_line_program(crane_steps(), start=bird_base_state())
    assert run.valid
    return run


@cache
def preliminary_run() -> ProgramRun:
    run = run_line_program([*PRECREASES, PRELIMINARY])
    assert run.valid
    return run


def mean_abs_diff(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())
