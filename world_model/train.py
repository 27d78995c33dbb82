"""Train the graph world model: ``learn2fold train wm --config configs/wm.yaml``.

Reads top to bottom (CleanRL style): config → data → model → optimizer → loop → final
checkpoint. Every hyper-parameter is a field of :class:`TrainConfig` (``configs/wm.yaml``
sets them; ``key=value`` overrides them on the command line).

* **Data**: the data engine's datasets of the ``train`` and ``val`` splits under
  ``data_dir`` (generated when missing), through their feature caches
  (:mod:`world_model.data`); or any dataset directories given as ``train_data`` /
  ``val_data``.
* **Losses**, one per head, weighted by ``w_*``: Δŝ — smooth L1 on the changed edges of
  valid rows (the affected mask teacher-forces which edges; eq. 2's gate m̂ is trained by
  the mask loss); m̂ — BCE against Level-0's affected mask on valid rows; ĉ — BCE against
  the violation target on invalid rows; validity — BCE; reason — cross-entropy over every
  reason, ``ok`` included, all rows; goal — smooth L1 on the goal distance after the step.
  Per-edge losses are means over the edges they cover.
* **Optimizer**: AdamW (fused; weight decay on matrices only), linear warm-up then a cosine decay
  to ``min_lr_frac · lr`` per optimizer step; gradients clipped to ``grad_clip``.
* **Each epoch**: held-out metrics on ``val`` (:mod:`world_model.metrics`, no interval),
  logged with the training losses to ``log.csv`` (and TensorBoard when installed).
* **Checkpoints**: ``last.safetensors`` (model, optimizer, scheduler, RNGs, counters)
  every ``ckpt_every`` steps and at each epoch's end; ``--resume`` continues from it and
  reaches the same final weights as an uninterrupted run (the batch order is a function
  of (seed, epoch) alone). ``model.safetensors`` + ``model.json``: the final weights and
  config (and a copy at ``export`` when set). ``stop_after`` ends a run abruptly after that
  many steps without saving, as a kill would (for the resume test).
* **Devices**: CPU by default (``device: auto`` takes CUDA when present); under
  ``torchrun`` each process trains on its slice of every batch with DDP.
"""

from __future__ import annotations

import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 (the torch convention)
from tqdm import tqdm

from learnkit.checkpoint import load_training_state, save_training_state, sidecar_path
from learnkit.config import config_dict, load_config
from learnkit.runlog import RunLog
from learnkit.runtime import ddp_context, pick_device, seed_everything

from . import CHECKPOINT_KIND, save_model
from .data import CACHE_VERSION, FeatureStore, default_workers, ensure_dataset
from .evaluate import collect_model
from .metrics import metric_table
from .model import WMConfig, WorldModel

__all__ = ["TrainConfig", "compute_losses", "train_main"]


@dataclass
class TrainConfig:
    """Every knob of a training run (``configs/wm.yaml``)."""

    # data
    data_dir: str = "data/wm"
    train_data: str = ""  # a dataset directory; empty: data_dir/train, generated if missing
    val_data: str = ""  # likewise data_dir/val
    train_transitions: int = 76_000
    val_transitions: int = 30_000
    data_seed: int = 0
    data_workers: int = 2
    # model
    hidden: int = 64
    layers: int = 4
    # optimization
    epochs: int = 20
    batch_size: int = 64
    lr: float = 2e-3
    min_lr_frac: float = 0.05
    warmup_steps: int = 200
    weight_decay: float = 0.01
    grad_clip: float = 1.0
    # losses
    w_delta: float = 1.0
    w_mask: float = 1.0
    w_violation: float = 1.0
    w_valid: float = 1.0
    w_reason: float = 1.0
    w_goal: float = 1.0
    mask_pos_weight: float = 1.0
    violation_pos_weight: float = 1.0
    # run
    seed: int = 0
    device: str = "auto"
    threads: int = 0  # torch.set_num_threads; 0 leaves torch's default
    eval_batch_size: int = 256
    log_every: int = 50
    ckpt_every: int = 500
    stop_after: int = 0  # end abruptly after this many steps (a simulated kill); 0: off
    progress: bool = True
    tensorboard: bool = True
    export: str = ""  # also write the final checkpoint here (e.g. the shipped one)


