"""Crease pattern in, verified folding sequence out: the full agent on one task.

:func:`solve` runs a planner (default: the full Learn2Fold planner on the shipped
checkpoints) on one :class:`~fold_env.envs.origami.types.EnvTask` — an OrigamiCode
instance, or a user's flat-foldable CP whose target is its own M/V labels folded flat
(:func:`user_task`) — and returns every proposed action with Level-0's verdict, the
states, and the episode's figures. :func:`write_outputs` exports what a person wants of
it: the multi-frame FOLD episode (Origami Simulator and Rabbit Ear open it), the token
program as JSON (``learn2fold fold CP --program P`` replays it), an animated GIF of the
3-D folding and a strip of state cards.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fold_env.cp.io.atomic import atomic_write_text
from fold_env.envs.origami.generator import TaskGenerator
from fold_env.envs.origami.reward import goal_distance
from fold_env.envs.origami.specs import SpaceSpec
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import Op

from .evaluation.episode import Rollout, rollout

__all__ = ["USER_CP_PLANNER", "SolveReport", "solve", "user_task", "write_outputs"]

#: Proposed actions allowed for a task with no reference program (a user's CP).
DEFAULT_MAX_STEPS = 48
#: The planner's settings for a task with no reference program: a CP unlike OrigamiCode's,
#: whose right moves are often not among the proposer's likeliest, so the plan search also
#: tries the line folds along the creases still off target, with a larger budget.
USER_CP_PLANNER = ("search_line_folds=true", "search_budget=300")
_UNCAPPED = SpaceSpec(n_max=1 << 20, e_max=1 << 20)


@dataclass
class SolveReport:
    task: EnvTask
    prompt: str
    rollout: Rollout
    goal_dist: float
    seconds: float

    @property
    def success(self) -> bool:
        return self.goal_dist == 0.0

    @property
    def step_valid(self) -> float:
        v = self.rollout.valid
        return sum(v) / len(v) if v else 1.0

    @property
    def executed(self) -> list[Any]:
        """The valid actions, in order (the folding sequence; ``stop`` left out)."""
        return [
            a
            for a, ok in zip(self.rollout.actions, self.rollout.valid, strict=True)
            if ok and a.op is not Op.STOP
        ]

    def instructions(self) -> list[str]:
        """The folding sequence as diagram captions, one per executed action
        (:func:`fold_env.sim.caption.captions`)."""
        from fold_env.sim.caption import captions

        actions = self.executed
        return captions(self.rollout.states[: len(actions) + 1], actions)

    def summary(self) -> dict[str, Any]:
        return {
            "task": self.task.id,
            "success": self.success,
            "steps": len(self.executed),
            "proposed": len(self.rollout.actions),
            "goal_dist": round(self.goal_dist, 4),
            "step_valid": round(self.step_valid, 4),
            "seconds": round(self.seconds, 3),
        }


def user_task(path: str | Path) -> EnvTask:
    """The task of a user's CP file: fold it flat along its own M/V labels."""
    return TaskGenerator(_UNCAPPED, cp=path).pick(None)  # type: ignore[arg-type]


def solve(
    task: EnvTask,
    *,
    prompt: str = "Fold this crease pattern flat.",
    agent: Any = None,
    seed: int = 0,
    max_steps: int | None = None,
    on_step: Any = None,
) -> SolveReport:
    """Fold ``task`` with ``agent`` (default: the full planner, with
    :data:`USER_CP_PLANNER` for a task that has no reference program); see the module
    docstring."""
    if agent is None:
        from .mpc import make_planner

        agent = make_planner("full", overrides=() if task.expert_actions else USER_CP_PLANNER)
    if max_steps is None:
        n = len(task.expert_actions or ())
        max_steps = n + 8 if n else DEFAULT_MAX_STEPS
    t0 = time.perf_counter()
    ro = rollout(agent, task, prompt, seed=seed, max_steps=max_steps, on_step=on_step)
    d = goal_distance(ro.final.alpha, task.target_alpha, task.creases)
    return SolveReport(task, prompt, ro, d, time.perf_counter() - t0)


def write_outputs(
    report: SolveReport,
    *,
    fold: str | Path | None = None,
    program: str | Path | None = None,
    gif: str | Path | None = None,
    cards: str | Path | None = None,
) -> list[Path]:
    """Write the requested exports of a solved episode; returns the paths written."""
    written = []
    actions = report.executed
    states = report.rollout.states
    if fold is not None:
        from fold_env.sim.episode import save_episode_fold

        save_episode_fold(fold, states, actions, title=f"learn2fold solve: {report.task.id}")
        written.append(Path(fold))
    if program is not None:
        text = json.dumps([a.to_dict() for a in actions], indent=1) + "\n"
        atomic_write_text(Path(program), text)
        written.append(Path(program))
    if gif is not None:
        from fold_env.render.episode import save_episode

        save_episode(states, gif, actions=actions, title=report.task.id)
        written.append(Path(gif))
    if cards is not None:
        _cards(report, Path(cards))
        written.append(Path(cards))
    return written


def _cards(report: SolveReport, path: Path, *, per_row: int = 6) -> None:
    import io

    import numpy as np
    from matplotlib.image import imsave

    from fold_env.cp.io.atomic import atomic_write_bytes
    from fold_env.render.card import state_card

    states = report.rollout.states
    labels = [None, *report.executed]
    imgs = [
        state_card(s, a, "ok" if a is not None else None, 320, 160)
        for s, a in zip(states, labels, strict=True)
    ]
    while len(imgs) % per_row:
        imgs.append(np.full_like(imgs[0], 255))
    rows = [np.concatenate(imgs[i : i + per_row], axis=1) for i in range(0, len(imgs), per_row)]
    buf = io.BytesIO()
    imsave(buf, np.concatenate(rows, axis=0), format="png")
    atomic_write_bytes(path, buf.getvalue())
