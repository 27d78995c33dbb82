"""``learn2fold eval --all``: every method on test_iid and test_ood, and the results page.

:func:`run_all` runs the harness for each method and split into ``runs/eval/<method>-<split>``
(resumable like any harness run); a method that cannot run here (no checkpoint, no
endpoint) is recorded with the reason instead of numbers. :func:`results_sections` turns
the summaries into the main table (Prec, Rec, F1, Edge-IoU, Cat-SR) and the ablation
table (Step-Valid, Traj-SR, Goal-Dist), each with the paper's reported numbers quoted
beside ours as a yardstick (they were measured on the paper's unreleased data, so they
are no comparison on the same data). :func:`write_marked_section` keeps each generated
section between markers, so the page's other sections are left alone.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fold_env.cp.io.atomic import replace_marked_section

from .report import format_metric

__all__ = [
    "ABLATION_METHODS",
    "PAPER_ABLATION",
    "PAPER_MAIN",
    "TARGETS",
    "results_sections",
    "run_all",
    "target_lines",
]

#: The paper's main table (Prec, Rec, F1, Edge-IoU, Cat-SR), learn2fold-method.md.
PAPER_MAIN = {
    "Gemini (prompted)": (0.287, 0.421, 0.342, 0.113, 0.494),
    "GPT-5.1 (prompted)": (0.263, 0.300, 0.266, 0.094, 0.675),
    "GPT-5.2 (prompted)": (0.124, 0.358, 0.165, 0.132, 0.160),
    "BrickGPT (fine-tuned)": (0.397, 0.225, 0.246, 0.051, 0.546),
    "Learn2Fold": (0.766, 0.711, 0.739, 0.582, 0.891),
}
#: The paper's ablation (Step-Valid, Traj-SR, Goal-Dist), IID then OOD.
PAPER_ABLATION = {
    "LM": ((0.708, 0.222, 0.796), (0.476, 0.207, 0.633)),
    "LM + WM": ((0.542, 0.250, 0.759), (0.323, 0.178, 0.560)),
    "Full": ((0.642, 0.333, 0.855), (0.412, 0.277, 0.487)),
}
ABLATION_METHODS = ("lm", "lm_wm", "full")
SPLITS = ("test_iid", "test_ood")


def run_all(
    methods: Sequence[str],
    *,
    runs: int,
    limit: int | None,
    workers: int,
    per_category: int | None = None,
    out_root: str | Path = "runs/eval",
    options: Mapping[str, Any] | None = None,
) -> dict[tuple[str, str], dict[str, Any] | str]:
    """(method, split) → its summary, or the reason it did not run."""
    from .harness import EvalConfig, evaluate
    from .registry import get_method

    out: dict[tuple[str, str], dict[str, Any] | str] = {}
    for method in methods:
        try:
            get_method(method).make(dict(options or {}))  # loads what it needs, or says why
        except Exception as exc:
            for split in SPLITS:
                out[(method, split)] = f"not run: {type(exc).__name__}: {exc}"
            continue
        for split in SPLITS:
            cfg = EvalConfig(
                method=method,
                split=split,
                runs=runs,
                limit=limit,
                per_category=per_category,
                workers=workers,
                options=dict(options or {}),
            )
            out[(method, split)] = evaluate(cfg, Path(out_root) / f"{method}-{split}")
    return out


def _cell(summary: dict[str, Any] | str | None, metric: str) -> str:
    if not isinstance(summary, dict):
        return "–"
    return format_metric(summary["overall"][metric])


def results_sections(results: Mapping[tuple[str, str], dict[str, Any] | str]) -> dict[str, str]:
    """The page's generated sections: name → Markdown body."""
    methods = list(dict.fromkeys(m for m, _ in results))
    main = ["| method | split | episodes | Prec | Rec | F1 | Edge-IoU | Cat-SR |", "|---" * 8 + "|"]
    notes = []
    for m in methods:
        for s in SPLITS:
            r = results.get((m, s))
            if isinstance(r, str):
                notes.append(f"- `{m}` on {s}: {r}")
                continue
            n = r["meta"]["episodes"] if r else 0
            main.append(
                f"| {m} | {s} | {n} | "
                + " | ".join(
                    _cell(r, k) for k in ("precision", "recall", "f1", "edge_iou", "cat_sr")
                )
                + " |"
            )
    main += [
        "",
        "The paper's reported numbers (its unreleased data; a yardstick, not a comparison):",
        "",
    ]
    main += ["| paper | Prec | Rec | F1 | Edge-IoU | Cat-SR |", "|---" * 6 + "|"]
    main += [
        f"| {k} | " + " | ".join(f"{v:.3f}" for v in vals) + " |" for k, vals in PAPER_MAIN.items()
    ]
    budgets = [line for m in methods for line in _rl_budgets(m)]
    if budgets:
        main += ["", "Training budgets of the RL tier policies (their checkpoints' sidecars):", ""]
        main += budgets
    if notes:
        main += ["", "Methods that did not run here:", "", *notes]
    abl = [
        "| method | IID Step-Valid | IID Traj-SR | IID Goal-Dist | OOD Step-Valid | OOD Traj-SR "
        "| OOD Goal-Dist |",
        "|---" * 7 + "|",
    ]
    for m in methods:
        cells = []
        for s in SPLITS:
            r = results.get((m, s))
            cells += [_cell(r, k) for k in ("step_valid", "traj_sr", "goal_dist")]
        abl.append(f"| {m} | " + " | ".join(cells) + " |")
    abl += ["", "The paper's ablation (its data):", ""]
    abl += [
        "| paper | IID Step-Valid | IID Traj-SR | IID Goal-Dist | OOD Step-Valid | OOD Traj-SR "
        "| OOD Goal-Dist |",
        "|---" * 7 + "|",
    ]
    for k, (iid, ood) in PAPER_ABLATION.items():
        abl.append(f"| {k} | " + " | ".join(f"{v:.3f}" for v in (*iid, *ood)) + " |")
    sections = {"Main table": "\n".join(main), "Ablation": "\n".join(abl)}
    targets = target_lines(results)
    if targets:
        sections["Targets"] = "\n".join(targets)
    return sections


