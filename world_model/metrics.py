"""Held-out metrics of a world-model predictor, with bootstrap confidence intervals.

Every metric is a weighted statistic of per-element values (a row, or an edge of a row),
each element belonging to an instance. The point value weights every element by 1; a
bootstrap replicate draws instances with replacement and weights each element by how
often its instance was drawn, so the interval reflects the spread over crease patterns,
not over the (correlated) rows of one instance. AUROC is rank-based (Mann-Whitney, ties
count one half), computed in numpy from one sort shared by all replicates.

The metrics (:func:`metric_table`):

* ``validity_auroc`` / ``validity_acc`` — P(valid) against Level-0's verdict, all rows
  (accuracy at 0.5);
* ``mask_iou`` — IoU of the predicted locality mask (m̂ > 0.5) with Level-0's affected
  mask, over valid rows whose mask is not empty (a valid step that changes no edge —
  turn over, rotate, a no-op — has no IoU; ``empty_mask_acc`` counts how often the
  prediction is empty there);
* ``violation_auroc`` — per-edge ĉ against the violation target, pooled over the edges
  of invalid rows;
* ``reason_acc`` — on invalid rows, the most likely failure reason (argmax over the
  reasons other than ``ok``) against Level-0's; ``reason_acc_all`` is the accuracy of
  the argmax over all classes on every row, ``ok`` included;
* ``delta_mae`` — on the changed edges (affected mask) of valid rows, the mean absolute
  error of the predicted state change Δŝ ⊙ m̂ against s_{t+1} − s_t, averaged over the
  two channels α/180 and ρ (``delta_alpha_deg``: the α part in degrees);
* ``goal_mae`` — the predicted goal distance after the step against the true one, all
  rows.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["METRICS", "Collected", "auroc", "bootstrap", "metric_table"]

#: The headline metrics, in table order.
METRICS = ("validity_auroc", "mask_iou", "violation_auroc", "reason_acc", "delta_mae", "goal_mae")


def auroc(scores: np.ndarray, labels: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Area under the ROC curve (ties count 1/2); NaN when a class is absent."""
    return float(_Auroc(scores, labels)(weights))


class _Auroc:
    """AUROC of fixed (score, label) pairs under any element weights: one sort, then
    O(n) per weighting."""

    def __init__(self, scores: np.ndarray, labels: np.ndarray) -> None:
        scores = np.asarray(scores, dtype=np.float64)
        self.labels = np.asarray(labels, dtype=bool)
        _, self.group = np.unique(scores, return_inverse=True)  # groups in rising order
        self.n_groups = int(self.group.max()) + 1 if len(scores) else 0

    def __call__(self, weights: np.ndarray | None) -> float:
        w = np.ones(len(self.labels)) if weights is None else np.asarray(weights, float)
        pos = np.bincount(self.group, weights=w * self.labels, minlength=self.n_groups)
        neg = np.bincount(self.group, weights=w * ~self.labels, minlength=self.n_groups)
        n_pos, n_neg = pos.sum(), neg.sum()
        if n_pos <= 0 or n_neg <= 0:
            return float("nan")
        below = np.cumsum(neg) - neg
        return float((pos * (below + 0.5 * neg)).sum() / (n_pos * n_neg))


@dataclass
class Collected:
    """A predictor's outputs on a set of rows, flattened (see :func:`metric_table`).

    Row arrays (R,): ``instance``, ``valid``, ``p_valid``, ``reason``, ``reason_probs``
    (R, C), ``goal``, ``goal_pred``. Edge arrays (ΣE over rows): ``edge_row``, ``mask``,
    ``mask_prob``, ``violation``, ``violation_prob``, ``d_alpha``/``d_rho`` (the true
    change) and ``d_alpha_pred``/``d_rho_pred`` (Δŝ ⊙ m̂), α in units of 180°."""

    instance: np.ndarray
    valid: np.ndarray
    p_valid: np.ndarray
    reason: np.ndarray
    reason_probs: np.ndarray
    goal: np.ndarray
    goal_pred: np.ndarray
    edge_row: np.ndarray
    mask: np.ndarray
    mask_prob: np.ndarray
    violation: np.ndarray
    violation_prob: np.ndarray
    d_alpha: np.ndarray
    d_rho: np.ndarray
    d_alpha_pred: np.ndarray
    d_rho_pred: np.ndarray

    @staticmethod
    def concat(parts: list[Collected]) -> Collected:
        out = {}
        offset = 0
        for name in Collected.__dataclass_fields__:
            vals = []
            offset = 0
            for p in parts:
                v = getattr(p, name)
                vals.append(v + offset if name == "edge_row" else v)
                offset += len(p.instance)
            out[name] = np.concatenate(vals)
        return Collected(**out)


def _weighted_mean(x: np.ndarray, w: np.ndarray) -> float:
    s = w.sum()
    return float((x * w).sum() / s) if s > 0 else float("nan")


