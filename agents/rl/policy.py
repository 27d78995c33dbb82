"""SB3 models and policies of the RL baselines, and their safetensors checkpoints.

A checkpoint is ``NAME.safetensors`` (the policy's ``state_dict``: the graph features
extractor, the actor and critic MLPs, the action and value heads) with ``NAME.json``
(kind, algorithm, tier, the resolved :class:`~agents.rl.config.RLConfig`, the training
budget and the end-of-training evaluation). SB3's own ``.zip`` is never written or read:
its data section is cloudpickled, and the project does not unpickle files. Loading
rebuilds the policy class from the stored config and spaces and loads the weights into it
(:func:`load_policy`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from stable_baselines3.common.policies import ActorCriticPolicy, MultiInputActorCriticPolicy

from agents.sb3_graph import OrigamiGraphExtractor
from learnkit.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

from .config import RLConfig, config_from_meta
from .envs import action_space, space_spec

__all__ = [
    "CHECKPOINT_KIND",
    "PolicyWeights",
    "build_model",
    "build_policy",
    "load_policy",
    "policy_kwargs",
    "save_policy",
]

CHECKPOINT_KIND = "learn2fold-rl-policy"


class PolicyWeights:
    """A policy's weights without SB3's aliases, for safetensors (which refuses tensors
    that share memory): a policy with a shared features extractor registers the one module
    under three names (``features_extractor``, ``pi_…``, ``vf_…``). ``state_dict()`` keeps
    the first name of each tensor; ``load_state_dict()`` fills the aliases back in (the
    same architecture aliases the same names). Duck-types the two methods of
    ``nn.Module`` that :mod:`learnkit.checkpoint` calls."""

    def __init__(self, policy: torch.nn.Module) -> None:
        self.policy = policy

    def _aliases(self) -> tuple[dict[str, torch.Tensor], dict[str, str]]:
        seen: dict[tuple, str] = {}
        unique: dict[str, torch.Tensor] = {}
        aliases: dict[str, str] = {}
        for k, v in self.policy.state_dict().items():
            key = (v.untyped_storage().data_ptr(), v.storage_offset(), tuple(v.shape), v.stride())
            if key in seen:
                aliases[k] = seen[key]
            else:
                seen[key] = k
                unique[k] = v
        return unique, aliases

    def state_dict(self) -> dict[str, torch.Tensor]:
        return self._aliases()[0]

    def load_state_dict(self, tensors: dict[str, torch.Tensor]) -> None:
        _, aliases = self._aliases()
        names = self.policy.state_dict().keys()
        missing = [k for k in names if aliases.get(k, k) not in tensors]
        if missing:
            raise RuntimeError(f"missing weights: {missing[:5]}")
        self.policy.load_state_dict({k: tensors[aliases.get(k, k)] for k in names})


def policy_kwargs(cfg: RLConfig) -> dict[str, Any]:
    """The policy's architecture (the same for training and for loading)."""
    return {
        "features_extractor_class": OrigamiGraphExtractor,
        "features_extractor_kwargs": {
            "hidden": cfg.hidden,
            "layers": cfg.layers,
            "per_edge": cfg.per_edge,
        },
        "net_arch": {"pi": list(cfg.net_arch), "vf": list(cfg.net_arch)},
    }


def _policy_class(cfg: RLConfig) -> type[ActorCriticPolicy]:
    if cfg.algo == "maskable_ppo":
        from sb3_contrib.common.maskable.policies import MaskableMultiInputActorCriticPolicy

        return MaskableMultiInputActorCriticPolicy
    return MultiInputActorCriticPolicy


def build_model(cfg: RLConfig, env: Any) -> Any:
    """A fresh ``PPO`` / ``MaskablePPO`` on the vector env ``env`` with ``cfg``'s settings."""
    if cfg.algo == "maskable_ppo":
        from sb3_contrib import MaskablePPO

        algo: Any = MaskablePPO
    else:
        from stable_baselines3 import PPO

        algo = PPO
    return algo(
        _policy_class(cfg),
        env,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=cfg.learning_rate,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
        vf_coef=cfg.vf_coef,
        max_grad_norm=cfg.max_grad_norm,
        policy_kwargs=policy_kwargs(cfg),
        seed=cfg.seed,
        device=_device(cfg.device),
        verbose=0,
    )


def _device(name: str) -> str:
    from learnkit.runtime import pick_device

    return str(pick_device(name))


def build_policy(cfg: RLConfig, device: str = "cpu") -> ActorCriticPolicy:
    """An untrained policy of ``cfg``'s architecture and spaces (no env needed)."""
    policy = _policy_class(cfg)(
        space_spec(cfg).padded_space(),
        action_space(cfg),
        lambda _progress: cfg.learning_rate,
        **policy_kwargs(cfg),
    )
    return policy.to(device)


def save_policy(path: str | Path, policy: torch.nn.Module, cfg: RLConfig, **extra: Any) -> Path:
    """Write the policy's weights and the sidecar (kind, config, ``extra``: budget, eval)."""
    from learnkit.config import config_dict

    meta = {
        **extra,
        "kind": CHECKPOINT_KIND,
        "algo": cfg.algo,
        "tier": cfg.tier,
        "config": config_dict(cfg),
    }
    return save_checkpoint(path, PolicyWeights(policy).state_dict(), meta)


def load_policy(path: str | Path, device: str = "cpu") -> tuple[ActorCriticPolicy, RLConfig, dict]:
    """The policy of a checkpoint (eval mode), its config and its sidecar."""
    tensors, meta = load_checkpoint(path)
    if meta.get("kind") != CHECKPOINT_KIND:
        raise CheckpointError(f"{path}: not an RL policy checkpoint (kind {meta.get('kind')!r})")
    cfg = config_from_meta(meta)
    policy = build_policy(cfg, device)
    try:
        PolicyWeights(policy).load_state_dict(tensors)
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not fit the config ({exc})") from None
    policy.set_training_mode(False)
    return policy, cfg, meta
