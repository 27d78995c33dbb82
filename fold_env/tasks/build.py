"""Build one task instance: program → Level-0 replay → grounding on G* → symmetries.

Every step of every instance is verified by Level-0 as it is built; a category whose
program does not verify raises :class:`TaskBuildError` naming the step and the reason (a
failing category is an error, never a skipped one).

The identity instance of a setting is built by replaying its line-mode program and
grounding it (:func:`~fold_env.sim.ground.ground_program`, a search over token actions).
A symmetric instance reuses that work: its crease pattern is Φ(g(G*)) and its token
program is the identity program carried through the symmetry's index map (each seed edge
to its image; ``side`` swaps when g is a mirror or the image edge runs the other way;
``rotate`` turns the other way under a mirror). That program is then *replayed* through
Level-0 on Φ(g(G*)): every step must be valid and the last state must carry Φ(g(G*))'s
labels — the simulator's equivariance is checked, not assumed. If the replay disagrees,
the symmetric line-mode program is replayed and grounded directly (``grounding`` says
which path built the instance).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..cp.canonical import SYMMETRIES, IndexMap, symmetry_map
from ..sim.actions import FoldAction, Op, Side
from ..sim.ground import GroundingError, ground_program
from ..sim.level0 import Level0Sim
from ..sim.program import run_line_program
from ..sim.state import FoldState
from .symmetry import transform_program
from .types import Category, TaskInstance

__all__ = [
    "TaskBuildError",
    "build_instance",
    "instance_id",
    "setting_key",
    "transport_actions",
]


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


def transport_actions(
    actions: Sequence[FoldAction], m: IndexMap, symmetry: str
) -> tuple[FoldAction, ...]:
    """Token actions on Φ(cp) carried to Φ(g(cp)) by the symmetry's index map ``m``."""
    mirror = bool(np.linalg.det(SYMMETRIES[symmetry]) < 0)
    n_edges = len(m.edges)
    out = []
    for a in actions:
        if a.op is Op.ROTATE and mirror and a.angle is not None:
            out.append(FoldAction.make(Op.ROTATE, angle=(360.0 - a.angle) % 360.0))
        elif a.edge is None:
            out.append(a)
        else:
            swap = mirror ^ bool(m.edges_flipped[a.edge])
            side = a.side
            if side is not None and swap:
                side = Side.RIGHT if side is Side.LEFT else Side.LEFT
            out.append(
                FoldAction.make(a.op, int(m.edges[a.edge]), side, a.scope, a.angle, n_edges=n_edges)
            )
    return tuple(out)


def _direct(
    category: Category, setting: Mapping[str, Any], symmetry: str, sim: Level0Sim
) -> TaskInstance:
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
        grounding="direct",
    )


def _transported(base: TaskInstance, symmetry: str, sim: Level0Sim) -> TaskInstance | None:
    cp, m = symmetry_map(base.cp, symmetry)
    actions = transport_actions(base.actions, m, symmetry)
    state = FoldState.initial(cp)
    states = [state]
    for a in actions:
        r = sim.step(cp, state, a)
        if not r.valid:
            return None
        state = r.next_state
        states.append(state)
    if list(state.z) != list(cp.edges_assignment):
        return None
    return TaskInstance(
        id=instance_id(base.category, base.setting, symmetry),
        category=base.category,
        tier=base.tier,
        setting=dict(base.setting),
        symmetry=symmetry,
        ood=base.ood,
        line_program=transform_program(base.line_program, symmetry),
        cp=cp,
        actions=actions,
        states=tuple(states),
        grounding="transported",
    )


_IDENTITY_CACHE: dict[tuple[str, str], TaskInstance] = {}


def build_instance(
    category: Category,
    setting: Mapping[str, Any],
    symmetry: str = "identity",
    *,
    sim: Level0Sim | None = None,
    transport: bool = True,
) -> TaskInstance:
    """Replay and ground one (setting, symmetry) of ``category`` (see the module docstring).

    ``transport=False`` always takes the direct path (replay the symmetric line-mode program
    and ground it), as the tests do to check the transported path against it.
    """
    sim = sim or Level0Sim()
    if symmetry not in SYMMETRIES:
        raise ValueError(f"unknown symmetry {symmetry!r}")
    if not transport:
        return _direct(category, setting, symmetry, sim)
    # The identity instance is built once per process and setting, whichever of the
    # setting's symmetries asks first: the data engine's shards hold a setting's
    # identity and its symmetric instances together, and building the identity for
    # itself and again as the others' base cost a second replay and grounding.
    key = (category.name, setting_key(setting))
    base = _IDENTITY_CACHE.get(key)
    if base is None or base.line_program != tuple(category.program(setting)):
        base = _direct(category, setting, "identity", sim)
        if len(_IDENTITY_CACHE) > 256:
            _IDENTITY_CACHE.clear()
        _IDENTITY_CACHE[key] = base
    if symmetry == "identity":
        return base
    inst = _transported(base, symmetry, sim)
    return inst if inst is not None else _direct(category, setting, symmetry, sim)
