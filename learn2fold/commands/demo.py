"""``learn2fold demo [--task T] [--out DIR]``: the full agent folds a benchmark crane.

The main job, in one command: the Learn2Fold planner (the shipped LM proposer and world
model, Level-0 filtering every candidate) folds an OrigamiCode instance from one of its
test prompts — by default the first crane of ``test_ood``, a crane structure no training
instance has — printing each step (the candidates, the chosen action and its score) and
the episode's metrics, and writes into ``--out`` (default ``out/``): an animated GIF of
the 3-D folding (``demo.gif``), a sheet of state cards (``demo_cards.png``) and the
multi-frame FOLD episode (``demo.fold``: Origami Simulator and Rabbit Ear open it).
Exit 0 when the target is reached, 1 when not.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="the full Learn2Fold agent folds a benchmark crane (GIF, cards, FOLD)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--task", help="an instance id or a category (default: a test_ood crane)")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--no-gif", action="store_true", help="skip the animation")
    p.set_defaults(run=run)


def _pick(task: str | None) -> str:
    from fold_env.tasks import list_instances
    from fold_env.tasks.registry import get_category

    if task is None:
        return list_instances(category="crane", split="test_ood")[0]
    if "/" in task:
        return task
    get_category(task)  # KeyError naming the known ones
    for split in ("test_ood", "test_iid", "val", "train"):
        ids = list_instances(category=task, split=split)
        if ids:
            return ids[0]
    raise KeyError(f"category {task!r} has no instance in the release")


def run(args: argparse.Namespace) -> int:
    import time

    t0 = time.perf_counter()
    try:
        iid = _pick(args.task)
    except KeyError as exc:
        print(f"learn2fold demo: error: {exc.args[0]}", file=sys.stderr)
        return 2
    from agents.evaluation.harness import benchmark_task
    from agents.mpc import make_planner
    from agents.solve import solve, write_outputs
    from fold_env.tasks.release import load_prompts

    task = benchmark_task(iid)
    prompts = [p for k in ("test", "val", "train") for p in load_prompts(k) if p.instance == iid]
    prompt = prompts[0].text if prompts else f"Fold a {task.category}."
    agent = make_planner("full")
    print(f"task {iid} ({task.tier})\nprompt: {prompt}")

    def show(k, decision, result):
        search = decision.trace.get("search")
        if search is not None:  # a step of a plan the beam search found
            what = (
                f"plan found: {len(search['plan']) - 1} folds to the target "
                f"({search['nodes']} nodes searched)"
                if "plan" in search
                else "following the plan"
            )
            print(f"{k + 1:>3}. {decision.action.to_text():<30} {what}")
            return
        attempts = decision.trace.get("attempts", [])
        cands = [c for a in attempts for c in a["candidates"]]
        rejected = sum(len(a["rejected"]) for a in attempts)
        score = decision.trace.get("score")
        print(
            f"{k + 1:>3}. {decision.action.to_text():<30} "
            + ("" if score is None else f"score {score:7.3f}  ")
            + f"{len(cands)} valid candidates, {rejected} rejected"
            + ("" if result.valid else f"  -> {result.reason.value}")
        )
        for c in sorted(cands, key=lambda c: -c["score"])[:3]:
            print(f"       {c['action']:<30} J {c['score']:7.3f}  U_goal {c['goal']:.3f}")

    report = solve(task, prompt=prompt, agent=agent, on_step=show)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    paths = write_outputs(
        report,
        fold=out / "demo.fold",
        gif=None if args.no_gif else out / "demo.gif",
        cards=out / "demo_cards.png",
    )
    s = report.summary()
    print(
        f"{'reached the target' if s['success'] else 'did not reach the target'}: {s['steps']} "
        f"steps ({len(task.expert_actions or ()) - 1} in the reference program), goal distance "
        f"{s['goal_dist']}, step validity {s['step_valid']}; planning {s['seconds']} s, "
        f"{time.perf_counter() - t0:.1f} s in all"
    )
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0 if report.success else 1
