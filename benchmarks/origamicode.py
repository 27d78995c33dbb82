"""OrigamiCode at full scale: verify every instance, generate the default dataset.

    python benchmarks/origamicode.py verify [--workers 2] [--log L.jsonl [--resume | --from-log]] [--write]
    python benchmarks/origamicode.py data [--workers 2] [--transitions 76000] [--write]

``verify`` builds and replays every instance of the suite (as ``learn2fold tasks verify``
does on a sample in CI) and writes ``docs/dataset.md``'s suite tables (per category and
tier: instances, valid, distinct sequences, steps per program, ops used, build time) and a
"Full verification" section in ``docs/benchmarks.md``. ``data`` generates the default
dataset into a temporary directory (fresh: nothing reused), times it, and writes the
per-kind validity and reasons tables into ``docs/dataset.md`` and the time into
``docs/benchmarks.md`` (target: 76,000 transitions in ≤ 5 minutes on the 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.report import write_section
from fold_env.cp.io.atomic import atomic_write_text
from fold_env.dataengine.engine import DataConfig, generate
from fold_env.tasks import all_categories, list_instances
from fold_env.tasks.prompts import test_prompts
from fold_env.tasks.verify import InstanceReport, verify_suite

DATASET_DOC = Path(__file__).resolve().parents[1] / "docs" / "dataset.md"
DATASET_HEADER = """# OrigamiCode dataset statistics

Produced by `python benchmarks/origamicode.py verify --write` (the suite) and
`python benchmarks/origamicode.py data --write` (the default data-engine dataset); every
figure is computed from a fresh build, none is typed in.
"""


def _dataset_section(name: str, body: str) -> None:
    text = DATASET_DOC.read_text() if DATASET_DOC.exists() else DATASET_HEADER
    section = f"<!-- begin {name} -->\n## {name}\n\n{body.strip()}\n<!-- end {name} -->\n"
    pat = re.compile(rf"<!-- begin {re.escape(name)} -->.*?<!-- end {re.escape(name)} -->\n", re.S)
    text = (
        pat.sub(lambda _: section, text) if pat.search(text) else text.rstrip() + "\n\n" + section
    )
    atomic_write_text(DATASET_DOC, text)


def _commit() -> str:
    """The checked-out commit (with ``+dirty`` when the tree has changes), for the log."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except OSError:
        return "unknown"
    return (head or "unknown") + ("+dirty" if dirty else "")


def _read_log(path: str) -> dict[str, tuple[str, InstanceReport]]:
    """Records of an earlier run: id → (commit, report); the last record of an id wins."""
    out: dict[str, tuple[str, InstanceReport]] = {}
    if not Path(path).exists():
        return out
    for line in Path(path).read_text().splitlines():
        if line.strip():
            rec = json.loads(line)
            commit = rec.pop("commit", "unknown")
            out[rec["id"]] = (commit, InstanceReport(**rec))
    return out


