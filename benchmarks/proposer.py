"""The LM proposer's numbers: results (docs/results.md), sampling latency and training time
(docs/benchmarks.md).

    python benchmarks/proposer.py results [--limit N] [--write]
    python benchmarks/proposer.py sample [--repeat 200] [--write]
    python benchmarks/proposer.py train [--write] [--install] [--out runs/lm_default]
    python benchmarks/proposer.py misses [--split test_ood] [--limit 300] [--checkpoint P]

* ``results``: the shipped checkpoint teacher-forced on val, test_iid and test_ood
  (:mod:`agents.proposer.evaluate`: action accuracy, per-slot accuracies, top-8 hit and
  its equivalence-aware form, 95%
  bootstrap intervals over prompts); ``--write`` replaces the "LM proposer" section of
  docs/results.md (creating the file if needed) and leaves every other section alone.
* ``sample``: ``Proposer.propose(k=8)`` on a crane-size state (the reference crane's CP,
  129 edges, after its first 5 steps), median and p95 over repeated calls on one torch
  thread: a fresh state each call (features, context encoding and the 5 slot passes), a
  re-sample at the same state (context cached: the planner's re-sampling under bans), with
  bans, and the exact greedy top-8.
* ``misses``: where the top-8 misses the expert action (per op, per quarter of the program)
  and how many misses hold a Level-0-equivalent action.
* ``train``: the default training run from scratch (``configs/lm.yaml``): the feature
  cache build and the training, timed, with the machine's load average sampled during the
  run (the CPUs are shared); ``--install`` copies the result to
  ``agents/proposer/checkpoints/lm_default.*`` (the shipped checkpoint).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agents.evaluation.tables import RESULTS_HEADER, write_marked_section  # noqa: E402
from benchmarks.report import write_section  # noqa: E402

RESULTS = ROOT / "docs" / "results.md"
SECTION = "LM proposer"
CRANE = "crane/neck=0.43,tail=0.42,head=0.114701/identity"
TARGETS = {"test_iid": 0.95, "test_ood": 0.90}


# ----------------------------------------------------------------------------- results
def results(args: argparse.Namespace) -> None:
    import hashlib

    import torch

    from agents.proposer import DEFAULT_CHECKPOINT, Proposer
    from agents.proposer.evaluate import evaluate, format_table

    torch.set_num_threads(1)
    path = Path(args.checkpoint) if args.checkpoint else DEFAULT_CHECKPOINT
    prop = Proposer.load(path)
    rows = []
    for split in ("val", "test_iid", "test_ood"):
        r = evaluate(
            prop, split, limit=args.limit, workers=args.workers, progress=True, equivalent=True
        )
        rows.append(r)
        print(json.dumps(r), flush=True)
    table = format_table(rows)
    print(table)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:12]
    hits = {r["split"]: r["top8_hit"]["value"] for r in rows}
    verdict = "; ".join(
        f"{s}: top-8 hit {hits[s]:.3f} vs target ≥ {t:.2f} — {'met' if hits[s] >= t else 'missed'}"
        for s, t in TARGETS.items()
    )
    limit = f" --limit {args.limit}" if args.limit else ""
    body = f"""`python benchmarks/proposer.py results{limit} --write` — {time.strftime("%Y-%m-%d")},
checkpoint `{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}` (sha256 {digest}…).
Teacher-forced along the expert programs (the final `stop` included) of every prompt of
the split (`learn2fold eval lm --split S --json` gives one row): `action_acc` — the exact
most likely action equals the expert's; `top8_hit` — the expert action is among the 8 most
likely whole actions (exact search over the slot tree); `top8_equiv` — the 8 hold the
expert action or one that Level-0 takes to the same next state (another seed on the same
fold line; what the planner needs, the targets are judged on `top8_hit`); per-slot
accuracies given the
expert's earlier slots, over the steps that use the slot. Steps are pooled over prompts;
[95% bootstrap interval over prompts]. Definitions: `agents/proposer/evaluate.py`.

