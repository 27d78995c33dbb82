"""Seeds, devices and distributed training.

* :func:`seed_everything` seeds Python, numpy and torch and asks torch for deterministic
  kernels, so a seeded CPU run repeats bit for bit;
* :func:`pick_device`: ``"auto"`` is CUDA when present, else CPU; ``"cpu"`` / ``"cuda"``
  as asked (``cuda`` without a GPU is an error, not a silent CPU run);
* :func:`ddp_context`: when launched by ``torchrun`` (``WORLD_SIZE`` > 1 in the
  environment) it joins the process group (NCCL on CUDA, Gloo on CPU) and says this
  process's rank; otherwise a single process of rank 0.
"""

from __future__ import annotations

import os
import random
from dataclasses import dataclass

import numpy as np
import torch

__all__ = ["DDPInfo", "ddp_context", "pick_device", "seed_everything"]


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)


def pick_device(name: str = "auto") -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise RuntimeError(f"device {name!r} was asked for, but torch sees no CUDA device")
    return torch.device(name)


@dataclass(frozen=True)
class DDPInfo:
    rank: int
    world_size: int
    local_rank: int

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def ddp_context(device: torch.device) -> DDPInfo:
    """Join the process group when run under ``torchrun``; a no-op otherwise."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return DDPInfo(0, 1, 0)
    import torch.distributed as dist

    if not dist.is_initialized():
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    return DDPInfo(dist.get_rank(), world, int(os.environ.get("LOCAL_RANK", "0")))
