"""``learn2fold eval``: the evaluation harness, and the learned parts on their own.

* ``learn2fold eval --method M --split {val,test_iid,test_ood} [--runs 2] [--limit N]
  [--per-category N] [--workers N] [--backend ray] [--out DIR] [--json]`` runs method M
  (``--list-methods``) on every prompt of the split (or the first N of each category:
  ``--per-category``), ``--runs`` episodes each (:mod:`agents.evaluation`), and
  writes per-episode JSONL and a summary (JSON, CSV, Markdown, plots, state cards) to
  ``--out`` (default ``runs/eval/<method>-<split>``); rerunning with the same ``--out``
  continues a killed run. ``--json`` prints the summary as one object keyed by metric.
  ``--llm-url URL --llm-model NAME`` configure the ``llm`` method (its API key comes from
  the environment variable ``L2F_LLM_API_KEY``, never from the command line).
* ``learn2fold eval --all [--methods a,b] [--runs 2] [--limit N] [--per-category N]
  [--workers N]`` runs every method on test_iid and test_ood and regenerates the main and
  ablation tables of ``docs/results.md`` (a method that cannot run here is listed with the reason).
* ``learn2fold eval {wm,lm} --split S [--checkpoint P] [--limit N] [--json]``: the world
  model on the data engine's transitions of the split, the LM proposer teacher-forced
  along the split's expert programs.

Like ``train``, this module only parses the command line: torch and checkpoints load when
an evaluation runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib import import_module
from typing import Any

from fold_env.tasks.suite import SPLITS

#: part → (module with ``eval_main``, what it is)
EVALUATORS = {
    "wm": ("world_model.evaluate", "the graph world model"),
    "lm": ("agents.proposer.evaluate", "the LM proposer"),
}
EVAL_SPLITS = tuple(s for s in SPLITS if s != "train")


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "eval",
        help="the evaluation harness; or the world model / LM proposer on a split",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--method", help="the method to run (see --list-methods)")
    p.add_argument("--split", choices=EVAL_SPLITS, help="the split whose prompts are run")
    p.add_argument("--runs", type=_positive, default=2, help="episodes per prompt (default 2)")
    p.add_argument("--limit", type=_positive, help="only the first N prompts")
    p.add_argument(
        "--per-category",
        type=_positive,
        help="only the first N prompts of each category (a stratified subset)",
    )
    p.add_argument("--workers", type=_positive, default=1, help="processes (default 1)")
    p.add_argument("--backend", choices=["process", "ray"], default="process")
    p.add_argument("--out", help="run folder (default runs/eval/<method>-<split>)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--list-methods", action="store_true", help="list the methods and exit")
    p.add_argument(
        "--mpc",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="methods full, lm_wm, lm: override a constant of configs/mpc.yaml (repeatable)",
    )
    p.add_argument("--llm-url", help="method llm: an OpenAI-compatible endpoint (…/v1)")
    p.add_argument("--llm-model", help="method llm: the model name (API key: $L2F_LLM_API_KEY)")
    p.add_argument(
        "--all",
        action="store_true",
        help="run every method (or --methods) on test_iid and test_ood and regenerate --doc",
    )
    p.add_argument("--methods", help="comma-separated methods for --all (default: all but expert)")
    p.add_argument("--doc", default="docs/results.md", help="the results page --all writes")
    p.set_defaults(run=run_harness)
    esub = p.add_subparsers(dest="eval_part", metavar="PART")
    for part, (_, what) in EVALUATORS.items():
        e = esub.add_parser(part, help=f"evaluate {what}")
        e.add_argument("--split", required=True, choices=EVAL_SPLITS)
        e.add_argument("--checkpoint", help="a .safetensors checkpoint (default: the shipped one)")
        e.add_argument("--limit", type=_positive, help="at most this many instances (a quick look)")
        e.add_argument("--json", action="store_true", help="print one JSON object")
        if part == "lm":
            e.add_argument(
                "--equivalent",
                action="store_true",
                help="also top8_equiv: a top-8 action reaching the expert's next state counts",
            )
        e.set_defaults(run=run_part)


def run_part(args: argparse.Namespace) -> int:
    return int(import_module(EVALUATORS[args.eval_part][0]).eval_main(args))


def _method_options(args: argparse.Namespace) -> dict[str, Any]:
    """The flags that configure a method (``EvalConfig.options``; only those given)."""
    given = (("llm_url", args.llm_url), ("llm_model", args.llm_model), ("mpc", args.mpc))
    return {k: v for k, v in given if v}


def run_harness(args: argparse.Namespace) -> int:
    from agents.evaluation.registry import get_method, list_methods

    if args.list_methods:
        for m in list_methods():
            print(f"{m.name:<14} {m.description}")
        return 0
    if args.all:
        return _run_all(args)
    if not args.method or not args.split:
        print(
            "learn2fold eval: error: give --method and --split (or a part: eval wm, eval lm); "
            "--list-methods lists the methods",
            file=sys.stderr,
        )
        return 2
    try:
        get_method(args.method)
    except KeyError as exc:
        print(f"learn2fold eval: error: {exc.args[0]}", file=sys.stderr)
        return 2
    if args.mpc:  # a bad constant fails here, not in every worker
        from agents.mpc import DEFAULT_CONFIG, MPCConfig
        from learnkit.config import ConfigError, load_config

        try:
            load_config(MPCConfig, DEFAULT_CONFIG, args.mpc)
        except (ConfigError, ValueError) as exc:
            print(f"learn2fold eval: error: --mpc: {exc}", file=sys.stderr)
            return 2
    from agents.evaluation.harness import EvalConfig, RunFolderError, evaluate

    config = EvalConfig(
        method=args.method,
        split=args.split,
        runs=args.runs,
        limit=args.limit,
        per_category=args.per_category,
        workers=args.workers,
        backend=args.backend,
        options=_method_options(args),
    )
    out = args.out or f"runs/eval/{args.method}-{args.split}"
    progress = None
    if not args.no_progress and not args.json:
        from tqdm import tqdm

        def progress(it):  # chunks of one instance's episodes
            return tqdm(it, unit="inst", file=sys.stderr, desc=f"{args.method}/{args.split}")

    try:
        summary = evaluate(config, out, progress=progress)
    except RunFolderError as exc:
        print(f"learn2fold eval: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({**summary["overall"], "meta": summary["meta"]}, indent=2))
    else:
        from agents.evaluation.report import format_metric

        for name, m in summary["overall"].items():
            print(f"{name:<11} {format_metric(m)}  (n = {m['n']})")
        print(f"wrote {out}/summary.md, summary.json, summary.csv, episodes.jsonl")
    return 0


def _scope(args: argparse.Namespace) -> str:
    """Which prompts a ``--all`` run covered, in words."""
    if args.per_category:
        what = f"the first {args.per_category} prompts of each category of each split"
        return what + (f", at most {args.limit} per split" if args.limit else "")
    return f"the first {args.limit} prompts of each split" if args.limit else "every prompt"


def _run_all(args: argparse.Namespace) -> int:
    from agents.evaluation.registry import list_methods
    from agents.evaluation.tables import (
        RESULTS_HEADER,
        results_sections,
        run_all,
        write_marked_section,
    )

    if args.methods:
        methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    else:
        methods = [m.name for m in list_methods() if m.name != "expert"]
    results = run_all(
        methods,
        runs=args.runs,
        limit=args.limit,
        per_category=args.per_category,
        workers=args.workers,
        options=_method_options(args),
    )
    command = (
        f"learn2fold eval --all --runs {args.runs} --workers {args.workers}"
        + (f" --per-category {args.per_category}" if args.per_category else "")
        + (f" --limit {args.limit}" if args.limit else "")
        + (f" --methods {','.join(methods)}" if args.methods else "")
    )
    scope = _scope(args) + f", {args.runs} runs each"
    for name, body in results_sections(results).items():
        text = f"`{command}` ({scope}; 95% bootstrap intervals in brackets)\n\n{body}"
        write_marked_section(args.doc, name, text, header=RESULTS_HEADER)
    print(f"wrote the main and ablation tables of {args.doc}")
    return 0
