"""Diagram captions for token actions: "petal fold the front flap upwards".

An origami diagram names each step by its move, the part of the model that moves and
where it goes; :func:`caption` reads all three off the step itself, so a caption never
says more than the simulator did:

* the move is the action's op (``petal`` → "petal fold", ``sink`` → "sink", a precrease →
  "fold and unfold");
* the part is "the point" for a reverse fold or a sink, "the model" for a collapse, else
  read off the faces that move (the step's ``moving_faces``): "the front flap" when,
  wherever they overlap faces that stay, they lie on the viewer's side of them, "the back
  flap" when behind, "the flap" when both or neither, "the paper" for a fold through every
  layer of the flat square and "all layers" for one through every layer later ("the
  model" only when everything moves);
* the direction is where the moving faces' area centroid goes in the viewer's frame
  (after a turn over or a rotation too): "upwards", "to the left", "down and to the
  right", … ; none when it barely moves (a squash or a sink presses the flap flat in
  place), for an unfold and for a collapse (its parts go different ways). A precrease's
  direction is the one its fold takes before the unfold.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .actions import FoldAction, Op
from .level0 import Level0Sim
from .state import FoldState

__all__ = ["caption", "captions"]

_VERBS = {
    Op.VALLEY: "valley fold",
    Op.MOUNTAIN: "mountain fold",
    Op.INSIDE_REVERSE: "inside reverse fold",
    Op.OUTSIDE_REVERSE: "outside reverse fold",
    Op.SQUASH: "squash fold",
    Op.PETAL: "petal fold",
    Op.RABBIT_EAR: "rabbit ear",
    Op.SINK: "sink",
    Op.COLLAPSE: "collapse",
    Op.PRECREASE: "fold and unfold",
    Op.UNFOLD: "unfold",
}

#: Ops that act on a point (a flap's tip), as diagrams say it.
_POINT_OPS = (Op.INSIDE_REVERSE, Op.OUTSIDE_REVERSE, Op.SINK)
_POINT = "the point"

#: Eight compass words for the direction the moving part goes (counter-clockwise from +x).
_DIRECTIONS = (
    "to the right",
    "up and to the right",
    "upwards",
    "up and to the left",
    "to the left",
    "down and to the left",
    "downwards",
    "down and to the right",
)

#: A displacement shorter than this fraction of the paper's size has no direction.
_STILL = 0.02


def caption(
    before: FoldState,
    action: FoldAction,
    after: FoldState,
    moving: Sequence[int],
    sim: Level0Sim | None = None,
) -> str:
    """The diagram caption of ``action`` taking ``before`` to ``after``; ``moving`` are the
    faces it moves (``StepResult.info["moving_faces"]``); ``sim`` folds a precrease's fold
    for its direction."""
    if action.op is Op.TURN_OVER:
        return "turn the model over"
    if action.op is Op.ROTATE:
        return f"rotate the model by {action.angle:g}°"
    if action.op is Op.STOP:
        return "done"
    moved = np.zeros(before.cp.n_faces, dtype=bool)
    moved[np.asarray(list(moving), dtype=np.int64)] = True
    part = _POINT if action.op in _POINT_OPS else _part(before, moved, action)
    if action.op is Op.COLLAPSE:
        part = "the model"
    words = [_VERBS[action.op], part]
    end = after
    if action.op is Op.PRECREASE:  # where the fold goes before it is unfolded
        fold = FoldAction.make("valley", action.edge, action.side, action.scope, 180.0)
        r = (sim or Level0Sim()).step(before.cp, before, fold)
        end = r.next_state if r.valid else after
    direction = _direction(before, end, moved)
    if direction and action.op not in (Op.UNFOLD, Op.COLLAPSE):
        words.append(direction)
    return " ".join(words)


def captions(
    states: Sequence[FoldState], actions: Sequence[FoldAction], sim: Level0Sim | None = None
) -> list[str]:
    """The caption of every step of a program (``states[k]`` → ``states[k + 1]`` by
    ``actions[k]``), replaying each step for its moving faces."""
    sim = sim or Level0Sim()
    out = []
    for k, action in enumerate(actions):
        r = sim.step(states[k].cp, states[k], action)
        moving = r.info.get("moving_faces", [])
        out.append(caption(states[k], action, states[k + 1], moving, sim))
    return out


def _part(state: FoldState, moved: np.ndarray, action: FoldAction) -> str:
    """Which part of the model moves, as a diagram says it (module docstring)."""
    if moved.all() or not moved.any():
        return "the model"
    if (
        action.scope is not None
        and action.scope.value == "all"
        and action.op
        in (
            Op.VALLEY,
            Op.MOUNTAIN,
            Op.PRECREASE,
        )
    ):
        return "the paper" if not (state.alpha != 0).any() else "all layers"
    pairs, above = state.pairs, state.above
    if len(pairs) == 0:
        return "the flap"
    a, b = moved[pairs[:, 0]], moved[pairs[:, 1]]
    mixed = a != b
    if not mixed.any():
        return "the flap"
    # +1 where the moving face of a mixed pair is above the still one (model +z), then
    # seen from the viewer's side.
    sign = np.where(a[mixed], above[mixed], -above[mixed]) * state.viewer
    if (sign > 0).all():
        return "the front flap"
    if (sign < 0).all():
        return "the back flap"
    return "the flap"


def _direction(before: FoldState, after: FoldState, moved: np.ndarray) -> str:
    """Where the moving faces' area centroid goes in the viewer's frame ('' if nowhere)."""
    cp = before.cp
    centre = cp.faces_centroid
    w = np.abs(cp.faces_area)[moved]
    if w.sum() <= 0:
        return ""
    here = [_centroid(s, centre, moved, w) for s in (before, after)]
    d = here[1] - here[0]
    if float(np.hypot(*d)) <= _STILL * cp.scale:
        return ""
    k = int(np.round(np.arctan2(d[1], d[0]) / (np.pi / 4))) % 8
    return _DIRECTIONS[k]


def _centroid(state: FoldState, centre: np.ndarray, moved: np.ndarray, w: np.ndarray) -> np.ndarray:
    m, t = state.faces_matrix[moved], state.faces_translation[moved]
    folded = np.einsum("fij,fj->fi", m, centre[moved]) + t
    return (folded * w[:, None]).sum(axis=0) / w.sum() @ state.view.T
