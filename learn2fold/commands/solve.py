"""``learn2fold solve FILE [--json] [--out E.fold] [--gif E.gif] [--program P.json] [--mpc K=V]``.

Crease pattern in, verified folding instructions out: the full Learn2Fold agent (the
shipped proposer and world model, every step checked by Level-0) folds your flat-foldable
crease pattern into its own M/V assignment, folded flat. Prints each step, the result and
the folding sequence as diagram captions ("valley fold the front flap upwards");
``--json`` prints one object with ``success``, ``steps``, ``goal_dist``, ``step_valid``,
``seconds`` and ``instructions`` (the captions). ``--program`` writes the token program, which ``learn2fold fold FILE
--program P.json`` replays; ``--out`` the multi-frame FOLD episode; ``--gif`` the 3-D
folding animated. ``--mpc KEY=VALUE`` changes a planner constant (a larger
``search_budget`` searches longer). Exit 0 when the target is reached, 1 when not, 2 on
bad input.
"""

from __future__ import annotations

import argparse
import json
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solve",
        help="the full agent folds your crease pattern: CP in, verified folding sequence out",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", help="a flat-foldable crease pattern (.fold .cp .opx .svg)")
    p.add_argument("--prompt", default="Fold this crease pattern flat.", help="the text goal")
    p.add_argument("--max-steps", type=int, default=None, help="proposed actions at most")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", metavar="E.fold", help="write the multi-frame FOLD episode")
    p.add_argument("--gif", metavar="E.gif", help="write the 3-D folding as an animated GIF")
    p.add_argument("--program", metavar="P.json", help="write the token program (JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--mpc",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a planner constant (configs/mpc.yaml, after solve's own: line folds "
        "on, search_budget=300), e.g. --mpc search_budget=1000; repeatable",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.max_steps is not None and args.max_steps < 1:
        print("learn2fold solve: error: --max-steps must be at least 1", file=sys.stderr)
        return 2
    from agents.mpc import DEFAULT_CONFIG, MPCConfig, make_planner
    from agents.solve import USER_CP_PLANNER, solve, user_task, write_outputs
    from fold_env.envs.origami.generator import TaskSelectionError
    from learnkit.config import ConfigError, load_config

    overrides = [*USER_CP_PLANNER, *args.mpc]
    try:
        load_config(MPCConfig, DEFAULT_CONFIG, overrides)
    except (ConfigError, ValueError) as exc:
        print(f"learn2fold solve: error: --mpc: {exc}", file=sys.stderr)
        return 2

    try:
        task = user_task(args.file)
    except TaskSelectionError as exc:
        print(f"learn2fold solve: error: {exc}", file=sys.stderr)
        return 2

    def show(k, decision, result):  # one line per proposed step
        if not args.json:
            verdict = "ok" if result.valid else result.reason.value
            score, search = decision.trace.get("score"), decision.trace.get("search")
            extra = "" if score is None else f"  score {score:.3f}"
            if search is not None:
                extra = (
                    f"  plan found ({search['nodes']} nodes searched)"
                    if "plan" in search
                    else "  (plan)"
                )
            print(f"{k + 1:>3}. {decision.action.to_text():<32} {verdict}{extra}")

    agent = make_planner("full", overrides=overrides)
    report = solve(
        task,
        prompt=args.prompt,
        agent=agent,
        seed=args.seed,
        max_steps=args.max_steps,
        on_step=show,
    )
    write_outputs(report, fold=args.out, program=args.program, gif=args.gif)
    s = report.summary()
    said = report.instructions()
    if args.json:
        print(json.dumps({**s, "instructions": said}))
    else:
        print("folding instructions:")
        for k, text in enumerate(said):
            print(f"{k + 1:>3}. {text}")
        print(
            f"{'reached the target' if s['success'] else 'did not reach the target'}: "
            f"{s['steps']} steps, goal distance {s['goal_dist']}, step validity "
            f"{s['step_valid']}, {s['seconds']} s"
        )
    return 0 if report.success else 1
