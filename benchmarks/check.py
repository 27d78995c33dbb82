"""Benchmark of ``learn2fold check`` / ``fold_env.check``: the first call and the warm one.

* **Cold process** — ``learn2fold check FILE`` as a user runs it, from a warm disk cache
  (the interpreter, numpy and the package read before): wall time and the process's CPU
  time, medians over repeated runs, with the ahead-of-time kernels (the default) and
  with them turned off (``L2F_NO_AOT=1``: numba's JIT, loading its cached kernels).
  ``python -c "import numpy"`` is timed beside it: what this machine gives any Python
  program that uses numpy, so that a loaded machine's figures can be read.
* **Env first step** — ``gym.make("Origami-v0", task="crane")`` + ``reset()`` + one
  ``step()`` in a new process (its task from the env's disk cache).
* **Warm** — ``load`` + ``check(count_layer_orders=True)`` in a warm process on the
  traditional models of the fixtures, and on the imprecise ones, medians over repeats;
  Flat-Folder's own published setup + solve times are quoted beside them (JavaScript, its
  authors' machine: not a side-by-side run; Flat-Folder cannot run here).

    python benchmarks/check.py [--repeat 9] [--write]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fold_env.cp import load  # noqa: E402
from fold_env.sim import aot  # noqa: E402
from fold_env.sim.check import check  # noqa: E402

FF = ROOT / "tests" / "fixtures" / "flat-folder"
CRANE = ROOT / "fold_env" / "data" / "crane.fold"
BIN = Path(sys.executable).parent
#: (name, file, Flat-Folder's state count, its published setup + solve ms)
MODELS = [
    ("Crane (reference)", CRANE, 5, 29.6 + 2.1),
    ("Kabuto", FF / "002_traditional_Kabuto.fold", 9, 7.2 + 0.4),
    ("Sailboat", FF / "001_traditional_Sailboat.fold", 4, 15.1 + 0.7),
    ("House", FF / "052_traditionaloripa_House.fold", 1, 1.6 + 0.1),
    ("Damashi bune", FF / "067_traditionaloripa_damashi_bune.fold", 1, 17.4 + 0.0),
    ("Pinwheel", FF / "102_traditionaloripa_Pinwheel.fold", 1, 1.9 + 0.0),
    ("Yakko", FF / "038_traditionaloripa_Yakko.fold", 1, 50.6 + 0.0),
    ("Pig", FF / "045_traditionaloripa_Pig.fold", 144, 10.8 + 0.5),
    ("4 Birdbase", FF / "082_traditionaloripa_4_Birdbase.fold", 81, 25.0 + 2.5),
    ("Golden Weave (imprecise)", FF / "025_lang_Golden_Weave.fold", 4194304, 1198.8 + 1.7),
    ("Velociraptor (imprecise)", FF / "250_juan_Velociraptor.fold", 2916, 682.3 + 2.0),
    ("Infinity 2", FF / "072_tanakaoripa_Infinity_2.fold", 1, 667.1 + 0.6),
]

ENV_FIRST_STEP = (
    "import gymnasium as gym, fold_env; "
    "env = gym.make('Origami-v0', task='crane'); env.reset(seed=0); "
    "env.step(env.action_space.sample())"
)


def _process(argv: list[str], env: dict[str, str] | None = None) -> tuple[float, float]:
    """(wall s, CPU s) of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _medians(
    argv: list[str], repeat: int, env: dict[str, str] | None = None
) -> tuple[float, float]:
    _process(argv, env)  # fill the disk cache
    runs = [_process(argv, env) for _ in range(repeat)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def cold(repeat: int) -> list[tuple[str, float, float]]:
    check_cmd = [str(BIN / "learn2fold"), "check", str(CRANE)]
    jit = {**os.environ, "L2F_NO_AOT": "1"}
    rows = [
        (
            '`python -c "import numpy"` (the floor)',
            *_medians([sys.executable, "-c", "import numpy"], repeat),
        ),
        ("`learn2fold check crane.fold`", *_medians(check_cmd, repeat)),
        (
            "`learn2fold check kabuto.fold`",
            *_medians([*check_cmd[:2], str(FF / "kabuto.fold")], repeat),
        ),
        (
            "`learn2fold check crane.fold`, `L2F_NO_AOT=1` (numba JIT, cached)",
            *_medians(check_cmd, repeat, jit),
        ),
        (
            "env: `gym.make(task='crane')` + `reset()` + `step()`",
            *_medians([sys.executable, "-c", ENV_FIRST_STEP], repeat),
        ),
    ]
    return rows


def warm(repeat: int) -> list[tuple]:
    rows = []
    for name, path, want, ff_ms in MODELS:
        check(load(path), count_layer_orders=True)  # imports and first calls outside the clock
        t_load, t_check, report = [], [], None
        for _ in range(repeat):
            t = time.perf_counter()
            cp = load(path)
            t_load.append(1e3 * (time.perf_counter() - t))
            t = time.perf_counter()
            report = check(cp, count_layer_orders=True)
            t_check.append(1e3 * (time.perf_counter() - t))
        assert report is not None
        rows.append(
            (
                name,
                cp.n_faces,
                report.layer_orders,
                want,
                statistics.median(t_load),
                statistics.median(t_check),
                ff_ms,
                len(report.warnings),
            )
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    args = ap.parse_args(argv)
    load_before = os.getloadavg()
    cold_rows = cold(args.repeat)
    warm_rows = warm(args.repeat)
    load_after = os.getloadavg()
    lines = [
        "| first call (new process) | wall s | CPU s |",
        "|---|---|---|",
        *(f"| {n} | {w:.2f} | {c:.2f} |" for n, w, c in cold_rows),
        "",
        "| model (warm process) | faces | layer orders | Flat-Folder's | load ms | check ms | Flat-Folder setup+solve ms (published) | Kawasaki warnings |",
        "|---|---|---|---|---|---|---|---|",
        *(
            f"| {n} | {f} | {o} | {w} | {tl:.1f} | {tc:.1f} | {ff:.1f} | {k} |"
            for n, f, o, w, tl, tc, ff, k in warm_rows
        ),
    ]
    body = "\n".join(lines)
    notes = (
        f"Targets (issue 22): `learn2fold check` on the crane ≤ 0.5 s wall from a warm disk "
        f"cache; env make + reset + first step ≤ 1 s. Load average (1, 5, 15 min) "
        f"{', '.join(f'{x:.1f}' for x in load_before)} before and "
        f"{', '.join(f'{x:.1f}' for x in load_after)} after, on {os.cpu_count()} cores: "
        "other jobs shared the machine, so read the wall times against the numpy floor in "
        "the same table. Medians of "
        f"{args.repeat} runs. Ahead-of-time kernels: {aot.status().replace(str(ROOT) + '/', '')}. "
        "Flat-Folder's times are "
        "the ones its authors published (examples/instagram_data.csv), not a run here."
    )
    print(notes + "\n\n" + body)
    if args.write:
        from benchmarks.report import write_section

        write_section(
            "Check: first call and warm",
            body,
            command="python benchmarks/check.py --write",
            notes=notes,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
