"""The methods that ship with the project, registered with the harness.

Each factory imports its agent only when called, so listing methods stays cheap.
"""

from __future__ import annotations

from typing import Any

from ..base import Agent
from .registry import register_method


def _random(options: dict[str, Any]) -> Agent:
    from ..random_agent import RandomAgent

    return RandomAgent()


register_method("random", _random, "uniform over the exact valid actions of each state")


class ExpertReplay:
    """The oracle: replays the task's reference token program (then ``stop``). It is the
    harness's sanity check and the tables' upper bound, never a result of a method."""

    name = "expert"

    def reset(self, task: Any, prompt: str, seed: int) -> None:
        self._actions = list(task.expert_actions or ())
        self._k = 0

    def act(self, state: Any) -> Any:
        from fold_env.sim.actions import FoldAction

        from ..base import Decision

        k, self._k = self._k, self._k + 1
        action = self._actions[k] if k < len(self._actions) else FoldAction.make("stop")
        return Decision(action, {"step": k})


def _expert(options: dict[str, Any]) -> Agent:
    return ExpertReplay()


register_method("expert", _expert, "oracle: replays the reference program (an upper bound)")


def _planner(mode: str):
    def make(options: dict[str, Any]) -> Agent:
        from ..mpc import make_planner

        return make_planner(mode)

    return make


register_method("full", _planner("full"), "Learn2Fold: proposer + Level-0 filter + world model")
register_method("lm_wm", _planner("lm_wm"), "ablation: proposer + world model, no Level-0")
register_method("lm", _planner("lm"), "ablation: the proposer's most likely action alone")
