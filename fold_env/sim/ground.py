"""Grounding: a line-mode program becomes CP-grounded token actions on its final CP.

Programs are authored in line mode from a blank square (``program.py``): each fold may
add creases, so the states live on ever finer crease patterns. The benchmark and the
agents act on one fixed, canonical crease pattern G* — the final one. Grounding replays
the program there:

1. the final CP is labelled with the final state's creases (M/V, F for precreased-flat);
   every state of the run is refined onto it (``episode.refine_state``) and
   carried through the canonical re-indexing Φ, giving the target states s*_0 … s*_T on G*;
2. for step k, the token action is searched among the edges that the step changed (a
   fold's seed edge is always one of its hinges): for each changed edge, side and scope,
   ``Level0Sim.step(G*, s*_k, action)`` is tried and the first action whose result equals
   s*_{k+1} (crease angles, crease memory, face isometries, layer order, view) is kept.
   The order of trial is fixed (edge index, then op — valley, mountain, unfold, inside
   and outside reverse —, then left/right, then all/flap), so grounding is deterministic;
   a step with no matching action is reported, never guessed;
3. a step no line op reproduces is tried as a compound op (collapse, squash, petal,
   rabbit_ear, sink; :mod:`fold_env.sim.completion`): the ops whose signature accepts the
   step's change, seeded at each changed edge (edge index, then left/right).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cp.canonical import IndexMap, canonicalize
from ..cp.pattern import CreasePattern
from .actions import FoldAction
from .completion import COMPOUND_OPS, SIGNATURES, changes_between
from .level0 import Level0Sim
from .program import ProgramRun
from .state import FoldState

#: Reverse folds are tried after the simple folds (their token form is the same).
_REVERSE_OPS = ("inside_reverse", "outside_reverse")

__all__ = ["GroundedProgram", "GroundingError", "ground_program"]


class GroundingError(ValueError):
    """A line-mode step has no CP-grounded token action that reproduces it."""

    def __init__(self, step: int, message: str) -> None:
        self.step = step
        super().__init__(f"step {step}: {message}")


@dataclass(frozen=True)
class GroundedProgram:
    """The final canonical CP, its token actions and the states they pass through."""

    cp: CreasePattern
    actions: tuple[FoldAction, ...]
    states: tuple[FoldState, ...]


def _reindex(state: FoldState, cp: CreasePattern, m: IndexMap) -> FoldState:
    """The same state on Φ(cp) (indices moved by the canonical map ``m``)."""
    e_inv = np.empty_like(m.edges)
    e_inv[m.edges] = np.arange(len(m.edges))
    f_inv = np.empty_like(m.faces)
    f_inv[m.faces] = np.arange(len(m.faces))
    pairs = m.faces[state.pairs] if len(state.pairs) else state.pairs
    above = state.above.copy()
    if len(pairs):
        swap = pairs[:, 0] > pairs[:, 1]
        pairs = np.where(swap[:, None], pairs[:, ::-1], pairs)
        above = np.where(swap, -above, above).astype(np.int8)
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        pairs, above = pairs[order], above[order]
    return FoldState(
        cp=cp,
        alpha=state.alpha[e_inv].copy(),
        rho=state.rho[e_inv].copy(),
        faces_matrix=state.faces_matrix[f_inv].copy(),
        faces_translation=state.faces_translation[f_inv].copy(),
        pairs=np.ascontiguousarray(pairs),
        above=np.ascontiguousarray(above),
        psi=state.psi,
        flipped=state.flipped,
        t=state.t,
    )


def _same(a: FoldState, b: FoldState) -> bool:
    return a.evolve(t=0).key == b.evolve(t=0).key


def ground_program(run: ProgramRun, *, sim: Level0Sim | None = None) -> GroundedProgram:
    """Ground a valid line-mode run on its final canonical crease pattern."""
    from .episode import refine_state

    if not run.valid:
        raise GroundingError(run.failed_step or 0, "the run has an invalid step")
    sim = sim or Level0Sim()
    # The final CP carries the creases the program made, with their final labels.
    last = run.final
    final = last.cp.replace(edges_assignment=last.z.tolist(), edges_foldAngle=last.alpha)
    canon, m = canonicalize(final)
    targets = [_reindex(refine_state(s, final), canon, m) for s in run.states]
    actions: list[FoldAction] = []
    state = targets[0]
    states = [state]
    for k in range(1, len(targets)):
        target = targets[k]
        action = _find_action(sim, canon, state, target)
        if action is None:
            raise GroundingError(k, "no token action on the final CP reproduces this step")
        actions.append(action)
        state = sim.step(canon, state, action).next_state
        states.append(state)
    return GroundedProgram(cp=canon, actions=tuple(actions), states=tuple(states))


def _find_action(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState
) -> FoldAction | None:
    if target.flipped != state.flipped:
        return FoldAction.make("turn_over")
    if target.psi != state.psi:
        k = (target.psi - state.psi) % 8
        k = (-k) % 8 if state.flipped else k
        return FoldAction.make("rotate", angle=45.0 * k)
    changed_alpha = np.flatnonzero(target.alpha != state.alpha)
    changed_rho = np.flatnonzero(target.rho != state.rho)
    if len(changed_alpha):
        edges, ops = changed_alpha, ("valley", "mountain", "unfold", *_REVERSE_OPS)
    else:
        edges, ops = changed_rho, ("precrease",)
    for e in edges.tolist():
        for op in ops:
            for side in ("left", "right"):
                for scope in ("all", "flap"):
                    angle = 180.0 if op in ("valley", "mountain", "precrease") else None
                    action = FoldAction.make(op, e, side, scope, angle, n_edges=cp.n_edges)
                    result = sim.step(cp, state, action)
                    if result.valid and _same(result.next_state, target):
                        return action
    if len(changed_alpha):
        return _find_compound(sim, cp, state, target, changed_alpha)
    return None


def _find_compound(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState, edges: np.ndarray
) -> FoldAction | None:
    """A compound token op reproducing the step: only ops whose signature accepts the
    step's crease change are tried, and only seeds whose kept face (the seed's face on the
    side that does not move) keeps its isometry in the target — the completion holds that
    face still, so no other seed can reproduce the step."""
    change = changes_between(state, target.alpha)
    ops = [op for op in COMPOUND_OPS if SIGNATURES[op](change)]
    tol = 1e-9 * cp.scale
    still = (np.abs(target.faces_matrix - state.faces_matrix).max(axis=(1, 2)) <= 1e-9) & (
        np.abs(target.faces_translation - state.faces_translation).max(axis=1) <= tol
    )
    for op in ops:
        for e in edges.tolist():
            for side, kept in (("left", 1), ("right", 0)):
                if not still[cp.edges_faces[e, kept]]:
                    continue
                action = FoldAction.make(op, e, side, "all", None, n_edges=cp.n_edges)
                result = sim.step(cp, state, action)
                if result.valid and _same(result.next_state, target):
                    return action
    return None
