"""The proposer's view of a crease pattern and a state: the env's canonical features.

Per-vertex and per-edge features come from
:func:`fold_env.envs.origami.observation.node_edge_features` (the same rows the world model
and the RL baselines see), global features from its ``global_features`` with the step
counter over a fixed horizon :data:`T_HORIZON`. :data:`SPEC` has caps large enough for the
largest OrigamiCode CP (322 edges), so the ``n_frac``/``e_frac`` globals stay below 1; the
proposer itself has no cap on the CP size.

A *task* here is anything that carries a crease pattern: an :class:`EnvTask`, a
:class:`~fold_env.tasks.types.TaskInstance` or a bare
:class:`~fold_env.cp.pattern.CreasePattern` (:func:`as_env_task` wraps the last two).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fold_env.cp.pattern import CreasePattern
from fold_env.envs.origami.observation import global_features, node_edge_features
from fold_env.envs.origami.specs import EDGE_FEATURES, GLOBAL_FEATURES, NODE_FEATURES, SpaceSpec
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import FoldAction
from fold_env.sim.state import FoldState

from .vocab import action_to_ids

__all__ = [
    "N_EDGE_FEATURES",
    "N_GLOBAL_FEATURES",
    "N_NODE_FEATURES",
    "SPEC",
    "T_HORIZON",
    "StepFeatures",
    "as_env_task",
    "step_features",
]

#: Caps of the featurizer's spec (only the global size fractions read them).
SPEC = SpaceSpec(n_max=512, e_max=1024)
#: The step counter's scale in the global features (t / T, clipped to 1).
T_HORIZON = 32
N_NODE_FEATURES = len(NODE_FEATURES)
N_EDGE_FEATURES = len(EDGE_FEATURES)
N_GLOBAL_FEATURES = len(GLOBAL_FEATURES)
#: The "no previous action" slot ids (op id = n_ops: an extra row of the op embedding).
NO_ACTION = (-1, 0, 0, 0, 0)


@dataclass(frozen=True)
class StepFeatures:
    """One (CP, state, previous action) as arrays: what the model's context encodes."""

    nodes: np.ndarray  # (V, N_NODE_FEATURES) float32
    edges: np.ndarray  # (E, N_EDGE_FEATURES) float32
    links: np.ndarray  # (E, 2) int64: the edges' vertices u → v
    glob: np.ndarray  # (N_GLOBAL_FEATURES,) float32
    prev: tuple[int, int, int, int, int]  # previous action's slot ids, NO_ACTION if none


def as_env_task(task: Any) -> EnvTask:
    """An :class:`EnvTask` for an EnvTask, a TaskInstance or a CreasePattern."""
    if isinstance(task, EnvTask):
        return task
    if isinstance(task, CreasePattern):
        cp, start, tid = task, FoldState.initial(task), "cp"
    elif hasattr(task, "cp") and hasattr(task, "states"):
        cp, start, tid = task.cp, task.states[0], str(getattr(task, "id", "instance"))
    else:
        raise TypeError(
            f"expected an EnvTask, a TaskInstance or a CreasePattern, got {type(task).__name__}"
        )
    zeros = np.zeros(cp.n_edges)
    tokens = np.zeros(3, dtype=np.int64)
    return EnvTask(id=tid, cp=cp, start=start, target_alpha=zeros, goal_tokens=tokens)


def step_features(
    task: Any, state: FoldState, history: Sequence[FoldAction] | None = None
) -> StepFeatures:
    """The features of ``state`` on ``task``'s CP, with the last action of ``history``."""
    env_task = as_env_task(task)
    nodes, edges = node_edge_features(env_task, state, SPEC)
    glob = global_features(env_task, state, SPEC, int(state.t), T_HORIZON)
    prev = action_to_ids(history[-1]) if history else NO_ACTION
    links = np.asarray(env_task.cp.edges_vertices, dtype=np.int64).reshape(-1, 2)
    return StepFeatures(nodes, edges, links, glob, prev)
