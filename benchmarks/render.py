"""Render time per frame at 320x240: ``env.render()`` (``render_mode="rgb_array"``) and
the two backends of :func:`fold_env.render.view3d.render_state` on expert states.

Rows, for the dog face (simple tier, flat) and the crane (complex tier, its last folds
open in 3-D), median and minimum over ``--repeat`` frames of each state, after one
untimed frame that creates the renderer:

* ``env.render()`` — what a Gymnasium user calls: the state's mesh, the camera that frames
  it and the offscreen render (pyrender over EGL by default; ``PYOPENGL_PLATFORM=osmesa``
  for OSMesa);
* ``gl`` / ``mpl`` — ``render_state(state, backend=...)``: pyrender, and the matplotlib
  fallback used when no GL context can be made.

States: the instance's expert trajectory (every state, unfolded sheet to final model).

    python benchmarks/render.py [--repeat 20] [--write]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import fold_env  # noqa: E402,F401  (registers Origami-v0)
from fold_env.render.view3d import active_backend, render_state  # noqa: E402
from fold_env.tasks import get_instance, list_instances  # noqa: E402

WIDTH, HEIGHT = 320, 240


def _times(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(median, min) ms of ``fn()`` over ``repeat`` calls, after one untimed call."""
    fn()
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out) * 1e3, min(out) * 1e3


def bench(category: str, repeat: int) -> list[str]:
    inst = list_instances(category=category, split="train")[0]
    states = list(get_instance(inst).states)
    env = gym.make("Origami-v0", instance=inst, render_mode="rgb_array")
    env.reset(seed=0)
    base = env.unwrapped
    frame = env.render()
    assert frame.shape == (HEIGHT, WIDTH, 3), frame.shape
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fallback's one-per-process notice
        for name, make_fn in (
            # the state is set before the timing (set_state also builds the observation)
            ("env.render()", lambda s: (base.set_state(s), env.render)[1]),
            ("gl", lambda s: lambda: render_state(s, WIDTH, HEIGHT, backend="gl")),
            ("mpl", lambda s: lambda: render_state(s, WIDTH, HEIGHT, backend="mpl")),
        ):
            meds, mins = zip(*(_times(make_fn(s), repeat) for s in states), strict=True)
            rows.append(
                f"| {category} | {name} | {len(states)} | {statistics.median(meds):.1f} | "
                f"{max(meds):.1f} | {min(mins):.1f} |"
            )
    env.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=20, help="timed frames per state")
    ap.add_argument("--write", action="store_true", help="put the table in docs/benchmarks.md")
    args = ap.parse_args()
    lines = [
        f"Backend of env.render() here: `{active_backend()}`. Per state: the median of "
        f"{args.repeat} frames; the table gives the median and the largest of those over "
        "the trajectory's states, and the fastest single frame.",
        "",
        "| task | renderer | states | ms per frame (median over states) | slowest state "
        "| fastest frame |",
        "|---|---|---|---|---|---|",
    ]
    for category in ("dog_face", "crane"):
        lines += bench(category, args.repeat)
    text = "\n".join(lines)
    print(text)
    if args.write:
        from benchmarks.report import write_section

        write_section(
            "Render time per frame (320x240)",
            text,
            command=("python benchmarks/render.py " + " ".join(sys.argv[1:])).strip(),
            notes=(
                "Target (env issue): report the render time per frame at 320x240. Offscreen "
                "pyrender over EGL with Mesa's software rasterizer (llvmpipe) on the shared "
                "2-core VM; mpl is the matplotlib fallback."
            ),
        )


if __name__ == "__main__":
    main()
