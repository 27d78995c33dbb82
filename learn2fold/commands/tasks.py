"""``learn2fold tasks {list,verify,show,release}``: the OrigamiCode benchmark.

* ``tasks list [--json]``: every category with its tier, number of settings and
  instances (per split), steps and ops of its reference setting, and the suite's counts
  (instances, test and validation prompts).
* ``tasks verify [--category C] [--tier T] [--sample N] [--workers W] [--log L] [--json]``: build
  every selected instance (line-mode replay + grounding), replay its token program with
  ``Level0Sim.step``, check every state from scratch and the target; reports duplicates
  (same canonical CP and token program) and compares each instance's CP and program
  hashes with the release's. Exit 1 if any instance fails or any hash differs.
* ``tasks show CATEGORY [--setting k] [--symmetry g] [--png OUT]``: the instance's
  program: each token action with its diagram caption (:mod:`fold_env.sim.caption`),
  then the line-mode steps, and, with ``--png``, a sheet of state cards (the CP
  with the creases folded so far, and the folded state, after every step).
* ``tasks release [--write [--workers W] | --check]``: the versioned release file
  (``fold_env/data/origamicode/v<N>.json.gz``: splits, CP and program hashes, prompts);
  ``--write`` builds every instance and assigns the splits from the hashes.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from collections import Counter
from typing import Any

from fold_env.sim.caption import captions
from fold_env.tasks import SPLITS, all_categories, build_instance, get_category, list_instances
from fold_env.tasks.build import TaskBuildError
from fold_env.tasks.prompts import N_TEST_PROMPTS, N_VAL_PROMPTS
from fold_env.tasks.symmetry import SYMMETRY_NAMES

from ..provenance import checkout_revision


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "tasks",
        help="the OrigamiCode benchmark: list, verify, show, release",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tsub = p.add_subparsers(dest="tasks_command", metavar="SUBCOMMAND", required=True)

    ls = tsub.add_parser("list", help="categories, tiers, instance and prompt counts")
    ls.add_argument("--json", action="store_true", help="print JSON")
    ls.add_argument("--no-build", action="store_true", help="skip building reference settings")
    ls.set_defaults(run=run_list)

    vf = tsub.add_parser("verify", help="replay and check every instance (exit 1 on failure)")
    vf.add_argument("--category", help="only this category")
    vf.add_argument("--tier", choices=["simple", "intermediate", "complex"])
    vf.add_argument("--split", choices=list(SPLITS))
    vf.add_argument("--sample", type=int, help="a seeded random sample of this many ids")
    vf.add_argument("--seed", type=int, default=0, help="seed of --sample")
    vf.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    vf.add_argument("--json", action="store_true", help="print a JSON report")
    vf.add_argument("--progress", action="store_true", help="show a progress bar on stderr")
    vf.add_argument(
        "--log",
        metavar="L.jsonl",
        help="append one JSON line per instance (benchmarks/origamicode.py verify --from-log "
        "tabulates it)",
    )
    vf.set_defaults(run=run_verify)

    sh = tsub.add_parser("show", help="one instance: program, tokens, state cards")
    sh.add_argument("category")
    sh.add_argument("--setting", type=int, default=0, help="index of the setting (default 0)")
    sh.add_argument("--symmetry", default="identity", choices=list(SYMMETRY_NAMES))
    sh.add_argument("--png", help="write a sheet of state cards to this PNG")
    sh.set_defaults(run=run_show)

    rl = tsub.add_parser("release", help="write or check the versioned split/prompt file")
    g = rl.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true")
    g.add_argument("--check", action="store_true")
    rl.add_argument("--workers", type=int, default=1, help="processes for --write (default 1)")
    rl.add_argument("--progress", action="store_true", help="show a progress bar on stderr")
    rl.set_defaults(run=run_release)


# ----------------------------------------------------------------------------- list
def run_list(args: argparse.Namespace) -> int:
    from fold_env.tasks.release import RELEASE, load_release

    release = load_release()
    member = {r["id"]: r["split"] for r in release["instances"]}
    rows: list[dict[str, Any]] = []
    for cat in all_categories():
        settings = cat.settings()
        ids = list_instances(category=cat.name)
        per_split = Counter(member.get(i, "unreleased") for i in ids)
        row: dict[str, Any] = {
            "category": cat.name,
            "tier": cat.tier,
            "title": cat.title,
            "final": cat.final,
            "settings": len(settings),
            "instances": len(ids),
            "splits": {s: per_split.get(s, 0) for s in SPLITS},
            "params": [p.name for p in cat.params],
            "ood": cat.ood_doc,
        }
        if per_split.get("unreleased"):
            row["unreleased"] = per_split["unreleased"]
        if not args.no_build:
            try:
                inst = build_instance(cat, settings[0])
                row["steps"] = inst.n_steps
                row["ops"] = sorted({a.op.value for a in inst.actions})
            except TaskBuildError as exc:
                row["steps"], row["ops"], row["error"] = None, [], str(exc)
        rows.append(row)
    counts = release["counts"]
    summary = {
        "release": RELEASE,
        "categories": len(rows),
        "tiers": dict(Counter(r["tier"] for r in rows)),
        "instances": sum(r["instances"] for r in rows),
        "splits": {s: sum(r["splits"][s] for r in rows) for s in SPLITS},
        "test_prompts": counts["test_prompts"],
        "validation_prompts": counts["val_prompts"],
        "train_prompts": counts["train_prompts"],
        "targets": {"instances": 5760, "test_prompts": N_TEST_PROMPTS, "validation": N_VAL_PROMPTS},
    }
    from fold_env.tasks.registry import PENDING_MODULES

    if args.json:
        out = {"summary": summary, "categories": rows, "pending": PENDING_MODULES}
        print(json.dumps(out, indent=2))
        return 0
    print(
        f"{'category':<20} {'tier':<13} {'settings':>8} {'inst':>5} {'train':>6} {'val':>5} "
        f"{'iid':>5} {'ood':>5} {'steps':>5}  ops"
    )
    for r in rows:
        steps = "-" if r.get("steps") is None else r["steps"]
        sp = r["splits"]
        print(
            f"{r['category']:<20} {r['tier']:<13} {r['settings']:>8} {r['instances']:>5} "
            f"{sp['train']:>6} {sp['val']:>5} {sp['test_iid']:>5} {sp['test_ood']:>5} "
            f"{steps!s:>5}  {','.join(r.get('ops', []))}"
        )
        print(f"    OOD: {r['ood']}")
        if "error" in r:
            print(f"    ! {r['error']}")
        if "unreleased" in r:
            print(f"    ! {r['unreleased']} instances are not in release v{RELEASE}")
    for name, why in PENDING_MODULES.items():
        print(f"pending (not in the suite): {name}: {why}")
    print(
        f"\n{summary['categories']} categories {summary['tiers']}; {summary['instances']} "
        f"instances {summary['splits']}; {summary['test_prompts']} test prompts, "
        f"{summary['validation_prompts']} validation, {summary['train_prompts']} training"
    )
    return 0


# ----------------------------------------------------------------------------- verify
def run_verify(args: argparse.Namespace) -> int:
    from fold_env.tasks.verify import verify_suite

    ids = list_instances(split=args.split, category=args.category, tier=args.tier)
    if args.sample is not None and args.sample < len(ids):
        ids = sorted(random.Random(args.seed).sample(ids, args.sample), key=ids.index)
    t0 = time.perf_counter()
    reports = verify_suite(ids, workers=max(1, args.workers))
    if args.progress:
        from tqdm import tqdm

        reports = tqdm(reports, total=len(ids), unit="inst", file=sys.stderr)
    reps = []
    log = open(args.log, "a") if args.log else None
    try:
        commit = checkout_revision() if log else ""
        for r in reports:
            reps.append(r)
            if log is not None:
                log.write(json.dumps({"commit": commit, **r.to_dict()}) + "\n")
                log.flush()
    finally:
        if log is not None:
            log.close()
    wall = time.perf_counter() - t0
    from fold_env.tasks.release import RELEASE, hash_problems, release_membership

    released = release_membership()
    mismatches = hash_problems(
        (
            {"id": r.id, "cp_hash": r.cp_hash, "program_hash": r.program_hash, "ops": r.op_counts}
            for r in reps
            if r.ok and r.id in released
        ),
    )
    failed = [r for r in reps if not r.ok]
    keys = Counter(r.key for r in reps if r.ok)
    duplicates = sum(n - 1 for n in keys.values() if n > 1)
    by_cat: dict[str, dict[str, Any]] = {}
    for r in reps:
        c = by_cat.setdefault(
            r.category, {"tier": r.tier, "n": 0, "ok": 0, "steps": [], "sec": 0.0}
        )
        c["n"] += 1
        c["ok"] += int(r.ok)
        c["steps"].append(r.steps)
        c["sec"] += r.seconds
    summary = {
        "instances": len(reps),
        "valid": len(reps) - len(failed),
        "failed": len(failed),
        "distinct": len(keys),
        "duplicates": duplicates,
        "release": RELEASE,
        "released": sum(r.id in released for r in reps),
        "hash_mismatches": len(mismatches),
        "wall_s": round(wall, 2),
        "workers": args.workers,
    }
    if args.json:
        out = {
            "summary": summary,
            "categories": {
                k: {
                    **{kk: v for kk, v in c.items() if kk != "steps"},
                    "mean_steps": sum(c["steps"]) / max(1, len(c["steps"])),
                }
                for k, c in by_cat.items()
            },
            "failures": [r.to_dict() for r in failed],
            "hash_mismatches": mismatches,
        }
        print(json.dumps(out, indent=2))
    else:
        for k, c in by_cat.items():
            mean = sum(c["steps"]) / max(1, len(c["steps"]))
            print(
                f"{k:<20} {c['tier']:<13} {c['ok']:>5}/{c['n']:<5} valid  "
                f"{mean:5.1f} steps  {1e3 * c['sec'] / max(1, c['n']):7.0f} ms/instance"
            )
        for r in failed[:20]:
            print(f"FAIL {r.id}: {r.reason}: {r.message}")
        for m in mismatches[:20]:
            print(f"HASH {m}")
        print(
            f"{summary['valid']}/{summary['instances']} valid, {summary['distinct']} distinct "
            f"sequences ({duplicates} duplicates); {summary['released']} in release v{RELEASE}, "
            f"{len(mismatches)} hash mismatches; {wall:.1f} s"
        )
    return 1 if failed or mismatches else 0


# ----------------------------------------------------------------------------- show
def run_show(args: argparse.Namespace) -> int:
    try:
        cat = get_category(args.category)
    except KeyError as exc:
        print(f"learn2fold tasks show: error: {exc.args[0]}", file=sys.stderr)
        return 2
    settings = cat.settings()
    if not 0 <= args.setting < len(settings):
        print(
            f"learn2fold tasks show: error: --setting must be in 0..{len(settings) - 1}",
            file=sys.stderr,
        )
        return 2
    try:
        inst = build_instance(cat, settings[args.setting], args.symmetry)
    except TaskBuildError as exc:
        print(f"learn2fold tasks show: {exc}", file=sys.stderr)
        return 1
    print(f"{inst.id}  ({cat.title}, {cat.tier}, final {cat.final}; OOD: {inst.ood})")
    print(
        f"crease pattern G*: {inst.cp.n_vertices} vertices, {inst.cp.n_edges} edges, "
        f"{inst.cp.n_faces} faces"
    )
    # Each action with its diagram caption; the line-mode steps they ground follow (a step
    # no single token reproduces grounds to several actions).
    said = captions(inst.states, inst.actions)
    for k, (action, text) in enumerate(zip(inst.actions, said, strict=True)):
        print(f"{k + 1:>3}. {action.to_text():<32} {text}")
    for k, step in enumerate(inst.line_program):
        print(f"  line step {k + 1}: {json.dumps(step.to_dict())}")
    if args.png:
        _state_sheet(inst, args.png)
        print(f"wrote {args.png}")
    return 0


def _state_sheet(inst: Any, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from fold_env.render.cp_plot import plot_cp
    from fold_env.render.folded2d import plot_folded
    from fold_env.render.png import save_axes_png

    n = len(inst.states)
    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(
        2 * rows, cols, figsize=(2.6 * cols, 5.2 * rows), dpi=90, squeeze=False
    )
    for ax in axes.ravel():
        ax.set_axis_off()
    for k, state in enumerate(inst.states):
        r, c = 2 * (k // cols), k % cols
        cp_now = inst.cp.replace(edges_assignment=state.z.tolist(), edges_foldAngle=state.alpha)
        label = "start" if k == 0 else f"{k}: {inst.actions[k - 1].to_text()}"
        plot_cp(cp_now, axes[r][c], title=label, linewidth=1.0)
        axes[r][c].title.set_fontsize(7)
        plot_folded(state, axes[r + 1][c])
    fig.suptitle(inst.id, fontsize=9)
    save_axes_png(axes[0][0], path)
    plt.close(fig)


# ----------------------------------------------------------------------------- release
def run_release(args: argparse.Namespace) -> int:
    from fold_env.tasks.release import (
        check_release,
        compute_hashes,
        make_release,
        release_path,
        write_release,
    )

    if args.write:
        records = compute_hashes(workers=max(1, args.workers))
        if args.progress:
            from tqdm import tqdm

            records = tqdm(records, total=len(list_instances()), unit="inst", file=sys.stderr)
        release = make_release(list(records))
        path = write_release(release)
        print(f"wrote {path}: {release['counts']}")
        problems = check_release()
        for p in problems:
            print(p)
        return 1 if problems else 0
    problems = check_release()
    for p in problems:
        print(p)
    print("release agrees with the code" if not problems else f"{release_path()} is stale")
    return 1 if problems else 0
