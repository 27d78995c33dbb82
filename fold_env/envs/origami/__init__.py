"""``Origami-v0``: fold a crease pattern with structured token actions (SPEC §5).

One job per module (Jumanji's layout):

* :mod:`.env` — :class:`OrigamiEnv` (the Gymnasium API, planning hooks, rendering);
* :mod:`.specs` — caps, feature layouts, spaces;
* :mod:`.generator` — which task an episode uses;
* :mod:`.observation` — state → padded Dict / graph observation;
* :mod:`.reward` — goal distance, success, reward;
* :mod:`.masks` — exact joint mask and its factorization;
* :mod:`.wrappers` — joint Discrete actions, JSON actions, graph ↔ padded views.
"""

from .env import DEFAULT_HORIZON, EnvSnapshot, OrigamiEnv
from .generator import TaskGenerator, TaskSelectionError
from .reward import RewardConfig, goal_distance
from .specs import CapExceededError, SpaceSpec
from .types import EnvTask
from .wrappers import (
    GraphToPadded,
    JointActionSpaceTooLargeError,
    JointDiscreteActions,
    JsonActions,
    PaddedToGraph,
)

__all__ = [
    "DEFAULT_HORIZON",
    "CapExceededError",
    "EnvSnapshot",
    "EnvTask",
    "GraphToPadded",
    "JointActionSpaceTooLargeError",
    "JointDiscreteActions",
    "JsonActions",
    "OrigamiEnv",
    "PaddedToGraph",
    "RewardConfig",
    "SpaceSpec",
    "TaskGenerator",
    "TaskSelectionError",
    "goal_distance",
]
