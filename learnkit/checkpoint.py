"""Checkpoints: safetensors weights with a JSON sidecar, and resumable training state.

A checkpoint is two files: ``NAME.safetensors`` (the tensors, nothing executable) and
``NAME.json`` (the config and anything else a reader needs to rebuild the model). Loading
refuses anything that is not a safetensors file (a pickle, a torch ``.pt`` zip, a
truncated file) with a :class:`CheckpointError`, before it reads a tensor: weights are
never unpickled. Both files are written atomically (temp file + rename), the tensors
first, so a reader never sees a sidecar without its weights.

:func:`save_training_state` / :func:`load_training_state` keep what a killed run needs to
continue as if it had not stopped: the model, the optimizer's state (its tensors in the
safetensors file, its hyper-parameters in the sidecar), the scheduler, the RNG states and
the loop's counters.
"""

from __future__ import annotations

import json
import random
import struct
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.torch import load as st_load
from safetensors.torch import save as st_save

from fold_env.cp.io.atomic import atomic_write_bytes, atomic_write_text

__all__ = [
    "CheckpointError",
    "load_checkpoint",
    "load_training_state",
    "save_checkpoint",
    "save_training_state",
    "sidecar_path",
]

#: A safetensors header larger than this is refused (a real one is a few kB per tensor).
MAX_HEADER = 100_000_000


class CheckpointError(ValueError):
    """A file that is not a checkpoint of ours (wrong format, missing sidecar, mismatch)."""


def sidecar_path(path: str | Path) -> Path:
    """``x.safetensors`` → ``x.json``."""
    return Path(path).with_suffix(".json")


def _check_safetensors(path: Path, data: bytes) -> None:
    if path.suffix != ".safetensors":
        raise CheckpointError(f"{path}: a checkpoint must be a .safetensors file")
    if len(data) < 8:
        raise CheckpointError(f"{path}: not a safetensors file (too short)")
    (n,) = struct.unpack("<Q", data[:8])
    if n > MAX_HEADER or 8 + n > len(data) or data[8:9] != b"{":
        raise CheckpointError(
            f"{path}: not a safetensors file (no valid header; pickles and torch .pt files "
            "are refused)"
        )
    try:
        json.loads(data[8 : 8 + n])
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise CheckpointError(f"{path}: not a safetensors file (header is not JSON)") from None


def save_checkpoint(path: str | Path, tensors: dict[str, torch.Tensor], meta: dict) -> Path:
    """Write ``tensors`` to ``path`` (.safetensors) and ``meta`` to its JSON sidecar."""
    path = Path(path)
    if path.suffix != ".safetensors":
        raise CheckpointError(f"{path}: a checkpoint must be a .safetensors file")
    path.parent.mkdir(parents=True, exist_ok=True)
    flat = {k: v.detach().cpu().contiguous() for k, v in tensors.items()}
    atomic_write_bytes(path, st_save(flat))
    atomic_write_text(sidecar_path(path), json.dumps(meta, indent=2, sort_keys=True) + "\n")
    return path


def load_checkpoint(path: str | Path) -> tuple[dict[str, torch.Tensor], dict]:
    """The tensors and the sidecar of a checkpoint (``CheckpointError`` if not one)."""
    path = Path(path)
    data = path.read_bytes()
    _check_safetensors(path, data)
    side = sidecar_path(path)
    if not side.exists():
        raise CheckpointError(f"{path}: its JSON sidecar {side.name} is missing")
    try:
        meta = json.loads(side.read_text())
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{side}: not valid JSON ({exc})") from None
    try:
        tensors = st_load(data)
    except Exception as exc:  # safetensors raises its own error types
        raise CheckpointError(f"{path}: unreadable safetensors file ({exc})") from None
    return tensors, meta


# ----------------------------------------------------------------------------- training
def _split_optimizer(state: dict) -> tuple[dict[str, torch.Tensor], dict]:
    tensors, plain = {}, {}
    for idx, slots in state["state"].items():
        for name, value in slots.items():
            key = f"optim.{idx}.{name}"
            if torch.is_tensor(value):
                tensors[key] = value
            else:
                plain[key] = value
    return tensors, {"param_groups": state["param_groups"], "plain": plain}


def _join_optimizer(tensors: dict[str, torch.Tensor], meta: dict) -> dict:
    state: dict[int, dict[str, Any]] = {}
    items = [(k, v) for k, v in tensors.items() if k.startswith("optim.")]
    items += list(meta["plain"].items())
    for key, value in items:
        _, idx, name = key.split(".", 2)
        state.setdefault(int(idx), {})[name] = value
    return {"state": state, "param_groups": meta["param_groups"]}


def save_training_state(
    path: str | Path,
    model: torch.nn.Module,
    optimizer: torch.optim.Optimizer,
    scheduler: Any,
    counters: dict,
    meta: dict | None = None,
) -> Path:
    """Everything a killed run needs to resume: weights, optimizer, scheduler, RNGs."""
    tensors = {f"model.{k}": v for k, v in model.state_dict().items()}
    opt_tensors, opt_meta = _split_optimizer(optimizer.state_dict())
    tensors.update(opt_tensors)
    tensors["rng.torch"] = torch.get_rng_state()
    np_state = np.random.get_state()
    side = {
        **(meta or {}),
        "counters": counters,
        "optimizer": opt_meta,
        "scheduler": scheduler.state_dict() if scheduler is not None else None,
        "rng": {
            "python": [random.getstate()[0], list(random.getstate()[1]), random.getstate()[2]],
            "numpy": [np_state[0], np_state[1].tolist(), *np_state[2:]],
        },
    }
    return save_checkpoint(path, tensors, side)


def load_training_state(
    path: str | Path,
    model: torch.nn.Module,
    optimizer: torch.optim.Optimizer,
    scheduler: Any,
) -> dict:
    """Restore what :func:`save_training_state` wrote; returns its counters."""
    tensors, side = load_checkpoint(path)
    weights = {k.removeprefix("model."): v for k, v in tensors.items() if k.startswith("model.")}
    model.load_state_dict(weights)
    optimizer.load_state_dict(_join_optimizer(tensors, side["optimizer"]))
    if scheduler is not None and side.get("scheduler") is not None:
        scheduler.load_state_dict(side["scheduler"])
    torch.set_rng_state(tensors["rng.torch"])
    py = side["rng"]["python"]
    random.setstate((py[0], tuple(py[1]), py[2]))
    npst = side["rng"]["numpy"]
    np.random.set_state((npst[0], np.asarray(npst[1], dtype=np.uint32), *npst[2:]))
    return side["counters"]
