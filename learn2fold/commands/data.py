"""``learn2fold data generate OUT [--transitions N] [--seed S] [--workers W] [--backend B]``.

Make (or finish) a data-engine dataset in the directory OUT: expert transitions of the
training programs plus counterfactual perturbations, each labelled by Level-0
(:mod:`fold_env.dataengine.engine`). Running it again on the same directory with the
same options makes only the missing shards (resumable); another config in a used
directory is refused (exit 2). ``data stats OUT`` prints per kind the validity and the
valid no-ops (``noop``: the step changes nothing), per reason the counts, and the size of
the per-edge violation target on invalid rows, with the invalid rows whose attribution
names nothing (an empty target).

Exit status: 0 done, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

from fold_env.dataengine.engine import DataConfig, generate
from fold_env.tasks.suite import SPLITS


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "data",
        help="the data engine: labelled expert and counterfactual transitions",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    dsub = p.add_subparsers(dest="data_command", metavar="SUBCOMMAND", required=True)
    g = dsub.add_parser("generate", help="make or finish a dataset")
    g.add_argument("out", help="dataset directory")
    g.add_argument("--transitions", type=int, default=DataConfig.target_transitions)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--split", default="train", choices=list(SPLITS))
    g.add_argument(
        "--shard-size", type=int, default=DataConfig.instances_per_shard, help="instances per shard"
    )
    g.add_argument("--category", action="append", default=[], help="only these categories")
    g.add_argument("--workers", type=int, default=1)
    g.add_argument("--backend", choices=["process", "ray"], default="process")
    g.add_argument("--no-progress", action="store_true")
    g.set_defaults(run=run_generate)
    s = dsub.add_parser("stats", help="validity, no-ops, reasons and violation targets per kind")
    s.add_argument("out", help="dataset directory")
    s.add_argument("--json", action="store_true")
    s.set_defaults(run=run_stats)


def run_generate(args: argparse.Namespace) -> int:
    config = DataConfig(
        target_transitions=args.transitions,
        seed=args.seed,
        split=args.split,
        instances_per_shard=args.shard_size,
        categories=tuple(args.category),
    )
    bar = None
    progress = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(unit="shard", file=sys.stderr)

        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

    try:
        rep = generate(
            args.out, config, workers=args.workers, backend=args.backend, progress=progress
        )
    except (ValueError, KeyError) as exc:
        print(f"learn2fold data generate: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if bar is not None:
            bar.close()
    print(
        f"{rep.out_dir}: {rep.transitions} transitions in {rep.shards} shards "
        f"({rep.made} made, {rep.skipped} already there) in {rep.seconds:.1f} s"
    )
    return 0


def run_stats(args: argparse.Namespace) -> int:
    """Per kind: rows, valid share and no-ops; per reason: rows and the invalid rows whose
    violation target is empty (the attribution named nothing); the violation target's
    size on invalid rows."""
    import numpy as np

    from fold_env.dataengine.schema import FORMAT_VERSION

    root = Path(args.out)
    mpath = root / "manifest.json"
    if not mpath.exists():
        print(f"learn2fold data stats: error: {root} has no manifest.json", file=sys.stderr)
        return 2
    manifest = json.loads(mpath.read_text())
    if manifest.get("format") != FORMAT_VERSION:
        print(
            f"learn2fold data stats: error: {root} is a dataset of format "
            f"{manifest.get('format')}; this version reads format {FORMAT_VERSION}",
            file=sys.stderr,
        )
        return 2
    kinds, reasons = manifest["kinds"], manifest["reasons"]
    per_kind: dict[str, Counter] = {k: Counter() for k in kinds}
    reason_hist: Counter = Counter()
    empty: Counter = Counter()
    sizes: list[np.ndarray] = []
    fractions: list[np.ndarray] = []
    for name in sorted(manifest["shards"]):
        with np.load(root / name, allow_pickle=False) as z:
            kind, valid, reason, noop = z["kind"], z["valid"], z["reason"], z["noop"]
            off = z["violation_offsets"]
            csum = np.concatenate([[0], np.cumsum(z["violation"], dtype=np.int64)])
            n_true = csum[off[1:]] - csum[off[:-1]]
            n_edges = np.diff(off)
        for k, v, r, o in zip(kind, valid, reason, noop, strict=True):
            c = per_kind[kinds[k]]
            c["valid" if v else "invalid"] += 1
            c["noop"] += bool(o)
            reason_hist[reasons[r]] += 1
        invalid = ~valid
        for r in reason[invalid & (n_true == 0)]:
            empty[reasons[r]] += 1
        sizes.append(n_true[invalid])
        fractions.append(n_true[invalid] / np.maximum(n_edges[invalid], 1))
    size = np.concatenate(sizes) if sizes else np.zeros(0)
    frac = np.concatenate(fractions) if fractions else np.zeros(0)
    out = {
        "transitions": sum(c["valid"] + c["invalid"] for c in per_kind.values()),
        "noop": sum(c["noop"] for c in per_kind.values()),
        "kinds": {k: dict(c) for k, c in per_kind.items() if c["valid"] + c["invalid"]},
        "reasons": dict(reason_hist.most_common()),
        "violation": {
            "invalid_rows": len(size),
            "empty": dict(empty.most_common()),
            "mean_edges": float(size.mean()) if len(size) else 0.0,
            "median_edges": float(np.median(size)) if len(size) else 0.0,
            "mean_fraction": float(frac.mean()) if len(frac) else 0.0,
        },
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{out['transitions']} transitions, {out['noop']} valid no-ops")
    for k, c in out["kinds"].items():
        n = c.get("valid", 0) + c.get("invalid", 0)
        print(f"  {k:<14} {n:>7}  valid {c.get('valid', 0) / n:6.1%}  no-op {c.get('noop', 0):>6}")
    for r, n in out["reasons"].items():
        print(f"  reason {r:<18} {n:>7}")
    vio = out["violation"]
    print(
        f"violation target on {vio['invalid_rows']} invalid rows: mean {vio['mean_edges']:.1f} "
        f"edges (median {vio['median_edges']:.0f}, {vio['mean_fraction']:.1%} of the CP's); "
        f"empty on {sum(vio['empty'].values())}"
        + "".join(f", {r} {n}" for r, n in vio["empty"].items())
    )
    return 0
