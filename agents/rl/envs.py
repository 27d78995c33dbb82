"""The env a tier policy trains and acts on: ``Origami-v0`` with the config's caps, op
vocabulary and angles, and a reset that picks the tier's instances.

* :class:`AngleSubset` — ``MultiDiscrete([n_ops, e_max, 2, 2, len(angles)])``: the angle
  slot chooses among the config's angles only (default 180°: every OrigamiCode model is
  flat, and a policy free to stop a fold part-way stalls in 3-D states, as
  ``examples/train_maskable_ppo.py`` measured). Its ``action_masks()`` is the env's
  factorized mask (the cheap candidate superset) restricted to those angles.
* :class:`TierResets` — each reset folds an instance drawn from the config's list (the
  tier's training instances), and with probability ``expert_starts`` starts on a random
  state of that instance's expert trajectory (a reverse curriculum: the success bonus is
  met early; evaluation always starts from the unfolded sheet).

Both the trainer and the harness agent build their env with :func:`make_env` /
:func:`make_task_env`, so the policy sees the observation it was trained on.
No torch here.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from fold_env.envs.origami.env import OrigamiEnv
from fold_env.envs.origami.reward import RewardConfig
from fold_env.envs.origami.specs import SpaceSpec
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import ANGLE_BINS, OPS, ROTATE_BINS, ActionParseError, FoldAction, Op
from fold_env.tasks import get_instance, list_instances

from .config import RLConfig

__all__ = [
    "AngleSubset",
    "TierResets",
    "action_space",
    "env_kwargs",
    "make_env",
    "make_task_env",
    "space_spec",
    "spread",
    "tier_instances",
]


def _ops(cfg: RLConfig) -> tuple[Op, ...]:
    return tuple(Op(o) for o in cfg.ops) if cfg.ops else OPS


def space_spec(cfg: RLConfig) -> SpaceSpec:
    """The env's spaces for ``cfg`` (caps, ops, goal conditioning)."""
    return SpaceSpec(
        n_max=cfg.n_max, e_max=cfg.e_max, ops=_ops(cfg), goal_conditioned=cfg.goal_conditioned
    )


def action_space(cfg: RLConfig) -> spaces.MultiDiscrete:
    """The policy's action space: ``[op, edge, side, scope, angle among cfg.angles]``."""
    spec = space_spec(cfg)
    return spaces.MultiDiscrete([spec.n_ops, spec.e_max, 2, 2, len(cfg.angles)])


def env_kwargs(cfg: RLConfig) -> dict[str, Any]:
    """``OrigamiEnv`` keyword arguments shared by training and acting."""
    return {
        "n_max": cfg.n_max,
        "e_max": cfg.e_max,
        "ops": _ops(cfg),
        "goal_conditioned": cfg.goal_conditioned,
        "horizon": cfg.max_episode_steps,
        "reward": RewardConfig(step_cost=cfg.step_cost, invalid=cfg.invalid_penalty),
        "mask_in_obs": False,  # the policy reads action_masks(), not the obs key
    }


def spread(ids: list[str], n: int) -> list[str]:
    """``n`` of ``ids`` evenly spaced over the list (the release lists instances category
    by category, so the first ``n`` would be one category); all of them if ``n`` is 0."""
    if not n or n >= len(ids):
        return list(ids)
    picks = np.linspace(0, len(ids) - 1, n).round().astype(int)
    return [ids[int(i)] for i in dict.fromkeys(picks.tolist())]


def tier_instances(cfg: RLConfig, split: str | None = None) -> list[str]:
    """The instance ids a run trains on (``split`` given: that split's, for evaluation):
    ``cfg.instances``, or the tier's instances of the split (``max_instances`` of them,
    spread over its categories)."""
    if cfg.instances:
        return list(cfg.instances)
    return spread(list_instances(split=split or cfg.split, tier=cfg.tier), cfg.max_instances)


