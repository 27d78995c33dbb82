"""The uniform random baseline: a uniformly random *valid* action of each state.

It draws with the env's own exact sampler (``OrigamiEnv.sample_valid_action``: rejection
sampling over the cheap candidates, each draw checked by Level-0), so it never proposes an
invalid step; ``stop`` is one of the valid actions, so it ends episodes early as often as
chance says.
"""

from __future__ import annotations

import numpy as np

from fold_env.envs.origami.env import OrigamiEnv
from fold_env.envs.origami.specs import DEFAULT_E_MAX, DEFAULT_N_MAX
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import OPS, FoldAction
from fold_env.sim.state import FoldState

from .base import Decision

__all__ = ["RandomAgent"]


class RandomAgent:
    name = "random"

    def __init__(self) -> None:
        self._env: OrigamiEnv | None = None
        self._rng = np.random.default_rng(0)

    def reset(self, task: EnvTask, prompt: str, seed: int) -> None:
        cp = task.cp  # caps sized to the task, so every benchmark CP fits
        caps = {"n_max": max(DEFAULT_N_MAX, cp.n_vertices), "e_max": max(DEFAULT_E_MAX, cp.n_edges)}
        if task.target is not None and task.category is not None:
            self._env = OrigamiEnv(instance=task.id, mask_in_obs=False, **caps)
        else:
            self._env = OrigamiEnv(cp=cp, target=task.target, mask_in_obs=False, **caps)
        self._env.reset(seed=seed)
        self._rng = np.random.default_rng(seed)

    def act(self, state: FoldState) -> Decision:
        env = self._env
        if env is None:
            raise RuntimeError("RandomAgent.act before reset")
        env.set_state(state)
        vec = env.sample_valid_action(self._rng)
        o, e, si, sc, an = (int(x) for x in vec)
        action = FoldAction.from_vector(
            [OPS.index(env.space_spec.ops[o]), e, si, sc, an], n_edges=env.task.cp.n_edges
        )
        return Decision(action, {"candidates": 1})