def _statistics(c: Collected, ok_index: int) -> dict[str, Callable[[np.ndarray], float]]:
    """Each metric as a function of per-instance weights (counts of a bootstrap draw)."""
    inst, er = c.instance, c.edge_row
    valid = c.valid.astype(bool)
    # validity
    val_auc = _Auroc(c.p_valid, valid)
    val_correct = ((c.p_valid > 0.5) == valid).astype(float)
    # mask IoU per valid row with a non-empty mask
    pred = c.mask_prob > 0.5
    truth = c.mask.astype(bool)
    n_rows = len(inst)
    inter = np.bincount(er, weights=pred & truth, minlength=n_rows)
    union = np.bincount(er, weights=pred | truth, minlength=n_rows)
    n_true = np.bincount(er, weights=truth, minlength=n_rows)
    n_pred = np.bincount(er, weights=pred, minlength=n_rows)
    iou_rows = valid & (n_true > 0)
    iou = np.where(union > 0, inter / np.maximum(union, 1), 1.0)
    empty_rows = valid & (n_true == 0)
    # violation, pooled over the edges of invalid rows
    inv_edges = ~valid[er]
    viol_auc = _Auroc(c.violation_prob[inv_edges], c.violation[inv_edges])
    viol_inst = inst[er][inv_edges]
    # reasons
    probs = c.reason_probs.copy()
    probs_fail = probs.copy()
    probs_fail[:, ok_index] = -1.0
    fail_correct = (probs_fail.argmax(1) == c.reason).astype(float)
    all_correct = (probs.argmax(1) == c.reason).astype(float)
    # state change on changed edges of valid rows
    changed = truth & valid[er]
    err_a = np.abs(c.d_alpha_pred - c.d_alpha)[changed]
    err_r = np.abs(c.d_rho_pred - c.d_rho)[changed]
    ch_inst = inst[er][changed]
    goal_err = np.abs(c.goal_pred - c.goal)

    def rw(wi: np.ndarray) -> np.ndarray:
        return wi[inst]

    return {
        "validity_auroc": lambda wi: val_auc(rw(wi)),
        "validity_acc": lambda wi: _weighted_mean(val_correct, rw(wi)),
        "mask_iou": lambda wi: _weighted_mean(iou[iou_rows], rw(wi)[iou_rows]),
        "empty_mask_acc": lambda wi: _weighted_mean(
            (n_pred[empty_rows] == 0).astype(float), rw(wi)[empty_rows]
        ),
        "violation_auroc": lambda wi: viol_auc(wi[viol_inst]),
        "reason_acc": lambda wi: _weighted_mean(fail_correct[~valid], rw(wi)[~valid]),
        "reason_acc_all": lambda wi: _weighted_mean(all_correct, rw(wi)),
        "delta_mae": lambda wi: _weighted_mean((err_a + err_r) / 2, wi[ch_inst]),
        "delta_alpha_deg": lambda wi: _weighted_mean(180.0 * err_a, wi[ch_inst]),
        "goal_mae": lambda wi: _weighted_mean(goal_err, rw(wi)),
    }


def bootstrap(
    stat: Callable[[np.ndarray], float], n_instances: int, reps: int, seed: int
) -> tuple[float, float]:
    """The 95% percentile interval of ``stat`` over instance resamples."""
    rng = np.random.default_rng(seed)
    vals = []
    for _ in range(reps):
        counts = np.bincount(rng.integers(0, n_instances, n_instances), minlength=n_instances)
        vals.append(stat(counts.astype(float)))
    arr = np.asarray(vals, dtype=float)
    arr = arr[np.isfinite(arr)]
    if len(arr) == 0:
        return float("nan"), float("nan")
    lo, hi = np.percentile(arr, [2.5, 97.5])
    return float(lo), float(hi)


def metric_table(
    c: Collected, *, ok_index: int = 0, reps: int = 1000, seed: int = 0
) -> dict[str, object]:
    """Every metric as ``{"value": v, "ci": [lo, hi]}`` (``reps`` bootstrap replicates
    over instances; ``reps=0``: no interval), plus ``n`` (rows, instances, valid and
    invalid rows, changed edges)."""
    _, inst = np.unique(c.instance, return_inverse=True)
    c = Collected(**{**c.__dict__, "instance": inst})
    n_inst = int(inst.max()) + 1 if len(inst) else 0
    stats = _statistics(c, ok_index)
    ones = np.ones(n_inst)
    out: dict[str, object] = {}
    for name, fn in stats.items():
        value = fn(ones)
        ci = list(bootstrap(fn, n_inst, reps, seed)) if reps else [value, value]
        out[name] = {"value": value, "ci": ci}
    valid = c.valid.astype(bool)
    out["n"] = {
        "rows": len(valid),
        "instances": n_inst,
        "valid_rows": int(valid.sum()),
        "invalid_rows": int((~valid).sum()),
        "changed_edges": int((c.mask.astype(bool) & valid[c.edge_row]).sum()),
    }
    return out
