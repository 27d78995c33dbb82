"""`Level0Sim`: the exact, deterministic, side-effect-free step function.

``Level0Sim().step(cp, state, action) -> StepResult(next_state, valid, reason, mask, info)``
(paper §3.4: ṡ, v, r, m). An invalid action returns the *same* state, ``valid=False``, a
stable :class:`~fold_env.sim.reasons.Reason` and an attribution in ``info``.

CP-grounded ops (token actions on a fixed CP) and the line mode (folds along arbitrary
lines from a blank square, used to author programs) share one mechanism,
:func:`fold_env.sim.linefold.fold_along_line`.

How a token action picks its fold (see ``docs/ops.md``):

* the fold line L runs through the folded image of the seed edge ``u -> v``;
* ``side=left`` moves the paper that lies left of ``u -> v`` in the CP (the seed edge's
  left face), ``right`` the paper on its right — wherever that paper lies now;
* ``scope=all`` moves every layer on the seed face's side of L; ``flap`` the seed face's
  flap (``unfold`` always moves the flap);
* valley swings towards the viewer, mountain away; ``angle`` 180 folds flat, a smaller bin
  stops the same fold at that angle: a 3-D state (:mod:`fold_env.sim.partial`).

Implemented now: valley, mountain, precrease, unfold, inside_reverse, outside_reverse
(:mod:`fold_env.sim.reverse`), turn_over, rotate, stop, and the compound ops collapse,
squash, petal, rabbit_ear, sink (scope ``all``) by minimal-change completion from the seed
(:mod:`fold_env.sim.completion`). Partial valley / mountain angles give 3-D states; from
one, only its open fold, its unfold, stop, turn_over and rotate are allowed (else
``not_flat``, a no-op; ``docs/ops.md`` "Partial angles"). In line mode,
:meth:`Level0Sim.collapse_line` changes listed precreased creases at once
(:mod:`fold_env.sim.compound`).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..cp.pattern import CreasePattern
from .actions import ActionParseError, FoldAction, Op, Scope, Side
from .completion import COMPOUND_OPS, complete
from .linefold import (
    ON_LINE_RTOL,
    LineFoldOutcome,
    _cp_geometry,
    flap_region,
    fold_along_line,
    line_through,
    select_moving,
    side_of_faces,
)
from .partial import check_open_fold, open_fold_state
from .reasons import Attribution, Reason
from .reverse import reverse_fold
from .state import FoldState, OpenFold, _mark_layers_checked, fold_axis, view_matrix

__all__ = ["Level0Sim", "StepResult"]

#: Reverse-fold ops and the kind :func:`~fold_env.sim.reverse.reverse_fold` takes.
_REVERSE = {Op.INSIDE_REVERSE: "inside", Op.OUTSIDE_REVERSE: "outside"}
_REVERSE_BY_NAME = {op.value: kind for op, kind in _REVERSE.items()}
_LINE_OPS = ("valley", "mountain", "precrease", *_REVERSE_BY_NAME)


@dataclass(frozen=True)
class StepResult:
    next_state: FoldState
    valid: bool
    reason: Reason
    mask: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def done(self) -> bool:
        return bool(self.info.get("stop", False))


class Level0Sim:
    """The Level-0 simulator. Stateless: all state lives in :class:`FoldState`."""

    def __init__(self, *, verify: bool = True, incremental: bool = True) -> None:
        # ``incremental=False`` rebuilds the whole layer problem on every simple fold (the
        # reference that tests and benchmarks compare the incremental path with).
        self.verify = verify
        self.incremental = incremental

    # ------------------------------------------------------------------ CP-grounded
    def step(self, cp: CreasePattern, state: FoldState, action: Any) -> StepResult:
        t0 = time.perf_counter()
        if state.cp is not cp and state.cp.n_edges != cp.n_edges:
            raise ValueError("the state belongs to another crease pattern")
        try:
            act = _as_action(action, cp.n_edges)
        except ActionParseError as exc:
            return self._invalid(state, Reason.BAD_TOKEN, Attribution(message=str(exc)), t0)
        op = act.op
        if op is Op.STOP:
            return self._valid(state, state.evolve(t=state.t + 1), None, t0, stop=True)
        if op is Op.TURN_OVER:
            return self._valid(
                state, state.evolve(flipped=not state.flipped, t=state.t + 1), None, t0
            )
        if op is Op.ROTATE:
            k = round(act.angle / 45.0)
            psi = (state.psi + (-k if state.flipped else k)) % 8
            return self._valid(state, state.evolve(psi=psi, t=state.t + 1), None, t0)
        if not state.is_flat:
            return self._from_open(cp, state, act, t0)
        if op in (Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE, Op.UNFOLD, *_REVERSE):
            return self._line_op(cp, state, act, t0)
        if op in COMPOUND_OPS:
            return self._compound_op(state, act, t0)
        return self._invalid(
            state,
            Reason.UNSUPPORTED,
            Attribution(message=f"{op} is not implemented in this version of Level-0"),
            t0,
        )

    def _compound_op(self, state: FoldState, act: FoldAction, t0: float) -> StepResult:
        """Token collapse, squash, petal, rabbit_ear, sink: minimal-change completion from
        the seed (:mod:`fold_env.sim.completion`); the seed's other face stays."""
        e = int(act.edge)  # type: ignore[arg-type]
        if act.scope is Scope.FLAP:
            return self._invalid(
                state,
                Reason.UNSUPPORTED,
                Attribution(
                    edges=(e,),
                    message=f"{act.op} takes scope 'all' (the completion decides which "
                    "layers move); scope 'flap' is not implemented",
                ),
                t0,
            )
        out = complete(state, e, act.op, act.side or Side.LEFT, verify=self.verify)
        if not out.valid:
            return self._invalid(state, out.reason, out.attribution, t0)
        assert out.state is not None
        return self._valid(state, out.state.evolve(t=state.t + 1), out, t0)

    def _line_op(
        self, cp: CreasePattern, state: FoldState, act: FoldAction, t0: float
    ) -> StepResult:
        # Only valley, mountain and precrease have an angle slot (actions._SLOTS).
        partial = act.angle is not None and act.angle != 180.0
        fold = self._line_fold(cp, state, act)
        if isinstance(fold, tuple) and isinstance(fold[0], Reason):
            return self._invalid(state, fold[0], fold[1], t0)
        out, n, d, moving_side, towards = fold  # type: ignore[misc]
        depth = _precrease_depth(act)
        if partial:
            res = self._open_fold(state, out, n, d, moving_side, towards, act, t0)
            if depth is None or not res.valid:
                return res
            # A precrease swung to the angle (checked in 3-D like the valley) and back.
            return self._valid(state, _next_state(state, state, out, depth), out, t0)
        if act.op in _REVERSE:
            return self._valid(state, out.state, out, t0)
        return self._valid(state, _next_state(state, state, out, depth), out, t0)

    def _line_fold(
        self, cp: CreasePattern, state: FoldState, act: FoldAction
    ) -> tuple[Reason, Attribution] | tuple[LineFoldOutcome, np.ndarray, float, int, int]:
        """The 180° line fold of a token action on a flat state (the one code path of
        valley, mountain, precrease, unfold and the reverse folds, whatever the angle
        slot says): ``(outcome, n, d, moving_side, towards)``, or ``(reason,
        attribution)``. A reverse fold's outcome state already counts the step."""
        e = int(act.edge)  # type: ignore[arg-type]
        outline, _, edges_faces = _edge_lists(cp)
        if outline[e]:
            return Reason.EDGE_NOT_CREASE, Attribution(
                edges=(e,), message="the seed edge is the paper's outline"
            )
        n, d, seed, sides, moving_side = _seed_line(cp, state, act)
        scope = "flap" if act.scope is Scope.FLAP else "all"
        if act.op in _REVERSE:
            rev = reverse_fold(
                state,
                n,
                d,
                kind=_REVERSE[act.op],
                moving_side=moving_side,
                scope=scope,
                seed_face=seed,
                verify=self.verify,
            )
            if not rev.valid:
                return rev.reason, rev.attribution
            assert rev.state is not None
            nxt = rev.state.evolve(t=state.t + 1)
            if self.verify:  # its pairs are the geometry's and check_orders passed
                _mark_layers_checked(nxt)
            return replace(rev, state=nxt), n, d, moving_side, 0
        if act.op is Op.UNFOLD:
            if abs(state.alpha[e]) < 180.0 - 1e-9:
                return Reason.PRECONDITION, Attribution(
                    edges=(e,), message="the seed edge is not folded"
                )
            # Both faces of a folded edge lie on one side: unfolding moves the seed's flap
            # back the way it came.
            other = edges_faces[e][1 if act.side is Side.LEFT else 0]
            towards = 1 if state.order_of(seed, other) > 0 else -1
            scope = "flap"
        else:
            towards = line_fold_towards(state, act.op)
            if act.op is Op.PRECREASE and state.alpha[e] != 0.0:
                return Reason.PRECONDITION, Attribution(
                    edges=(e,), message="precrease needs a flat seed edge"
                )
        out = fold_along_line(
            state,
            n,
            d,
            moving_side=moving_side,
            towards=towards,
            scope=scope,
            seed_face=seed,
            verify=self.verify,
            incremental=self.incremental,
            sides=sides,
        )
        if not out.valid:
            return out.reason, out.attribution
        assert out.state is not None and out.hinges is not None
        if act.op is Op.UNFOLD and (np.abs(out.state.alpha[out.hinges]) > 0).any():
            folds = out.hinges[np.abs(out.state.alpha[out.hinges]) > 0]
            return Reason.PRECONDITION, Attribution(
                edges=tuple(int(x) for x in folds),
                message="unfolding this side would fold other creases",
            )
        return out, n, d, moving_side, towards

    # ------------------------------------------------------------------ 3-D states
    def _open_fold(
        self,
        state: FoldState,
        out: LineFoldOutcome,
        n: np.ndarray,
        d: float,
        moving_side: int,
        towards: int,
        act: FoldAction,
        t0: float,
        prev: FoldState | None = None,
    ) -> StepResult:
        """A partial valley / mountain of the flat ``state`` whose 180° fold ``out`` is
        valid: the exact 3-D check at the angle and at every bin below it, then the open
        fold (``fold_env/sim/partial.py``). ``prev``: the state the step starts from when
        it is not ``state`` (a 3-D state whose base ``state`` is): invalid answers return
        it, the mask compares with it."""
        prev = state if prev is None else prev
        assert out.state is not None and out.moving is not None and out.hinges is not None
        angle = float(act.angle)  # type: ignore[arg-type]
        if not _cp_geometry(state.cp).convex:
            return self._invalid(
                prev,
                Reason.UNSUPPORTED,
                Attribution(message="partial angles need convex faces; this CP has others"),
                t0,
            )
        of_axis = fold_axis(n, moving_side, towards)
        hit = check_open_fold(state, out.moving, d * n, of_axis, towards, angle)
        if hit is not None:
            return self._invalid(
                prev,
                Reason.SELF_INTERSECTION,
                Attribution(
                    faces=(hit.moving_face, hit.stationary_face),
                    message=hit.message,
                    extra={"kind": hit.kind, "angle": hit.angle},
                ),
                t0,
            )
        nxt = open_fold_state(
            state, out.state, out.moving, out.hinges, n, d, moving_side, towards, angle
        )
        return self._valid(prev, nxt.evolve(t=prev.t + 1), out, t0)

    def _from_open(
        self, cp: CreasePattern, state: FoldState, act: FoldAction, t0: float
    ) -> StepResult:
        """A step from a 3-D state: the open fold at another angle (180 completes it),
        ``unfold`` of one of its hinges; stop, turn_over, rotate are handled by
        :meth:`step` itself; everything else is ``not_flat``."""
        of = state.open_fold
        assert of is not None
        base = state.base_state()
        if act.op is Op.UNFOLD and act.edge is not None and int(act.edge) in of.hinges:
            nxt = base.evolve(t=state.t + 1)
            if of.base_checked:
                _mark_layers_checked(nxt)
            return self._valid(state, nxt, None, t0)
        if (
            act.op in (Op.VALLEY, Op.MOUNTAIN)
            and self._on_open_line(cp, base, act, of)
            and _moves_as_open_fold(cp, base, act, of)
        ):
            fold = self._line_fold(cp, base, replace(act, angle=180.0))
            if not (isinstance(fold, tuple) and isinstance(fold[0], Reason)):
                out, n, d, moving_side, towards = fold  # type: ignore[misc]
                assert out.moving is not None and out.state is not None
                if towards == of.towards and np.array_equal(out.moving, of.moving):
                    if act.angle == 180.0:
                        return self._valid(state, out.state.evolve(t=state.t + 1), out, t0)
                    return self._open_fold(
                        base, out, n, d, moving_side, towards, act, t0, prev=state
                    )
        return self._invalid(
            state,
            Reason.NOT_FLAT,
            Attribution(
                edges=tuple(int(e) for e in of.hinges),
                faces=tuple(int(f) for f in np.flatnonzero(of.moving)),
                message=f"{act.op} from a 3-D state: only the open fold itself (another "
                "angle, 180 completes it), unfold of its hinges, stop, turn_over and rotate "
                "are allowed",
            ),
            t0,
        )

    @staticmethod
    def _on_open_line(cp: CreasePattern, base: FoldState, act: FoldAction, of: OpenFold) -> bool:
        """Whether the seed edge lies on the open fold's line, the line :meth:`_line_fold`
        would fold along (the same computation): a fold along any other line is
        ``not_flat`` without folding the base first (most probes of a 3-D state)."""
        _, edges_vertices, _ = _edge_lists(cp)
        u, v = edges_vertices[int(act.edge)]  # type: ignore[arg-type]
        vf = base.vertices_folded
        n, d = line_through(vf[u].tolist(), vf[v].tolist())
        c = float(n @ of.normal)
        return abs(c) > 1.0 - 1e-12 and abs(c * d - of.offset) <= ON_LINE_RTOL * cp.scale

    # ------------------------------------------------------------------ results
    def _valid(
        self,
        state: FoldState,
        nxt: FoldState,
        out: LineFoldOutcome | None,
        t0: float,
        *,
        stop: bool = False,
    ) -> StepResult:
        if nxt.cp is state.cp:
            mask = (nxt.alpha != state.alpha) | (nxt.rho != state.rho)
        else:
            mask = np.ones(nxt.cp.n_edges, dtype=bool)
        info = {
            # Attribution().to_dict(), written out (a fresh dict: callers may keep it)
            "attribution": {"vertices": [], "edges": [], "faces": [], "message": ""},
            "moving_faces": []
            if out is None or out.moving is None
            else out.moving.nonzero()[0].tolist(),
            "time_ms": (time.perf_counter() - t0) * 1e3,
            "stop": stop,
        }
        return StepResult(nxt, True, Reason.OK, mask, info)

    def reject(self, state: FoldState, reason: Reason, attribution: Attribution) -> StepResult:
        """An invalid result for ``state`` (for callers that find the problem themselves)."""
        return self._invalid(state, reason, attribution, time.perf_counter())

    def _invalid(
        self, state: FoldState, reason: Reason, attribution: Attribution, t0: float
    ) -> StepResult:
        info = {
            "attribution": attribution.to_dict(),
            "moving_faces": [],
            "time_ms": (time.perf_counter() - t0) * 1e3,
            "stop": False,
        }
        return StepResult(state, False, reason, np.zeros(state.cp.n_edges, dtype=bool), info)

    # ------------------------------------------------------------------ line mode
    def collapse_line(self, state: FoldState, creases: Any, *, hold: Any) -> StepResult:
        """A compound fold (collapse, squash, petal) on precreased creases: ``creases`` are
        ``(p, q, label)`` paper segments (label V, M, F or U), ``hold`` a paper point whose
        face stays (:func:`fold_env.sim.compound.collapse`). No face is split."""
        from .compound import collapse

        t0 = time.perf_counter()
        try:
            specs = [
                ((float(p[0]), float(p[1])), (float(q[0]), float(q[1])), str(z))
                for p, q, z in creases
            ]
            hold_pt = (float(hold[0]), float(hold[1]))
        except (TypeError, ValueError, IndexError):
            return self._invalid(
                state,
                Reason.BAD_TOKEN,
                Attribution(message="creases must be (p, q, label) paper segments, hold a point"),
                t0,
            )
        out = collapse(state, specs, hold=hold_pt, verify=self.verify)
        if not out.valid:
            return self._invalid(state, out.reason, out.attribution, t0)
        assert out.state is not None
        return self._valid(state, out.state.evolve(t=state.t + 1), out, t0)

    def fold_line(
        self,
        state: FoldState,
        line: Any,
        *,
        op: str = "valley",
        scope: str = "all",
        flap_point: Any = None,
        flap_paper_point: Any = None,
    ) -> StepResult:
        """A Line-Folder style fold: ``line = [[ux, uy], d]`` in the *view* frame; the
        paper with u·x > d moves. Faces the line crosses are split first (new creases),
        so the returned state may live on a larger crease pattern. ``op``: valley,
        mountain, precrease, inside_reverse or outside_reverse; ``scope="flap"`` with
        ``flap_point`` (view coordinates) moves the flap under that point (the layer
        nearest the viewer), or with ``flap_paper_point`` (paper coordinates) the flap
        holding that point of the paper (a reverse fold's flap is the paper joined to it
        beyond the line, without the "paper in the way" closure)."""
        from .split import split_along_line

        t0 = time.perf_counter()
        try:
            (ux, uy), d = line
            u = np.array([float(ux), float(uy)])
            d = float(d)
        except (TypeError, ValueError):
            return self._invalid(
                state, Reason.BAD_TOKEN, Attribution(message="line must be [[ux, uy], d]"), t0
            )
        norm = np.hypot(*u)
        if not np.isfinite(norm) or norm == 0 or not np.isfinite(d):
            return self._invalid(
                state,
                Reason.BAD_TOKEN,
                Attribution(message="line normal must be finite and non-zero"),
                t0,
            )
        if op not in _LINE_OPS:
            return self._invalid(
                state, Reason.BAD_TOKEN, Attribution(message=f"unknown line-mode op {op!r}"), t0
            )
        u, d = u / norm, d / norm
        view = view_matrix(state.psi, state.flipped)
        n_m = view.T @ u  # u · (V x) = (Vᵀ u) · x
        towards = state.viewer if op in ("valley", "precrease") else -state.viewer
        flap = None
        if scope == "flap":
            if flap_paper_point is not None:
                seed = _paper_face_at(state.cp, np.asarray(flap_paper_point, dtype=float))
            elif flap_point is not None:
                seed = _face_at(state, view.T @ np.asarray(flap_point, dtype=float), state.viewer)
            else:
                return self._invalid(
                    state,
                    Reason.BAD_TOKEN,
                    Attribution(message="a flap fold needs flap_point or flap_paper_point"),
                    t0,
                )
            if seed is None:
                where = flap_paper_point if flap_paper_point is not None else flap_point
                on_crease = flap_paper_point is not None and _on_a_crease(state.cp, where)
                msg = (
                    f"the flap point {tuple(where)} lies on a crease: pick a point inside one face"
                    if on_crease
                    else f"no paper under the flap point {tuple(where)}"
                )
                return self._invalid(state, Reason.PRECONDITION, Attribution(message=msg), t0)
            flap = flap_region(
                state,
                n_m,
                d,
                seed,
                moving_side=1,
                towards=towards,
                in_the_way=op not in _REVERSE_BY_NAME,
            )
        elif scope != "all":
            return self._invalid(
                state, Reason.BAD_TOKEN, Attribution(message=f"unknown scope {scope!r}"), t0
            )
        try:
            split_state, _parent_edge, parent_face = split_along_line(state, n_m, d, faces=flap)
        except ValueError as exc:
            return self._invalid(state, Reason.PRECONDITION, Attribution(message=str(exc)), t0)
        flap_mask = None if flap is None else flap[parent_face]
        if op in _REVERSE_BY_NAME:
            out = reverse_fold(
                split_state,
                n_m,
                d,
                kind=_REVERSE_BY_NAME[op],
                moving_side=1,
                scope=scope,
                flap_mask=flap_mask,
                verify=self.verify,
            )
        else:
            out = fold_along_line(
                split_state,
                n_m,
                d,
                moving_side=1,
                towards=towards,
                scope=scope,
                flap_mask=flap_mask,
                verify=self.verify,
                incremental=self.incremental,
            )
        if not out.valid:
            return self._invalid(state, out.reason, out.attribution, t0)
        assert out.state is not None and out.hinges is not None
        depth = 1.0 if op == "precrease" else None
        return self._valid(state, _next_state(state, split_state, out, depth), out, t0)


