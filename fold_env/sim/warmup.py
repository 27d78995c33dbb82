"""Compile the simulator's kernels once, at set-up, so that no user call waits on a compiler.

``python -m fold_env.sim.warmup`` (``scripts/setup.sh`` runs it after installing):

1. builds the ahead-of-time module of the check's kernels (:mod:`fold_env.sim.aot`), so
   ``learn2fold check`` runs without importing numba (needs a C compiler; without one,
   the check JIT-compiles as before and this step says so);
2. fills numba's on-disk cache for the other kernels by running what uses them: the
   check through numba's JIT (compound ops build layer problems too), the grounding of a
   few benchmark instances whose programs use every kind of op (simple, reverse and
   compound folds, line-mode folds), an env episode with its masks and random valid
   actions, and a partial-angle fold (the 3-D check). Built instances also land in the
   env's task cache;
3. prints what it compiled, what it did not reach, and what it cost.

Later processes load the kernels from the cache (milliseconds each) instead of compiling
them (seconds each). ``docs/design/setup-warmup.md`` has the figures.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

#: Instances whose programs use every kind of op: simple folds (dog face), reverse folds
#: (swan), compound ops (crane: petal and rabbit-ear folds; waterbomb; square twist).
WARMUP_INSTANCES = (
    "dog_face/ear=0.2,tilt=0,chin=0.25/identity",
    "swan/neck=0.5625,head=0.0625,head_fold=inside/identity",
    "waterbomb/corner=0.5,sides=centre,back=no/identity",
    "square_twist/r=0.25,centre=middle,side=back,grid=twist/identity",
    "crane/neck=0.46194,tail=0.46194,head=0.114701/identity",
)
_HERE = Path(__file__).resolve().parent
_KERNEL_NAMES = re.compile(r"@kernel\s*\ndef (\w+)|compiled\((_\w+)\)")


def all_kernels() -> set[str]:
    """Names of every kernel in the package (``@kernel`` functions, ``compiled(fn)``
    calls), read from the sources."""
    names: set[str] = set()
    for f in _HERE.parent.rglob("*.py"):
        for a, b in _KERNEL_NAMES.findall(f.read_text()):
            names.add(a or b)
    return names


def compiled_kernels() -> set[str]:
    """Names of the kernels this process has compiled (or loaded from numba's cache)."""
    from .kernels import _COMPILED

    return {fn.__name__ for fn, disp in _COMPILED.items() if getattr(disp, "signatures", None)}


def _step(message: str, quiet: bool) -> float:
    if not quiet:
        print(message, flush=True)
    return time.perf_counter()


def _stamp_path() -> Path:
    return _HERE / "__pycache__" / "warmup.stamp"


def code_stamp() -> str:
    """Hash of the package's sources and of the numba and numpy versions: a warm-up is
    valid for exactly this code."""
    import hashlib

    from .aot import _versions

    h = hashlib.sha256(repr(sorted(_versions().items())).encode())
    for f in sorted(_HERE.parent.rglob("*.py")):
        h.update(str(f.relative_to(_HERE.parent)).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def is_warm() -> bool:
    """True when this code was warmed up already (and the ahead-of-time module is fine)."""
    try:
        return _stamp_path().read_text().strip() == code_stamp()
    except OSError:
        return False


def warm_up(*, aot: bool = True, quiet: bool = False) -> dict[str, object]:
    """Run the warm-up (see the module docstring); returns what it did."""
    import numpy as np

    t0 = time.perf_counter()
    out: dict[str, object] = {}
    from .aot import available

    if aot and available():
        out["aot"] = "up to date"
    elif aot:
        t = _step("compiling the check's kernels ahead of time ...", quiet)
        try:
            from .aot import build

            build(quiet=True)
            out["aot"] = f"built in {time.perf_counter() - t:.0f} s"
        except Exception as exc:  # no C compiler, read-only install: the JIT still works
            out["aot"] = f"not built ({type(exc).__name__}: {exc}); the check JIT-compiles"
        if not quiet:
            print(f"  {out['aot']}", flush=True)

    t = _step("filling numba's cache: the check ...", quiet)
    from .aot import _warm_up as check_workloads

    check_workloads()
    out["check_s"] = round(time.perf_counter() - t, 1)

    t = _step("... benchmark instances (every kind of op) ...", quiet)
    from ..envs.origami.generator import TaskGenerator
    from ..envs.origami.specs import SpaceSpec

    gen = TaskGenerator(SpaceSpec(n_max=1 << 20, e_max=1 << 20))
    tasks = []
    for iid in WARMUP_INSTANCES:
        try:
            tasks.append(gen.get(iid))
        except Exception as exc:  # a category changed under us: warm up with the rest
            if not quiet:
                print(f"  skipped {iid}: {exc}", flush=True)
    out["instances_s"] = round(time.perf_counter() - t, 1)

    t = _step("... an env episode, masks, random valid actions, a partial fold ...", quiet)
    from ..envs.origami.env import OrigamiEnv
    from .actions import FoldAction

    rng = np.random.default_rng(0)
    for task in tasks[:1] + tasks[-1:]:
        env = OrigamiEnv(instance=task.id, mask_in_obs=True)
        env.reset(seed=0)
        for _ in range(6):
            env.step(env.sample_valid_action(rng))
        env.reset(seed=1)
        crease = int(np.flatnonzero(task.creases)[0])
        env.step_json(FoldAction.make("valley", crease, "left", "all", 90.0).to_json())
        env.action_masks()
        # flap folds on a folded state (the flap search with layers in the way)
        env.reset(seed=2)
        for a in (task.expert_actions or ())[: len(task.expert_actions or ()) // 2]:
            env.step_json(a.to_json())
        for e in np.flatnonzero(task.creases)[:40].tolist():
            for side in ("left", "right"):
                env.probe(FoldAction.make("valley", e, side, "flap", 180.0))
        env.close()
    out["env_s"] = round(time.perf_counter() - t, 1)

    # ``learn2fold fold --line-mode``'s path: a line-mode program from the blank square
    from ..tasks import get_instance
    from .program import run_line_program

    run_line_program(get_instance(WARMUP_INSTANCES[0]).line_program)
    every, done = all_kernels(), compiled_kernels()
    out["kernels"] = len(done & every)
    out["not_reached"] = sorted(every - done)
    out["total_s"] = round(time.perf_counter() - t0, 1)
    try:
        _stamp_path().parent.mkdir(parents=True, exist_ok=True)
        _stamp_path().write_text(code_stamp() + "\n")
    except OSError:
        pass
    if not quiet:
        missing = ", ".join(out["not_reached"]) or "none"  # type: ignore[arg-type]
        print(
            f"compiled {out['kernels']} of {len(every)} kernels in {out['total_s']} s "
            f"(not reached: {missing})",
            flush=True,
        )
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m fold_env.sim.warmup", description=__doc__)
    p.add_argument("--no-aot", action="store_true", help="skip the ahead-of-time module")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--force", action="store_true", help="even if this code was warmed up")
    args = p.parse_args(argv)
    if not args.force and is_warm():
        if not args.quiet:
            print("kernels already compiled for this code (--force to redo)")
        return 0
    warm_up(aot=not args.no_aot, quiet=args.quiet)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
