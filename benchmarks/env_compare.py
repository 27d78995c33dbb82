"""Env throughput of the working tree against another revision, in the same hour.

This VM's speed drifts by a factor of two or more between hours, so figures written at
different times do not compare. This script checks ``REV`` out into a temporary git
worktree and times both trees in alternating fresh processes, ``--rounds`` times each,
with ``env_throughput.py``'s own policies (``random_valid``: uniform over the exact
valid set; ``expert_replay``), and prints the medians. Each process warms up (kernels
compiled or loaded) before it is timed.

    python benchmarks/env_compare.py REV [--rounds 3] [--write]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (label, task, policy, steps)
CASES = [
    ("crane, random valid", "crane", "random_valid", 1000),
    ("crane, expert replay", "crane", "expert_replay", 400),
    ("dog face, random valid", "dog_face", "random_valid", 1000),
]

#: Run in a fresh process with the tree under test first on the path.
_TIMER = """
import sys, time
sys.path[:0] = [{tree!r}, {tree!r} + "/benchmarks"]
import env_throughput as et
et.BUDGET_S = 1e9
run = getattr(et, {policy!r})(et.pick_instance({task!r}))
run(30)
t = time.perf_counter()
n = run({steps})
print(n / (time.perf_counter() - t))
"""


def rate(tree: Path, task: str, policy: str, steps: int) -> float:
    code = _TIMER.format(tree=str(tree), task=task, policy=policy, steps=steps)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tree, capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rev", help="the revision to compare with (a commit, tag or branch)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="put the table in docs/benchmarks.md")
    args = ap.parse_args()
    rev = subprocess.run(
        ["git", "rev-parse", "--short", args.rev], cwd=ROOT, capture_output=True, text=True,
        check=True,
    ).stdout.strip()  # fmt: skip
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
        check=True,
    ).stdout.strip()  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "tree"
        subprocess.run(
            ["git", "worktree", "add", "--detach", "-q", str(old), rev], cwd=ROOT, check=True
        )
        try:
            got: dict[tuple[str, str], list[float]] = {}
            for _ in range(args.rounds):
                for label, task, policy, steps in CASES:
                    for name, tree in (("old", old), ("new", ROOT)):
                        got.setdefault((label, name), []).append(rate(tree, task, policy, steps))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT)
    lines = [
        f"| setting | `{rev}` steps/s | working tree (`{head}`) steps/s | ratio |",
        "|---|---|---|---|",
    ]
    for label, *_ in CASES:
        a = statistics.median(got[(label, "old")])
        b = statistics.median(got[(label, "new")])
        lines.append(f"| {label} | {a:,.0f} | {b:,.0f} | {b / a:.2f} |")
    text = "\n".join(lines)
    print(text)
    if args.write:
        sys.path.insert(0, str(ROOT))
        from benchmarks.report import write_section

        write_section(
            "Env throughput against an earlier revision",
            text,
            command="python benchmarks/env_compare.py " + " ".join(sys.argv[1:]),
            notes=(
                f"Alternating fresh processes, {args.rounds} rounds, medians; "
                "env_throughput.py's policies (random valid: 1,000 steps, expert replay: "
                "400). Same hour for both trees, so the ratio holds whatever the VM's speed."
            ),
        )


if __name__ == "__main__":
    main()