{table}

Targets (issue 19): {verdict}. Tuning used val only.
"""
    if args.write:
        write_marked_section(RESULTS, SECTION, body, header=RESULTS_HEADER)
        print(f"wrote the {SECTION} section of {RESULTS}")


# ----------------------------------------------------------------------------- sampling
def _ms(fn, repeat: int) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - t))
    times.sort()
    return statistics.median(times), times[int(0.95 * (len(times) - 1))]


def sample(args: argparse.Namespace) -> None:
    import torch

    from agents.proposer import load_default
    from fold_env.tasks import get_instance

    torch.set_num_threads(1)
    prop = load_default()
    inst = get_instance(CRANE)
    k0 = 5
    state, hist = inst.states[k0], inst.actions[:k0]
    prompt = "Fold a paper crane with a long neck."
    banned = [p.action for p in prop.propose(prompt, inst, state, hist, k=4, greedy=True)]
    bedges = sorted({a.edge for a in banned if a.edge is not None})
    seed = iter(range(10**9))

    def fresh() -> None:
        prop._cache.clear()
        prop.propose(prompt, inst, state, hist, k=8, seed=next(seed))

    def cached() -> None:
        prop.propose(prompt, inst, state, hist, k=8, seed=next(seed))

    def bans() -> None:
        prop._cache.clear()
        prop.propose(
            prompt,
            inst,
            state,
            hist,
            k=8,
            seed=next(seed),
            banned_edges=bedges,
            banned_actions=banned,
        )

    def greedy() -> None:
        prop._cache.clear()
        prop.propose(prompt, inst, state, hist, k=8, greedy=True)

    for f in (fresh, cached, bans, greedy):  # warm up
        for _ in range(5):
            f()
    rows = []
    for name, f in (
        ("K = 8 samples, new state (features + encode + 5 slot passes)", fresh),
        ("K = 8 samples, same state again (context cached)", cached),
        (f"K = 8 samples under bans ({len(bedges)} edges, {len(banned)} actions), new state", bans),
        ("exact greedy top-8, new state", greedy),
    ):
        med, p95 = _ms(f, args.repeat)
        rows.append((name, med, p95))
        print(f"{name}: median {med:.2f} ms, p95 {p95:.2f} ms")
    load = os.getloadavg()[0]
    from benchmarks.level0 import speed_probe_ms

    probe = speed_probe_ms(51)
    body = "| call | median (ms) | p95 (ms) |\n|---|---|---|\n" + "\n".join(
        f"| {n} | {m:.2f} | {p:.2f} |" for n, m, p in rows
    )
    verdict = "met" if rows[0][1] <= 10 else "missed"
    notes = (
        f"`Proposer.propose` on the reference crane ({inst.cp.n_edges} edges) after its first "
        f"{k0} steps, shipped checkpoint, one torch thread, {args.repeat} calls per row; "
        f"load average {load:.1f} on the 2 shared cores while it ran (Level-0 speed probe "
        f"{probe:.3f} ms: `benchmarks/level0.py`'s measure of the VM's speed). Target (issue 19): "
        f"K = 8 samples on a crane-size state ≤ 10 ms median — {verdict} "
        f"({rows[0][1]:.2f} ms for a new state)."
    )
    print(notes)
    if args.write:
        write_section(
            "LM proposer sampling",
            body,
            command=f"python benchmarks/proposer.py sample --repeat {args.repeat} --write",
            notes=notes,
        )


# ----------------------------------------------------------------------------- training
def _busy_processes() -> dict[str, float]:
    """The other processes using CPU now: command line → % CPU (from ps)."""
    try:
        out = subprocess.run(
            ["ps", "-eo", "pcpu,pid,args", "--sort=-pcpu"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.splitlines()[1:]
    except (OSError, subprocess.SubprocessError):
        return {}
    me = os.getpid()
    busy: dict[str, float] = {}
    for line in out:
        parts = line.split(None, 2)
        if len(parts) == 3 and float(parts[0]) >= 20 and int(parts[1]) != me:
            cmd = parts[2][:70]
            busy[cmd] = max(busy.get(cmd, 0.0), float(parts[0]))
    return busy


def train_bench(args: argparse.Namespace) -> None:
    from agents.proposer.config import TrainConfig
    from agents.proposer.data import build_cache, cache_root
    from agents.proposer.train import install, train
    from fold_env.tasks import list_instances
    from learnkit.config import load_config

    cfg = load_config(TrainConfig, ROOT / "configs" / "lm.yaml", ["progress=false"])
    out = Path(args.out)
    if out.exists():
        shutil.rmtree(out)
    loads: list[float] = []
    busy: dict[str, float] = {}
    stop = threading.Event()

    def watch() -> None:
        while not stop.wait(30):
            loads.append(os.getloadavg()[0])
            for cmd, pct in _busy_processes().items():
                busy[cmd] = max(busy.get(cmd, 0.0), pct)

    threading.Thread(target=watch, daemon=True).start()
    cache = cache_root(cfg.cache_dir)
    if args.fresh_cache and cache.exists():
        shutil.rmtree(cache)
    t0 = time.perf_counter()
    build_cache(cfg.cache_dir, list_instances(split="train"), workers=cfg.workers, progress=False)
    t_cache = time.perf_counter() - t0
    t1 = time.perf_counter()
    path = train(cfg, out)
    t_train = time.perf_counter() - t1
    stop.set()
    meta = json.loads(path.with_suffix(".json").read_text())["training"]
    size = path.stat().st_size + path.with_suffix(".json").stat().st_size
    others = [
        f"{cmd} (up to {pct:.0f}% CPU)"
        for cmd, pct in sorted(busy.items(), key=lambda kv: -kv[1])
        if "benchmarks/proposer.py" not in cmd
    ]
    mean_load = statistics.mean(loads) if loads else os.getloadavg()[0]
    print(f"cache {t_cache:.0f} s, training {t_train:.0f} s, model {size / 1e6:.2f} MB")
    body = f"""| part | wall time |