def compute_losses(
    out: dict[str, torch.Tensor], batch: dict[str, torch.Tensor], cfg: TrainConfig
) -> dict[str, torch.Tensor]:
    """One loss per head (see the module docstring); empty selections give 0."""
    valid = batch["valid"]
    edge_valid = valid[batch["edge_batch"]]
    mask = batch["mask"]
    zero = out["goal"].sum() * 0.0

    def bce(logits: torch.Tensor, target: torch.Tensor, pos_weight: float) -> torch.Tensor:
        if logits.numel() == 0:
            return zero
        pw = torch.tensor(pos_weight, device=logits.device)
        return F.binary_cross_entropy_with_logits(logits, target.float(), pos_weight=pw)

    changed = mask & edge_valid
    if changed.any():
        d_alpha = (batch["next_alpha"] - batch["alpha_deg"]) / 180.0
        d_rho = batch["next_rho"] - batch["edge_x"][:, 1]
        target = torch.stack([d_alpha, d_rho], -1)[changed]
        delta = F.smooth_l1_loss(out["delta"][changed], target, beta=0.1)
    else:
        delta = zero
    return {
        "delta": delta,
        "mask": bce(out["mask_logit"][edge_valid], mask[edge_valid], cfg.mask_pos_weight),
        "violation": bce(
            out["violation_logit"][~edge_valid],
            batch["violation"][~edge_valid],
            cfg.violation_pos_weight,
        ),
        "valid": bce(out["valid_logit"], valid, 1.0),
        "reason": F.cross_entropy(out["reason_logits"], batch["reason"]),
        "goal": F.smooth_l1_loss(out["goal"], batch["goal"], beta=0.05),
    }