def _precrease_depth(act: FoldAction) -> float | None:
    """How far a precrease creases its hinges (ρ, 1 at 180°); None for other ops."""
    if act.op is not Op.PRECREASE:
        return None
    return 1.0 if act.angle is None else float(act.angle) / 180.0


def _next_state(
    state: FoldState, base: FoldState, out: LineFoldOutcome, precrease: float | None
) -> FoldState:
    """The step's result: the folded state, or for a precrease of depth ``precrease`` the
    unmoved ``base`` (the state, split in line mode) with the hinge creases remembered
    (ρ = max(ρ, depth))."""
    assert out.state is not None and out.hinges is not None
    if precrease is not None:
        rho = base.rho.copy()
        rho[out.hinges] = np.maximum(rho[out.hinges], precrease)
        return base.evolve(rho=rho, t=state.t + 1)
    return out.state.evolve(t=state.t + 1)


#: Parsed text actions by (text, n_edges): agents repeat the same few thousand strings,
#: and a FoldAction is immutable. Only successful parses are kept (an error is raised
#: afresh, with its message); cleared when full.
_PARSED: dict[tuple[str, int], FoldAction] = {}
_PARSED_MAX = 1 << 14


def _as_action(action: Any, n_edges: int) -> FoldAction:
    if isinstance(action, FoldAction):
        if action.edge is not None and not 0 <= action.edge < n_edges:
            raise ActionParseError(f"edge {action.edge} is out of range", slot="edge")
        return action
    if isinstance(action, dict):
        return FoldAction.from_dict(action, n_edges=n_edges)
    if isinstance(action, str):
        got = _PARSED.get((action, n_edges))
        if got is not None:
            return got
        text = action.strip()
        if text.startswith("{"):
            got = FoldAction.from_json(text, n_edges=n_edges)
        else:
            got = FoldAction.from_text(text, n_edges=n_edges)
        if len(_PARSED) >= _PARSED_MAX:
            _PARSED.clear()
        _PARSED[(action, n_edges)] = got
        return got
    return FoldAction.from_vector(action, n_edges=n_edges)


