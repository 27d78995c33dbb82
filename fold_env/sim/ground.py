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
   a step with no matching action is reported, never guessed. Trials that provably cannot
   reproduce the step are skipped without running the simulator (``_find_action``: every
   line op reflects its moving set across L and keeps the rest, so the moved faces, their
   reflections and the changed creases rule most candidates out); the order of the others
   is unchanged, so the action found is the same first match (tested against the unpruned
   order), and the matching trial's result is kept as the step's state;
3. a step no line op reproduces is tried as a compound op (:mod:`fold_env.sim.completion`):
   first the traditional move the step's crease change is (squash, petal, sink or
   rabbit_ear by the definitions of :mod:`fold_env.sim.traditional`), then collapse, then
   the other ops, each only if its signature accepts the change, seeded at each changed
   edge (edge index, then left/right); the token names the move a diagram names;
4. a step no single token reproduces (two rabbit ears at once, two flaps unfolded at once,
   an accordion pleat: changes on lines that share no interior vertex, which no one
   completion reaches) is grounded as several token actions (``_find_split``): a first
   action is kept if it is valid and every crease it changes takes the step's target
   value (a part of the step), and the rest of the step is grounded from its result, in
   the same fixed order (changed edge, op — line ops, then compound ops —, side, scope),
   depth first, within a fixed budget of simulator trials (once it is spent, the first
   parts already tried are still completed by one action each). A compound part is then
   renamed to the move its own change is, where that op's token gives the same state
   (``_named``). The actions of one step are recorded with its index
   (``GroundedProgram.steps``).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..cp.canonical import IndexMap, canonicalize
from ..cp.pattern import CreasePattern
from .actions import FoldAction, Op
from .completion import COMPOUND_OPS, SIGNATURES, changes_between
from .level0 import Level0Sim, StepResult
from .linefold import line_through, side_of_faces
from .program import ProgramRun
from .reasons import Reason
from .state import FoldState
from .traditional import traditional_op

#: Reverse folds are tried after the simple folds (their token form is the same).
_REVERSE_OPS = ("inside_reverse", "outside_reverse")

__all__ = ["GroundedProgram", "GroundingError", "ground_program", "target_states"]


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
    #: per action, the index (from 1) of the line-mode step it grounds (a step no single
    #: token reproduces grounds to several actions, see the module docstring)
    steps: tuple[int, ...] = ()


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


def target_states(run: ProgramRun) -> tuple[CreasePattern, list[FoldState]]:
    """Step 1 of grounding: the final canonical CP G* (labelled with the final state's
    creases) and every state of the run refined onto it, s*_0 … s*_T. Tests use it to
    check one token step against its line-mode step where earlier steps do not ground."""
    from .episode import refine_state

    if not run.valid:
        raise GroundingError(run.failed_step or 0, "the run has an invalid step")
    # The final CP carries the creases the program made, with their final labels.
    last = run.final
    final = last.cp.replace(edges_assignment=last.z.tolist(), edges_foldAngle=last.alpha)
    canon, m = canonicalize(final)
    return canon, [_reindex(refine_state(s, final), canon, m) for s in run.states]


def ground_program(run: ProgramRun, *, sim: Level0Sim | None = None) -> GroundedProgram:
    """Ground a valid line-mode run on its final canonical crease pattern."""
    canon, targets = target_states(run)
    sim = sim or Level0Sim()
    actions: list[FoldAction] = []
    step_of: list[int] = []
    state = targets[0]
    states = [state]
    for k in range(1, len(targets)):
        target = targets[k]
        found = _find_action(sim, canon, state, target)
        parts = [found] if found is not None else _find_split(sim, canon, state, target)
        if parts is None:
            raise GroundingError(k, "no token action on the final CP reproduces this step")
        for part in parts:
            action, result = _named(sim, canon, state, *part)
            actions.append(action)
            step_of.append(k)
            # The matching trial's result is the step's result (the simulator is
            # deterministic).
            state = result.next_state
            states.append(state)
    return GroundedProgram(
        cp=canon, actions=tuple(actions), states=tuple(states), steps=tuple(step_of)
    )


#: Simulator trials one step's split search may make (``_find_split``).
SPLIT_BUDGET = 400
#: At most this many token actions ground one line-mode step.
SPLIT_DEPTH = 6


