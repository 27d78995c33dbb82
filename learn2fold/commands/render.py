"""``learn2fold render FILE [--program P.json [--line-mode]] --out OUT``: pictures of folds.

What is drawn:

* with ``--program``: the episode of running the program on FILE (as ``learn2fold
  fold`` runs it: token actions on the crease pattern, or line-mode steps with
  ``--line-mode``, where FILE may be the word ``square``). The run stops at the first
  invalid step; the valid prefix is drawn;
* without: FILE is an episode ``.fold`` (``file_frames`` of folded states, as ``fold
  --out`` writes) and its states are drawn; or FILE is a crease pattern, folded flat
  along its M/V creases (with its first valid layer order) and drawn as one state.

The output's extension picks the form: ``.png`` the last state's 3-D view (``--card``:
its state card — the crease pattern beside the view, with the last action and reason);
``.gif`` / ``.mp4`` an animation with every fold moving (MP4 needs imageio-ffmpeg);
``.fold`` the multi-frame FOLD episode.

Exit status: 0 written, 1 the program had an invalid step or the crease pattern does not
fold flat (what could be drawn is written), 2 bad input (unreadable file or program,
unknown output extension, missing writer).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from fold_env.cp import load
from fold_env.sim.state import FoldState

from ._args import non_negative_int, one_line_errors, positive_float, positive_int
from .fold import _read_program, _start

OUTPUTS = (".png", ".gif", ".mp4", ".fold")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render",
        help="render a folded state or an episode (PNG, GIF, MP4, FOLD)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("file", help="a crease pattern, an episode .fold, or 'square' in line mode")
    p.add_argument("--program", default=None, metavar="P.json", help="a program to run first")
    p.add_argument("--line-mode", action="store_true", help="the program is line-mode steps")
    p.add_argument("--out", required=True, metavar="OUT", help="OUT.png, .gif, .mp4 or .fold")
    p.add_argument("--size", default="320x240", metavar="WxH", help="image size (%(default)s)")
    p.add_argument("--card", action="store_true", help="PNG: a state card instead of the view")
    p.add_argument(
        "--fps", type=positive_float, default=12.0, help="animation frame rate (%(default)s)"
    )
    p.add_argument(
        "--frames-per-step",
        type=positive_int,
        default=12,
        help="frames per animated step (%(default)s)",
    )
    p.add_argument(
        "--backend",
        choices=("auto", "gl", "mpl"),
        default=None,
        help="raster backend (default: $L2F_RENDER_BACKEND or auto)",
    )
    p.add_argument(
        "--frame", type=non_negative_int, default=None, help="FOLD frame of the CP to read"
    )
    p.add_argument("--canonical", action="store_true", help="canonicalize the CP first")
    p.set_defaults(run=run)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--size must look like 320x240, not {text!r}") from None
    if not (8 <= w <= 4096 and 8 <= h <= 4096):
        raise ValueError(f"--size must be between 8x8 and 4096x4096, not {text!r}")
    return w, h


def fold_flat(cp: Any) -> FoldState | None:
    """The crease pattern folded flat along its M/V creases from face 0, with the first
    layer order the solver finds; None if it does not fold flat."""
    from fold_env.sim.flat import flat_geometry
    from fold_env.sim.layers import FOLDED, LayerSolver, build_layer_problem

    assign = cp.edges_assignment
    folded = np.isin(assign, FOLDED)
    geometry = flat_geometry(cp, folded, root_face=0)
    if geometry.closure_error > 1e-6:
        return None
    try:
        problem = build_layer_problem(cp, geometry, assign)
    except ValueError:
        return None
    result = LayerSolver(problem).solve(count_limit=1)
    if not result.satisfiable or result.orders is None:
        return None
    alpha = np.where(assign == "V", 180.0, np.where(assign == "M", -180.0, 0.0))
    return FoldState(
        cp=cp,
        alpha=alpha,
        rho=np.isin(assign, ["M", "V", "F"]).astype(float),
        faces_matrix=geometry.faces_matrix,
        faces_translation=geometry.faces_translation,
        pairs=np.asarray(problem.pairs, dtype=np.int64).reshape(-1, 2),
        above=result.orders.astype(np.int8),
    )


def _is_episode_file(path: str) -> bool:
    if not path.lower().endswith(".fold"):
        return False
    try:
        with open(path, "rb") as fh:
            doc = json.loads(fh.read())
    except (OSError, ValueError):
        return False
    frames = doc.get("file_frames") if isinstance(doc, dict) else None
    return bool(
        isinstance(frames, list)
        and frames
        and isinstance(frames[0], dict)
        and "foldedForm" in (frames[0].get("frame_classes") or [])
    )


def _err(msg: str) -> int:
    print(f"learn2fold render: error: {msg}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    ext = Path(args.out).suffix.lower()
    if ext not in OUTPUTS:
        return _err(f"cannot write {args.out}: the output must end in {', '.join(OUTPUTS)}")
    if not Path(args.out).resolve().parent.is_dir():
        return _err(f"no such directory for {args.out}")
    try:
        size = _size(args.size)
    except ValueError as exc:
        return _err(str(exc))
    if ext in (".gif", ".mp4", ".png"):
        try:
            import imageio  # noqa: F401
        except ImportError:
            return _err("rendering needs imageio: pip install 'learn2fold[render]'")

    states: list[FoldState]
    actions: list[Any]
    last_reason: Any = None
    status = 0
    if args.program is not None:
        from fold_env.sim.program_io import (
            parse_line_program,
            parse_token_program,
            record_line_episode,
            record_token_episode,
        )

        data = _read_program(args.program)
        start = _start(args)
        if args.line_mode:
            steps: list[Any] = parse_line_program(data, source=args.program)
            episode = record_line_episode(steps, start=start)
        else:
            steps = parse_token_program(data, n_edges=start.cp.n_edges, source=args.program)
            episode = record_token_episode(start.cp, steps, start=start)
        states, actions = episode.states, episode.actions
        last_reason = episode.results[-1].reason if episode.results else None
        if not episode.valid:
            bad = episode.failed_step
            res = episode.results[-1]
            print(
                f"learn2fold render: step {bad} is invalid ({res.reason.value}); "
                "drawing the valid prefix",
                file=sys.stderr,
            )
            status = 1
    elif _is_episode_file(args.file):
        from fold_env.sim.episode import load_episode_fold

        _, states, actions = load_episode_fold(args.file)
    else:
        if args.file == "square" and not Path(args.file).exists():
            states, actions = [_start(args)], [None]  # _start: needs --line-mode
        else:
            cp = load(args.file, frame=args.frame)
            if args.canonical:
                from fold_env.cp import canonicalize

                cp = canonicalize(cp)[0]
            state = fold_flat(cp)
            if state is None:
                print(
                    f"learn2fold render: {args.file} does not fold flat; drawing the crease "
                    "pattern unfolded",
                    file=sys.stderr,
                )
                state = FoldState.initial(cp)
                status = 1
            states, actions = [state], [None]

    from fold_env.render import save_episode
    from fold_env.render.episode import AnimationError

    try:
        if ext == ".png":
            import imageio.v3 as iio

            from fold_env.cp.io.atomic import atomic_write_bytes

            if args.card:
                from fold_env.render import state_card

                img = state_card(
                    states[-1], actions[-1], last_reason, size[0], size[1], backend=args.backend
                )
            else:
                from fold_env.render import render_state

                img = render_state(states[-1], size[0], size[1], backend=args.backend)
            atomic_write_bytes(args.out, iio.imwrite("<bytes>", img, extension=".png"))
            n = 1
        else:
            n = save_episode(
                states,
                args.out,
                fps=args.fps,
                frames_per_step=args.frames_per_step,
                size=size,
                actions=actions,
                backend=args.backend,
            )
    except AnimationError as exc:
        return _err(str(exc))
    except ValueError as exc:
        return _err(str(exc))
    what = "state(s)" if ext == ".fold" else "frame(s)"
    print(f"wrote {args.out}: {n} {what} from {len(states)} state(s)")
    return status
