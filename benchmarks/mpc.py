"""MPC decision latency on crane-size states, and the harness's time per episode.

    python benchmarks/mpc.py [--instances 3] [--runs DIR ...] [--write]

**Latency.** The full planner (shipped checkpoints, ``configs/mpc.yaml``; and the same
planner with ``horizon=1``, no exact rollout, for comparison) folds a few val cranes
(about 70 faces at the end) in its own episodes; every decision's ``act()`` time (the
proposer's sampling, the Level-0 filter, the rollouts, the world model's scoring, any
re-sampling, the plan search) is the planner's own trace entry. Median, mean, p95 and
maximum over the decisions, after one warm-up episode; beside the shipped planner the same
planner without the plan search, and the paper's one-step planner (no search, horizon 1).
Target (issue 20): median ≤ 25 ms on the 2-core CPU machine.

**Episodes.** For each harness run folder given with ``--runs`` (e.g.
``runs/eval/full-test_ood``), the mean seconds per episode (each episode's own wall
time, in its worker) and what the whole benchmark — 3,840 test prompts × 2 runs with
``--workers 2`` — would take at that rate: a projection from a stratified subset, not a
run of the whole benchmark. Target (issue 20): ≤ 60 minutes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.report import write_section

#: The planner settings measured: name → configs/mpc.yaml overrides.
SETTINGS = {
    "shipped (configs/mpc.yaml)": (),
    "no plan search": ("search_width=0",),
    "one step (no search, horizon 1)": ("search_width=0", "horizon=1"),
}
FULL_EPISODES = 3840 * 2


def latency_rows(instances: int) -> list[str]:
    import torch

    from agents.evaluation.episode import rollout
    from agents.evaluation.harness import benchmark_task
    from agents.mpc import make_planner
    from fold_env.envs.origami.reward import goal_distance
    from fold_env.tasks import list_instances

    torch.set_num_threads(1)
    ids = list_instances(category="crane", split="val")[:instances]
    rows = []
    for name, overrides in SETTINGS.items():
        planner = make_planner("full", overrides=overrides)
        warm = benchmark_task(ids[0])  # caches, numba, first torch calls
        rollout(planner, warm, "Fold a paper crane.", seed=1, max_steps=4)
        times, faces, rounds, rejected, solved = [], [], 0, 0, 0
        for iid in ids:
            task = benchmark_task(iid)
            n = len(task.expert_actions)
            ro = rollout(planner, task, "Fold a paper crane.", seed=0, max_steps=n + 8)
            solved += int(goal_distance(ro.final.alpha, task.target_alpha, task.creases) == 0)
            for trace in ro.traces:  # act()'s own time, recorded by the planner
                times.append(trace["ms"])
                faces.append(task.cp.n_faces)
                rounds += len(trace.get("attempts", []))
                rejected += sum(len(a["rejected"]) for a in trace.get("attempts", []))
        t = np.array(times)
        med, p95 = float(np.median(t)), float(np.percentile(t, 95))
        rows.append(
            f"| {name} | {len(t)} | {int(np.median(faces))} | {med:.1f} | {t.mean():.1f} | "
            f"{p95:.1f} | {t.max():.0f} | {rounds / len(t):.2f} | {rejected / len(t):.2f} | "
            f"{solved} / {len(ids)} | median ≤ 25 ms: {'met' if med <= 25 else 'missed'} "
            f"(the mean: {'met' if t.mean() <= 25 else 'missed'}) |"
        )
    return rows


def episode_rows(folders: list[str]) -> list[str]:
    rows = []
    for folder in folders:
        eps = [json.loads(x) for x in Path(folder, "episodes.jsonl").read_text().splitlines()]
        sec = np.array([e["seconds"] for e in eps])
        proj = sec.mean() * FULL_EPISODES / 2 / 60  # two workers in parallel
        rows.append(
            f"| `{folder}` | {len(eps)} | {sec.mean():.2f} | {np.median(sec):.2f} | "
            f"{sec.max():.1f} | {proj:.0f} | ≤ 60 min ({'met' if proj <= 60 else 'missed'}) |"
        )
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--instances", type=int, default=3, help="val cranes to fold")
    ap.add_argument("--runs", nargs="*", default=[], help="harness run folders to summarize")
    ap.add_argument("--runs-note", default="", help="how the --runs folders were made (written)")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()

    load0 = os.getloadavg()
    body = (
        "| planner | decisions | faces (median) | median ms | mean ms | p95 ms | max ms | "
        "rounds per decision | rejections per decision | cranes folded | target |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(latency_rows(args.instances))
    )
    if args.runs:
        body += (
            "\n\nSeconds per episode in harness runs (each episode's own wall time in its "
            "worker), and the whole benchmark (3,840 prompts × 2 runs, `--workers 2`) "
            "projected at that rate:\n\n"
            + (args.runs_note.strip() + "\n\n" if args.runs_note else "")
            + "| run | episodes | mean s | median s | max s | projected minutes | target |\n"
            "|---|---|---|---|---|---|---|\n" + "\n".join(episode_rows(args.runs))
        )
    load1 = os.getloadavg()
    notes = (
        "With the plan search, the decision that finds a plan pays for the whole episode "
        "and the decisions that follow it cost a lookup, so the median says little: the "
        "mean is the cost per decision that an episode pays. "
        f"The full planner folding {args.instances} val cranes, one torch thread. Load "
        f"average (1/5/15 min) before: {load0[0]:.1f}/{load0[1]:.1f}/{load0[2]:.1f}, after: "
        f"{load1[0]:.1f}/{load1[1]:.1f}/{load1[2]:.1f} (other jobs on the 2 cores inflate "
        "the figures)."
    )
    print(notes + "\n\n" + body)
    if args.write:
        command = "python benchmarks/mpc.py --write" + (
            " --runs " + " ".join(args.runs) if args.runs else ""
        )
        write_section("MPC decision latency", body, command=command, notes=notes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
