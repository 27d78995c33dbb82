"""Caps, feature layouts and the Gymnasium spaces of ``Origami-v0`` / ``OrigamiGraph-v0``.

Observations are padded to fixed caps (``n_max`` vertices, ``e_max`` edges) so that SB3's
rollout buffers and Gymnasium's vector envs can stack them; the caps are env arguments,
and a crease pattern that exceeds them is refused with :class:`CapExceededError` (never
silently truncated). Every ``Box`` has finite bounds, and every feature is scaled so that
its bound holds provably (see the per-feature notes below and ``docs/design/env-spaces.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from ...sim.actions import ANGLE_BINS, OPS, Op

__all__ = [
    "DEFAULT_E_MAX",
    "DEFAULT_N_MAX",
    "EDGE_FEATURES",
    "GLOBAL_FEATURES",
    "GOAL_TOKENS",
    "GOAL_TOKEN_MAX",
    "NODE_FEATURES",
    "Z_CLASSES",
    "CapExceededError",
    "SpaceSpec",
]

#: Default caps: large enough for the reference crane (58 vertices, 129 edges).
DEFAULT_N_MAX = 128
DEFAULT_E_MAX = 256

#: Crease-type classes of the one-hot codes (current z and CP label z₀), in this order.
#: CP labels outside them (C cut, J join) are encoded as U.
Z_CLASSES = ("M", "V", "U", "F", "B")

#: Node features: paper position (centred on the CP's bounding box, divided by its
#: diameter: |x| <= 1/2), folded position as the viewer sees it (centred on the folded
#: shape's bounding box, same scale: isometries keep the shape's diameter, so |x| <= 1),
#: and an outline flag.
NODE_FEATURES = ("x", "y", "fold_x", "fold_y", "boundary")

#: Edge features: α/180, ρ, z one-hot (5), z₀ one-hot (5), length / diameter, the paper
#: direction (unit vector) and the folded direction as the viewer sees it (unit vector).
#: With ``goal_conditioned=True`` one more column: the target angle α*/180.
EDGE_FEATURES = (
    "alpha",
    "rho",
    *(f"z_{c}" for c in Z_CLASSES),
    *(f"z0_{c}" for c in Z_CLASSES),
    "length",
    "dir_x",
    "dir_y",
    "fold_dir_x",
    "fold_dir_y",
)
GOAL_EDGE_FEATURE = "target_alpha"

#: Global features: cos ψ·45°, sin ψ·45°, turned over (0/1), t / T (clipped to 1),
#: n_vertices / n_max, n_edges / e_max.
GLOBAL_FEATURES = ("cos_psi", "sin_psi", "flipped", "t_frac", "n_frac", "e_frac")

#: Goal tokens (ints): 1 + the category's index in the registry, 1 + the tier's index in
#: TIERS, 1 + the setting's index in the category's ``settings()``; 0 means "none" (a
#: user's own crease pattern). This is the text goal an agent without α* is told.
GOAL_TOKENS = ("category", "tier", "setting")
GOAL_TOKEN_MAX = 65535

#: Bound of every float feature box (the features above stay within ±1; the margin keeps
#: float rounding inside the box).
FEATURE_BOUND = 2.0


class CapExceededError(ValueError):
    """A crease pattern is larger than the env's observation caps (``n_max`` / ``e_max``)."""

    def __init__(self, what: str, size: int, cap: int, source: str) -> None:
        self.what, self.size, self.cap, self.source = what, size, cap, source
        arg = "n_max" if what == "vertices" else "e_max"
        super().__init__(
            f"{source}: the crease pattern has {size} {what}, more than the env's cap "
            f"{arg}={cap}; make the env with a larger {arg}"
        )


@dataclass(frozen=True)
class SpaceSpec:
    """The caps and vocabularies one env instance uses; builds its spaces."""

    n_max: int = DEFAULT_N_MAX
    e_max: int = DEFAULT_E_MAX
    ops: tuple[Op, ...] = OPS
    goal_conditioned: bool = False

    def __post_init__(self) -> None:
        if self.n_max < 3 or self.e_max < 3:
            raise ValueError("n_max and e_max must be at least 3 (a triangle)")
        if not self.ops:
            raise ValueError("ops must not be empty")
        if Op.STOP not in self.ops:
            raise ValueError("ops must include 'stop' (the always-valid action)")
        if len(set(self.ops)) != len(self.ops):
            raise ValueError("ops must not repeat")

    # ------------------------------------------------------------------ sizes
    @property
    def n_ops(self) -> int:
        return len(self.ops)

    @property
    def n_angles(self) -> int:
        return len(ANGLE_BINS)

    @property
    def nvec(self) -> np.ndarray:
        """``[n_ops, e_max, 2, 2, n_angles]``: the MultiDiscrete action sizes."""
        return np.array([self.n_ops, self.e_max, 2, 2, self.n_angles], dtype=np.int64)

    @property
    def joint_shape(self) -> tuple[int, int, int, int, int]:
        return tuple(int(x) for x in self.nvec)  # type: ignore[return-value]

    @property
    def edge_feature_names(self) -> tuple[str, ...]:
        return (*EDGE_FEATURES, GOAL_EDGE_FEATURE) if self.goal_conditioned else EDGE_FEATURES

    def check_fits(self, n_vertices: int, n_edges: int, source: str) -> None:
        """Raise :class:`CapExceededError` if a CP of this size does not fit."""
        if n_vertices > self.n_max:
            raise CapExceededError("vertices", n_vertices, self.n_max, source)
        if n_edges > self.e_max:
            raise CapExceededError("edges", n_edges, self.e_max, source)

    # ------------------------------------------------------------------ spaces
    def action_space(self) -> spaces.MultiDiscrete:
        return spaces.MultiDiscrete(self.nvec)

    def padded_space(self) -> spaces.Dict:
        b = FEATURE_BOUND
        f_e = len(self.edge_feature_names)
        return spaces.Dict(
            {
                "node_feats": spaces.Box(-b, b, (self.n_max, len(NODE_FEATURES)), np.float32),
                "edge_feats": spaces.Box(-b, b, (self.e_max, f_e), np.float32),
                # An int Box, not MultiDiscrete: SB3 would one-hot a MultiDiscrete.
                "edge_index": spaces.Box(0, self.n_max - 1, (self.e_max, 2), np.int64),
                "node_mask": spaces.MultiBinary(self.n_max),
                "edge_mask": spaces.MultiBinary(self.e_max),
                "global": spaces.Box(-b, b, (len(GLOBAL_FEATURES),), np.float32),
                "goal_tokens": spaces.Box(0, GOAL_TOKEN_MAX, (len(GOAL_TOKENS),), np.int64),
                "action_mask": spaces.MultiBinary(int(self.nvec.sum())),
            }
        )

    def graph_space(self) -> spaces.Dict:
        """The graph view: the CP graph as a ``spaces.Graph`` (one graph edge per CP edge,
        ``edge_links`` = its two vertices), beside the same global, goal and mask keys."""
        b = FEATURE_BOUND
        padded = self.padded_space()
        return spaces.Dict(
            {
                "graph": spaces.Graph(
                    node_space=spaces.Box(-b, b, (len(NODE_FEATURES),), np.float32),
                    edge_space=spaces.Box(-b, b, (len(self.edge_feature_names),), np.float32),
                ),
                "global": padded["global"],
                "goal_tokens": padded["goal_tokens"],
                "action_mask": padded["action_mask"],
            }
        )
