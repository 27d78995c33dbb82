"""Helpers of the world-model tests."""

from __future__ import annotations

from pathlib import Path


def tiny_overrides(dataset: Path, **extra: object) -> list[str]:
    """``key=value`` overrides of a small, fast training run on the tiny dataset."""
    values = {
        "train_data": str(dataset),
        "val_data": str(dataset),
        "hidden": 16,
        "layers": 2,
        "epochs": 2,
        "batch_size": 32,
        "lr": 3e-3,
        "warmup_steps": 2,
        "data_workers": 1,
        "threads": 1,
        "log_every": 1,
        "ckpt_every": 4,
        "progress": False,
        "tensorboard": False,
        **extra,
    }
    return [f"{k}={v}" for k, v in values.items()]
