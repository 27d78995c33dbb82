"""Goal distance, success and the per-step reward.

**Goal distance** d(s) ∈ [0, 1]: the fraction of the CP's creases (edges that are not the
paper's outline) whose fold angle differs from the target's α* by more than
``ANGLE_TOL`` degrees. In Level-0's CP-grounded flat states every angle is 0 or ±180, so
this counts the creases whose crease state (flat, valley, mountain) is wrong. It compares
angles only: ψ and the turn-over flag are viewing choices, and in a flat CP-grounded state
the face positions follow from the angles (up to a rigid motion); the layer order is not
compared (two stackings with the same angles count as the same shape).

**Success**: d(s) = 0 when the agent emits ``stop``.

**Reward** of one step: ``progress · (d(s) − d(s'))`` (potential-based shaping: it sums to
``progress · (d(s₀) − d(s_T))`` over an episode, so it cannot be farmed by folding and
unfolding), ``− invalid`` for an invalid action (a no-op), ``− step_cost`` per step, and at
``stop`` ``+ success`` if the target is reached (``− fail_stop`` otherwise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ANGLE_TOL", "RewardConfig", "goal_distance", "step_reward"]

#: Angles closer than this (degrees) count as equal.
ANGLE_TOL = 0.5


def goal_distance(alpha: np.ndarray, target_alpha: np.ndarray, creases: np.ndarray) -> float:
    """Fraction of ``creases`` whose angle in ``alpha`` differs from ``target_alpha``."""
    n = int(np.count_nonzero(creases))
    if n == 0:
        return 0.0
    wrong = np.abs(np.asarray(alpha)[creases] - np.asarray(target_alpha)[creases]) > ANGLE_TOL
    return float(np.count_nonzero(wrong)) / n


@dataclass(frozen=True)
class RewardConfig:
    """The reward's weights (see the module docstring)."""

    progress: float = 1.0
    success: float = 1.0
    invalid: float = 0.05
    step_cost: float = 0.0
    fail_stop: float = 0.0


def step_reward(
    cfg: RewardConfig,
    *,
    valid: bool,
    d_before: float,
    d_after: float,
    stop: bool,
) -> float:
    """The reward of one step (see the module docstring)."""
    r = cfg.progress * (d_before - d_after) - cfg.step_cost
    if not valid:
        r -= cfg.invalid
    if stop:
        r += cfg.success if d_after == 0.0 else -cfg.fail_stop
    return float(r)
