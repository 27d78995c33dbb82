"""The evaluation harness: metrics on hand-made episodes, resume, the oracle's scores."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.evaluation.harness import EvalConfig, evaluate, plan_episodes, read_episodes
from agents.evaluation.metrics import action_tokens, episode_metrics, summarize
from fold_env.sim.actions import FoldAction


def A(text: str) -> FoldAction:
    return FoldAction.from_text(text)


def test_tokens_and_episode_counts_on_a_hand_made_episode() -> None:
    assert action_tokens(A("valley e3 left all 180")) == [
        "op:valley",
        "edge:3",
        "side:left",
        "scope:all",
        "angle:180",
    ]
    assert action_tokens(A("stop - - - -")) == []
    expert = [A("valley e3 left all 180"), A("mountain e5 right flap 180"), A("stop - - - -")]
    # Step 1 equals the expert's, an invalid proposal is skipped, step 2 shares only
    # its side with the expert's step 2, and a third step has no expert step to match.
    acts = [
        A("valley e3 left all 180"),
        A("valley e4 left all 180"),
        A("valley e7 right all 90"),
        A("turn_over - - - -"),
        A("stop - - - -"),
    ]
    aff = np.array([0, 0, 0, 1, 0, 0], bool)
    exp_aff = np.array([0, 0, 0, 1, 0, 1], bool)
    m = episode_metrics(acts, [True, False, True, True, True], aff, expert, exp_aff, 0.5)
    assert (m["tp"], m["n_pred"], m["n_ref"]) == (5 + 1, 5 + 5 + 1, 10)
    assert m["edge_iou"] == pytest.approx(0.5)
    assert (m["steps"], m["valid_steps"], m["all_valid"], m["success"]) == (5, 4, False, False)


def test_summary_macro_averages_over_categories() -> None:
    def row(cat: str, tp: int, npred: int, nref: int, ok: bool) -> dict:
        return {
            "category": cat,
            "tp": tp,
            "n_pred": npred,
            "n_ref": nref,
            "edge_iou": 1.0 if ok else 0.0,
            "success": ok,
            "steps": 4,
            "valid_steps": 4 if ok else 2,
            "all_valid": ok,
            "goal_dist": 0.0 if ok else 0.5,
        }

    rows = [row("a", 4, 4, 4, True)] * 3 + [row("b", 1, 4, 2, False)]
    s = summarize(rows, n_boot=50)
    # Category a: P = R = 1; b: P = 1/4, R = 1/2. Macro: P = 0.625, R = 0.75.
    assert s["precision"]["value"] == pytest.approx(0.625)
    assert s["recall"]["value"] == pytest.approx(0.75)
    f1_b = 2 * 0.25 * 0.5 / 0.75
    assert s["f1"]["value"] == pytest.approx((1 + f1_b) / 2)
    assert s["cat_sr"]["value"] == pytest.approx(0.5)  # 1.0 and 0.0: not 3/4
    assert s["traj_sr"]["value"] == pytest.approx(0.75)
    assert s["step_valid"]["value"] == pytest.approx(14 / 16) and s["step_valid"]["n"] == 16
    assert s["goal_dist"]["value"] == pytest.approx(0.125)
    for m in s.values():
        assert m["ci"][0] <= m["value"] <= m["ci"][1]


def _strip(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k != "meta"}


def test_a_killed_run_resumes_to_the_same_summary(tmp_path: Path) -> None:
    full = evaluate(EvalConfig("expert", "val", runs=2, limit=4), tmp_path / "full")
    part = tmp_path / "part"
    evaluate(EvalConfig("expert", "val", runs=2, limit=2), part)  # "killed" half way
    with (part / "episodes.jsonl").open("a") as fh:
        fh.write('{"method": "expert", "prompt_id": "torn')  # a line cut by the kill
    resumed = evaluate(EvalConfig("expert", "val", runs=2, limit=4), part)
    assert resumed["meta"]["ran_now"] == 4 and resumed["meta"]["episodes"] == 8
    assert _strip(resumed) == _strip(full)
    lines = (part / "episodes.jsonl").read_text().splitlines()
    records = [json.loads(x) for x in lines if x.startswith("{") and x.endswith("}")]
    assert len({(r["prompt_id"], r["run"]) for r in records}) == 8


def test_the_oracle_scores_one_and_files_are_written(tmp_path: Path) -> None:
    s = evaluate(EvalConfig("expert", "test_ood", runs=1, limit=3), tmp_path)
    o = s["overall"]
    for m in ("precision", "recall", "f1", "edge_iou", "cat_sr", "traj_sr", "step_valid"):
        assert o[m]["value"] == pytest.approx(1.0), m
    assert o["goal_dist"]["value"] == 0.0
    for f in ("summary.json", "summary.csv", "summary.md", "main.png", "tiers.png"):
        assert (tmp_path / f).stat().st_size > 0
    ep = json.loads((tmp_path / "episodes.jsonl").read_text().splitlines()[0])
    for key in ("prompt", "instance", "actions", "valid", "reasons", "final_state_hash", "seconds"):
        assert key in ep


def test_plan_takes_the_split_s_prompts() -> None:
    from fold_env.tasks.suite import instance_split

    plan = plan_episodes(EvalConfig("random", "test_iid", runs=2, limit=5))
    assert len(plan) == 10 and {r for _, r in plan} == {0, 1}
    assert {instance_split(p["instance"]) for p, _ in plan} == {"test_iid"}
    with pytest.raises(ValueError, match="split"):
        EvalConfig("random", "nope")


def test_per_category_takes_the_first_prompts_of_every_category() -> None:
    from collections import Counter

    from agents.evaluation.harness import split_prompts

    plan = plan_episodes(EvalConfig("random", "val", runs=1, per_category=2))
    counts = Counter(p["instance"].split("/", 1)[0] for p, _ in plan)
    assert len(counts) == 25 and set(counts.values()) == {2}
    # the first two of each category, in release order
    first: dict[str, list[str]] = {}
    for p in split_prompts("val"):
        first.setdefault(p["instance"].split("/", 1)[0], []).append(p["id"])
    assert [p["id"] for p, _ in plan] == [
        p["id"] for p in split_prompts("val") if p["id"] in first[p["instance"].split("/")[0]][:2]
    ]
    assert len(plan_episodes(EvalConfig("random", "val", runs=1, per_category=2, limit=7))) == 7
    with pytest.raises(ValueError, match="per_category"):
        EvalConfig("random", "val", per_category=0)


def test_targets_are_judged_from_the_summaries() -> None:
    from agents.evaluation.tables import target_lines

    def summary(**vals):
        base = {"cat_sr": 1.0, "f1": 0.95, "edge_iou": 0.95, "step_valid": 1.0, "traj_sr": 0.9}
        base.update(vals)
        over = {}
        for k, v in base.items():
            v, lo, hi = v if isinstance(v, tuple) else (v, v, v)
            over[k] = {"value": v, "ci": [lo, hi], "n": 10}
        return {"overall": over}

    results = {
        ("full", "test_iid"): summary(f1=0.8),
        ("full", "test_ood"): summary(cat_sr=0.7, traj_sr=(0.75, 0.65, 0.85)),
        ("lm_wm", "test_ood"): summary(traj_sr=(0.5, 0.4, 0.6)),
        ("lm", "test_ood"): summary(traj_sr=(0.45, 0.35, 0.55)),
    }
    lines = target_lines(results)
    missed = [x for x in lines if "**missed**" in x]
    assert len(lines) == 9
    assert any("test_iid, f1" in x for x in missed) and any("test_ood, cat_sr" in x for x in missed)
    assert "Traj-SR" in missed[-1]  # lm_wm and lm overlap
    results[("lm", "test_ood")] = summary(traj_sr=(0.2, 0.1, 0.3))
    assert (
        "met" in target_lines(results)[-1]
        and len([x for x in target_lines(results) if "**missed**" in x]) == 2
    )


def test_a_run_folder_of_other_settings_is_refused(tmp_path: Path) -> None:
    """Resuming reuses a folder's episodes, so a run with other settings (here another
    planner constant) must not write into it: its episodes would be mixed."""
    from agents.evaluation.harness import RunFolderError

    evaluate(EvalConfig("expert", "val", runs=1, limit=1), tmp_path)
    evaluate(EvalConfig("expert", "val", runs=2, limit=2), tmp_path)  # more of the same: fine
    with pytest.raises(RunFolderError, match="options"):
        evaluate(EvalConfig("expert", "val", runs=1, limit=1, options={"mpc": ["k=4"]}), tmp_path)
    with pytest.raises(RunFolderError, match="seed"):
        evaluate(EvalConfig("expert", "val", runs=1, limit=1, seed=3), tmp_path)
    assert len(read_episodes(tmp_path / "episodes.jsonl")) == 4  # nothing written by either
