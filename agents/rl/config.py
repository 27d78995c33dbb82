"""The RL baselines' config: one :class:`RLConfig` per (algorithm, tier).

``configs/rl.yaml`` holds the values shared by every run at its top level and, under
``tiers:``, what differs per tier (observation caps, episode length, budget). A run's
config is resolved in that order — dataclass defaults, the file's top level, the file's
tier section, then ``key=value`` overrides — by :func:`resolve_config`. The resolved
config is stored in every checkpoint's JSON sidecar, and :func:`config_from_meta` rebuilds
it from there: the policy is rebuilt from its config and only its weights are read from
the safetensors file (never an SB3 ``.zip``, whose data section is a pickle).

This module imports neither torch nor stable-baselines3 (the CLI reads it at parse time).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from fold_env.sim.actions import ANGLE_BINS, OPS
from fold_env.tasks.types import TIERS
from learnkit.config import ConfigError, load_config, parse_overrides

__all__ = ["ALGOS", "DEFAULT_CONFIG", "RLConfig", "config_from_meta", "resolve_config"]

#: The algorithms: stable-baselines3's PPO and sb3-contrib's MaskablePPO.
ALGOS = ("ppo", "maskable_ppo")
DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "rl.yaml"


@dataclass(frozen=True)
class RLConfig:
    """One training run of a tier policy (every field can be overridden: ``seed=1``)."""

    algo: str = "maskable_ppo"
    tier: str = "simple"
    # tasks: the tier's instances of ``split`` (or the listed ``instances``)
    split: str = "train"
    instances: tuple[str, ...] = ()  # explicit instance ids (a one-instance run, a test)
    max_instances: int = 0  # 0: every instance of the tier and split; else N spread over it
    expert_starts: float = 0.5  # share of training episodes started on an expert state
    # env (the observation and action spaces follow from these: keep them in the sidecar)
    n_max: int = 104
    e_max: int = 104
    ops: tuple[str, ...] = ()  # the op vocabulary; () = every op
    angles: tuple[float, ...] = (180.0,)  # fold angles the policy may choose
    goal_conditioned: bool = True  # α* per edge in the observation
    max_episode_steps: int = 24
    step_cost: float = 0.01
    invalid_penalty: float = 0.05
    # network (agents.sb3_graph.OrigamiGraphExtractor and the actor / critic heads)
    hidden: int = 64
    layers: int = 2
    per_edge: int = 4
    net_arch: tuple[int, ...] = (128,)
    # PPO
    total_timesteps: int = 50_000
    n_envs: int = 4
    n_steps: int = 128  # per env and rollout
    batch_size: int = 64
    n_epochs: int = 10
    learning_rate: float = 1e-3
    gamma: float = 0.95
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    # run
    seed: int = 0
    device: str = "cpu"  # cpu | cuda | auto
    threads: int = 1  # torch threads (0: torch's default)
    vec_env: str = "dummy"  # dummy | subproc (forkserver processes)
    max_minutes: float = 0.0  # 0: no wall-clock limit; else stop (and save) after this
    save_every: int = 10_000  # timesteps between resumable states (last.safetensors)
    eval_split: str = "val"  # greedy episodes at the end, from the unfolded sheet
    eval_episodes: int = 20  # 0: none
    progress: bool = True
    export: str = ""  # also write the final checkpoint here (e.g. the shipped one)

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ConfigError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if self.tier not in TIERS:
            raise ConfigError(f"tier must be one of {TIERS}, got {self.tier!r}")
        names = {op.value for op in OPS}
        bad = [o for o in self.ops if o not in names]
        if bad:
            raise ConfigError(f"ops: unknown op(s) {bad}; known: {sorted(names)}")
        if self.ops and "stop" not in self.ops:
            raise ConfigError("ops must include 'stop' (the always-valid action)")
        if not self.angles or any(a not in ANGLE_BINS for a in self.angles):
            raise ConfigError(f"angles must be a non-empty subset of {list(ANGLE_BINS)}")
        if not 0.0 <= self.expert_starts <= 1.0:
            raise ConfigError("expert_starts must be within [0, 1]")
        if self.vec_env not in ("dummy", "subproc"):
            raise ConfigError("vec_env must be 'dummy' or 'subproc'")
        positive = ("n_envs", "n_steps", "batch_size", "n_epochs", "max_episode_steps")
        for name in positive:
            if getattr(self, name) < 1:
                raise ConfigError(f"{name} must be at least 1")
        if self.total_timesteps < 0 or self.eval_episodes < 0 or self.max_instances < 0:
            raise ConfigError("total_timesteps, eval_episodes and max_instances must be ≥ 0")

    @property
    def name(self) -> str:
        """``<algo>-<tier>``: the run's and the checkpoint's name."""
        return f"{self.algo}-{self.tier}"


def _read_yaml(path: str | Path | None) -> dict[str, Any]:
    if path is None:
        return {}
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the config ({exc.strerror})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys to values")
    return data


def resolve_config(
    path: str | Path | None,
    overrides: Sequence[str] | Mapping[str, Any] = (),
) -> RLConfig:
    """The config of one run: ``path``'s top level, then its ``tiers: <tier>:`` section,
    then ``overrides`` (``algo`` and ``tier`` are among them: ``learn2fold train rl`` passes
    its ``--algo`` / ``--tier`` so)."""
    data = _read_yaml(path)
    tiers = data.pop("tiers", {}) or {}
    if not isinstance(tiers, dict) or any(not isinstance(v, dict) for v in tiers.values()):
        raise ConfigError(f"{path}: 'tiers' must map a tier to its keys")
    unknown = sorted(set(tiers) - set(TIERS))
    if unknown:
        raise ConfigError(f"{path}: unknown tier section(s) {unknown}; tiers are {TIERS}")
    extra = dict(overrides) if isinstance(overrides, Mapping) else parse_overrides(overrides)
    tier = extra.get("tier", data.get("tier", RLConfig.tier))
    merged = {**data, **(tiers.get(tier) or {}), **extra}
    return load_config(RLConfig, None, merged)


def config_from_meta(meta: Mapping[str, Any]) -> RLConfig:
    """The config stored in a checkpoint's sidecar (``meta["config"]``)."""
    try:
        return load_config(RLConfig, None, dict(meta["config"]))
    except KeyError:
        raise ConfigError("the checkpoint's sidecar has no 'config'") from None
