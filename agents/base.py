"""What every agent is: it is told the task, then asked for one action per state.

An agent (the Learn2Fold planner, its ablations, the baselines) implements
:class:`Agent`: ``reset(task, prompt, seed)`` at the start of an episode and
``act(state) -> Decision`` for each state; the :class:`Decision` carries the chosen
:class:`~fold_env.sim.actions.FoldAction` and a trace (candidates, scores, rejections
with reasons) that the harness logs and the state cards draw. An agent whose output is
not an action at all (a language model's reply that does not parse) answers
``Decision(None, {"parse_error": ...})``: the harness records an invalid step with reason
``bad_token``, as the env does for a malformed action. The harness
(:mod:`agents.evaluation`) runs agents on OrigamiCode prompts; :func:`act_on_env` runs one
step of an agent on a live ``Origami-v0`` env.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import FoldAction
from fold_env.sim.state import FoldState

__all__ = ["Agent", "Decision", "act_on_env"]


@dataclass
class Decision:
    """An agent's answer for one state: the action and what led to it (JSON-ready).

    ``action`` is None when the agent produced no action (its output did not parse; the
    trace's ``"parse_error"`` says why): an invalid step with reason ``bad_token``.
    """

    action: FoldAction | None
    trace: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Agent(Protocol):
    name: str

    def reset(self, task: EnvTask, prompt: str, seed: int) -> None: ...

    def act(self, state: FoldState) -> Decision: ...


def act_on_env(agent: Agent, env: Any) -> tuple[np.ndarray, Decision]:
    """One decision of ``agent`` on an ``Origami-v0`` env (wrapped or not): its action as
    the env's MultiDiscrete vector, and the decision. Call ``agent.reset(env.unwrapped.task,
    prompt, seed)`` after each ``env.reset``."""
    base = env.unwrapped
    decision = agent.act(base.state)
    if decision.action is None:  # not an action: a vector the env answers with bad_token
        return np.full(5, -1, dtype=np.int64), decision
    return base.encode_action(decision.action), decision
