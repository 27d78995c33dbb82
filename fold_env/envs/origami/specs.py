"""Caps, feature layouts and the Gymnasium spaces of ``Origami-v0`` / ``OrigamiGraph-v0``.

Observations are padded to fixed caps (``n_max`` vertices, ``e_max`` edges) so that SB3's
rollout buffers and Gymnasium's vector envs can stack them. The caps are env arguments;
left out, they size themselves from the tasks the env can draw: the defaults below, or
more where the selection's largest crease pattern needs it (:func:`caps_for`, from the
per-category sizes of the benchmark release, :data:`CATEGORY_SIZES`), so every task of
the benchmark fits. A crease pattern that exceeds caps set by hand is refused with
:class:`CapExceededError`, which names the cap and the smallest value that fits (never
silently truncated). Every ``Box`` has finite bounds, and every feature is scaled so that
its bound holds provably (see the per-feature notes below and ``docs/design/env-spaces.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from ...sim.actions import ANGLE_BINS, OPS, Op

__all__ = [
    "CAP_STEP",
    "CATEGORY_SIZES",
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
    "caps_for",
    "category_sizes",
]

#: Default caps: large enough for the reference crane (58 vertices, 129 edges) and every
#: simple and intermediate task; an env whose tasks need more sizes itself (caps_for).
DEFAULT_N_MAX = 128
DEFAULT_E_MAX = 256
#: Caps grown past the defaults are rounded up to a multiple of this.
CAP_STEP = 64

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


#: Release the sizes below were measured on (``fold_env.tasks.release.RELEASE``).
SIZES_RELEASE = 3
#: The largest crease pattern of each OrigamiCode category: ``(vertices, edges)``, from
#: building every identity instance of release 2 (a setting's 8 symmetric instances share
#: its sizes; the release file stores every instance's edge count, and
#: ``tests/envs/test_caps.py`` checks these against it and against built instances).
#: :func:`measure_category_sizes` measures them again.
CATEGORY_SIZES: dict[str, tuple[int, int]] = {
    "airplane": (24, 39),
    "box_pleat_relief": (48, 82),
    "cicada": (15, 26),
    "crane": (58, 129),
    "cup": (14, 21),
    "dog_face": (14, 21),
    "dove": (63, 134),
    "fish": (35, 68),
    "flapping_bird": (26, 61),
    "fortune_teller": (49, 96),
    "heart": (57, 102),
    "house": (19, 30),
    "jumping_frog": (56, 107),
    "kabuto": (19, 36),
    "long_tail_bird": (58, 125),
    "masu_box": (41, 88),
    "miura_ori": (30, 49),
    "pinwheel": (29, 56),
    "sailboat": (18, 31),
    "square_twist": (73, 140),
    "stag_beetle": (85, 180),
    "swan": (28, 51),
    "tulip": (37, 68),
    "twist_tessellation": (159, 322),
    "waterbomb": (37, 68),
}


def category_sizes() -> dict[str, tuple[int, int]]:
    """``category -> (vertices, edges)`` of its largest crease pattern in the benchmark
    (:data:`CATEGORY_SIZES`)."""
    return CATEGORY_SIZES


def measure_category_sizes(workers: int = 1) -> dict[str, tuple[int, int]]:
    """Build every identity instance and return the largest ``(vertices, edges)`` per
    category (minutes: it grounds every setting's program)."""
    from concurrent.futures import ProcessPoolExecutor

    from ...tasks import list_instances

    ids = [i for i in list_instances() if i.endswith("/identity")]
    out: dict[str, tuple[int, int]] = {}
    with ProcessPoolExecutor(max(1, workers)) as pool:
        for iid, v, e in pool.map(_size_of, ids, chunksize=4):
            c = iid.split("/", 1)[0]
            pv, pe = out.get(c, (0, 0))
            out[c] = (max(pv, v), max(pe, e))
    return out


def _size_of(iid: str) -> tuple[str, int, int]:
    from ...tasks import get_instance

    cp = get_instance(iid).cp
    return iid, cp.n_vertices, cp.n_edges


def _round_up(n: int) -> int:
    return -(-n // CAP_STEP) * CAP_STEP


def caps_for(size: tuple[int, int] | None) -> tuple[int, int]:
    """``(n_max, e_max)`` for crease patterns up to ``size = (vertices, edges)``: the
    defaults, or, where those are too small, the size rounded up to ``CAP_STEP``."""
    if size is None:
        return DEFAULT_N_MAX, DEFAULT_E_MAX
    v, e = size
    n_max = DEFAULT_N_MAX if v <= DEFAULT_N_MAX else _round_up(v)
    e_max = DEFAULT_E_MAX if e <= DEFAULT_E_MAX else _round_up(e)
    return n_max, e_max


class CapExceededError(ValueError):
    """A crease pattern is larger than the env's observation caps (``n_max`` / ``e_max``).

    ``smallest`` is the smallest value of the cap that fits this crease pattern;
    ``fits`` (where known) the one that fits every task the env can draw."""

    def __init__(
        self, what: str, size: int, cap: int, source: str, fits: int | None = None
    ) -> None:
        self.what, self.size, self.cap, self.source = what, size, cap, source
        self.smallest, self.fits = size, fits
        arg = "n_max" if what == "vertices" else "e_max"
        self.arg = arg
        every = (
            f" ({arg}={fits} fits every task this env can draw)"
            if fits is not None and fits > size
            else ""
        )
        super().__init__(
            f"{source}: the crease pattern has {size} {what}, more than the env's cap "
            f"{arg}={cap}; the smallest {arg} that fits it is {arg}={size}{every}, or leave "
            f"{arg} out and the env sizes it from its tasks"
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

    def check_fits(
        self,
        n_vertices: int,
        n_edges: int,
        source: str,
        *,
        fits: tuple[int, int] | None = None,
    ) -> None:
        """Raise :class:`CapExceededError` if a CP of this size does not fit (``fits``:
        the ``(vertices, edges)`` every task of the env's selection fits, for the
        message)."""
        if n_vertices > self.n_max:
            raise CapExceededError(
                "vertices", n_vertices, self.n_max, source, None if fits is None else fits[0]
            )
        if n_edges > self.e_max:
            raise CapExceededError(
                "edges", n_edges, self.e_max, source, None if fits is None else fits[1]
            )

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
