"""Render an ``Origami-v0`` episode to a GIF (and a multi-frame FOLD file).

Plays a benchmark instance's expert program (its CP-grounded token actions, ending in
``stop``) through the env, collects the states with ``env.unwrapped.state``, and writes
them with :func:`fold_env.render.save_episode`: every fold animated from its start to its
end angle (``--frames-per-step`` frames each), offscreen with pyrender (EGL on a headless
machine; ``PYOPENGL_PLATFORM=osmesa`` for OSMesa; a matplotlib fallback with a warning
when no GL context can be made). The same call writes ``.mp4`` (needs imageio-ffmpeg) or
``.fold``. ``env.render()`` with ``render_mode="rgb_array"`` gives the current state as
one frame, which is what the last lines save as a PNG.

    python examples/render_episode.py [--task dog_face] [--out out/episode.gif]

Needs the render extra: ``pip install 'learn2fold[render]'``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")  # before anything imports OpenGL

import gymnasium as gym

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fold_env  # noqa: F401  (registers Origami-v0)
from fold_env.render import save_episode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="dog_face", help="instance id, category or tier")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="out/episode.gif", help=".gif, .mp4 or .fold")
    ap.add_argument("--frames-per-step", type=int, default=8)
    args = ap.parse_args()

    env = gym.make("Origami-v0", task=args.task, render_mode="rgb_array")
    env.reset(seed=args.seed)
    base = env.unwrapped
    expert = base.task.expert_actions
    if expert is None:
        raise SystemExit(f"{base.task.id} has no expert program")
    states = [base.state]
    for action in expert:
        _obs, _r, term, trunc, info = env.step(base.encode_action(action))
        if not info["valid"]:  # an expert step is always valid; say so loudly if not
            raise SystemExit(f"expert step {action} refused: {info['reason']}")
        states.append(base.state)
        if term or trunc:
            break
    print(f"{base.task.id}: {len(expert)} actions, success {info['success']}")

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    n = save_episode(states, out, frames_per_step=args.frames_per_step, actions=list(expert))
    print(f"wrote {out} ({n} frames)")
    frame = env.render()  # the final state, one RGB frame (H, W, 3) uint8
    png = out.with_suffix(".png")
    import imageio.v3 as iio

    iio.imwrite(png, frame)
    print(f"wrote {png} {frame.shape}")
    env.close()


if __name__ == "__main__":
    main()