|---|---|
| feature cache of the train split ({cfg.workers} processes{", built from scratch" if args.fresh_cache else ", existing parts reused"}) | {t_cache / 60:.1f} min |
| training: {meta["steps"]} steps, {cfg.epochs} epochs over {meta["train_examples"]} expert steps, {meta["torch_threads"]} torch thread | {t_train / 60:.1f} min |
| total | {(t_cache + t_train) / 60:.1f} min |
"""
    verdict = "met" if t_train <= 20 * 60 else "missed"
    full = (
        [
            json.loads(line)
            for line in (cache / "build_log.jsonl").read_text().splitlines()
            if line.strip()
        ]
        if (cache / "build_log.jsonl").exists()
        else []
    )
    n_train = len({i.rsplit("/", 1)[0] for i in list_instances(split="train")})
    fresh = [r for r in full if r["settings"] == n_train]
    cache_note = (
        f" The last from-scratch build of the train split's feature cache ({n_train} settings, "
        f"{fresh[-1]['workers']} processes) took {fresh[-1]['seconds'] / 60:.1f} min "
        f"(`{cache.relative_to(ROOT) if cache.is_relative_to(ROOT) else cache}/build_log.jsonl`)."
        if fresh
        else ""
    )
    notes = (
        f"`learn2fold train lm --config configs/lm.yaml` from scratch ({meta['n_params']:,} "
        f"parameters; checkpoint + sidecar {size / 1e6:.2f} MB). The 2 cores were shared: mean "
        f"load average {mean_load:.1f} while it ran; other busy processes seen: "
        + ("; ".join(others[:6]) if others else "none")
        + f". Target (issue 19): training to the default checkpoint ≤ 20 min — {verdict}."
        + cache_note
    )
    print(notes)
    if args.install:
        install(out)
        print("installed the shipped checkpoint from", out)
    if args.write:
        write_section(
            "LM proposer training",
            body,
            command="python benchmarks/proposer.py train --write --install"
            + (" --fresh-cache" if args.fresh_cache else ""),
            notes=notes,
        )


# ----------------------------------------------------------------------------- misses
def misses(args: argparse.Namespace) -> None:
    """Where the top-8 misses the expert action on a split: per op, per quarter of the
    program, and how many misses hold a Level-0-equivalent action (the same next state)."""
    from collections import Counter

    import torch

    from agents.proposer import DEFAULT_CHECKPOINT, Proposer
    from agents.proposer.data import collate, load_examples
    from agents.proposer.decode import top_k_ids
    from agents.proposer.evaluate import _ExpertStates, split_prompts
    from agents.proposer.vocab import ids_to_action

    torch.set_num_threads(1)
    prop = Proposer.load(Path(args.checkpoint) if args.checkpoint else DEFAULT_CHECKPOINT)
    prompts = split_prompts(args.split, args.limit)
    data = load_examples("data/lm", list(dict.fromkeys(p.instance for p in prompts)))
    rows_of, experts = data.rows_of(), _ExpertStates()
    steps, missed, kinds = Counter(), Counter(), Counter()
    with torch.inference_mode():
        for p in prompts:
            rows = rows_of[p.instance]
            b = collate(data, rows, [prop.tokenizer.encode(p.text)] * len(rows))
            top = top_k_ids(prop.model, prop.model.encode(b.to(prop.device)), 8)
            for j, row in enumerate(rows.tolist()):
                target = tuple(int(x) for x in data.action[row])
                op = ids_to_action(target).op.value
                quarter = f"quarter {1 + min(3, 4 * j // len(rows))}"
                steps.update((op, quarter))
                ranked = [ids for ids, _ in top[j]]
                if target in ranked:
                    continue
                missed.update((op, quarter))
                same = experts.equivalent(p.instance, int(data.step[row]), ranked)
                kinds["equivalent in the 8" if same else "no equivalent in the 8"] += 1
    n = sum(kinds.values())
    print(
        f"{args.split}: {len(prompts)} prompts, {sum(v for k, v in steps.items() if not k.startswith('quarter'))} steps, {n} top-8 misses"
    )
    for k, v in kinds.items():
        print(f"  {k}: {v} ({v / max(1, n):.0%} of the misses)")
    for key in sorted(steps, key=lambda k: (k.startswith("quarter"), -missed[k])):
        print(
            f"  {key}: {missed[key]} of {steps[key]} missed ({missed[key] / max(1, n):.0%} of the misses)"
        )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("results", help="evaluate the shipped checkpoint on val/test_iid/test_ood")
    r.add_argument("--limit", type=int, help="at most this many prompts per split")
    r.add_argument("--checkpoint", help="another checkpoint than the shipped one")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--write", action="store_true")
    r.set_defaults(run=results)
    s = sub.add_parser("sample", help="sampling latency on a crane-size state")
    s.add_argument("--repeat", type=int, default=200)
    s.add_argument("--write", action="store_true")
    s.set_defaults(run=sample)
    m = sub.add_parser("misses", help="where the top-8 misses, and equivalent actions")
    m.add_argument("--split", default="test_ood")
    m.add_argument("--limit", type=int, default=300)
    m.add_argument("--checkpoint", help="another checkpoint than the shipped one")
    m.set_defaults(run=misses)
    t = sub.add_parser("train", help="time the default training run from scratch")
    t.add_argument("--out", default="runs/lm_default")
    t.add_argument("--fresh-cache", action="store_true", help="rebuild the feature cache too")
    t.add_argument("--install", action="store_true", help="ship the result as the default")
    t.add_argument("--write", action="store_true")
    t.set_defaults(run=train_bench)
    args = ap.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