def _to(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


def _meta(cfg: TrainConfig, mcfg: WMConfig, extra: dict) -> dict:
    return {
        "kind": CHECKPOINT_KIND,
        "model": mcfg.to_dict(),
        "train": config_dict(cfg),
        "feature_cache_version": CACHE_VERSION,
        **extra,
    }


def train_main(config_path: str | None, overrides: list[str], out: str, resume: bool) -> int:
    """Train per the config; 0 when the run finished (or stopped by ``stop_after``)."""
    cfg = load_config(TrainConfig, config_path, overrides)
    out_dir = Path(out)
    device = pick_device(cfg.device)
    ddp = ddp_context(device)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    seed_everything(cfg.seed)

    # ---------------------------------------------------------------- data
    workers = cfg.data_workers or default_workers()
    roots = []
    for split, given, n in (
        ("train", cfg.train_data, cfg.train_transitions),
        ("val", cfg.val_data, cfg.val_transitions),
    ):
        if given:
            roots.append(Path(given))
        elif ddp.is_main:
            roots.append(
                ensure_dataset(
                    cfg.data_dir, split, transitions=n, seed=cfg.data_seed, workers=workers
                )
            )
        else:
            roots.append(Path(cfg.data_dir) / split)
    if ddp.is_main:  # the caches are made once, by rank 0
        train = FeatureStore.open(roots[0], workers=workers, progress=cfg.progress)
        val = FeatureStore.open(roots[1], workers=workers, progress=cfg.progress)
    if ddp.world_size > 1:
        torch.distributed.barrier()
    if not ddp.is_main:
        train = FeatureStore.open(roots[0], workers=1, progress=False)
        val = FeatureStore.open(roots[1], workers=1, progress=False)

    # ---------------------------------------------------------------- model
    mcfg = WMConfig(hidden=cfg.hidden, layers=cfg.layers)
    model = WorldModel(mcfg).to(device)
    net: torch.nn.Module = model
    if ddp.world_size > 1:
        net = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[ddp.local_rank] if device.type == "cuda" else None
        )
    n_params = sum(p.numel() for p in model.parameters())

    # ---------------------------------------------------------------- optimizer
    decay = [p for p in model.parameters() if p.dim() >= 2]
    no_decay = [p for p in model.parameters() if p.dim() < 2]
    opt = torch.optim.AdamW(
        [{"params": decay, "weight_decay": cfg.weight_decay}, {"params": no_decay}],
        lr=cfg.lr,
        weight_decay=0.0,
        fused=True,  # one kernel for all parameters: 0.6 ms a step instead of 3.6 (CPU)
    )
    # every batch is split over the processes: under DDP the last, partial batch is dropped
    # (a process must never get an empty slice)
    steps_per_epoch = (
        math.ceil(len(train) / cfg.batch_size)
        if ddp.world_size == 1
        else len(train) // cfg.batch_size
    )
    total_steps = cfg.epochs * steps_per_epoch
    warmup = min(cfg.warmup_steps, max(total_steps - 1, 0))
    cosine = torch.optim.lr_scheduler.CosineAnnealingLR(
        opt, T_max=max(total_steps - warmup, 1), eta_min=cfg.lr * cfg.min_lr_frac
    )
    sched: torch.optim.lr_scheduler.LRScheduler = cosine
    if warmup > 0:
        ramp = torch.optim.lr_scheduler.LinearLR(opt, start_factor=0.01, total_iters=warmup)
        sched = torch.optim.lr_scheduler.SequentialLR(opt, [ramp, cosine], milestones=[warmup])

    # ---------------------------------------------------------------- resume
    last = out_dir / "last.safetensors"
    epoch, batch_idx, step = 0, 0, 0
    if resume and last.exists():
        counters = load_training_state(last, model, opt, sched)
        epoch, batch_idx, step = counters["epoch"], counters["batch"], counters["step"]
        if ddp.is_main:
            print(f"world model: resuming {last} at epoch {epoch}, step {step}")
    elif ddp.is_main:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "log.csv").unlink(missing_ok=True)  # a fresh run starts a fresh log
    meta = {"n_params": n_params, "train_rows": len(train), "val_rows": len(val)}
    if ddp.is_main:
        print(
            f"world model: {n_params} parameters; {len(train)} train / {len(val)} val rows; "
            f"{cfg.epochs} epochs x {steps_per_epoch} steps on {device}"
        )

    def save_state(epoch: int, batch_idx: int, step: int) -> None:
        if ddp.is_main:
            counters = {"epoch": epoch, "batch": batch_idx, "step": step}
            save_training_state(last, model, opt, sched, counters, _meta(cfg, mcfg, meta))

    # ---------------------------------------------------------------- loop
    weights = {
        "delta": cfg.w_delta,
        "mask": cfg.w_mask,
        "violation": cfg.w_violation,
        "valid": cfg.w_valid,
        "reason": cfg.w_reason,
        "goal": cfg.w_goal,
    }
    log_keys = ["epoch", "lr", "loss", *(f"loss_{k}" for k in weights), "transitions_per_s"]
    log_keys += [f"val_{k}" for k in ("validity_auroc", "mask_iou", "violation_auroc")]
    log_keys += [f"val_{k}" for k in ("reason_acc", "delta_mae", "goal_mae", "loss")]
    blank = dict.fromkeys(log_keys, "")
    log = RunLog(out_dir, tensorboard=cfg.tensorboard) if ddp.is_main else None
    bar = tqdm(
        total=total_steps, initial=step, disable=not (cfg.progress and ddp.is_main), unit="step"
    )
    steps_this_run, seen, t_log = 0, 0, time.perf_counter()
    sums = dict.fromkeys(weights, 0.0)
    n_sums = 0
    while epoch < cfg.epochs:
        perm = np.random.default_rng([cfg.seed, epoch]).permutation(len(train))
        model.train()
        while batch_idx < steps_per_epoch:
            rows = perm[batch_idx * cfg.batch_size : (batch_idx + 1) * cfg.batch_size]
            rows = rows[ddp.rank :: ddp.world_size]
            batch = _to(train.batch(rows), device)
            out = net(batch)
            losses = compute_losses(out, batch, cfg)
            loss = sum(weights[k] * v for k, v in losses.items())
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            sched.step()
            batch_idx += 1
            step += 1
            steps_this_run += 1
            seen += len(rows) * ddp.world_size
            for k, v in losses.items():
                sums[k] += float(v.detach())
            n_sums += 1
            bar.update(1)
            if cfg.stop_after and steps_this_run >= cfg.stop_after:
                bar.close()
                if log is not None:
                    log.close()
                print(f"world model: stopped after {steps_this_run} steps (stop_after)")
                return 0
            if log is not None and step % cfg.log_every == 0:
                dt = time.perf_counter() - t_log
                row = {k: sums[k] / n_sums for k in weights}
                total = sum(weights[k] * row[k] for k in weights)
                log.log(
                    step,
                    **{
                        **blank,
                        "epoch": epoch,
                        "lr": sched.get_last_lr()[0],
                        "loss": total,
                        **{f"loss_{k}": v for k, v in row.items()},
                        "transitions_per_s": seen / max(dt, 1e-9),
                    },
                )
                bar.set_postfix(loss=f"{total:.4f}", tps=f"{seen / max(dt, 1e-9):.0f}")
                sums, n_sums, seen, t_log = dict.fromkeys(weights, 0.0), 0, 0, time.perf_counter()
            if step % cfg.ckpt_every == 0:
                save_state(epoch, batch_idx, step)
        # -------------------------------------------------------- held-out evaluation
        epoch += 1
        batch_idx = 0
        if ddp.is_main:
            t_eval = time.perf_counter()
            col, val_loss = collect_model(model, val, cfg.eval_batch_size, loss_cfg=cfg)
            table = metric_table(col, reps=0)
            vals = {f"val_{k}": table[k]["value"] for k in log_keys_val(log_keys)}  # type: ignore[index]
            vals["val_loss"] = val_loss
            if log is not None:
                log.log(step, **{**blank, "epoch": epoch, **vals})
            bar.write(
                f"epoch {epoch}/{cfg.epochs} val: "
                + " ".join(f"{k[4:]}={v:.4f}" for k, v in vals.items())
                + f" ({time.perf_counter() - t_eval:.0f} s)"
            )
            meta["val"] = {k[4:]: v for k, v in vals.items()}
        save_state(epoch, 0, step)
        t_log = time.perf_counter()
        seen = 0
    bar.close()
    if log is not None:
        log.close()

    # ---------------------------------------------------------------- final checkpoint
    if ddp.is_main:
        final = save_model(out_dir / "model.safetensors", model, _meta(cfg, mcfg, meta))
        print(f"world model: wrote {final}")
        if cfg.export:
            dest = Path(cfg.export)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(final, dest)
            shutil.copyfile(sidecar_path(final), sidecar_path(dest))
            print(f"world model: exported to {dest}")
    if ddp.world_size > 1:
        torch.distributed.barrier()
    return 0


def log_keys_val(keys: list[str]) -> list[str]:
    """The metric names among the ``val_*`` log keys (``val_loss`` aside)."""
    return [k[4:] for k in keys if k.startswith("val_") and k != "val_loss"]
