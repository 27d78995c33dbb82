"""World-model benchmarks and results.

    python benchmarks/world_model.py speed [--steps 300] [--threads 1 2] [--write]
    python benchmarks/world_model.py results [--reps 1000] [--write]

``speed``: training throughput (transitions/s: batch assembly, forward, backward and the
AdamW step of the default config on the default dataset, median over windows of 50 steps,
for each thread count, with the process's CPU time beside the wall time, so that a shared
machine shows as CPU s < wall s) and the planner's inference latency (``WorldModel.predict``
of 8 candidate actions on a crane state, 58 vertices / 129 edges / 72 faces, features
included; median and p95 of repeats) of the shipped checkpoint. ``--write`` replaces the
"World model" section of docs/benchmarks.md. Targets (issue 18): ≥ 2,000 transitions/s on
2 cores; ≤ 5 ms per 8-candidate call.

``results``: the six held-out metrics (95% bootstrap intervals over instances) of the
shipped checkpoint and of the op + cheap-mask baseline on val, test_iid and test_ood
(:func:`world_model.evaluate.evaluate_split`); ``--write`` replaces the "World model"
section of docs/results.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from agents.evaluation.tables import RESULTS_HEADER  # noqa: E402
from benchmarks.report import write_section  # noqa: E402

RESULTS = ROOT / "docs" / "results.md"
TARGETS = {"validity_auroc": 0.95, "mask_iou": 0.90, "violation_auroc": 0.90, "reason_acc": 0.90}


# ----------------------------------------------------------------------------- speed
def _load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def train_throughput(steps: int, threads: int, window: int = 50) -> dict[str, float]:
    """Transitions per wall second and per CPU second of the default config's training
    step on the default dataset (after 20 warm-up steps)."""
    from learnkit.config import load_config
    from world_model.data import FeatureStore, ensure_dataset
    from world_model.model import WMConfig, WorldModel
    from world_model.train import TrainConfig, compute_losses

    cfg = load_config(TrainConfig, ROOT / "configs" / "wm.yaml")
    torch.set_num_threads(threads)
    store = FeatureStore.open(ensure_dataset(ROOT / cfg.data_dir, "train"), progress=False)
    torch.manual_seed(0)
    model = WorldModel(WMConfig(hidden=cfg.hidden, layers=cfg.layers))
    opt = torch.optim.AdamW(
        model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True
    )
    perm = np.random.default_rng(0).permutation(len(store))
    walls, cpus, edges = [], [], 0
    t_wall, t_cpu, n = time.perf_counter(), time.process_time(), 0
    for i in range(20 + steps):
        rows = perm[(i * cfg.batch_size) % len(store) :][: cfg.batch_size]
        batch = store.batch(rows)
        losses = compute_losses(model(batch), batch, cfg)
        loss = sum(getattr(cfg, f"w_{k}") * v for k, v in losses.items())
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
        opt.step()
        if i < 20:
            t_wall, t_cpu = time.perf_counter(), time.process_time()
            continue
        n += len(rows)
        edges += int(batch["edge_x"].shape[0])
        if (i - 19) % window == 0:
            walls.append(n / (time.perf_counter() - t_wall))
            cpus.append(n / max(time.process_time() - t_cpu, 1e-9))
            t_wall, t_cpu, n = time.perf_counter(), time.process_time(), 0
    return {
        "threads": threads,
        "wall": statistics.median(walls),
        "cpu": statistics.median(cpus),
        "edges_per_row": edges / (steps * cfg.batch_size),
        "windows": len(walls),
    }


def crane_case(k: int = 8, seed: int = 0):
    """A crane state (the flat state halfway through its program) and k of its cheap
    mask's candidate actions, drawn with a fixed seed."""
    from fold_env.envs.origami.masks import CandidateMasker, action_table
    from fold_env.sim.actions import OPS
    from fold_env.sim.level0 import Level0Sim
    from fold_env.tasks import get_instance, list_instances
    from world_model.data import FEATURE_SPEC

    inst = get_instance(list_instances(category="crane")[0])
    flat = [s for s in inst.states if s.is_flat]
    state = flat[len(flat) // 2]
    rows = CandidateMasker(FEATURE_SPEC, Level0Sim()).rows(inst.cp, state)
    pick = np.random.default_rng(seed).choice(rows, size=k, replace=False)
    table = action_table(OPS, inst.cp.n_edges)
    return inst, state, [table.action(int(r)) for r in pick]


def predict_latency(repeat: int, threads: int) -> dict[str, float]:
    """Median and p95 ms of ``predict`` for 8 crane candidates (shipped checkpoint)."""
    from world_model import DEFAULT_CHECKPOINT, WMConfig, WorldModel, load_default

    torch.set_num_threads(threads)
    model = load_default() if DEFAULT_CHECKPOINT.exists() else WorldModel(WMConfig()).eval()
    inst, state, actions = crane_case()
    for _ in range(20):
        model.predict(inst, state, actions)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        model.predict(inst, state, actions)
        times.append(1e3 * (time.perf_counter() - t))
    times.sort()
    return {
        "threads": threads,
        "median": statistics.median(times),
        "p95": times[int(0.95 * (len(times) - 1))],
        "n_edges": inst.cp.n_edges,
        "n_faces": inst.cp.n_faces,
    }


def run_speed(args: argparse.Namespace) -> int:
    load_before = _load()
    thr = [train_throughput(args.steps, t) for t in args.threads]
    lat = [predict_latency(args.repeat, t) for t in args.threads]
    load_after = _load()
    lines = [
        "### Training throughput (default config, default dataset)",
        "",
        "| torch threads | transitions / s (wall) | transitions / CPU s | edges / row | target |",
        "|---|---|---|---|---|",
    ]
    for r in thr:
        met = "met" if r["wall"] >= 2000 else "missed"
        lines.append(
            f"| {r['threads']} | {r['wall']:.0f} | {r['cpu']:.0f} | {r['edges_per_row']:.0f} | "
            f"≥ 2,000 on 2 cores ({met}) |"
        )
    lines += [
        "",
        "### Inference latency: `predict`, 8 candidates on a crane state "
        f"({lat[0]['n_edges']} edges, {lat[0]['n_faces']} faces), features included",
        "",
        "| torch threads | median ms | p95 ms | target |",
        "|---|---|---|---|",
    ]
    for r in lat:
        met = "met" if r["median"] <= 5 else "missed"
        lines.append(
            f"| {r['threads']} | {r['median']:.2f} | {r['p95']:.2f} | ≤ 5 ms median ({met}) |"
        )
    notes = (
        f"Load average (1/5/15 min) before: {load_before}, after: {load_after}. "
        f"Throughput: median over windows of 50 steps after 20 warm-up steps "
        f"({args.steps} steps per thread count); transitions / CPU s divides by this "
        "process's CPU time, so on a shared machine it stays near what an idle one gives "
        "while the wall figure drops. Latency: median of "
        f"{args.repeat} calls after 20 warm-up calls."
    )
    body = "\n".join(lines)
    print(notes + "\n\n" + body)
    if args.write:
        cmd = "python benchmarks/world_model.py speed " + " ".join(
            [f"--steps {args.steps}", "--threads", *map(str, args.threads), "--write"]
        )
        write_section("World model", body, command=cmd, notes=notes)
    return 0


# ----------------------------------------------------------------------------- results
def _cell(m: dict, digits: int = 4) -> str:
    lo, hi = m["ci"]
    return f"{m['value']:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def run_results(args: argparse.Namespace) -> int:
    from world_model import DEFAULT_CHECKPOINT
    from world_model.evaluate import evaluate_split
    from world_model.metrics import METRICS

    t0 = time.perf_counter()
    tables = {}
    for split in ("val", "test_iid", "test_ood"):
        for base in (False, True):
            tables[(split, base)] = evaluate_split(
                split, baseline=base, reps=args.reps, data_dir=str(ROOT / "data" / "wm")
            )
    head = "| split | predictor | " + " | ".join(METRICS) + " | n (rows / instances) |"
    lines = [head, "|" + "---|" * (len(METRICS) + 3)]
    for (split, base), t in tables.items():
        name = "baseline (op + cheap mask)" if base else "world model (shipped)"
        cells = " | ".join(_cell(t[m]) for m in METRICS)
        lines.append(f"| {split} | {name} | {cells} | {t['n']['rows']} / {t['n']['instances']} |")
    extra = ("validity_acc", "reason_acc_all", "empty_mask_acc", "delta_alpha_deg")
    lines += ["", "| split | predictor | " + " | ".join(extra) + " |", "|" + "---|" * 6]
    for (split, base), t in tables.items():
        name = "baseline" if base else "world model"
        cells = " | ".join(_cell(t[m], 1 if m == "delta_alpha_deg" else 3) for m in extra)
        lines.append(f"| {split} | {name} | {cells} |")
    ood = tables[("test_ood", False)]
    verdict = ", ".join(
        f"{k} {ood[k]['value']:.3f} (target ≥ {v:.2f}: "
        f"{'met' if ood[k]['value'] >= v else 'missed'})"
        for k, v in TARGETS.items()
    )
    n_val = tables[("val", False)]["n"]
    side = DEFAULT_CHECKPOINT.with_suffix(".json")
    notes = _results_notes(verdict, n_val, side, args.reps, time.perf_counter() - t0)
    body = "\n".join(lines)
    print(notes + "\n\n" + body)
    if args.write:
        write_section(
            "World model",
            body,
            command=f"python benchmarks/world_model.py results --reps {args.reps} --write",
            notes=notes,
            doc=RESULTS,
            header=RESULTS_HEADER,
        )
    return 0


def _results_notes(verdict: str, n: dict, sidecar: Path, reps: int, seconds: float) -> str:
    import json

    meta = json.loads(sidecar.read_text()) if sidecar.exists() else {}
    train = meta.get("train", {})
    model = meta.get("model", {})
    return (
        "Checkpoint `world_model/checkpoints/wm_default.safetensors` "
        f"(hidden {model.get('hidden')}, {model.get('layers')} blocks, "
        f"{meta.get('n_params')} parameters, {train.get('epochs')} epochs on the default "
        f"dataset of {meta.get('train_rows')} transitions). Each split's dataset: the data "
        "engine's transitions of that split's instances (30,000 targeted, seed 0: one setting of every category at least). "
        "Metrics (`world_model/metrics.py`): validity AUROC over all rows; mask IoU "
        "(m̂ > 0.5 against Level-0's affected mask) over valid rows whose mask is not empty; "
        "violation AUROC per edge, pooled over invalid rows; reason accuracy over invalid "
        "rows (argmax over the failure reasons; `reason_acc_all`: argmax over every class, "
        "`ok` included, all rows); Δs MAE over the changed edges of valid rows (mean of the "
        "α/180 and ρ channels; `delta_alpha_deg`: the α part in degrees); goal MAE over all "
        f"rows. Intervals: {reps} bootstrap resamples of instances. The baseline "
        "(`OpBaseline`) sees only the op and whether the action is in the env's cheap "
        "candidate mask: validity P(valid | op, in mask) from train; mask and violation "
        "score: the seed edge; reason: train's most frequent failure per (op, in mask); "
        "Δs = 0; goal: train's mean per op.\n\n"
        f"Targets on test_ood (tuned on val only): {verdict}. "
        f"Run time {seconds:.0f} s."
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("speed", help="training throughput and inference latency")
    s.add_argument("--steps", type=int, default=300)
    s.add_argument("--repeat", type=int, default=300)
    s.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    s.add_argument("--write", action="store_true")
    s.set_defaults(run=run_speed)
    r = sub.add_parser("results", help="held-out metrics of the model and the baseline")
    r.add_argument("--reps", type=int, default=1000)
    r.add_argument("--write", action="store_true")
    r.set_defaults(run=run_results)
    args = ap.parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    sys.exit(main())