#: The full system's targets (issue 20): (metric, split, bound, "≥" or "=").
TARGETS = (
    ("cat_sr", "test_iid", 0.95, "≥"),
    ("cat_sr", "test_ood", 0.80, "≥"),
    ("f1", "test_iid", 0.90, "≥"),
    ("f1", "test_ood", 0.90, "≥"),
    ("edge_iou", "test_iid", 0.90, "≥"),
    ("edge_iou", "test_ood", 0.90, "≥"),
    ("step_valid", "test_iid", 1.0, "="),
    ("step_valid", "test_ood", 1.0, "="),
)


def target_lines(results: Mapping[tuple[str, str], dict[str, Any] | str]) -> list[str]:
    """The full system against its targets, each met or missed, and the ablation order
    on test_ood (Full > LM + WM > LM in Traj-SR with intervals that do not overlap)."""
    out = []
    for metric, split, bound, op in TARGETS:
        r = results.get(("full", split))
        if not isinstance(r, dict):
            continue
        m = r["overall"][metric]
        ok = m["value"] >= bound if op == "≥" else abs(m["value"] - bound) < 1e-12
        out.append(
            f"- full, {split}, {metric}: {format_metric(m)} against {op} {bound:.2f} — "
            + ("met" if ok else "**missed**")
        )
    chain = [results.get((m, "test_ood")) for m in ("full", "lm_wm", "lm")]
    if all(isinstance(r, dict) for r in chain):
        ts = [r["overall"]["traj_sr"] for r in chain]  # type: ignore[index]
        apart = all(a["ci"][0] > b["ci"][1] for a, b in itertools.pairwise(ts))
        out.append(
            "- test_ood Traj-SR, full > lm_wm > lm with intervals apart: "
            + ", ".join(format_metric(t) for t in ts)
            + " — "
            + ("met" if apart else "**missed**")
        )
    return out


def _rl_budgets(method: str) -> list[str]:
    """One line per tier policy of an RL method: its timesteps, wall time and own greedy
    evaluation, as its checkpoint's sidecar records them (nothing for other methods)."""
    if method not in ("ppo", "maskable_ppo"):
        return []
    import json

    from fold_env.tasks.types import TIERS

    from ..rl.agent import find_checkpoint

    out = []
    for tier in TIERS:
        try:
            path = find_checkpoint(method, tier, None)
        except FileNotFoundError:
            continue
        meta = json.loads(path.with_suffix(".json").read_text())
        b, ev = meta.get("budget", {}), meta.get("eval", {})
        out.append(
            f"- `{method}` {tier}: {b.get('timesteps', '?'):,} timesteps, "
            f"{b.get('wall_s', 0) / 60:.1f} min wall ({b.get('n_envs', '?')} envs, "
            f"{b.get('threads', '?')} thread, {b.get('machine', '?')}"
            + (", stopped by its wall-clock limit" if b.get("stopped_by_clock") else "")
            + f"); its own greedy evaluation on {ev.get('episodes', '?')} {ev.get('instances', '')}"
            f" episodes: success {ev.get('success', float('nan')):.2f}"
        )
    return out


def write_marked_section(path: str | Path, name: str, body: str, *, header: str) -> None:
    """Put ``body`` as the section ``name`` of the page at ``path`` (created with
    ``header``), replacing an earlier version; atomic."""
    section = f"<!-- begin {name} -->\n## {name}\n\n{body.strip()}\n<!-- end {name} -->\n"
    replace_marked_section(path, name, section, header=header)
