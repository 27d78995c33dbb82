"""Wrappers: one joint ``Discrete`` action with the exact mask, JSON actions, graph ↔ padded.

* :class:`JointDiscreteActions` — ``Discrete(K)`` over the env's distinct canonical token
  actions (``K`` = every (op, edge slot, side, scope, angle) an op uses; see
  :mod:`.masks`), and ``action_masks()`` = the exact joint mask. MaskablePPO then masks
  exactly instead of per dimension. Its rollout buffer stores one float32 per action per
  step, so the wrapper refuses sizes whose masks would not fit (:class:`JointActionSpaceTooLargeError`).
* :class:`JsonActions` — actions are JSON strings (``spaces.Text``), as a language model
  writes them; bad JSON is an invalid no-op, never an exception.
* :class:`GraphToPadded` / :class:`PaddedToGraph` — convert between the two observation
  views (the graph view for GNN code, the padded one for SB3).
"""

from __future__ import annotations

import os
import string
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.spaces import GraphInstance

from .masks import action_table
from .observation import pad_graph
from .specs import SpaceSpec

__all__ = [
    "GraphToPadded",
    "JointActionSpaceTooLargeError",
    "JointDiscreteActions",
    "JsonActions",
    "PaddedToGraph",
    "graph_to_padded",
    "padded_to_graph",
]


class JointActionSpaceTooLargeError(ValueError):
    """The joint action space is too large for a rollout buffer of masks in memory."""


def _memory_bytes() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8 * 1024**3


class JointDiscreteActions(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """One ``Discrete`` action per distinct canonical token action, with the exact mask.

    ``rollout_size`` is the number of transitions one rollout keeps (SB3: ``n_steps ·
    n_envs``); ``max_mask_bytes`` (default: a quarter of the machine's memory) bounds the
    float32 masks of one rollout. The env's observation is unchanged (its ``action_mask``
    key stays the factorized mask); use :meth:`action_masks` for the joint one.
    """

    def __init__(
        self,
        env: gym.Env,
        *,
        rollout_size: int = 2048,
        max_mask_bytes: int | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, rollout_size=rollout_size, max_mask_bytes=max_mask_bytes
        )
        gym.Wrapper.__init__(self, env)
        spec: SpaceSpec = env.unwrapped.space_spec
        self.table = action_table(spec.ops, spec.e_max, spec.n_angles)
        k = len(self.table)
        need = 4 * k * int(rollout_size)
        limit = _memory_bytes() // 4 if max_mask_bytes is None else int(max_mask_bytes)
        if need > limit:
            raise JointActionSpaceTooLargeError(
                f"a joint action space of {k} actions (ops={len(spec.ops)}, e_max={spec.e_max}) "
                f"needs {need / 2**20:.0f} MiB of float32 masks per rollout of {rollout_size} "
                f"steps, more than the {limit / 2**20:.0f} MiB allowed: lower e_max, restrict "
                "ops, use a shorter rollout, or keep the factorized MultiDiscrete masks"
            )
        self.action_space = spaces.Discrete(k)

    def action_vector(self, index: int) -> np.ndarray:
        """The ``MultiDiscrete`` vector of joint action ``index``."""
        return np.array(self.table.vectors[int(index)], dtype=np.int64)

    def index_of(self, vector: Any) -> int:
        """The joint index of a canonical ``MultiDiscrete`` vector (``KeyError`` if none)."""
        flat = int(np.ravel_multi_index(tuple(int(x) for x in vector), self.table.joint_shape))
        k = int(np.searchsorted(self.table.flat, flat))
        if k >= len(self.table) or self.table.flat[k] != flat:
            raise KeyError(f"{list(vector)} is not a canonical action vector")
        return k

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        try:
            k = int(np.asarray(action).reshape(()))
        except (TypeError, ValueError):
            k = -1
        vec = self.action_vector(k) if 0 <= k < len(self.table) else np.full(5, -1)
        return self.env.step(vec)

    def action_masks(self) -> np.ndarray:
        """The exact mask over the ``Discrete`` actions (bool, length ``K``)."""
        base = self.env.unwrapped
        cp = base.task.cp
        small = action_table(self.table.ops, cp.n_edges, self.table.joint_shape[4])
        rows = base.masker.valid_rows(cp, base.state)
        # The same vectors, located in the e_max table (flat indices are sorted).
        flat = np.ravel_multi_index(small.vectors[rows].T, self.table.joint_shape)
        out = np.zeros(len(self.table), dtype=bool)
        out[np.searchsorted(self.table.flat, flat)] = True
        return out


#: Characters a JSON action may use (spaces.Text needs a finite charset).
JSON_CHARSET = string.ascii_letters + string.digits + ' {}[]":,.-_+'


class JsonActions(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Actions are JSON strings: ``'{"op": "valley", "edge": 3, ...}'`` (``env.step_json``)."""

    def __init__(self, env: gym.Env, *, max_length: int = 256) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, max_length=max_length)
        gym.Wrapper.__init__(self, env)
        self.action_space = spaces.Text(max_length=max_length, charset=JSON_CHARSET)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        return self.env.unwrapped.step_json(
            action if isinstance(action, (str, dict)) else str(action)
        )


def graph_to_padded(obs: dict[str, Any], spec: SpaceSpec) -> dict[str, np.ndarray]:
    """A graph-view observation as the padded Dict of the same caps (fresh arrays)."""
    g: GraphInstance = obs["graph"]
    spec.check_fits(len(g.nodes), len(g.edges), "observation")
    return {
        **pad_graph(g.nodes, g.edges, g.edge_links, spec),
        "global": np.array(obs["global"], dtype=np.float32),
        "goal_tokens": np.array(obs["goal_tokens"], dtype=np.int64),
        "action_mask": np.array(obs["action_mask"], dtype=np.int8),
    }


def padded_to_graph(obs: dict[str, Any]) -> dict[str, Any]:
    """A padded observation as the graph view (masks drop the padding; fresh arrays)."""
    nm = np.asarray(obs["node_mask"]).astype(bool)
    em = np.asarray(obs["edge_mask"]).astype(bool)
    return {
        "graph": GraphInstance(
            nodes=np.array(obs["node_feats"][nm], dtype=np.float32),
            edges=np.array(obs["edge_feats"][em], dtype=np.float32),
            edge_links=np.array(obs["edge_index"][em], dtype=np.int64),
        ),
        "global": np.array(obs["global"], dtype=np.float32),
        "goal_tokens": np.array(obs["goal_tokens"], dtype=np.int64),
        "action_mask": np.array(obs["action_mask"], dtype=np.int8),
    }


class GraphToPadded(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Turn an ``OrigamiGraph-v0`` env into the padded view (for SB3)."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self._spec: SpaceSpec = env.unwrapped.space_spec
        self.observation_space = self._spec.padded_space()

    def observation(self, observation: dict[str, Any]) -> dict[str, np.ndarray]:
        return graph_to_padded(observation, self._spec)


class PaddedToGraph(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Turn an ``Origami-v0`` env into the graph view (for GNN code)."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self.observation_space = env.unwrapped.space_spec.graph_space()

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        return padded_to_graph(observation)