#: Per CP: the seed-edge facts a token fold reads, as Python lists (indexing a numpy
#: array one element at a time costs more than the list lookup): whether each edge is
#: the outline, its ends and its [left, right] faces.
_EDGE_LISTS: weakref.WeakKeyDictionary[
    CreasePattern, tuple[list[bool], list[list[int]], list[list[int]]]
] = weakref.WeakKeyDictionary()


def _edge_lists(cp: CreasePattern) -> tuple[list[bool], list[list[int]], list[list[int]]]:
    got = _EDGE_LISTS.get(cp)
    if got is None:
        outline = (cp.edges_is_boundary | (cp.edges_assignment == "B")).tolist()
        got = (outline, cp.edges_vertices.tolist(), cp.edges_faces.tolist())
        _EDGE_LISTS[cp] = got
    return got


def _seed_line(
    cp: CreasePattern, state: FoldState, act: FoldAction
) -> tuple[np.ndarray, float, int, tuple[np.ndarray, np.ndarray], int]:
    """The fold line of a token line action and where its paper is: ``(n, d, seed face,
    side_of_faces of the line, the seed's side)``. L runs through the folded image of
    the seed edge u -> v; the side is the CP's (the paper left or right of u -> v moves,
    on whichever side of L its face lies now)."""
    _, edges_vertices, edges_faces = _edge_lists(cp)
    e = int(act.edge)  # type: ignore[arg-type]
    u, v = edges_vertices[e]
    vf = state.vertices_folded
    n, d = line_through(vf[u].tolist(), vf[v].tolist())  # plain floats: cheaper to read
    seed = edges_faces[e][0 if act.side is Side.LEFT else 1]
    sides = side_of_faces(state, n, d)
    return n, d, seed, sides, int(sides[0][seed])


