"""Held-out metrics: AUROC against brute force, the bootstrap, the baseline, eval JSON."""

from __future__ import annotations

import json

import numpy as np
import torch

from world_model.evaluate import OpBaseline, collect_baseline, collect_model
from world_model.metrics import METRICS, auroc, metric_table
from world_model.model import WMConfig, WorldModel


def _pairwise_auroc(s: np.ndarray, y: np.ndarray, w: np.ndarray) -> float:
    pos, neg = np.flatnonzero(y), np.flatnonzero(~y)
    num = 0.0
    for i in pos:
        for j in neg:
            num += w[i] * w[j] * (1.0 if s[i] > s[j] else 0.5 if s[i] == s[j] else 0.0)
    return num / (w[pos].sum() * w[neg].sum())


def test_auroc_matches_the_pairwise_definition_with_ties_and_weights() -> None:
    rng = np.random.default_rng(0)
    s = rng.integers(0, 5, 60).astype(float)  # many ties
    y = rng.random(60) < 0.4
    w = rng.integers(0, 3, 60).astype(float)
    assert np.isclose(auroc(s, y), _pairwise_auroc(s, y, np.ones(60)))
    assert np.isclose(auroc(s, y, w), _pairwise_auroc(s, y, w))
    assert auroc(np.arange(4.0), np.array([0, 0, 1, 1], bool)) == 1.0
    assert np.isnan(auroc(np.arange(3.0), np.ones(3, bool)))


def test_metric_table_of_model_and_baseline(tiny_store) -> None:
    torch.manual_seed(0)
    model = WorldModel(WMConfig(hidden=16, layers=2))
    col, _ = collect_model(model, tiny_store, 64)
    table = metric_table(col, reps=50)
    for name in METRICS:
        lo, hi = table[name]["ci"]
        assert lo <= table[name]["value"] + 1e-9 and table[name]["value"] <= hi + 1e-9, name
    assert table["n"]["rows"] == len(tiny_store)
    json.dumps(table)  # plain JSON values
    base = collect_baseline(OpBaseline.fit(tiny_store), tiny_store)
    bt = metric_table(base, reps=0)
    # the baseline predicts no state change, and the seed edge alone as the mask
    assert bt["delta_mae"]["value"] > 0
    assert 0 <= bt["mask_iou"]["value"] <= 1
    assert bt["n"] == table["n"]


def test_a_perfect_predictor_scores_perfectly(tiny_store) -> None:
    col, _ = collect_model(WorldModel(WMConfig(hidden=8, layers=1)), tiny_store, 128)
    col.p_valid = col.valid.astype(float)
    col.mask_prob = col.mask.astype(float)
    col.violation_prob = col.violation.astype(float)
    col.reason_probs = np.eye(col.reason_probs.shape[1])[col.reason]
    col.d_alpha_pred, col.d_rho_pred = col.d_alpha * col.mask, col.d_rho * col.mask
    col.goal_pred = col.goal.copy()
    t = metric_table(col, reps=0)
    for name in ("validity_auroc", "mask_iou", "reason_acc", "validity_acc"):
        assert t[name]["value"] == 1.0, name
    if np.isfinite(t["violation_auroc"]["value"]):
        assert t["violation_auroc"]["value"] == 1.0
    assert t["delta_mae"]["value"] == 0.0 and t["goal_mae"]["value"] == 0.0


def test_eval_main_prints_the_documented_json(tiny_dataset, tmp_path, monkeypatch, capsys) -> None:
    """``learn2fold eval wm --split S --checkpoint P --json`` (on the tiny dataset)."""
    import argparse

    from world_model import evaluate, save_model

    monkeypatch.setattr(evaluate, "ensure_dataset", lambda *a, **k: tiny_dataset)
    torch.manual_seed(0)
    ckpt = save_model(tmp_path / "m.safetensors", WorldModel(WMConfig(hidden=8, layers=1)))
    args = argparse.Namespace(split="val", checkpoint=str(ckpt), limit=3, json=True)
    assert evaluate.eval_main(args) == 0
    out = json.loads(capsys.readouterr().out)
    for name in METRICS:
        assert set(out[name]) == {"value", "ci"} and len(out[name]["ci"]) == 2
    assert out["n"]["instances"] == 3
    bad = argparse.Namespace(split="val", checkpoint=str(tmp_path / "x.pt"), limit=None, json=True)
    (tmp_path / "x.pt").write_bytes(b"\x80\x04 not a checkpoint")
    assert evaluate.eval_main(bad) == 2
