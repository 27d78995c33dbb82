"""Evaluate the world model on a split: ``learn2fold eval wm --split S [--json]``.

The split's data-engine dataset (``data/wm/<split>``, generated when missing: 30,000
transitions of the split's instances, seed 0) is run through the checkpoint (the shipped
one by default) and scored by :mod:`world_model.metrics` with 95% bootstrap intervals over
instances. ``--limit N`` keeps the first N instances of the dataset. ``--json`` prints one
JSON object: ``validity_auroc, mask_iou, violation_auroc, reason_acc, delta_mae,
goal_mae`` (each ``{"value", "ci"}``; ``null`` where a subset has nothing to score), the
secondary metrics, and ``n``.

:class:`OpBaseline` is the no-graph-learning reference row: it sees only the op and
whether the action is in the env's cheap candidate mask
(:class:`~fold_env.envs.origami.masks.CandidateMasker`), with frequencies fitted on the
training set.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 (the torch convention)

from fold_env.dataengine.engine import REASONS
from fold_env.sim.actions import OPS, uses_slots

from .data import FeatureStore, default_workers, ensure_dataset
from .metrics import METRICS, Collected, metric_table
from .model import WorldModel

__all__ = ["OpBaseline", "collect_baseline", "collect_model", "eval_main", "evaluate_split"]

_OK = REASONS.index("ok")
_USES_EDGE = np.array([uses_slots(op)[0] for op in OPS])


@torch.no_grad()
def collect_model(
    model: WorldModel,
    store: FeatureStore,
    batch_size: int = 256,
    *,
    rows: np.ndarray | None = None,
    loss_cfg: Any = None,
) -> tuple[Collected, float]:
    """The model's predictions on ``rows`` of ``store`` (all by default), and the mean
    weighted training loss when ``loss_cfg`` (a :class:`TrainConfig`) is given."""
    from .train import compute_losses  # the training losses, for the held-out loss

    was = model.training
    model.eval()
    device = model.device
    parts, loss_sum, n_b = [], 0.0, 0
    for sel, batch in store.batches(batch_size, rows=rows):
        b = {k: v.to(device) for k, v in batch.items()}
        out = model(b)
        if loss_cfg is not None:
            losses = compute_losses(out, b, loss_cfg)
            loss_sum += float(
                sum(getattr(loss_cfg, f"w_{k}") * v for k, v in losses.items())
            ) * len(sel)
            n_b += len(sel)
        m = torch.sigmoid(out["mask_logit"])
        parts.append(
            _collected(
                store,
                sel,
                batch,
                p_valid=torch.sigmoid(out["valid_logit"]),
                reason_probs=F.softmax(out["reason_logits"], -1),
                goal_pred=out["goal"],
                mask_prob=m,
                violation_prob=torch.sigmoid(out["violation_logit"]),
                d_alpha_pred=out["delta"][:, 0] * m,
                d_rho_pred=out["delta"][:, 1] * m,
            )
        )
    model.train(was)
    return Collected.concat(parts), (loss_sum / n_b if n_b else float("nan"))


def _np(t: torch.Tensor | np.ndarray) -> np.ndarray:
    return t.detach().cpu().numpy() if torch.is_tensor(t) else np.asarray(t)


def _collected(
    store: FeatureStore, sel: np.ndarray, batch: dict[str, torch.Tensor], **pred: Any
) -> Collected:
    a = store.arrays
    return Collected(
        instance=a["row_instance"][sel],
        valid=_np(batch["valid"]),
        reason=_np(batch["reason"]),
        goal=_np(batch["goal"]),
        edge_row=_np(batch["edge_batch"]),
        mask=_np(batch["mask"]),
        violation=_np(batch["violation"]),
        d_alpha=_np((batch["next_alpha"] - batch["alpha_deg"]) / 180.0),
        d_rho=_np(batch["next_rho"] - batch["edge_x"][:, 1]),
        **{k: _np(v).astype(np.float64) for k, v in pred.items()},
    )


# ----------------------------------------------------------------------------- baseline
@dataclass
class OpBaseline:
    """Per-(op, in cheap mask) frequencies from the training set; no graph learning.

    * validity: P(valid | op, in the cheap candidate mask), Laplace-smoothed;
    * locality mask: the seed edge alone (nothing for ops without a seed);
    * violation score: 1 on the seed edge, 0 elsewhere;
    * reason: the training set's most frequent failure reason for (op, in mask) (the
      most frequent overall where that cell saw no failure) with probability
      1 − P(valid), ``ok`` with P(valid);
    * Δŝ: 0 (the state is predicted unchanged);
    * goal distance: the training mean of the goal distance after the step, per op."""

    p_valid: np.ndarray  # (n_ops, 2)
    reason: np.ndarray  # (n_ops, 2) reason index
    goal: np.ndarray  # (n_ops,)

    @classmethod
    def fit(cls, store: FeatureStore) -> OpBaseline:
        a = store.arrays
        op, cheap = a["row_action"][:, 0], a["row_in_cheap"].astype(np.int64)
        valid, reason = a["row_valid"], a["row_reason"]
        n_ops = len(OPS)
        cell = op * 2 + cheap
        n = np.bincount(cell, minlength=2 * n_ops)
        k = np.bincount(cell, weights=valid, minlength=2 * n_ops)
        p_valid = ((k + 1) / (n + 2)).reshape(n_ops, 2)
        fails = ~valid.astype(bool)
        overall = np.bincount(reason[fails], minlength=len(REASONS))
        overall[_OK] = -1
        counts = np.zeros((2 * n_ops, len(REASONS)))
        np.add.at(counts, (cell[fails], reason[fails]), 1)
        counts[:, _OK] = -1
        best = np.where(counts.max(1) > 0, counts.argmax(1), overall.argmax())
        n_op = np.bincount(op, minlength=n_ops)
        goal_sum = np.bincount(op, weights=a["row_goal_next"], minlength=n_ops)
        goal = np.where(n_op > 0, goal_sum / np.maximum(n_op, 1), a["row_goal_next"].mean())
        return cls(p_valid, best.reshape(n_ops, 2), goal)


def collect_baseline(
    base: OpBaseline, store: FeatureStore, rows: np.ndarray | None = None
) -> Collected:
    """The baseline's predictions on ``rows`` of ``store`` (all by default)."""
    a = store.arrays
    parts = []
    for sel, batch in store.batches(1024, rows=rows):
        op = a["row_action"][sel, 0]
        cheap = a["row_in_cheap"][sel].astype(np.int64)
        seed_row = np.zeros(len(batch["edge_batch"]), dtype=bool)
        has = _USES_EDGE[op]
        seeds = _np(batch["edge_offset"])[has] + a["row_action"][sel, 1][has]
        seed_row[seeds] = True
        p_valid = base.p_valid[op, cheap]
        probs = np.zeros((len(sel), len(REASONS)))
        probs[np.arange(len(sel)), base.reason[op, cheap]] = 1.0 - p_valid
        probs[:, _OK] = p_valid
        zeros = np.zeros(len(seed_row))
        parts.append(
            _collected(
                store,
                sel,
                batch,
                p_valid=p_valid,
                reason_probs=probs,
                goal_pred=base.goal[op],
                mask_prob=seed_row.astype(float),
                violation_prob=seed_row.astype(float),
                d_alpha_pred=zeros,
                d_rho_pred=zeros,
            )
        )
    return Collected.concat(parts)


