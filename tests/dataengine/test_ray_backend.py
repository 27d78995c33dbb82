"""The data engine's Ray backend makes the same shards as the process pool.

Needs the ``ray`` extra (CI installs it); skipped where Ray is not installed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fold_env.dataengine.engine import DataConfig, generate

ray = pytest.importorskip("ray")

CONFIG = DataConfig(target_transitions=300, instances_per_shard=4, categories=("dog_face", "cup"))


def _shards(path: Path) -> dict[str, str]:
    shards = json.loads((path / "manifest.json").read_text())["shards"]
    return {name: entry["sha256"] for name, entry in shards.items()}


def test_ray_backend_matches_the_process_backend(tmp_path: Path) -> None:
    by_process, by_ray = tmp_path / "process", tmp_path / "ray"
    generate(by_process, CONFIG, workers=1)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        report = generate(by_ray, CONFIG, backend="ray")
    finally:
        ray.shutdown()
    assert report.made == report.shards >= 2
    assert _shards(by_ray) == _shards(by_process)
    for name in _shards(by_ray):
        assert (by_ray / name).read_bytes() == (by_process / name).read_bytes()
