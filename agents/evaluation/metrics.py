"""The paper's metrics (SPEC §10), per episode and over a set of episodes, with bootstrap CIs.

Per episode (:func:`episode_metrics`, from what the harness records):

* **tokens** — each action is a set of slot tokens ``op:valley``, ``edge:17``,
  ``side:left``, ``scope:flap``, ``angle:180`` (slots the op does not use are NONE and are
  not tokens; ``stop`` has none). Tokens are compared *step by step*: the k-th executed
  (valid) action against the k-th action of the expert program; ``tp`` counts the tokens
  the two share, summed over the steps both have; every token of an executed action is
  predicted (``n_pred``), every token of an expert action is reference (``n_ref``), so
  extra steps cost precision and missing ones recall. (An order-free bag of tokens was
  tried first: the uniform random agent scored F1 ≈ 0.4 on it, since a few tokens —
  ``op:valley``, ``scope:all``, ``angle:180`` — fill most programs; aligned by step it
  scores what a policy gets right where it matters);
* **edge IoU** — |A ∩ B| / |A ∪ B| of the edges the episode's executed actions changed (the
  union of the simulator's affected masks) and the edges the expert program changes
  (1 when both are empty);
* **success** — the final state is the target (goal distance 0);
* **step validity** — valid proposed steps / proposed steps (``stop`` included);
* **goal distance** — the final state's goal distance (the fraction of creases whose
  angle differs from the target's, ``fold_env.envs.origami.reward.goal_distance``).

Over episodes (:func:`summarize`): precision = Σtp / Σpredicted and recall = Σtp /
Σreference *within each category* (micro over tokens), F1 from them, then each averaged
over categories; Edge-IoU the mean per category, averaged over categories; **Cat-SR** the
success rate per category, averaged over categories; **Traj-SR** the fraction of all
episodes that succeed with every proposed step valid; **Step-Valid** Σvalid / Σproposed;
**Goal-Dist** the mean final distance. Every metric comes with its count and a 95%
bootstrap confidence interval (episodes resampled within each category, so the category
mix stays fixed; percentile interval over ``n_boot`` resamples, seeded).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fold_env.sim.actions import FoldAction, Op

__all__ = ["METRICS", "action_tokens", "episode_metrics", "summarize"]

#: The summary's metric names, in table order.
METRICS = ("precision", "recall", "f1", "edge_iou", "cat_sr", "traj_sr", "step_valid", "goal_dist")


def action_tokens(action: FoldAction) -> list[str]:
    """The slot tokens of one action (none for ``stop``)."""
    if action.op is Op.STOP:
        return []
    out = [f"op:{action.op.value}"]
    if action.edge is not None:
        out.append(f"edge:{action.edge}")
    if action.side is not None:
        out.append(f"side:{action.side.value}")
    if action.scope is not None:
        out.append(f"scope:{action.scope.value}")
    if action.angle is not None:
        out.append(f"angle:{action.angle:g}")
    return out


def episode_metrics(
    actions: Sequence[FoldAction | None],
    valid: Sequence[bool],
    affected: np.ndarray,
    expert_actions: Sequence[FoldAction],
    expert_affected: np.ndarray,
    goal_distance: float,
) -> dict[str, Any]:
    """One episode's counts (see the module docstring). ``actions`` are the proposed ones
    (None where the agent's output was no action; such a step is invalid); ``affected`` /
    ``expert_affected``: bool per CP edge, the union of the executed / expert steps'
    affected masks."""
    pred = [set(action_tokens(a)) for a, ok in zip(actions, valid, strict=True) if ok]
    ref = [set(action_tokens(a)) for a in expert_actions]
    pred = [t for t in pred if t]  # stop has no tokens and is no step of the sequence
    ref = [t for t in ref if t]
    tp = sum(len(p & r) for p, r in zip(pred, ref, strict=False))
    a, b = np.asarray(affected, bool), np.asarray(expert_affected, bool)
    union = int(np.count_nonzero(a | b))
    iou = 1.0 if union == 0 else int(np.count_nonzero(a & b)) / union
    n_valid = int(sum(bool(v) for v in valid))
    return {
        "tp": tp,
        "n_pred": sum(len(p) for p in pred),
        "n_ref": sum(len(r) for r in ref),
        "edge_iou": iou,
        "success": bool(goal_distance == 0.0),
        "steps": len(actions),
        "valid_steps": n_valid,
        "all_valid": n_valid == len(actions),
        "goal_dist": float(goal_distance),
    }


def _table(rows: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    keys = ("tp", "n_pred", "n_ref", "edge_iou", "success", "steps", "valid_steps", "all_valid")
    out = {k: np.array([float(r[k]) for r in rows]) for k in keys}
    out["goal_dist"] = np.array([float(r["goal_dist"]) for r in rows])
    return out


def _point(t: dict[str, np.ndarray], cat: np.ndarray, n_cat: int) -> dict[str, float]:
    """Every metric for one (re)sample; ``cat`` is each row's category index."""

    def per_cat(x: np.ndarray) -> np.ndarray:
        return np.bincount(cat, weights=x, minlength=n_cat)

    count = np.bincount(cat, minlength=n_cat).astype(float)
    tp, npred, nref = per_cat(t["tp"]), per_cat(t["n_pred"]), per_cat(t["n_ref"])
    prec = np.divide(tp, npred, out=np.zeros(n_cat), where=npred > 0)
    rec = np.divide(tp, nref, out=np.zeros(n_cat), where=nref > 0)
    f1 = np.divide(2 * prec * rec, prec + rec, out=np.zeros(n_cat), where=(prec + rec) > 0)
    has = count > 0
    steps = t["steps"].sum()
    return {
        "precision": float(prec[has].mean()),
        "recall": float(rec[has].mean()),
        "f1": float(f1[has].mean()),
        "edge_iou": float((per_cat(t["edge_iou"])[has] / count[has]).mean()),
        "cat_sr": float((per_cat(t["success"])[has] / count[has]).mean()),
        "traj_sr": float(np.mean(t["success"] * t["all_valid"])),
        "step_valid": float(t["valid_steps"].sum() / steps) if steps else 1.0,
        "goal_dist": float(t["goal_dist"].mean()),
    }


def summarize(
    rows: Sequence[Mapping[str, Any]], *, n_boot: int = 1000, seed: int = 0
) -> dict[str, dict[str, Any]]:
    """Metric → ``{"value", "ci": [lo, hi], "n"}`` over episode rows (each with a
    ``category`` and the :func:`episode_metrics` counts); ``n`` is the number of episodes
    (``steps`` for Step-Valid, categories for the category averages is in ``categories``)."""
    if not rows:
        return {m: {"value": None, "ci": [None, None], "n": 0} for m in METRICS}
    names = sorted({r["category"] for r in rows})
    cat = np.array([names.index(r["category"]) for r in rows])
    t = _table(rows)
    point = _point(t, cat, len(names))
    rng = np.random.default_rng(seed)
    groups = [np.flatnonzero(cat == k) for k in range(len(names))]
    boots = {m: np.empty(n_boot) for m in METRICS}
    for b in range(n_boot):
        idx = np.concatenate([g[rng.integers(len(g), size=len(g))] for g in groups])
        vals = _point({k: v[idx] for k, v in t.items()}, cat[idx], len(names))
        for m in METRICS:
            boots[m][b] = vals[m]
    n_steps = int(t["steps"].sum())
    out = {}
    for m in METRICS:
        lo, hi = np.percentile(boots[m], [2.5, 97.5])
        out[m] = {
            "value": point[m],
            "ci": [float(lo), float(hi)],
            "n": n_steps if m == "step_valid" else len(rows),
            "categories": len(names),
        }
    return out
