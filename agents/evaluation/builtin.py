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

        return make_planner(mode, overrides=options.get("mpc", ()))

    return make


register_method("full", _planner("full"), "Learn2Fold: proposer + Level-0 filter + world model")
register_method("lm_wm", _planner("lm_wm"), "ablation: proposer + world model, no Level-0")
register_method("lm", _planner("lm"), "ablation: the proposer's most likely action alone")


def _rl(algo: str):
    def make(options: dict[str, Any]) -> Agent:
        from ..rl.agent import RLAgent

        agent = RLAgent(algo, checkpoints=options.get("rl_checkpoints"))
        agent.check_checkpoints()  # every tier's policy, or the commands that train them
        return agent

    return make


register_method("ppo", _rl("ppo"), "baseline: PPO tier policy (SB3, graph extractor), greedy")
register_method(
    "maskable_ppo",
    _rl("maskable_ppo"),
    "baseline: MaskablePPO tier policy (sb3-contrib, factorized masks), greedy",
)


def _rollback(options: dict[str, Any]) -> Agent:
    from ..rollback import make_rollback

    return make_rollback()


register_method(
    "rollback",
    _rollback,
    "baseline: BrickGPT-style rejection sampling and rollback on the proposer",
)


def _llm(options: dict[str, Any]) -> Agent:
    from ..llm.agent import make_llm

    return make_llm(options)


register_method("llm", _llm, "baseline: a prompted LLM (--llm-url, --llm-model; key from env)")