class AngleSubset(gym.Wrapper):
    """The angle slot picks among ``angles`` (degrees; see the module docstring).

    A fold op takes the angle itself; ``rotate`` (whose bins are 45° … 315°) takes the
    same number of degrees where that is one of its bins, else 180°.
    """

    def __init__(self, env: gym.Env, angles: tuple[float, ...]) -> None:
        super().__init__(env)
        spec: SpaceSpec = env.unwrapped.space_spec
        self.angles = tuple(float(a) for a in angles)
        self._fold_bin = np.array([ANGLE_BINS.index(a) for a in self.angles], dtype=np.int64)
        self._rotate_bin = np.array(
            [ROTATE_BINS.index(a if a in ROTATE_BINS else 180.0) for a in self.angles],
            dtype=np.int64,
        )
        self._rotate = spec.ops.index(Op.ROTATE) if Op.ROTATE in spec.ops else -1
        self._n_ops, self._e_max = spec.n_ops, spec.e_max
        self.action_space = spaces.MultiDiscrete([spec.n_ops, spec.e_max, 2, 2, len(self.angles)])

    def env_vector(self, action: Any) -> np.ndarray:
        """The wrapped env's ``MultiDiscrete`` vector of a policy action."""
        vec = np.asarray(action, dtype=np.int64).reshape(-1).copy()
        if vec.shape != (5,) or not 0 <= vec[4] < len(self.angles):
            return np.full(5, -1, dtype=np.int64)  # the env answers bad_token
        table = self._rotate_bin if vec[0] == self._rotate else self._fold_bin
        vec[4] = table[vec[4]]
        return vec

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        return self.env.step(self.env_vector(action))

    def action_masks(self) -> np.ndarray:
        """The factorized mask (bool), its angle part restricted to ``angles``."""
        mask = np.asarray(self.env.unwrapped.action_masks(), dtype=bool)
        head = self._n_ops + self._e_max + 4
        angle = mask[head:][self._fold_bin]
        if not angle.any():  # no valid fold at these angles: any index (it is unused)
            angle[:] = True
        return np.concatenate([mask[:head], angle])


class TierResets(gym.Wrapper):
    """Each reset picks an instance of ``ids`` (or ``options["instance"]``) and maybe an
    expert state (see the module docstring)."""

    def __init__(self, env: gym.Env, ids: list[str], expert_starts: float, seed: int = 0) -> None:
        super().__init__(env)
        if not ids:
            raise ValueError("TierResets needs at least one instance id")
        self.ids = list(ids)
        self.expert_starts = float(expert_starts)
        self._rng = np.random.default_rng(seed)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        iid = options.get("instance") or self.ids[int(self._rng.integers(len(self.ids)))]
        obs, info = self.env.reset(seed=seed, options={**options, "instance": iid})
        if self.expert_starts > 0 and self._rng.random() < self.expert_starts:
            base = self.env.unwrapped
            states = get_instance(iid).states[:-1]  # start ... the state before the target
            base.set_state(states[int(self._rng.integers(len(states)))])
            obs, info = base.observe()
        return obs, info

    def action_masks(self) -> np.ndarray:
        return self.env.action_masks()


def make_env(cfg: RLConfig, rank: int = 0) -> gym.Env:
    """A training env of ``cfg`` (the ``rank``-th of a vector env: its own reset stream)."""
    ids = tier_instances(cfg)
    env = gym.make(
        "Origami-v0",
        instance=ids[0],
        max_episode_steps=cfg.max_episode_steps,
        **env_kwargs(cfg),
    )
    env = AngleSubset(env, cfg.angles)
    return TierResets(env, ids, cfg.expert_starts, seed=cfg.seed * 1000 + rank)


def make_task_env(cfg: RLConfig, task: EnvTask, seed: int = 0) -> AngleSubset:
    """The acting env for one harness task (an OrigamiCode instance or a user's CP), with
    the observation and action spaces the policy of ``cfg`` was trained on; reset."""
    if task.category is not None:
        base = OrigamiEnv(instance=task.id, **env_kwargs(cfg))
    else:
        base = OrigamiEnv(cp=task.cp, target=task.target_alpha, **env_kwargs(cfg))
    base.reset(seed=seed)
    return AngleSubset(base, cfg.angles)


def decode(cfg: RLConfig, env: AngleSubset, action: Any) -> tuple[FoldAction | None, str]:
    """The token action of a policy action on ``env``'s task (None and why, when the vector
    names no action of this CP, e.g. a padding edge slot)."""
    vec = env.env_vector(action)
    base: OrigamiEnv = env.unwrapped
    try:
        o = int(vec[0])
        if not 0 <= o < base.space_spec.n_ops:
            raise ActionParseError(f"op index {o} is out of range", slot="op")
        full = [OPS.index(base.space_spec.ops[o]), *(int(x) for x in vec[1:])]
        return FoldAction.from_vector(full, n_edges=base.task.cp.n_edges), ""
    except ActionParseError as exc:
        return None, str(exc)
