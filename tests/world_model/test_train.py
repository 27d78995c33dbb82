"""Training: overfitting a tiny set, checkpoints that reload exactly, resume after a kill."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import torch
from wm_helpers import tiny_overrides

from learnkit.checkpoint import CheckpointError, load_checkpoint
from learnkit.config import ConfigError, load_config
from world_model import load_model, save_model
from world_model.model import WMConfig, WorldModel
from world_model.train import TrainConfig, compute_losses, train_main


def _losses(run: Path) -> list[float]:
    with (run / "log.csv").open() as fh:
        return [float(r["loss"]) for r in csv.DictReader(fh) if r["loss"]]


def test_a_tiny_dataset_is_overfitted(tiny_store) -> None:
    """64 transitions, the training losses and optimizer: the loss falls by a large factor."""
    torch.manual_seed(0)
    model = WorldModel(WMConfig(hidden=32, layers=2))
    cfg = load_config(TrainConfig, None, tiny_overrides(Path(".")))
    opt = torch.optim.AdamW(model.parameters(), lr=5e-3)
    batch = tiny_store.batch(np.random.default_rng(0).choice(len(tiny_store), 64, replace=False))
    losses = []
    for _ in range(250):
        loss = sum(compute_losses(model(batch), batch, cfg).values())
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < losses[0] / 20, (losses[0], losses[-1])


def test_train_main_writes_logs_and_checkpoints(tiny_dataset: Path, tmp_path: Path) -> None:
    assert train_main(None, tiny_overrides(tiny_dataset), str(tmp_path), False) == 0
    losses = _losses(tmp_path)
    assert len(losses) >= 20 and np.mean(losses[-3:]) < np.mean(losses[:3])
    for name in ("model.safetensors", "model.json", "last.safetensors", "last.json"):
        assert (tmp_path / name).exists(), name
    model = load_model(tmp_path / "model.safetensors")
    assert "val" in model.meta and "validity_auroc" in model.meta["val"]


def test_a_saved_checkpoint_reloads_to_identical_predictions(tiny_store, tmp_path: Path) -> None:
    torch.manual_seed(3)
    model = WorldModel(WMConfig(hidden=16, layers=2)).eval()
    path = save_model(tmp_path / "m.safetensors", model, {"note": "test"})
    again = load_model(path)
    assert again.meta["note"] == "test"
    batch = tiny_store.batch(np.arange(16))
    with torch.no_grad():
        a, b = model(batch), again(batch)
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0)


def test_non_safetensors_files_are_refused(tmp_path: Path) -> None:
    model = WorldModel(WMConfig(hidden=8, layers=1))
    pickled = tmp_path / "weights.safetensors"
    torch.save(model.state_dict(), pickled)  # a torch pickle under the right name
    (tmp_path / "weights.json").write_text('{"kind": "learn2fold.world_model"}')
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        load_model(pickled)
    pt = tmp_path / "weights.pt"
    torch.save(model.state_dict(), pt)
    with pytest.raises(CheckpointError, match=r"must be a \.safetensors file"):
        load_model(pt)
    # a real safetensors file without the world model's sidecar is refused too
    other = tmp_path / "other.safetensors"
    save_model(other, model)
    (tmp_path / "other.json").write_text('{"kind": "something-else"}')
    with pytest.raises(CheckpointError, match="not a world-model checkpoint"):
        load_model(other)


def test_a_killed_run_resumes_to_the_same_final_weights(tiny_dataset: Path, tmp_path: Path) -> None:
    full, killed = tmp_path / "full", tmp_path / "killed"
    assert train_main(None, tiny_overrides(tiny_dataset), str(full), False) == 0
    # killed after 10 steps: its last saved state is step 8 (ckpt_every=4), as a real kill
    # loses what came after the last checkpoint
    assert train_main(None, tiny_overrides(tiny_dataset, stop_after=10), str(killed), False) == 0
    assert not (killed / "model.safetensors").exists()
    _, side = load_checkpoint(killed / "last.safetensors")
    assert side["counters"]["step"] == 8
    assert train_main(None, tiny_overrides(tiny_dataset), str(killed), True) == 0
    a, _ = load_checkpoint(full / "model.safetensors")
    b, _ = load_checkpoint(killed / "model.safetensors")
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k


def test_a_config_typo_is_an_error(tiny_dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="hiddn"):
        train_main(None, [*tiny_overrides(tiny_dataset), "hiddn=3"], str(tmp_path), False)


def test_the_shipped_config_loads() -> None:
    cfg = load_config(TrainConfig, Path(__file__).parents[2] / "configs" / "wm.yaml")
    assert cfg.train_transitions == 76_000 and cfg.epochs > 0
