"""Helpers the category tests share: run a program and insist it is valid, compare CPs."""

from __future__ import annotations

import numpy as np
from shapely import MultiLineString, unary_union

from fold_env.cp import CreasePattern, canonicalize
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep, ProgramRun, run_line_program
from fold_env.sim.state import FoldState

SIM = Level0Sim()


def run_valid(steps, label: str, start: FoldState | None = None) -> ProgramRun:  # type: ignore[no-untyped-def]
    """Replay ``steps``; fail naming the first invalid step, its reason and attribution."""
    run = run_line_program(steps, start=start, sim=SIM)
    if not run.valid:
        k = run.failed_step
        r = run.results[k]
        raise AssertionError(
            f"{label}: step {k} ({steps[k].op} {steps[k].note}) {r.reason}: {r.info['attribution']}"
        )
    return run


def final_cp(state: FoldState) -> CreasePattern:
    """The state's crease pattern labelled with its creases (M/V/F)."""
    return state.cp.replace(edges_assignment=state.z.tolist(), edges_foldAngle=state.alpha)


def cp_key(cp: CreasePattern) -> tuple[bytes, bytes, tuple[str, ...]]:
    """Canonical coordinates, edges and labels: equal keys are the same crease pattern."""
    c = canonicalize(cp)[0]
    return (
        np.round(c.vertices_coords, 7).tobytes(),
        c.edges_vertices.tobytes(),
        tuple(c.edges_assignment.tolist()),
    )


def creases(state: FoldState, label: str):  # type: ignore[no-untyped-def]
    """The union of the state's creases with ``label`` (M, V or F), as paper segments."""
    xy = state.cp.vertices_coords
    segs = [
        xy[e].tolist() for e, z in zip(state.cp.edges_vertices, state.z, strict=True) if z == label
    ]
    return unary_union(MultiLineString(segs)) if segs else MultiLineString()


def same_lines(got, want: list) -> bool:  # type: ignore[no-untyped-def]
    """Two sets of segments cover the same points (up to floating error)."""
    w = unary_union(MultiLineString([list(s) for s in want]))
    return (
        abs(got.length - w.length) < 1e-7
        and w.buffer(1e-9).contains(got)
        and got.buffer(1e-9).contains(w)
    )


_PREFIX_STATES: dict[tuple[LineStep, ...], FoldState] = {}


def fold_prefix_cached(steps: tuple[LineStep, ...]) -> FoldState:
    """The final state of ``steps``, replaying only the part no earlier call replayed (the
    settings of a category share long prefixes); fails naming the first invalid step."""
    k = len(steps)
    while k > 0 and steps[:k] not in _PREFIX_STATES:
        k -= 1
    state = _PREFIX_STATES[steps[:k]] if k else None
    for i in range(k, len(steps)):
        run = run_line_program([steps[i]], start=state, sim=SIM)
        if not run.valid:
            r = run.results[0]
            raise AssertionError(
                f"step {i} ({steps[i].op} {steps[i].note}) {r.reason}: {r.info['attribution']}"
            )
        state = run.final
        _PREFIX_STATES[steps[: i + 1]] = state
    assert state is not None
    return state


def assert_instance_replays(inst) -> None:  # type: ignore[no-untyped-def]
    """A built instance: its line program folds its CP G*, and its token program replays
    validly from the unfolded start to the target's crease labels."""
    run = run_line_program(inst.line_program, sim=SIM)
    assert cp_key(inst.cp) == cp_key(final_cp(run.final))
    state = inst.start
    for action in inst.actions:
        res = SIM.step(inst.cp, state, action)
        assert res.valid, (action, res.reason)
        state = res.next_state
    assert np.array_equal(state.z, inst.target.z)
