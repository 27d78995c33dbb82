"""MPC decision latency on crane-size states, and the harness's wall time per episode.

    python benchmarks/mpc.py [--instances 3] [--write]

Latency: the full planner (shipped checkpoints, ``configs/mpc.yaml``) folds a few val
cranes (about 70 faces at the end) in its own episodes; every decision's ``act()`` time
(the proposer's sampling, the Level-0 filter, the world model's scoring, any re-sampling)
is the planner's own trace entry. Median and p95 over the decisions, after one warm-up
decision per instance. Target (issue 20):
median ≤ 25 ms on the 2-core CPU machine.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from benchmarks.report import write_section


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--instances", type=int, default=3, help="val cranes to fold")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()

    import torch

    from agents.evaluation.episode import rollout
    from agents.evaluation.harness import benchmark_task
    from agents.mpc import make_planner
    from fold_env.tasks import list_instances

    torch.set_num_threads(1)
    planner = make_planner("full")
    times, faces, rejected, rounds = [], [], 0, 0
    for iid in list_instances(category="crane", split="val")[: args.instances]:
        task = benchmark_task(iid)
        planner.reset(task, "Fold a paper crane.", 0)
        planner.act(task.start)  # warm-up: caches, first torch calls
        n = len(task.expert_actions)
        ro = rollout(planner, task, "Fold a paper crane.", seed=0, max_steps=n + 8)
        for d_trace in ro.traces:  # act()'s own time, recorded by the planner
            times.append(d_trace["ms"])
            faces.append(task.cp.n_faces)
            rounds += len(d_trace.get("attempts", []))
            rejected += sum(len(a["rejected"]) for a in d_trace.get("attempts", []))
    t = np.array(times)
    med, p95 = float(np.median(t)), float(np.percentile(t, 95))
    body = (
        "| decisions | faces (median) | median ms | p95 ms | rounds per decision | "
        "Level-0 rejections per decision | target |\n|---|---|---|---|---|---|---|\n"
        f"| {len(t)} | {int(np.median(faces))} | {med:.1f} | {p95:.1f} | "
        f"{rounds / len(t):.2f} | {rejected / len(t):.2f} | median ≤ 25 ms "
        f"({'met' if med <= 25 else 'not met'}) |"
    )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(body)
    print(f"load (1 min) at the end: {load:.1f}")
    if args.write:
        write_section(
            "MPC decision latency",
            body,
            command="python benchmarks/mpc.py --write",
            notes=(
                f"The full planner folding {args.instances} val cranes, one torch thread; "
                f"load average {load:.1f} at the end of the run (other jobs on the machine "
                "inflate the figures)."
            ),
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
