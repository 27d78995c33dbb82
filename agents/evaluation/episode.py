"""One evaluation episode: an agent folds one task from one prompt, checked by Level-0.

The loop is the env's, without the env's observation work: the agent is reset with the
task and the prompt, then asked for an action per state; Level-0 answers each one; a
valid action advances the state, an invalid one is a no-op that is recorded with its
reason (and counts against Step-Valid). The episode ends at ``stop`` or after
``max_steps`` proposed actions. The record is plain JSON (one line of the harness's
``episodes.jsonl``).
"""

from __future__ import annotations

import hashlib
import time
from functools import lru_cache
from typing import Any

import numpy as np

from fold_env.envs.origami.reward import goal_distance
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim

from ..base import Agent
from .metrics import episode_metrics

__all__ = ["episode_seed", "expert_affected", "run_episode"]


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
    """Fold ``task`` with ``agent`` from ``prompt`` (``{"id", "instance", "text"}``)."""
    sim = sim or Level0Sim()
    t0 = time.perf_counter()
    agent.reset(task, prompt["text"], seed)
    state = task.start
    actions: list[FoldAction] = []
    valid: list[bool] = []
    reasons: list[str] = []
    traces: list[dict[str, Any]] = []
    affected = np.zeros(task.cp.n_edges, dtype=bool)
    for _ in range(max_steps):
        decision = agent.act(state)
        action = decision.action
        result = sim.step(task.cp, state, action)
        actions.append(action)
        valid.append(bool(result.valid))
        reasons.append(result.reason.value)
        traces.append(decision.trace)
        if result.valid:
            affected |= np.asarray(result.mask, dtype=bool)
            state = result.next_state
        if action.op is Op.STOP:
            break
    d = goal_distance(state.alpha, task.target_alpha, task.creases)
    m = episode_metrics(
        actions, valid, affected, task.expert_actions or (), expert_affected(task), d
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
        "actions": [a.to_text() for a in actions],
        "valid": valid,
        "reasons": reasons,
        "stopped": bool(actions and actions[-1].op is Op.STOP),
        "final_state_hash": state.evolve(t=0).key.hex()[:32],
        **m,
        "seconds": round(time.perf_counter() - t0, 4),
        "trace": traces,
    }
