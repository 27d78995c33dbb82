"""An evaluation's summary files: JSON, CSV and Markdown tables, PNG plots, state cards.

:func:`write_summary` writes into the run folder:

* ``summary.json`` — ``{"meta", "overall", "tiers", "categories"}``; each holds every
  metric of :data:`~agents.evaluation.metrics.METRICS` as ``{"value", "ci", "n"}``;
* ``summary.csv`` — one row per (scope, metric);
* ``summary.md`` — the overall table and the per-tier and per-category tables;
* ``main.png`` (the overall metrics with their intervals) and ``tiers.png`` (Cat-SR and
  Traj-SR by tier);
* ``cards_<k>.png`` — state-card strips (the start and every executed step) of a few
  episodes: the first success and the first failure, when there are any.
"""

from __future__ import annotations

import csv
import io
import json
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fold_env.cp.io.atomic import atomic_write_bytes, atomic_write_text

from .metrics import METRICS, summarize

__all__ = ["format_metric", "markdown_table", "write_summary"]

LABELS = {
    "precision": "Prec",
    "recall": "Rec",
    "f1": "F1",
    "edge_iou": "Edge-IoU",
    "cat_sr": "Cat-SR",
    "traj_sr": "Traj-SR",
    "step_valid": "Step-Valid",
    "goal_dist": "Goal-Dist",
}


def format_metric(m: Mapping[str, Any]) -> str:
    """``0.912 [0.88, 0.94]`` (or ``–`` when there were no episodes)."""
    if m.get("value") is None:
        return "–"
    lo, hi = m["ci"]
    return f"{m['value']:.3f} [{lo:.3f}, {hi:.3f}]"


def markdown_table(rows: Mapping[str, Mapping[str, Any]], first: str) -> str:
    """A Markdown table: one row per key of ``rows`` (a scope → metrics mapping)."""
    head = f"| {first} | n | " + " | ".join(LABELS[m] for m in METRICS) + " |"
    sep = "|---" * (len(METRICS) + 2) + "|"
    lines = [head, sep]
    for name, metrics in rows.items():
        n = metrics[METRICS[0]]["n"]
        lines.append(
            f"| {name} | {n} | " + " | ".join(format_metric(metrics[m]) for m in METRICS) + " |"
        )
    return "\n".join(lines)


def _grouped(episodes: Sequence[Mapping[str, Any]], key: str) -> dict[str, list]:
    out: dict[str, list] = defaultdict(list)
    for e in episodes:
        out[str(e[key])].append(e)
    return dict(sorted(out.items()))


def write_summary(
    episodes: Sequence[Mapping[str, Any]], out: Path, meta: Mapping[str, Any]
) -> dict[str, Any]:
    """Write the summary files of one evaluation into ``out``; returns the summary."""
    summary = {
        "meta": dict(meta),
        "overall": summarize(episodes),
        "tiers": {k: summarize(v, n_boot=300) for k, v in _grouped(episodes, "tier").items()},
        "categories": {
            k: summarize(v, n_boot=200) for k, v in _grouped(episodes, "category").items()
        },
    }
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, sort_keys=True) + "\n")
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["scope", "name", "metric", "value", "ci_lo", "ci_hi", "n"])
    scopes = [("overall", {"all": summary["overall"]})]
    scopes += [("tier", summary["tiers"]), ("category", summary["categories"])]
    for scope, groups in scopes:
        for name, metrics in groups.items():
            for m in METRICS:
                v = metrics[m]
                w.writerow([scope, name, m, v["value"], *v["ci"], v["n"]])
    atomic_write_text(out / "summary.csv", buf.getvalue())
    md = [
        f"# {meta.get('method')} on {meta.get('split')} (release v{meta.get('release')}, "
        f"{meta.get('runs')} runs per prompt, {len(episodes)} episodes)",
        "",
        markdown_table({"all": summary["overall"]}, "scope"),
        "",
        "## By tier",
        "",
        markdown_table(summary["tiers"], "tier"),
        "",
        "## By category",
        "",
        markdown_table(summary["categories"], "category"),
        "",
    ]
    atomic_write_text(out / "summary.md", "\n".join(md))
    if episodes:
        _plots(summary, out)
        _card_strips(episodes, out)
    return summary


def _plots(summary: Mapping[str, Any], out: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    overall = summary["overall"]
    fig = Figure(figsize=(7, 3), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    vals = [overall[m]["value"] or 0.0 for m in METRICS]
    errs = [
        [v - (overall[m]["ci"][0] or v) for m, v in zip(METRICS, vals, strict=True)],
        [(overall[m]["ci"][1] or v) - v for m, v in zip(METRICS, vals, strict=True)],
    ]
    ax.bar([LABELS[m] for m in METRICS], vals, yerr=errs, color="#4c78a8", capsize=3)
    ax.set_ylim(0, 1.05)
    ax.set_title(f"{summary['meta'].get('method')} on {summary['meta'].get('split')}", fontsize=9)
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(out / "main.png")

    tiers = summary["tiers"]
    fig = Figure(figsize=(5, 3), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    names = list(tiers)
    width = 0.38
    for k, m in enumerate(("cat_sr", "traj_sr")):
        xs = [i + (k - 0.5) * width for i in range(len(names))]
        ax.bar(xs, [tiers[t][m]["value"] or 0.0 for t in names], width, label=LABELS[m])
    ax.set_xticks(range(len(names)), names, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    ax.set_title("success by tier", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "tiers.png")


def _card_strips(episodes: Sequence[Mapping[str, Any]], out: Path, *, max_cards: int = 8) -> None:
    """Cards of the first success and the first failure (replayed through Level-0)."""
    import numpy as np
    from matplotlib.image import imsave

    from fold_env.render.card import state_card
    from fold_env.sim.actions import FoldAction
    from fold_env.sim.level0 import Level0Sim

    from .harness import benchmark_task

    picks = []
    for want in (True, False):
        hit = next((e for e in episodes if bool(e["success"]) is want), None)
        if hit is not None:
            picks.append(hit)
    sim = Level0Sim()
    for k, e in enumerate(picks):
        task = benchmark_task(e["instance"])
        state = task.start
        cards = [state_card(state, None, None, 320, 160, backend="mpl")]
        for text, ok in zip(e["actions"], e["valid"], strict=True):
            if text is None:  # the agent's output was not an action (bad_token)
                card = state_card(state, "(no action)", "bad_token", 320, 160, backend="mpl")
            else:
                action = FoldAction.from_text(text)
                r = sim.step(task.cp, state, action)
                if ok and r.valid:
                    state = r.next_state
                card = state_card(state, action, r.reason, 320, 160, backend="mpl")
            cards.append(card)
            if len(cards) >= max_cards:
                break
        buf = io.BytesIO()
        imsave(buf, np.concatenate(cards, axis=1), format="png")
        atomic_write_bytes(out / f"cards_{k}.png", buf.getvalue())
