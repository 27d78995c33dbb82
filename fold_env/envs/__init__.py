"""Gymnasium environments (importing this package imports gymnasium, never torch).

* :mod:`fold_env.envs.origami` — ``Origami-v0`` / ``OrigamiGraph-v0`` (registered by
  ``import fold_env``).
"""

from .origami import (
    CapExceededError,
    EnvSnapshot,
    GraphToPadded,
    JointActionSpaceTooLargeError,
    JointDiscreteActions,
    JsonActions,
    OrigamiEnv,
    PaddedToGraph,
    RewardConfig,
)

__all__ = [
    "CapExceededError",
    "EnvSnapshot",
    "GraphToPadded",
    "JointActionSpaceTooLargeError",
    "JointDiscreteActions",
    "JsonActions",
    "OrigamiEnv",
    "PaddedToGraph",
    "RewardConfig",
]