def run_verify(args: argparse.Namespace) -> int:
    ids = list_instances(category=args.category) if args.category else list_instances()
    population = len(ids)
    if args.sample and args.sample < len(ids):
        import random

        ids = sorted(random.Random(args.seed).sample(ids, args.sample), key=ids.index)
    commit = _commit()
    done = _read_log(args.log) if args.log and (args.resume or args.from_log) else {}
    todo = [i for i in ids if i not in done]
    missing = 0
    if args.from_log:  # tabulate what the log holds; verify nothing
        missing = len(todo)
        ids = [i for i in ids if i in done]
        todo = []
    t0 = time.perf_counter()
    fresh: dict[str, InstanceReport] = {}
    for k, r in enumerate(verify_suite(todo, workers=args.workers)):
        fresh[r.id] = r
        if args.log:  # one JSON line per instance, so a long run can stop and resume
            with open(args.log, "a") as fh:
                fh.write(json.dumps({"commit": commit, **r.to_dict()}) + "\n")
        if k % 200 == 0:
            print(f"{k}/{len(todo)} {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    wall = time.perf_counter() - t0
    reps = [fresh[i] if i in fresh else done[i][1] for i in ids]
    commits = Counter(commit if i in fresh else done[i][0] for i in ids)
    rows = []
    tier_rows: dict[str, Counter] = defaultdict(Counter)
    for cat in all_categories():
        rs = [r for r in reps if r.category == cat.name]
        if not rs:
            continue
        ok = [r for r in rs if r.ok]
        keys = {r.key for r in ok}
        steps = [r.steps for r in ok] or [0]
        ops = sorted({o for r in ok for o in r.ops})
        ms = 1e3 * np.median([r.seconds for r in rs]) if rs else 0.0
        ood = sum(1 for i in list_instances(category=cat.name, split="test_ood"))
        rows.append(
            f"| {cat.name} | {cat.tier} | {cat.final} | {len(rs)} | {len(ok)} | {len(keys)} | "
            f"{ood} | {min(steps)}–{max(steps)} ({np.mean(steps):.1f}) | {', '.join(ops)} | "
            f"{ms:.0f} |"
        )
        t = tier_rows[cat.tier]
        t["categories"] += 1
        t["instances"] += len(rs)
        t["valid"] += len(ok)
        t["distinct"] += len(keys)
    failed = [r for r in reps if not r.ok]
    distinct = len({r.key for r in reps if r.ok})
    prompts = test_prompts()
    body = (
        "| category | tier | final | instances | valid | distinct | OOD | steps min–max (mean) "
        "| ops | median build+verify ms |\n|---|---|---|---|---|---|---|---|---|---|\n"
        + "\n".join(rows)
        + "\n\n| tier | categories | instances | valid | distinct |\n|---|---|---|---|---|\n"
        + "\n".join(
            f"| {t} | {c['categories']} | {c['instances']} | {c['valid']} | {c['distinct']} |"
            for t, c in tier_rows.items()
        )
        + (
            f"\n\nVerified a seeded sample of {len(reps)} of the {population} instances "
            f"(`--sample {args.sample} --seed {args.seed}`); the columns count the sample."
            if args.sample and len(reps) < population
            else ""
        )
        + f"\n\nTotal: {len(reps)} instances, {len(reps) - len(failed)} valid, {distinct} "
        f"distinct (canonical CP, token program) sequences, "
        f"{len(reps) - len(failed) - distinct} duplicates removed; {len(prompts)} test prompts "
        f"(target 3,840), {min(1150, len(prompts))} validation prompts.\n"
        + "".join(f"\n- FAIL `{r.id}`: {r.reason}: {r.message}" for r in failed[:30])
        + (
            f"\n\n{missing} of the {population} instances have no record in the log yet "
            "(not verified by this table)."
            if missing
            else ""
        )
        + (
            "\n\nRecords by commit (a resumed run reuses earlier records): "
            + ", ".join(f"`{c}` {n}" for c, n in commits.most_common())
            + "."
            if len(commits) > 1 or done
            else f"\n\nAll records from commit `{commit}`."
        )
    )
    print(body)
    if args.write:
        _dataset_section("Suite", body)
        write_section(
            "OrigamiCode verification",
            f"| instances (of {population}) | valid | distinct | verified this run | workers "
            f"| wall s this run | s/instance (sum of per-instance times / instances) |\n"
            f"|---|---|---|---|---|---|---|\n"
            f"| {len(reps)} | {len(reps) - len(failed)} | {distinct} | {len(fresh)} | "
            f"{args.workers} | {wall:.0f} | {sum(r.seconds for r in reps) / max(1, len(reps)):.2f} |"
            f"\n\nRecords by commit: "
            + ", ".join(f"`{c}` {n}" for c, n in commits.most_common())
            + ".",
            command=f"python benchmarks/origamicode.py verify --workers {args.workers}"
            + (f" --sample {args.sample} --seed {args.seed}" if args.sample else "")
            + (f" --log {Path(args.log).name}" if args.log else "")
            + (" --from-log" if args.from_log else " --resume" if args.resume else "")
            + " --write",
        )
    return 1 if failed else 0


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and its waited-for children."""
    import resource

    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _steal_seconds() -> float:
    """CPU seconds the hypervisor took from this virtual machine since boot (all cores;
    Linux ``/proc/stat``; NaN elsewhere). On a shared VM the same run's wall time varies
    with it."""
    try:
        with open("/proc/stat") as fh:
            fields = fh.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def run_data(args: argparse.Namespace) -> int:
    config = DataConfig(target_transitions=args.transitions)
    with tempfile.TemporaryDirectory() as tmp:
        cpu0 = _cpu_seconds()
        steal0 = _steal_seconds()
        t0 = time.perf_counter()
        rep = generate(tmp, config, workers=args.workers)
        wall = time.perf_counter() - t0
        steal = _steal_seconds() - steal0
        # CPU time of this process and its (reaped) workers: on a machine shared with
        # other jobs the wall time says how busy the machine was, this what the run costs.
        cpu = _cpu_seconds() - cpu0
        stats = rep.stats
    kinds: dict[str, Counter] = defaultdict(Counter)
    reasons: Counter = Counter()
    for key, n in stats.items():
        if key == "expert":
            kinds["expert"]["valid"] += n
        elif key.startswith("reason:"):
            reasons[key.removeprefix("reason:")] += n
        elif ":" in key:
            kind, verdict = key.split(":")
            kinds[kind][verdict] += n
    body = (
        "| kind | transitions | valid | invalid | valid share |\n|---|---|---|---|---|\n"
        + "\n".join(
            f"| {k} | {c['valid'] + c['invalid']} | {c['valid']} | {c['invalid']} | "
            f"{c['valid'] / max(1, c['valid'] + c['invalid']):.1%} |"
            for k, c in kinds.items()
        )
        + "\n\n| reason | transitions |\n|---|---|\n"
        + "\n".join(f"| {r} | {n} |" for r, n in reasons.most_common())
        + f"\n\n{rep.transitions} transitions in {rep.shards} shards (seed {config.seed})."
    )
    print(body)
    print(
        f"{rep.transitions} transitions in {wall:.1f} s with {args.workers} workers; "
        f"{cpu:.1f} CPU s ({rep.transitions / max(cpu, 1e-9):.0f} transitions per CPU s); "
        f"{steal:.0f} s stolen by the hypervisor"
    )
    if args.write:
        _dataset_section("Default dataset: perturbation kinds", body)
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        write_section(
            "Data engine",
            "| transitions | shards | workers | wall s | CPU s | transitions / CPU s | "
            "load (1 min) at end | CPU s stolen (VM) | target |\n"
            "|---|---|---|---|---|---|---|---|---|\n"
            f"| {rep.transitions} | {rep.shards} | {args.workers} | {wall:.0f} | {cpu:.0f} | "
            f"{rep.transitions / max(cpu, 1e-9):.0f} | {load:.1f} | {steal:.0f} | "
            f"76,000 in ≤ 300 s ({'met' if wall <= 300 else 'not met'}) |\n\n"
            f"CPU s: user + system time of the run and its workers. With {args.workers} "
            f"workers on {os.cpu_count()} cores the run needs at least CPU s / "
            f"{args.workers} of wall time; a wall time far above that means the machine was "
            "shared with other jobs (the load column) or the virtual machine's host took "
            "CPU time (stolen, from /proc/stat, summed over cores).",
            command=f"python benchmarks/origamicode.py data --workers {args.workers} --write",
        )
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("verify")
    v.add_argument("--workers", type=int, default=2)
    v.add_argument("--sample", type=int, default=0, help="verify a seeded sample (0: all)")
    v.add_argument("--seed", type=int, default=0)
    v.add_argument("--category", help="only this category")
    v.add_argument("--log", help="append one JSON line per verified instance to this file")
    v.add_argument("--resume", action="store_true", help="skip ids already in --log")
    v.add_argument(
        "--from-log", action="store_true", help="only tabulate the records in --log (no runs)"
    )
    v.add_argument("--write", action="store_true")
    v.set_defaults(run=run_verify)
    d = sub.add_parser("data")
    d.add_argument("--workers", type=int, default=2)
    d.add_argument("--transitions", type=int, default=76_000)
    d.add_argument("--write", action="store_true")
    d.set_defaults(run=run_data)
    args = ap.parse_args()
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
