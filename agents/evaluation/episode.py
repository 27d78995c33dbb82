"""One evaluation episode: an agent folds one task from one prompt, checked by Level-0.

The loop is the env's, without the env's observation work: the agent is reset with the
task and the prompt, then asked for an action per state; Level-0 answers each one; a
valid action advances the state, an invalid one is a no-op that is recorded with its
reason (and counts against Step-Valid). A decision without an action (an output that did
not parse, ``Decision(None, {"parse_error": ...})``) is an invalid step with reason
``bad_token``, recorded as ``null`` in ``actions``. The episode ends at ``stop`` or after
``max_steps`` proposed actions. The record is plain JSON (one line of the harness's
``episodes.jsonl``).
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from fold_env.envs.origami.reward import goal_distance
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim, StepResult
from fold_env.sim.reasons import Attribution, Reason
from fold_env.sim.state import FoldState

from ..base import Agent, Decision
from .metrics import episode_metrics

__all__ = ["Rollout", "episode_seed", "expert_affected", "rollout", "run_episode"]


def episode_seed(prompt_id: str, run: int, base_seed: int = 0) -> int:
    """The seed of one (prompt, run): a stable hash, so reruns and resumes repeat."""
    h = hashlib.sha256(f"{base_seed}:{prompt_id}:{run}".encode()).digest()
    return int.from_bytes(h[:4], "big")


@lru_cache(maxsize=256)
def _expert_affected_cached(task_id: str, task: EnvTask) -> np.ndarray:
    sim = Level0Sim()
    state = task.start
    out = np.zeros(task.cp.n_edges, dtype=bool)
    for a in task.expert_actions or ():
        r = sim.step(task.cp, state, a)
        if not r.valid:
            raise RuntimeError(f"{task_id}: the expert program fails at {a.to_text()}")
        out |= np.asarray(r.mask, dtype=bool)
        state = r.next_state
    out.setflags(write=False)
    return out


def expert_affected(task: EnvTask) -> np.ndarray:
    """The union of the simulator's affected masks along the task's expert program."""
    return _expert_affected_cached(task.id, task)


@dataclass
class Rollout:
    """What one episode did: the proposed actions with Level-0's verdicts (None where the
    agent's output was not an action: reason ``bad_token``), the agent's traces, the
    states it went through (the start and one per valid step), and the union of the
    affected masks."""

    actions: list[FoldAction | None]
    valid: list[bool]
    reasons: list[str]
    traces: list[dict[str, Any]]
    states: list[FoldState]
    affected: np.ndarray

    @property
    def final(self) -> FoldState:
        return self.states[-1]


def rollout(
    agent: Agent,
    task: EnvTask,
    prompt: str,
    *,
    seed: int,
    max_steps: int,
    sim: Level0Sim | None = None,
    on_step: Callable[[int, Decision, StepResult], None] | None = None,
) -> Rollout:
    """Run ``agent`` on ``task`` until it stops or has proposed ``max_steps`` actions."""
    sim = sim or Level0Sim()
    agent.reset(task, prompt, seed)
    state = task.start
    out = Rollout([], [], [], [], [state], np.zeros(task.cp.n_edges, dtype=bool))
    for k in range(max_steps):
        decision = agent.act(state)
        action = decision.action
        if action is None:  # the agent's output was not an action: bad_token, nothing runs
            why = str(decision.trace.get("parse_error", "the agent returned no action"))
            result = sim.reject(state, Reason.BAD_TOKEN, Attribution(message=why))
        else:
            result = sim.step(task.cp, state, action)
        out.actions.append(action)
        out.valid.append(bool(result.valid))
        out.reasons.append(result.reason.value)
        out.traces.append(decision.trace)
        if on_step is not None:
            on_step(k, decision, result)
        if action is None:
            continue
        if result.valid:
            out.affected |= np.asarray(result.mask, dtype=bool)
            if action.op is not Op.STOP:
                state = result.next_state
                out.states.append(state)
        if action.op is Op.STOP:
            break
    return out


def run_episode(
    agent: Agent,
    task: EnvTask,
    prompt: dict[str, str],
    *,
    run: int,
    seed: int,
    max_steps: int,
    method: str,
    sim: Level0Sim | None = None,
) -> dict[str, Any]:
    """Fold ``task`` with ``agent`` from ``prompt`` (``{"id", "instance", "text"}``): the
    harness's JSON record of the episode."""
    t0 = time.perf_counter()
    ro = rollout(agent, task, prompt["text"], seed=seed, max_steps=max_steps, sim=sim)
    state = ro.final
    d = goal_distance(state.alpha, task.target_alpha, task.creases)
    m = episode_metrics(
        ro.actions, ro.valid, ro.affected, task.expert_actions or (), expert_affected(task), d
    )
    return {
        "method": method,
        "prompt_id": prompt["id"],
        "prompt": prompt["text"],
        "instance": task.id,
        "category": task.category,
        "tier": task.tier,
        "run": run,
        "seed": seed,
        "actions": [None if a is None else a.to_text() for a in ro.actions],
        "valid": ro.valid,
        "reasons": ro.reasons,
        "stopped": bool(ro.actions and ro.actions[-1] is not None and ro.actions[-1].op is Op.STOP),
        "final_state_hash": state.evolve(t=0).key.hex()[:32],
        **m,
        "seconds": round(time.perf_counter() - t0, 4),
        "trace": ro.traces,
    }
