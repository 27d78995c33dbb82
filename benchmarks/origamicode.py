"""OrigamiCode at full scale: verify every instance, generate the default dataset.

    python benchmarks/origamicode.py verify [--workers 2] [--log L.jsonl [--resume | --from-log]] [--write]
    python benchmarks/origamicode.py data [--workers 2] [--transitions 76000] [--write]
    python benchmarks/origamicode.py audit [--workers 2] [--write]
    python benchmarks/origamicode.py releases [--old 2] [--new 3]

``verify`` builds and replays every instance of the suite (as ``learn2fold tasks verify``
does on a sample in CI) and writes ``docs/dataset.md``'s suite tables (per category and
tier: instances, valid, distinct sequences, steps per program, ops used, build time; the
expert actions per op and tier) and a
"Full verification" section in ``docs/benchmarks.md``. ``data`` generates the default
dataset into a temporary directory (fresh: nothing reused), times it, and writes the
per-kind validity and reasons tables into ``docs/dataset.md`` and the time into
``docs/benchmarks.md`` (target: 76,000 transitions in ≤ 5 minutes on the 2-core machine).
``audit`` checks the release's claims without trusting its hashes: it rebuilds every
instance, hashes its crease pattern's geometry up to the 8 symmetries with code of its own
(edge segments by their rounded end points, not the release's canonical form), and counts
evaluation instances that share geometry with train, patterns shared by two categories,
validation instances among the test prompts' instances, test prompt texts among the
training prompts, and test_ood instances whose token program some train instance has;
it writes the counts to ``docs/dataset.md``. ``releases`` compares two stored release files
(the figures of ``docs/dataset.md``'s "Releases" entries).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.report import write_section
from fold_env.cp.io.atomic import replace_marked_section
from fold_env.dataengine.engine import DataConfig, generate
from fold_env.sim.actions import Op
from fold_env.tasks import all_categories, list_instances
from fold_env.tasks.release import load_prompts, load_release
from fold_env.tasks.verify import InstanceReport, verify_suite
from learn2fold.provenance import checkout_revision

DATASET_DOC = Path(__file__).resolve().parents[1] / "docs" / "dataset.md"
DATASET_HEADER = """# OrigamiCode dataset statistics

