"""The harness agent of the RL baselines: a trained tier policy's greedy action per state.

For each task the agent takes the policy of the task's tier (``task.tier``; a user's CP,
which has none, gets the first tier whose caps it fits), builds the acting env of that
policy's config (:func:`~agents.rl.envs.make_task_env`: the same caps, op vocabulary,
angles and goal conditioning as in training) and, at every state, restores it there
(``set_state``, with the step counter the harness is at, so the t/T feature matches) and
asks the policy for its deterministic action — with the factorized action mask for
``maskable_ppo``, without one for ``ppo``. A policy action that names no action of this
CP (an edge slot past the CP's edges, which plain PPO can pick) is returned as
``Decision(None, ...)``: the harness counts it as an invalid step with reason
``bad_token``, as the env would.

Checkpoints are looked up, in order, in ``options["rl_checkpoints"]`` (a folder holding
``<algo>-<tier>.safetensors`` or ``<algo>-<tier>/model.safetensors``), the shipped
``agents/rl/checkpoints/`` and ``runs/rl/<algo>-<tier>/model.safetensors`` (where
``learn2fold train rl`` writes by default). A missing policy is an error naming the command
that trains it: an evaluation never silently scores a tier without its policy.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fold_env.envs.origami.env import EnvSnapshot
from fold_env.envs.origami.specs import CapExceededError
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.state import FoldState
from fold_env.tasks.types import TIERS

from ..base import Decision
from .config import RLConfig
from .envs import AngleSubset, decode, make_task_env

__all__ = ["SHIPPED_DIR", "RLAgent", "find_checkpoint"]

SHIPPED_DIR = Path(__file__).resolve().parent / "checkpoints"


def find_checkpoint(algo: str, tier: str, where: str | Path | None = None) -> Path:
    """The checkpoint of ``algo``'s ``tier`` policy (see the module docstring)."""
    name = f"{algo}-{tier}"
    places = []
    if where:
        places += [Path(where) / f"{name}.safetensors", Path(where) / name / "model.safetensors"]
    places += [SHIPPED_DIR / f"{name}.safetensors", Path("runs/rl") / name / "model.safetensors"]
    for p in places:
        if p.exists():
            return p
    raise FileNotFoundError(
        f"no {algo} policy for the {tier} tier (looked in {', '.join(map(str, places))}); "
        f"train it with: learn2fold train rl --algo {algo} --tier {tier}"
    )


class RLAgent:
    """A PPO / MaskablePPO tier policy as an :class:`~agents.base.Agent`."""

    def __init__(
        self,
        algo: str,
        *,
        checkpoints: str | Path | None = None,
        device: str = "cpu",
        threads: int = 1,
    ) -> None:
        self.name = algo
        self.algo = algo
        self._where = checkpoints
        self._device = device
        self._threads = threads
        self._policies: dict[str, tuple[Any, RLConfig, dict, Path]] = {}
        self._env: AngleSubset | None = None
        self._current: tuple[Any, RLConfig, dict, Path] | None = None
        self._k = 0

    def check_checkpoints(self) -> list[Path]:
        """Every tier's checkpoint (``FileNotFoundError`` naming the commands that train
        the missing ones): the harness's factory calls this, so a run fails at once."""
        found, missing = [], []
        for tier in TIERS:
            try:
                found.append(find_checkpoint(self.algo, tier, self._where))
            except FileNotFoundError:
                missing.append(tier)
        if missing:
            cmds = "; ".join(f"learn2fold train rl --algo {self.algo} --tier {t}" for t in missing)
            raise FileNotFoundError(
                f"no {self.algo} policy for the {', '.join(missing)} tier(s); train with: {cmds}"
            )
        return found

    def _policy(self, tier: str) -> tuple[Any, RLConfig, dict, Path]:
        got = self._policies.get(tier)
        if got is None:
            import torch

            from .policy import load_policy

            if self._threads:
                torch.set_num_threads(self._threads)  # tiny nets: one thread is fastest
            path = find_checkpoint(self.algo, tier, self._where)
            policy, cfg, meta = load_policy(path, self._device)
            if cfg.algo != self.algo:
                raise ValueError(f"{path} holds a {cfg.algo} policy, not {self.algo}")
            got = self._policies[tier] = (policy, cfg, meta, path)
        return got

    def reset(self, task: EnvTask, prompt: str, seed: int) -> None:
        tiers = [task.tier] if task.tier else list(TIERS)
        last_error: Exception | None = None
        for tier in tiers:
            cur = self._policy(tier)
            try:
                env = make_task_env(cur[1], task, seed)
            except CapExceededError as exc:
                last_error = exc
                continue
            self._env, self._current, self._k = env, cur, 0
            return
        raise ValueError(f"{task.id}: no {self.algo} tier policy fits this CP ({last_error})")

    def act(self, state: FoldState) -> Decision:
        if self._env is None or self._current is None:
            raise RuntimeError("RLAgent.act before reset")
        policy, cfg, meta, path = self._current
        env, k = self._env, self._k
        self._k += 1
        base = env.unwrapped
        obs = base.set_state(EnvSnapshot(base.task.id, state, k))
        kw = {"action_masks": env.action_masks()} if cfg.algo == "maskable_ppo" else {}
        vec, _ = policy.predict(obs, deterministic=True, **kw)
        action, why = decode(cfg, env, vec)
        trace: dict[str, Any] = {"policy": cfg.name, "vector": [int(x) for x in vec]}
        if k == 0:
            trace["checkpoint"] = path.name
            trace["budget"] = meta.get("budget")
        if action is None:
            trace["parse_error"] = why
        return Decision(action, trace)
