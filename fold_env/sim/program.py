"""Line-mode folding programs written with paper points.

Diagrams say "fold corner A onto B along the line through P and Q". A :class:`LineStep`
says the same with points *of the paper*: the fold line runs through the folded images of
paper points ``through[0]`` and ``through[1]``; the paper point ``moving`` lies on the side
that moves; a ``flap`` fold moves the flap holding paper point ``flap`` (default: the
``moving`` point). ``op`` is valley, mountain, precrease, inside_reverse, outside_reverse
(see :mod:`fold_env.sim.reverse`), turn_over, rotate, or collapse (a compound fold —
collapse, squash, petal — given by ``creases``, paper segments with their new labels, and
a ``hold`` paper point; see :mod:`fold_env.sim.compound`). Writing steps in paper points
makes a program independent of how the model lies in front of the viewer, so the same
program runs for every symmetric variant.

:func:`run_line_program` replays a program from the blank square (or any start state)
through :meth:`Level0Sim.fold_line`, stopping at the first invalid step.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..cp.io.soup import cp_from_segments
from ..cp.pattern import CreasePattern
from .level0 import Level0Sim, StepResult
from .linefold import line_through
from .reasons import Attribution, Reason
from .state import FoldState

__all__ = ["LineStep", "ProgramRun", "folded_image", "run_line_program", "unit_square"]

Point = tuple[float, float]


def unit_square() -> CreasePattern:
    """The blank unit square, [0, 1]², as a crease pattern."""
    corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    segs = np.array([(corners[i], corners[(i + 1) % 4]) for i in range(4)], dtype=float)
    return cp_from_segments(
        segs, ["B"] * 4, metadata={"file_spec": 1.2, "frame_classes": ["creasePattern"]}
    )


@dataclass(frozen=True)
class LineStep:
    """One step of a line-mode program (see the module docstring)."""

    op: str
    through: tuple[Point, Point] | None = None
    moving: Point | None = None
    scope: str = "all"
    flap: Point | None = None
    angle: float | None = None  # rotate only
    note: str = ""
    #: collapse only: ``(p, q, label)`` paper segments (see :mod:`fold_env.sim.compound`)
    creases: tuple[tuple[Point, Point, str], ...] = ()
    hold: Point | None = None  # collapse only: a paper point whose face stays

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"op": self.op}
        for key in ("through", "moving", "flap", "angle", "note", "creases", "hold"):
            value = getattr(self, key)
            if value not in (None, "", ()):
                out[key] = value
        if self.scope != "all":
            out["scope"] = self.scope
        return out


@dataclass
class ProgramRun:
    states: list[FoldState]
    results: list[StepResult] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return all(r.valid for r in self.results)

    @property
    def final(self) -> FoldState:
        return self.states[-1]

    @property
    def failed_step(self) -> int | None:
        return next((k for k, r in enumerate(self.results) if not r.valid), None)


def folded_image(state: FoldState, point: Sequence[float]) -> np.ndarray:
    """Where a paper point lies now, in view coordinates."""
    from shapely import Point as SPoint
    from shapely.geometry import Polygon

    cp = state.cp
    p = np.asarray(point, dtype=float)
    tol = 1e-9 * cp.scale
    sp = SPoint(*p)
    for f, cyc in enumerate(cp.faces_vertices):
        if Polygon(cp.vertices_coords[list(cyc)]).distance(sp) <= tol:
            folded = state.faces_matrix[f] @ p + state.faces_translation[f]
            return folded @ state.view.T
    raise ValueError(f"paper point {tuple(p)} is not on the paper")


def step_line(state: FoldState, step: LineStep) -> list[object]:
    """The ``[[ux, uy], d]`` view-frame line of a step, oriented so ``moving`` has u·x > d."""
    if step.through is None or step.moving is None:
        raise ValueError(f"{step.op} needs 'through' and 'moving' points")
    p, q = (folded_image(state, x) for x in step.through)
    if np.hypot(*(q - p)) <= 1e-9 * state.cp.scale:
        raise ValueError(f"the points {step.through} land on the same spot: they define no line")
    m = folded_image(state, step.moving)
    n, d = line_through(p, q)
    side = float(n @ m - d)
    if abs(side) <= 1e-9 * state.cp.scale:
        raise ValueError(f"the moving point {step.moving} lies on the fold line")
    if side < 0:
        n, d = -n, -d
    return [n.tolist(), d]


def run_line_program(
    steps: Sequence[LineStep], start: FoldState | None = None, *, sim: Level0Sim | None = None
) -> ProgramRun:
    """Replay a program; stops at the first invalid step (its result is kept)."""
    sim = sim or Level0Sim()
    state = start if start is not None else FoldState.initial(unit_square())
    run = ProgramRun(states=[state])
    for step in steps:
        if step.op == "turn_over":
            result = sim.step(state.cp, state, "turn_over - - - -")
        elif step.op == "rotate":
            result = sim.step(state.cp, state, f"rotate - - - {step.angle:g}")
        elif step.op == "collapse":
            if step.hold is None or not step.creases:
                result = sim.reject(
                    state,
                    Reason.PRECONDITION,
                    Attribution(message="collapse needs 'creases' and a 'hold' point"),
                )
                run.results.append(result)
                return run
            result = sim.collapse_line(state, step.creases, hold=step.hold)
        else:
            try:
                line = step_line(state, step)
            except ValueError as exc:
                result = sim.reject(state, Reason.PRECONDITION, Attribution(message=str(exc)))
                run.results.append(result)
                return run
            result = sim.fold_line(
                state,
                line,
                op=step.op,
                scope=step.scope,
                flap_paper_point=(step.flap or step.moving) if step.scope == "flap" else None,
            )
        run.results.append(result)
        if not result.valid:
            return run
        state = result.next_state
        run.states.append(state)
    return run