def _find_split(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState
) -> list[tuple[FoldAction, StepResult]] | None:
    """Several token actions that together reproduce the step (module docstring, 4).

    A first action must change at least one crease and only to its target value (so each
    part brings the state strictly closer to the target and the depth is bounded by the
    number of changed creases); the trials follow the fixed order of
    :func:`_part_candidates`, depth first, so the split found is deterministic."""
    budget = [SPLIT_BUDGET]

    def go(s: FoldState, depth: int) -> list[tuple[FoldAction, StepResult]] | None:
        for action, result in _part_candidates(sim, cp, s, target, budget):
            nxt = result.next_state
            if _same(nxt, target):
                return [(action, result)]
            if depth <= 1:
                continue
            found = _find_action(sim, cp, nxt, target)
            if found is not None:
                return [(action, result), found]
            # The budget bounds the trials, not the candidates already tried: once it is
            # spent no deeper split is searched, but the remaining candidates of this level
            # are still completed by one action each (a deeper branch tried first must not
            # use up the budget that the later two-action split needs; Miura-ori 4×3).
            if depth > 2 and budget[0] > 0:
                rest = go(nxt, depth - 1)
                if rest is not None:
                    return [(action, result), *rest]
        return None

    if target.flipped != state.flipped or target.psi != state.psi:
        return None
    return go(state, SPLIT_DEPTH)


def _part_candidates(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState, budget: list[int]
) -> Iterator[tuple[FoldAction, StepResult]]:
    """Valid token actions whose crease changes are a non-empty part of the step's.

    *Exact* parts come first: those that put every face they move where the target has it
    (the others follow, in the same order, without new trials). A compound token op holds
    the seed's other face still; a part holding a face that the step moves displaces the
    rest of the model, which no later part can undo (two rabbit ears: each ear seeded on
    the wrong side moves the whole sheet around its own flap). Parts that move a face
    twice (an accordion pleat) are not exact and still found, after the exact ones."""
    later: list[tuple[FoldAction, StepResult]] = []
    for action, result in _part_trials(sim, cp, state, target, budget):
        if _moves_to_target(state, result.next_state, target):
            yield action, result
        else:
            later.append((action, result))
    yield from later


def _moves_to_target(state: FoldState, nxt: FoldState, target: FoldState) -> bool:
    """Every face whose isometry changes from ``state`` to ``nxt`` has its target one."""
    tol = 1e-9 * state.cp.scale

    def differ(a: FoldState, b: FoldState) -> np.ndarray:
        return (np.abs(a.faces_matrix - b.faces_matrix).max(axis=(1, 2)) > 1e-9) | (
            np.abs(a.faces_translation - b.faces_translation).max(axis=1) > tol
        )

    moved = differ(state, nxt)
    return not (moved & differ(nxt, target)).any()


def _part_trials(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState, budget: list[int]
) -> Iterator[tuple[FoldAction, StepResult]]:
    """Every valid part action, in the fixed trial order (``_part_candidates``).

    A compound op is tried only if a part of the step can have its signature: a part's
    changes are some of the step's (each edge changing the same way), so an op that needs
    an unfold (squash, petal), a flip (sink) or three folds (rabbit_ear) needs the step
    to have them. Skipping the others changes no result; it saves their completion
    searches, which find nothing only after enumerating every local assignment."""
    changed = np.flatnonzero(target.alpha != state.alpha)
    step = changes_between(state, target.alpha)
    possible = {
        Op.SQUASH: bool(step.unfolds),
        Op.PETAL: bool(step.unfolds),
        Op.SINK: bool(step.flips),
        Op.RABBIT_EAR: len(step.folds) >= 3,
    }
    compound = (op.value for op in COMPOUND_OPS if possible.get(op, True))
    ops = ("valley", "mountain", "unfold", *_REVERSE_OPS, *compound)
    line_ops = {"valley", "mountain", "unfold", *_REVERSE_OPS}
    for e in changed.tolist():
        for op in ops:
            if op == "unfold" and abs(state.alpha[e]) < 180.0 - 1e-9:
                continue  # unfold needs a folded seed (precondition)
            for side in ("left", "right"):
                for scope in ("all", "flap") if op in line_ops else ("all",):
                    if budget[0] <= 0:
                        return
                    budget[0] -= 1
                    angle = 180.0 if op in ("valley", "mountain") else None
                    action = FoldAction.make(op, e, side, scope, angle, n_edges=cp.n_edges)
                    result = sim.step(cp, state, action)
                    if not result.valid:
                        continue
                    a = result.next_state.alpha
                    moved = np.flatnonzero(a != state.alpha)
                    if len(moved) and (a[moved] == target.alpha[moved]).all():
                        yield action, result


