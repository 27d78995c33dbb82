"""learnkit: configs with overrides, safetensors checkpoints, resumable training state."""

from __future__ import annotations

import io
import pickle
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import torch

from learnkit.checkpoint import (
    CheckpointError,
    load_checkpoint,
    load_training_state,
    save_checkpoint,
    save_training_state,
)
from learnkit.config import ConfigError, config_dict, load_config
from learnkit.runlog import RunLog
from learnkit.runtime import pick_device, seed_everything


@dataclass(frozen=True)
class Cfg:
    lr: float = 1e-3
    hidden: int = 32
    name: str = "x"
    dims: tuple[int, ...] = field(default=(1, 2))
    path: str | None = None


def test_config_reads_yaml_and_overrides_with_types(tmp_path: Path) -> None:
    f = tmp_path / "c.yaml"
    f.write_text("lr: 0.01\nhidden: 8\n")
    c = load_config(Cfg, f, ["hidden=16", "dims=[3, 4]", "lr=2"])
    assert c == Cfg(lr=2.0, hidden=16, dims=(3, 4))
    assert config_dict(c)["dims"] == [3, 4]
    with pytest.raises(ConfigError, match="unknown config keys"):
        load_config(Cfg, f, ["hiden=3"])
    with pytest.raises(ConfigError, match="expected int"):
        load_config(Cfg, None, ["hidden=abc"])
    with pytest.raises(ConfigError, match="key=value"):
        load_config(Cfg, None, ["hidden"])


def test_checkpoint_round_trip_and_refusals(tmp_path: Path) -> None:
    t = {"w": torch.arange(6.0).reshape(2, 3), "b": torch.tensor([1, 2], dtype=torch.int64)}
    p = save_checkpoint(tmp_path / "m.safetensors", t, {"config": {"hidden": 3}})
    got, meta = load_checkpoint(p)
    assert meta == {"config": {"hidden": 3}}
    assert all(torch.equal(got[k], t[k]) for k in t)
    # A pickle (what torch.save writes) under the right name is refused, never unpickled.
    bad = tmp_path / "evil.safetensors"
    buf = io.BytesIO()
    torch.save(t, buf)
    bad.write_bytes(buf.getvalue())
    (tmp_path / "evil.json").write_text("{}")
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        load_checkpoint(bad)
    bad.write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        load_checkpoint(bad)
    with pytest.raises(CheckpointError, match=r"\.safetensors"):
        load_checkpoint(tmp_path / "m.json")
    (tmp_path / "m.json").unlink()
    with pytest.raises(CheckpointError, match="sidecar"):
        load_checkpoint(p)


def _train(steps: int, resume_at: int | None, tmp: Path) -> torch.Tensor:
    seed_everything(0)
    model = torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.Dropout(0.2), torch.nn.Linear(8, 1))
    opt = torch.optim.AdamW(model.parameters(), lr=1e-2)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=steps)
    start = 0
    ckpt = tmp / "state.safetensors"
    if resume_at is not None and ckpt.exists():
        start = load_training_state(ckpt, model, opt, sched)["step"]
    for step in range(start, steps):
        x = torch.randn(16, 4)
        loss = (model(x).squeeze(-1) - x.sum(-1)).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if resume_at is not None and step + 1 == resume_at and not ckpt.exists():
            save_training_state(ckpt, model, opt, sched, {"step": step + 1})
            return torch.cat([p.detach().flatten() for p in model.parameters()])  # "killed"
    return torch.cat([p.detach().flatten() for p in model.parameters()])


def test_a_killed_run_resumes_to_the_same_weights(tmp_path: Path) -> None:
    full = _train(30, None, tmp_path)
    _train(30, 13, tmp_path)  # stops after saving at step 13
    resumed = _train(30, 13, tmp_path)
    assert torch.equal(full, resumed)


def test_runlog_appends_csv_across_runs(tmp_path: Path) -> None:
    with RunLog(tmp_path, tensorboard=False) as log:
        log.log(1, loss=0.5)
    with RunLog(tmp_path, tensorboard=False) as log:
        log.log(2, loss=0.25)
    lines = (tmp_path / "log.csv").read_text().splitlines()
    assert lines == ["step,loss", "1,0.5", "2,0.25"]


def test_pick_device() -> None:
    assert pick_device("cpu").type == "cpu"
    assert pick_device("auto").type in ("cpu", "cuda")
    if not torch.cuda.is_available():
        with pytest.raises(RuntimeError, match="CUDA"):
            pick_device("cuda")