# ----------------------------------------------------------------------------- CLI
def evaluate_split(
    split: str,
    *,
    checkpoint: str | None = None,
    limit: int | None = None,
    baseline: bool = False,
    data_dir: str = "data/wm",
    reps: int = 1000,
    batch_size: int = 256,
) -> dict[str, Any]:
    """The metric table (:func:`metric_table`) of the model — or of :class:`OpBaseline`
    fitted on the training set when ``baseline`` — on ``split``'s dataset."""
    from . import load_default, load_model

    workers = default_workers()
    store = FeatureStore.open(ensure_dataset(data_dir, split, workers=workers), workers=workers)
    rows = store.rows_of_instances(limit)
    if baseline:
        train = FeatureStore.open(ensure_dataset(data_dir, "train", workers=workers))
        col = collect_baseline(OpBaseline.fit(train), store, rows)
        source = "baseline:op+cheap-mask"
    else:
        model = load_model(checkpoint) if checkpoint else load_default()
        col, _ = collect_model(model, store, batch_size, rows=rows)
        source = checkpoint or "shipped"
    table = metric_table(col, ok_index=_OK, reps=reps)
    table["split"] = split
    table["predictor"] = source
    return table


def eval_main(args: Any) -> int:
    """``learn2fold eval wm``: print the split's metrics (a table, or JSON with ``--json``)."""
    from learnkit.checkpoint import CheckpointError

    try:
        table = evaluate_split(args.split, checkpoint=args.checkpoint, limit=args.limit)
    except (CheckpointError, FileNotFoundError) as exc:
        print(f"learn2fold eval wm: error: {exc}", file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(json.dumps(_finite(table)))
        return 0
    n = table["n"]
    print(f"world model on {args.split} ({n['rows']} rows, {n['instances']} instances)")
    for name in (*METRICS, "validity_acc", "reason_acc_all", "empty_mask_acc", "delta_alpha_deg"):
        m = table[name]
        print(f"  {name:16s} {m['value']:.4f}  [{m['ci'][0]:.4f}, {m['ci'][1]:.4f}]")
    return 0


def _finite(x: Any) -> Any:
    """NaN (a metric with no rows to score, e.g. a class absent under ``--limit``) as null:
    strict JSON has no NaN."""
    if isinstance(x, float) and not np.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return x