@dataclass(frozen=True)
class _StepChange:
    """What a step does to the faces and creases, for ruling out line-op candidates.

    A line op (simple or reverse fold, unfold) reflects every face of its moving set M
    across the fold line L and copies every other face's isometry unchanged. A reflected
    face's matrix changes by ``-2 n nᵀ A`` (an entry of size ≥ 1), so a candidate can only
    reproduce the step if M is exactly ``moved`` (matrix change > 0.5) and every other
    face is unchanged: ``clean`` says no face changed otherwise."""

    moved: np.ndarray  # (F,) bool
    clean: bool
    changed: frozenset[int]  # edges whose crease angle changes
    cut: frozenset[int]  # edges between a moved face and a non-moved one
    inside: frozenset[int]  # edges with both faces moved
    towards: frozenset[int]  # the swing directions a simple fold's new creases allow

    @classmethod
    def of(cls, cp: CreasePattern, state: FoldState, target: FoldState) -> _StepChange:
        d_mat = np.abs(target.faces_matrix - state.faces_matrix).max(axis=(1, 2))
        d_tr = np.abs(target.faces_translation - state.faces_translation).max(axis=1)
        moved = d_mat > 0.5
        other = ((d_mat > 1e-6) | (d_tr > 1e-6 * cp.scale)) & ~moved
        ef = cp.edges_faces
        both = (ef >= 0).all(axis=1)
        m0 = np.where(ef[:, 0] >= 0, moved[ef[:, 0]], False)
        m1 = np.where(ef[:, 1] >= 0, moved[ef[:, 1]], False)
        cut = np.flatnonzero(both & (m0 != m1))
        changed = np.flatnonzero(target.alpha != state.alpha)
        # A simple fold's hinge e that was flat gets V iff towards · orient(fixed face) > 0
        # (linefold.fold_along_line: the moving face lies on the swing side of the fixed).
        towards = {1, -1}
        orient = state.faces_orientation
        for e in cut.tolist():
            if state.alpha[e] != 0.0 or target.alpha[e] == 0.0:
                continue
            fixed = int(ef[e, 0] if not moved[ef[e, 0]] else ef[e, 1])
            towards &= {int(np.sign(target.alpha[e]) * orient[fixed])}
        return cls(
            moved=moved,
            clean=not other.any(),
            changed=frozenset(changed.tolist()),
            cut=frozenset(cut.tolist()),
            inside=frozenset(np.flatnonzero(both & m0 & m1).tolist()),
            towards=frozenset(towards),
        )


def _find_action(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState
) -> tuple[FoldAction, StepResult] | None:
    """The first token action, in the documented order, whose result equals ``target``.

    Candidates that provably cannot match are skipped without running the simulator
    (:class:`_StepChange`; the order of the rest is unchanged, so the same action is
    found): a seed face that does not move, a moved face off the seed's side of L, a
    scope ``all`` whose moving side is not exactly the moved faces, a simple fold whose
    hinges are not exactly the changed creases or whose swing gives them the wrong sense,
    an unfold that would fold something, the second scope of an unfold (it always moves
    the flap), a fold line across which the moved faces' target isometries are not
    reflections of their current ones, and scope ``flap`` after scope ``all`` failed with
    the same moving set."""
    if target.flipped != state.flipped:
        action = FoldAction.make("turn_over")
        return action, sim.step(cp, state, action)
    if target.psi != state.psi:
        k = (target.psi - state.psi) % 8
        k = (-k) % 8 if state.flipped else k
        action = FoldAction.make("rotate", angle=45.0 * k)
        return action, sim.step(cp, state, action)
    changed_alpha = np.flatnonzero(target.alpha != state.alpha)
    changed_rho = np.flatnonzero(target.rho != state.rho)
    if len(changed_alpha):
        found = _find_line_op(sim, cp, state, target, changed_alpha)
        if found is not None:
            return found
        return _find_compound(sim, cp, state, target, changed_alpha)
    for e in changed_rho.tolist():
        for side in ("left", "right"):
            for scope in ("all", "flap"):
                action = FoldAction.make("precrease", e, side, scope, 180.0, n_edges=cp.n_edges)
                result = sim.step(cp, state, action)
                if result.valid and _same(result.next_state, target):
                    return action, result
    return None