Produced by `python benchmarks/origamicode.py verify --write` (the suite) and
`python benchmarks/origamicode.py data --write` (the default data-engine dataset); every
figure is computed from a fresh build, none is typed in.
"""


def _dataset_section(name: str, body: str) -> None:
    section = f"<!-- begin {name} -->\n## {name}\n\n{body.strip()}\n<!-- end {name} -->\n"
    replace_marked_section(DATASET_DOC, name, section, header=DATASET_HEADER)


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


def _op_table(reps: list[InstanceReport]) -> str:
    """Expert token actions per op and tier (over the valid instances' programs), with the
    number of categories whose programs use the op."""
    tiers = list(dict.fromkeys(c.tier for c in all_categories()))
    counts: dict[str, Counter] = defaultdict(Counter)
    cats: dict[str, set[str]] = defaultdict(set)
    for r in reps:
        if r.ok:
            for op, n in r.op_counts.items():
                counts[op][r.tier] += n
                cats[op].add(r.category)
    total = {t: sum(c[t] for c in counts.values()) for t in tiers}
    order = [op.value for op in Op if op.value in counts]
    head = "| op | " + " | ".join(tiers) + " | all | share | categories |\n"
    head += "|---" * (len(tiers) + 4) + "|\n"
    rows = []
    for op in order:
        n = sum(counts[op].values())
        rows.append(
            f"| {op} | "
            + " | ".join(str(counts[op][t]) for t in tiers)
            + f" | {n} | {100 * n / max(1, sum(total.values())):.1f}% | {len(cats[op])} |"
        )
    rows.append(
        "| **all** | "
        + " | ".join(str(total[t]) for t in tiers)
        + f" | {sum(total.values())} | 100% | |"
    )
    return "Expert token actions by op and tier:\n\n" + head + "\n".join(rows)


def run_verify(args: argparse.Namespace) -> int:
    ids = list_instances(category=args.category) if args.category else list_instances()
    population = len(ids)
    if args.sample and args.sample < len(ids):
        import random

        ids = sorted(random.Random(args.seed).sample(ids, args.sample), key=ids.index)
    commit = checkout_revision()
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
    op_table = _op_table(reps)
    prompts = load_prompts("test")
    n_val = len(load_prompts("val"))
    body = (
        "| category | tier | final | instances | valid | distinct | OOD | steps min–max (mean) "
        "| ops | median build+verify ms |\n|---|---|---|---|---|---|---|---|---|---|\n"
        + "\n".join(rows)
        + "\n\n| tier | categories | instances | valid | distinct |\n|---|---|---|---|---|\n"
        + "\n".join(
            f"| {t} | {c['categories']} | {c['instances']} | {c['valid']} | {c['distinct']} |"
            for t, c in tier_rows.items()
        )
        + "\n\n"
        + op_table
        + (
            f"\n\nVerified a seeded sample of {len(reps)} of the {population} instances "
            f"(`--sample {args.sample} --seed {args.seed}`); the columns count the sample."
            if args.sample and len(reps) < population
            else ""
        )
        + f"\n\nTotal: {len(reps)} instances, {len(reps) - len(failed)} valid, {distinct} "
        f"distinct (canonical CP, token program) sequences, "
        f"{len(reps) - len(failed) - distinct} duplicates removed; {len(prompts)} test prompts "
        f"(target 3,840), {n_val} validation prompts.\n"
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
    empty: Counter = Counter()  # invalid rows whose attribution names nothing, by reason
    for key, n in stats.items():
        if key == "expert":
            kinds["expert"]["valid"] += n
        elif key.startswith("reason:"):
            reasons[key.removeprefix("reason:")] += n
        elif key.startswith("violation:empty:"):
            empty[key.removeprefix("violation:empty:")] += n
        elif key.startswith("violation:"):
            continue  # rows and edges: the summary line below
        elif ":" in key:
            kind, verdict = key.split(":")  # verdict: valid, invalid or noop
            kinds[kind][verdict] += n
    invalid_rows = stats.get("violation:rows", 0)
    body = (
        "| kind | transitions | valid | invalid | valid share | valid no-ops |\n"
        "|---|---|---|---|---|---|\n"
        + "\n".join(
            f"| {k} | {c['valid'] + c['invalid']} | {c['valid']} | {c['invalid']} | "
            f"{c['valid'] / max(1, c['valid'] + c['invalid']):.1%} | {c['noop']} |"
            for k, c in kinds.items()
        )
        + "\n\n| reason | transitions |\n|---|---|\n"
        + "\n".join(f"| {r} | {n} |" for r, n in reasons.most_common())
        + f"\n\n{rep.transitions} transitions in {rep.shards} shards (seed {config.seed}). "
        f"Violation target on the {invalid_rows} invalid rows: "
        f"{stats.get('violation:edges', 0) / max(1, invalid_rows):.1f} edges on average; "
        f"empty (the attribution names nothing) on {sum(empty.values())}"
        + "".join(f", {r} {n}" for r, n in empty.most_common())
        + "."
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


# The square's 8 symmetries, written out here (not taken from the package) so that the
# audit shares no code with the hashes it checks.
_D4 = [
    np.array(m, dtype=float)
    for m in (
        [[1, 0], [0, 1]],
        [[0, -1], [1, 0]],
        [[-1, 0], [0, -1]],
        [[0, 1], [-1, 0]],
        [[-1, 0], [0, 1]],
        [[1, 0], [0, -1]],
        [[0, 1], [1, 0]],
        [[0, -1], [-1, 0]],
    )
]


def _segments_hash(coords: np.ndarray, edges: np.ndarray) -> str:
    """The smallest hash over the 8 symmetries of the sorted list of edge segments, each
    an (end point, end point) pair rounded to 7 decimals of the sheet's size."""
    import hashlib

    lo, hi = coords.min(axis=0), coords.max(axis=0)
    centre, size = (lo + hi) / 2, float((hi - lo).max())
    best = None
    for m in _D4:
        q = np.round(((coords - centre) @ m.T) / size, 7) + 0.0
        segs = sorted(tuple(sorted((tuple(q[u]), tuple(q[v])))) for u, v in edges.tolist())
        h = hashlib.sha256(repr(segs).encode()).hexdigest()
        best = h if best is None or h < best else best
    return best or ""


def _audit_setting(ids: list[str]) -> list[dict]:
    from fold_env.tasks import get_instance

    out = []
    for iid in ids:
        inst = get_instance(iid)
        out.append(
            {
                "id": iid,
                "category": inst.category,
                "geometry": _segments_hash(
                    np.asarray(inst.cp.vertices_coords, float),
                    np.asarray(inst.cp.edges_vertices, int),
                ),
                "program": " | ".join(a.to_text() for a in inst.actions),
            }
        )
    return out


def run_audit(args: argparse.Namespace) -> int:
    from concurrent.futures import ProcessPoolExecutor

    release = load_release()
    split = {r["id"]: r["split"] for r in release["instances"]}
    ids = list_instances()
    # One job per setting (its 8 symmetries share one grounding), in suite order.
    jobs: list[list[str]] = []
    for iid in ids:
        head = iid.rsplit("/", 1)[0]
        if jobs and jobs[-1][0].rsplit("/", 1)[0] == head:
            jobs[-1].append(iid)
        else:
            jobs.append([iid])
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        rows = [r for chunk in pool.map(_audit_setting, jobs) for r in chunk]
    wall = time.perf_counter() - t0
    unreleased = [r["id"] for r in rows if r["id"] not in split]
    for r in rows:
        r["split"] = split.get(r["id"], "unreleased")
    train_geo = {r["geometry"] for r in rows if r["split"] == "train"}
    train_prog = {r["program"] for r in rows if r["split"] == "train"}
    evaluation = [r for r in rows if r["split"] in ("val", "test_iid", "test_ood")]
    cats_of: dict[str, set[str]] = defaultdict(set)
    for r in rows:
        cats_of[r["geometry"]].add(r["category"])
    test_p, val_p, train_p = (load_prompts(k) for k in ("test", "val", "train"))
    test_inst = {p.instance for p in test_p}
    ood = [r for r in rows if r["split"] == "test_ood"]
    novel = sum(r["program"] not in train_prog for r in ood)
    counts = {
        "instances rebuilt": len(rows),
        "instances not in the release": len(unreleased),
        "evaluation instances (val, test_iid, test_ood) sharing CP geometry with train": sum(
            r["geometry"] in train_geo for r in evaluation
        ),
        "CP geometries shared between categories": sum(len(c) > 1 for c in cats_of.values()),
        "validation instances among the test prompts' instances": len(
            {r["id"] for r in rows if r["split"] == "val"} & test_inst
        ),
        "validation prompts' instances among the test prompts' instances": len(
            {p.instance for p in val_p} & test_inst
        ),
        "test prompt texts among the training prompts": len(
            {p.text for p in test_p} & {p.text for p in train_p}
        ),
        "test prompts": len(test_p),
        "validation prompts": len(val_p),
        "training prompts": len(train_p),
        "test_ood instances": len(ood),
        "test_ood instances with a token program no train instance has": novel,
    }
    share = novel / max(1, len(ood))
    body = (
        "| check | count |\n|---|---|\n"
        + "\n".join(f"| {k} | {v} |" for k, v in counts.items())
        + f"\n\ntest_ood token-program novelty: {share:.1%} (target ≥ 95%). Rebuilt in "
        f"{wall:.0f} s with {args.workers} workers at `{checkout_revision()}`, release "
        f"v{release['version']}."
    )
    print(body)
    per_cat = Counter((r["category"], r["split"]) for r in rows)
    splits_body = (
        "| category | tier | train | val | test_iid | test_ood | structural OOD holdout |\n"
        "|---|---|---|---|---|---|---|\n"
        + "\n".join(
            f"| {c.name} | {c.tier} | "
            + " | ".join(
                str(per_cat[(c.name, s)]) for s in ("train", "val", "test_iid", "test_ood")
            )
            + f" | {c.ood_doc} |"
            for c in all_categories()
        )
        + "\n\n"
        + ", ".join(
            f"{s} {sum(n for (_, sp), n in per_cat.items() if sp == s)}"
            for s in ("train", "val", "test_iid", "test_ood")
        )
        + " instances (rebuilt by this run, split as the release records)."
    )
    print(splits_body)
    if args.write:
        _dataset_section("Splits and structural OOD holdouts", splits_body)
        _dataset_section("Independent audit of the release", body)
    bad = (
        counts["evaluation instances (val, test_iid, test_ood) sharing CP geometry with train"]
        or counts["CP geometries shared between categories"]
        or counts["validation instances among the test prompts' instances"]
        or counts["test prompt texts among the training prompts"]
        or unreleased
        or share < 0.95
    )
    return 1 if bad else 0


def run_releases(args: argparse.Namespace) -> int:
    """What changed between two stored releases: ids kept, renamed (a new parameter's
    value appended to the setting, same crease pattern), added and removed; token programs
    and crease patterns changed, per category; instances that moved split."""
    old = {r["id"]: r for r in load_release(args.old)["instances"]}
    new = {r["id"]: r for r in load_release(args.new)["instances"]}
    renamed: dict[str, str] = {}
    for iid in sorted(set(old) - set(new)):
        cat, key, g = iid.split("/")
        same = [
            n
            for n in new
            if n not in old
            and n.startswith(f"{cat}/{key},")
            and n.endswith(f"/{g}")
            and new[n]["cp_hash"] == old[iid]["cp_hash"]
        ]
        if len(same) == 1:
            renamed[iid] = same[0]
    pairs = [(i, i) for i in old if i in new] + list(renamed.items())
    programs = Counter(
        old[a]["category"] for a, b in pairs if old[a]["program_hash"] != new[b]["program_hash"]
    )
    cps = Counter(old[a]["category"] for a, b in pairs if old[a]["cp_hash"] != new[b]["cp_hash"])
    moved = Counter(
        (old[a]["split"], new[b]["split"]) for a, b in pairs if old[a]["split"] != new[b]["split"]
    )
    matched_new = {b for _, b in pairs}
    print(f"release v{args.old} -> v{args.new}: {len(old)} -> {len(new)} instances")
    print(
        f"- same id: {sum(a == b for a, b in pairs)}; renamed: {len(renamed)}; "
        f"added: {len(set(new) - matched_new)}; removed: {len(set(old) - {a for a, _ in pairs})}"
    )
    print(
        f"- token programs changed: {sum(programs.values())} ({', '.join(f'{c} {n}' for c, n in programs.most_common())})"
    )
    print(f"- crease patterns changed: {sum(cps.values())}")
    print(
        f"- moved split: {sum(moved.values())} ({', '.join(f'{a} -> {b} {n}' for (a, b), n in moved.most_common())})"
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
    a = sub.add_parser("audit")
    a.add_argument("--workers", type=int, default=2)
    a.add_argument("--write", action="store_true")
    a.set_defaults(run=run_audit)
    r = sub.add_parser("releases", help="what changed between two stored releases")
    r.add_argument("--old", type=int, default=2)
    r.add_argument("--new", type=int, default=3)
    r.set_defaults(run=run_releases)
    args = ap.parse_args()
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
