"""A tiny data-engine dataset of dog_face and cup (about 400 transitions, made once per session)
and its world-model feature cache, shared by the world-model tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from fold_env.dataengine.engine import DataConfig, generate

TINY = DataConfig(target_transitions=400, categories=("dog_face", "cup"), instances_per_shard=4)


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wm_tiny")
    generate(out, TINY)
    return out


@pytest.fixture(scope="session")
def tiny_store(tiny_dataset: Path):
    from world_model.data import FeatureStore

    return FeatureStore.open(tiny_dataset, workers=1, progress=False)


@pytest.fixture(autouse=True)
def one_torch_thread():
    """These tests' tensors are small: one intra-op thread is faster, and on a shared
    machine two threads wait on each other at every op (see docs/design/world-model.md)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