def _find_line_op(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState, edges: np.ndarray
) -> tuple[FoldAction, StepResult] | None:
    ch = _StepChange.of(cp, state, target)
    if not ch.clean or not ch.moved.any():
        return None  # no line op moves faces that way (a compound op may)
    viewer = state.viewer
    simple = ch.changed == ch.cut  # a simple fold changes exactly its hinges
    ops: list[str] = []
    if simple and viewer in ch.towards:
        ops.append("valley")
    if simple and -viewer in ch.towards:
        ops.append("mountain")
    if simple and not target.alpha[list(ch.changed)].any():
        ops.append("unfold")
    if ch.cut <= ch.changed <= ch.cut | ch.inside:  # hinges and spine creases
        ops.extend(_REVERSE_OPS)
    if not ops:
        return None
    ef = cp.edges_faces
    vf = state.vertices_folded
    moved = ch.moved
    mats, trans = state.faces_matrix[moved], state.faces_translation[moved]
    t_mats, t_trans = target.faces_matrix[moved], target.faces_translation[moved]
    for e in edges.tolist():
        u, v = cp.edges_vertices[e]
        n, d = line_through(vf[u], vf[v])
        # Every line op reflects its moving set across L (linefold.reflect_moving): the
        # moved faces' target isometries must be those reflections.
        r = np.eye(2) - 2.0 * np.outer(n, n)
        if (np.abs(r @ mats - t_mats).max() > 1e-6) or (
            np.abs(trans @ r.T + 2.0 * d * n - t_trans).max() > 1e-6 * cp.scale
        ):
            continue
        side_now, _ = side_of_faces(state, n, d)
        sides: list[tuple[str, bool]] = []  # the sides that can move M, whole side or not
        for side, seed in (("left", int(ef[e, 0])), ("right", int(ef[e, 1]))):
            if seed < 0 or not moved[seed]:
                continue  # the seed face always moves
            on_side = side_now == side_now[seed]
            if on_side[moved].all():  # the moving set lies on the seed's side of L
                sides.append((side, bool((on_side == moved).all())))
        for op in ops:
            if op == "unfold" and abs(state.alpha[e]) < 180.0 - 1e-9:
                continue  # unfold needs a folded seed (precondition)
            for side, whole_side in sides:
                all_failed = False
                for scope in ("all", "flap"):
                    if scope == "all" and not whole_side:
                        continue  # scope all moves the whole side
                    if scope == "flap" and (op == "unfold" or all_failed):
                        continue  # the same moving set as the trial just made
                    angle = 180.0 if op in ("valley", "mountain") else None
                    action = FoldAction.make(op, e, side, scope, angle, n_edges=cp.n_edges)
                    result = sim.step(cp, state, action)
                    if result.valid and _same(result.next_state, target):
                        return action, result
                    # Scope flap moves the same set when it moves the whole side, and
                    # runs the same fold then; only the face-crossing test differs.
                    all_failed = scope == "all" and result.reason is not Reason.LINE_CUTS_FACE
    return None


def _compound_order(state: FoldState, alpha: np.ndarray) -> list[Op]:
    """The compound ops in the order grounding tries them for a step to ``alpha``: the
    traditional move the change is (:func:`fold_env.sim.traditional.traditional_op`),
    then ``collapse``, then the others (a step whose own op's completion is not the step)."""
    named = traditional_op(state, alpha)
    return list(dict.fromkeys((named, Op.COLLAPSE, *COMPOUND_OPS)))


def _named(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, action: FoldAction, result: StepResult
) -> tuple[FoldAction, StepResult]:
    """A compound part of a split step under the name of the move it is: the first seed
    (changed edge, then left/right) whose token of that op gives the same state, else the
    action found."""
    if action.op not in COMPOUND_OPS:
        return action, result
    nxt = result.next_state
    named = traditional_op(state, nxt.alpha)
    if named is action.op:
        return action, result
    for e in np.flatnonzero(nxt.alpha != state.alpha).tolist():
        for side in ("left", "right"):
            trial = FoldAction.make(named.value, e, side, "all", None, n_edges=cp.n_edges)
            r = sim.step(cp, state, trial)
            if r.valid and _same(r.next_state, nxt):
                return trial, r
    return action, result


def _find_compound(
    sim: Level0Sim, cp: CreasePattern, state: FoldState, target: FoldState, edges: np.ndarray
) -> tuple[FoldAction, StepResult] | None:
    """A compound token op reproducing the step, the traditional move the step is first
    (:func:`_compound_order`): only ops whose signature accepts the step's crease change
    are tried, and only seeds whose kept face (the seed's face on the side that does not
    move) keeps its isometry in the target — the completion holds that face still, so no
    other seed can reproduce the step."""
    change = changes_between(state, target.alpha)
    ops = [op for op in _compound_order(state, target.alpha) if SIGNATURES[op](change)]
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
                    return action, result
    return None
