"""Folding programs as data: parse them, replay them, record the episode.

Two program forms, as ``learn2fold fold`` reads them from JSON:

* token programs — a list of actions (JSON objects or text, :mod:`fold_env.sim.actions`),
  replayed on a fixed crease pattern with :meth:`Level0Sim.step`;
* line-mode programs — a list of steps, either paper-point :class:`LineStep` dicts
  (``{"op", "through", "moving", "scope", "flap"}``) or Line-Folder style
  :class:`LineFoldStep` dicts (``{"op", "line": [[ux, uy], d], "scope", "flap_point"}``),
  replayed from a start state with :meth:`Level0Sim.fold_line`.

Malformed programs raise :class:`ProgramError` (a ``FormatError``) naming the step.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..cp.errors import FormatError
from ..cp.pattern import CreasePattern
from .actions import ROTATE_BINS, ActionParseError, FoldAction
from .level0 import Level0Sim, StepResult
from .program import LineStep, step_line
from .reasons import Attribution, Reason
from .state import FoldState

__all__ = [
    "LINE_OPS",
    "Episode",
    "LineFoldStep",
    "ProgramError",
    "line_step_from_dict",
    "parse_line_program",
    "parse_token_program",
    "record_line_episode",
    "record_token_episode",
]

Point = tuple[float, float]


class ProgramError(FormatError):
    """A folding program that cannot be read: not JSON, wrong structure, a bad step."""


def _num(x: float) -> float | int:
    return int(x) if float(x).is_integer() else x


@dataclass(frozen=True)
class LineFoldStep:
    """A Line-Folder style line-mode step: ``line = [[ux, uy], d]`` in the view frame, the
    paper with u·x > d moves; a flap fold names the flap by a view point (the top layer
    there) or a paper point. Also ``turn_over`` and ``rotate`` (``angle``)."""

    op: str
    line: tuple[Point, float] | None = None
    scope: str = "all"
    flap_point: Point | None = None
    flap_paper_point: Point | None = None
    angle: float | None = None
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"op": self.op}
        if self.line is not None:
            out["line"] = [list(self.line[0]), self.line[1]]
        if self.scope != "all":
            out["scope"] = self.scope
        for key in ("flap_point", "flap_paper_point"):
            value = getattr(self, key)
            if value is not None:
                out[key] = list(value)
        if self.angle is not None:
            out["angle"] = _num(self.angle)
        if self.note:
            out["note"] = self.note
        return out


#: Line-mode ops.
LINE_OPS = (
    "valley",
    "mountain",
    "precrease",
    "inside_reverse",
    "outside_reverse",
    "turn_over",
    "rotate",
)


def _point(value: Any, what: str) -> Point:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or not all(_is_number(x) for x in value)
    ):
        raise ValueError(f"{what} must be a point [x, y] of finite numbers, got {value!r}")
    return (float(value[0]), float(value[1]))


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_keys(data: Mapping[str, Any], allowed: set[str]) -> None:
    unknown = set(data) - allowed
    if unknown:
        raise ValueError(
            f"unknown key(s) {', '.join(sorted(map(str, unknown)))} "
            f"(expected {', '.join(sorted(allowed))})"
        )


def line_step_from_dict(data: Any) -> LineStep | LineFoldStep:
    """Parse one line-mode step (the inverse of ``LineStep.to_dict`` and
    :meth:`LineFoldStep.to_dict`). Raises ValueError naming the problem.

    * paper points (:class:`LineStep`): ``{"op", "through": [[x, y], [x, y]], "moving":
      [x, y], "scope": "all" | "flap", "flap": [x, y]}``;
    * Line-Folder style (:class:`LineFoldStep`): ``{"op", "line": [[ux, uy], d], "scope",
      "flap_point": [x, y]}`` (view coordinates) or ``"flap_paper_point"``;
    * ``{"op": "turn_over"}``, ``{"op": "rotate", "angle": 90}`` (multiples of 45).
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"a line-mode step must be a JSON object, got {type(data).__name__}")
    op = data.get("op")
    if op not in LINE_OPS:
        raise ValueError(f"op must be one of {', '.join(LINE_OPS)}, got {op!r}")
    note = data.get("note", "")
    if not isinstance(note, str):
        raise ValueError("note must be a string")
    if op == "turn_over":
        _check_keys(data, {"op", "note"})
        return LineStep("turn_over", note=note)
    if op == "rotate":
        _check_keys(data, {"op", "angle", "note"})
        angle = data.get("angle")
        if not _is_number(angle) or float(angle) not in ROTATE_BINS:
            raise ValueError(f"rotate needs an angle in {', '.join(f'{b:g}' for b in ROTATE_BINS)}")
        return LineStep("rotate", angle=float(angle), note=note)
    scope = data.get("scope", "all")
    if scope not in ("all", "flap"):
        raise ValueError(f"scope must be 'all' or 'flap', got {scope!r}")
    if "line" in data:
        _check_keys(data, {"op", "line", "scope", "flap_point", "flap_paper_point", "note"})
        line = data["line"]
        if not isinstance(line, (list, tuple)) or len(line) != 2 or not _is_number(line[1]):
            raise ValueError(f"line must be [[ux, uy], d], got {line!r}")
        u = _point(line[0], "the line's normal")
        if math.hypot(*u) == 0 or not math.isfinite(math.hypot(*u)):
            raise ValueError("the line's normal must be non-zero")
        fp = data.get("flap_point")
        fpp = data.get("flap_paper_point")
        if scope == "flap" and (fp is None) == (fpp is None):
            raise ValueError("a flap fold needs exactly one of flap_point, flap_paper_point")
        if scope == "all" and (fp is not None or fpp is not None):
            raise ValueError("flap_point / flap_paper_point need scope 'flap'")
        return LineFoldStep(
            op,
            line=(u, float(line[1])),
            scope=scope,
            flap_point=None if fp is None else _point(fp, "flap_point"),
            flap_paper_point=None if fpp is None else _point(fpp, "flap_paper_point"),
            note=note,
        )
    if "through" in data:
        _check_keys(data, {"op", "through", "moving", "scope", "flap", "note"})
        through = data["through"]
        if not isinstance(through, (list, tuple)) or len(through) != 2:
            raise ValueError(f"through must be two points [[x, y], [x, y]], got {through!r}")
        if "moving" not in data:
            raise ValueError("a paper-point step needs 'moving' (a paper point on the moving side)")
        flap = data.get("flap")
        if flap is not None and scope != "flap":
            raise ValueError("'flap' needs scope 'flap'")
        return LineStep(
            op,
            through=(_point(through[0], "through[0]"), _point(through[1], "through[1]")),
            moving=_point(data["moving"], "moving"),
            scope=scope,
            flap=None if flap is None else _point(flap, "flap"),
            note=note,
        )
    raise ValueError(
        f"a {op} step needs 'line' ([[ux, uy], d]) or 'through' and 'moving' (paper points)"
    )


