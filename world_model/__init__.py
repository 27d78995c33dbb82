"""The graph world model: residual dynamics, locality mask, violation and step heads.

``M_φ(G*, s_t, a_t) → (Δŝ_t, m̂_t, ĉ_{t+1})`` with ŝ_{t+1} = s_t + Δŝ_t ⊙ expand(m̂_t)
(paper §3.3, eq. 2), plus step validity, reason class and goal progress
(:mod:`world_model.model`); trained on the data engine's transitions
(:mod:`world_model.train`), evaluated per split (:mod:`world_model.evaluate`).
Design note: ``docs/design/world-model.md``.

``load_default()`` is the shipped checkpoint (trained on the default dataset);
``load_model(path)`` any other. Depends on fold_env (never the reverse).
"""

from __future__ import annotations

from pathlib import Path

from .model import Prediction, WMConfig, WorldModel

__all__ = [
    "DEFAULT_CHECKPOINT",
    "Prediction",
    "WMConfig",
    "WorldModel",
    "load_default",
    "load_model",
    "save_model",
]

#: The ``kind`` every world-model checkpoint's sidecar carries.
CHECKPOINT_KIND = "learn2fold.world_model"

#: The shipped checkpoint (its JSON sidecar beside it).
DEFAULT_CHECKPOINT = Path(__file__).parent / "checkpoints" / "wm_default.safetensors"


def load_model(path: str | Path, *, device: str = "cpu") -> WorldModel:
    """A :class:`WorldModel` from a safetensors checkpoint and its JSON sidecar, in eval
    mode. A file that is not one (a pickle, a ``.pt``, no sidecar) raises
    :class:`learnkit.checkpoint.CheckpointError`; weights are never unpickled."""
    from learnkit.checkpoint import CheckpointError, load_checkpoint

    tensors, meta = load_checkpoint(path)
    if meta.get("kind") != CHECKPOINT_KIND or "model" not in meta:
        raise CheckpointError(f"{path}: not a world-model checkpoint (its sidecar says otherwise)")
    model = WorldModel(WMConfig.from_dict(meta["model"]))
    try:
        model.load_state_dict(tensors)
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not fit the sidecar's config ({exc})") from None
    model.meta = meta  # type: ignore[attr-defined]
    return model.to(device).eval()


def save_model(path: str | Path, model: WorldModel, extra: dict | None = None) -> Path:
    """Write ``model`` as a checkpoint: safetensors weights and a JSON sidecar with its
    :class:`WMConfig` (``model``), the ``kind``, and ``extra`` (the training config,
    validation metrics, ...)."""
    from learnkit.checkpoint import save_checkpoint

    meta = {**(extra or {}), "kind": CHECKPOINT_KIND, "model": model.config.to_dict()}
    return save_checkpoint(path, model.state_dict(), meta)


def load_default(*, device: str = "cpu") -> WorldModel:
    """The shipped world model (``world_model/checkpoints/wm_default.safetensors``)."""
    return load_model(DEFAULT_CHECKPOINT, device=device)