def line_fold_towards(state: FoldState, op: Op) -> int:
    """Where a token line fold swings its paper (model ±z): valley and precrease towards
    the viewer, mountain away."""
    return state.viewer if op in (Op.VALLEY, Op.PRECREASE) else -state.viewer


def _moves_as_open_fold(cp: CreasePattern, base: FoldState, act: FoldAction, of: OpenFold) -> bool:
    """Whether the flat fold of a valley / mountain ``act`` on ``base`` (the open fold's
    flat state) would swing the open fold's paper the same way, judged from its moving
    set alone (:func:`~fold_env.sim.linefold.select_moving`, the fold's own first steps).
    It is necessary for the action to continue the open fold, and most probes of a 3-D
    state fail it, so they are answered ``not_flat`` without folding the base."""
    outline, _, _ = _edge_lists(cp)
    if outline[int(act.edge)]:  # type: ignore[arg-type]
        return False
    towards = line_fold_towards(base, act.op)
    if towards != of.towards:
        return False
    n, d, seed, sides, moving_side = _seed_line(cp, base, act)
    got = select_moving(
        base,
        n,
        d,
        moving_side=moving_side,
        scope="flap" if act.scope is Scope.FLAP else "all",
        seed_face=seed,
        towards=towards,
        sides=sides,
    )
    return not isinstance(got, LineFoldOutcome) and np.array_equal(got[0], of.moving)


