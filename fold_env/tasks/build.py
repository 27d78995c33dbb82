"""Build one task instance: program → symmetry → Level-0 replay → grounding on G*.

Every step of every instance is verified by Level-0 as it is built; a category whose
program does not verify raises :class:`TaskBuildError` naming the step and the reason (a
failing category is an error, never a skipped one).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..sim.ground import GroundingError, ground_program
from ..sim.level0 import Level0Sim
from ..sim.program import run_line_program
from .symmetry import transform_program
from .types import Category, TaskInstance

__all__ = ["TaskBuildError", "build_instance", "instance_id", "setting_key"]


class TaskBuildError(RuntimeError):
    """An instance's program does not verify or cannot be grounded."""

    def __init__(self, instance: str, step: int | None, message: str) -> None:
        self.instance = instance
        self.step = step
        where = f" step {step}" if step is not None else ""
        super().__init__(f"{instance}{where}: {message}")


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def setting_key(setting: Mapping[str, Any]) -> str:
    """``name=value,...`` in parameter order (``-`` for a category without parameters)."""
    return ",".join(f"{k}={_fmt(v)}" for k, v in setting.items()) or "-"


def instance_id(category: str, setting: Mapping[str, Any], symmetry: str) -> str:
    """The stable id ``category/setting/symmetry``, e.g. ``crane/neck=long/rot90``."""
    return f"{category}/{setting_key(setting)}/{symmetry}"


def build_instance(
    category: Category,
    setting: Mapping[str, Any],
    symmetry: str = "identity",
    *,
    sim: Level0Sim | None = None,
) -> TaskInstance:
    """Replay and ground one (setting, symmetry) of ``category``."""
    sim = sim or Level0Sim()
    iid = instance_id(category.name, setting, symmetry)
    steps = transform_program(category.program(setting), symmetry)
    run = run_line_program(steps, sim=sim)
    if not run.valid:
        k = run.failed_step
        r = run.results[k] if k is not None else None
        detail = (
            f"{r.reason.value}: {r.info['attribution'].get('message', '')}"
            if r is not None
            else "invalid"
        )
        raise TaskBuildError(iid, k, f"line-mode step is invalid ({detail})")
    try:
        grounded = ground_program(run, sim=sim)
    except GroundingError as exc:
        raise TaskBuildError(iid, exc.step, f"cannot be grounded: {exc}") from exc
    return TaskInstance(
        id=iid,
        category=category.name,
        tier=category.tier,
        setting=dict(setting),
        symmetry=symmetry,
        ood=category.is_ood(setting),
        line_program=steps,
        cp=grounded.cp,
        actions=grounded.actions,
        states=grounded.states,
    )