def _program_list(data: Any, source: str | None) -> list[Any]:
    if isinstance(data, (str, bytes)):
        try:
            data = json.loads(data)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ProgramError(f"the program is not valid JSON ({exc})", source=source) from None
    if isinstance(data, Mapping) and "steps" in data:
        data = data["steps"]
    if not isinstance(data, list):
        raise ProgramError(
            "a program must be a JSON list of steps (or an object with 'steps')", source=source
        )
    return data


def parse_token_program(
    data: Any, *, n_edges: int | None = None, source: str | None = None
) -> list[FoldAction]:
    """Token actions from a program: a JSON list (or its text) whose entries are action
    objects, text strings (``"valley e17 left all 180"``) or 5-integer vectors."""
    out = []
    for k, entry in enumerate(_program_list(data, source), start=1):
        try:
            out.append(_parse_action(entry, n_edges))
        except ActionParseError as exc:
            raise ProgramError(str(exc), source=source, element=("step", k)) from None
    return out


def _parse_action(entry: Any, n_edges: int | None) -> FoldAction:
    if isinstance(entry, FoldAction):
        return FoldAction.from_dict(entry.to_dict(), n_edges=n_edges)
    if isinstance(entry, Mapping):
        return FoldAction.from_dict(dict(entry), n_edges=n_edges)
    if isinstance(entry, str):
        text = entry.strip()
        if text.startswith("{"):
            return FoldAction.from_json(text, n_edges=n_edges)
        return FoldAction.from_text(text, n_edges=n_edges)
    if isinstance(entry, (list, tuple)):
        return FoldAction.from_vector(entry, n_edges=n_edges)
    raise ActionParseError(
        f"a step must be an action object, text or vector, got {type(entry).__name__}"
    )


