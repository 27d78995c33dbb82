"""The env's plain values: the task an episode runs on."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ...cp.pattern import CreasePattern
from ...sim.actions import FoldAction
from ...sim.state import FoldState

__all__ = ["EnvTask"]


@dataclass(frozen=True, eq=False)
class EnvTask:
    """What one episode needs: the crease pattern G*, the start, the goal.

    ``target_alpha`` (degrees, per CP edge) is the goal the reward and the success check
    use; ``target`` is the full target state where one is known (benchmark instances),
    ``expert_actions`` the reference token program (with ``stop``) where one exists.
    ``goal_tokens`` is the integer text goal (see ``specs.GOAL_TOKENS``).
    """

    id: str
    cp: CreasePattern
    start: FoldState
    target_alpha: np.ndarray
    goal_tokens: np.ndarray
    target: FoldState | None = None
    expert_actions: tuple[FoldAction, ...] | None = None
    category: str | None = None
    tier: str | None = None

    @cached_property
    def creases(self) -> np.ndarray:
        """Edge mask of the CP's creases (every edge that is not the paper's outline;
        read-only, computed once: the goal distance reads it every step)."""
        cp = self.cp
        out = ~(np.asarray(cp.edges_is_boundary) | (cp.edges_assignment == "B"))
        out.setflags(write=False)
        return out