def _paper_face_at(cp: CreasePattern, point: np.ndarray) -> int | None:
    """The CP face containing a paper point (None if it is off the paper)."""
    from shapely import contains_xy
    from shapely.geometry import Polygon

    for f, cyc in enumerate(cp.faces_vertices):
        if contains_xy(Polygon(cp.vertices_coords[list(cyc)]), *point):
            return f
    return None


def _on_a_crease(cp: CreasePattern, point: Any) -> bool:
    """True if a paper point lies on an edge (it then belongs to no single face)."""
    from shapely import Point
    from shapely.geometry import LineString

    p = Point(*np.asarray(point, dtype=float))
    tol = 1e-9 * cp.scale
    return any(
        LineString(cp.vertices_coords[e]).distance(p) <= tol for e in cp.edges_vertices.tolist()
    )


def _face_at(state: FoldState, point: np.ndarray, viewer: int) -> int | None:
    """The face under a model-frame point that is nearest the viewer."""
    from shapely import contains_xy
    from shapely.geometry import Polygon

    cp = state.cp
    vf = state.vertices_folded
    hits = [
        f for f, cyc in enumerate(cp.faces_vertices) if contains_xy(Polygon(vf[list(cyc)]), *point)
    ]
    if not hits:
        return None
    best = hits[0]
    for f in hits[1:]:
        if state.order_of(f, best) * viewer > 0:
            best = f
    return best