def parse_line_program(data: Any, *, source: str | None = None) -> list[LineStep | LineFoldStep]:
    """Line-mode steps from a program (see :func:`line_step_from_dict`)."""
    out = []
    for k, entry in enumerate(_program_list(data, source), start=1):
        try:
            out.append(line_step_from_dict(entry))
        except ValueError as exc:
            raise ProgramError(str(exc), source=source, element=("step", k)) from None
    return out


@dataclass
class Episode:
    """A recorded run: ``states[0]`` the start, ``states[i]`` after ``actions[i]``
    (``actions[0]`` is None). ``results`` has one entry per attempted step; the run stops
    at the first invalid one (kept as the last result) or after ``stop``."""

    states: list[FoldState]
    actions: list[dict[str, Any] | None]
    results: list[StepResult] = field(default_factory=list)
    stopped: bool = False

    @property
    def valid(self) -> bool:
        return all(r.valid for r in self.results)

    @property
    def failed_step(self) -> int | None:
        """1-based index of the invalid step, if any."""
        return next((k for k, r in enumerate(self.results, start=1) if not r.valid), None)

    @property
    def final(self) -> FoldState:
        return self.states[-1]


def record_token_episode(
    cp: CreasePattern,
    actions: Sequence[Any],
    *,
    start: FoldState | None = None,
    sim: Level0Sim | None = None,
) -> Episode:
    """Replay token actions on ``cp`` with :meth:`Level0Sim.step`."""
    sim = sim or Level0Sim()
    state = start if start is not None else FoldState.initial(cp)
    ep = Episode(states=[state], actions=[None])
    for action in actions:
        result = sim.step(cp, state, action)
        ep.results.append(result)
        if not result.valid:
            break
        state = result.next_state
        ep.states.append(state)
        ep.actions.append(_parse_action(action, cp.n_edges).to_dict())
        if result.done:
            ep.stopped = True
            break
    return ep


def _line_result(sim: Level0Sim, state: FoldState, step: LineStep | LineFoldStep) -> StepResult:
    if step.op == "turn_over":
        return sim.step(state.cp, state, "turn_over - - - -")
    if step.op == "rotate":
        return sim.step(state.cp, state, f"rotate - - - {step.angle:g}")
    if isinstance(step, LineFoldStep):
        return sim.fold_line(
            state,
            [list(step.line[0]), step.line[1]] if step.line is not None else None,
            op=step.op,
            scope=step.scope,
            flap_point=step.flap_point,
            flap_paper_point=step.flap_paper_point,
        )
    try:
        line = step_line(state, step)
    except ValueError as exc:
        return sim.reject(state, Reason.PRECONDITION, Attribution(message=str(exc)))
    return sim.fold_line(
        state,
        line,
        op=step.op,
        scope=step.scope,
        flap_paper_point=(step.flap or step.moving) if step.scope == "flap" else None,
    )


def record_line_episode(
    steps: Sequence[LineStep | LineFoldStep],
    *,
    start: FoldState | None = None,
    sim: Level0Sim | None = None,
) -> Episode:
    """Replay line-mode steps (from the blank unit square unless ``start`` is given)."""
    from .program import unit_square

    sim = sim or Level0Sim()
    state = start if start is not None else FoldState.initial(unit_square())
    ep = Episode(states=[state], actions=[None])
    for step in steps:
        result = _line_result(sim, state, step)
        ep.results.append(result)
        if not result.valid:
            break
        state = result.next_state
        ep.states.append(state)
        ep.actions.append(step.to_dict())
    return ep
