"""``learn2fold fold FILE --program P.json [--line-mode] --out OUT.fold [--gif OUT.gif]``.

Run a folding program through the Level-0 simulator and export the episode.

* **Token mode** (default): FILE is a crease pattern (.fold, .cp, .opx, .svg; add
  ``--canonical`` to canonicalize it first, so that edge ids are Φ's). P.json is a JSON
  list of token actions: objects ``{"op": "valley", "edge": 17, "side": "left",
  "scope": "all", "angle": 180}``, text strings ``"valley e17 left all 180"`` or
  5-integer vectors. Each is replayed with ``Level0Sim.step``.
* **Line mode** (``--line-mode``; FILE may be the word ``square`` for the blank unit
  square): P.json is a list of line-mode steps, Line-Folder style ``{"op": "valley",
  "line": [[ux, uy], d], "scope": "all" | "flap", "flap_point": [x, y]}`` (view
  coordinates; or ``"flap_paper_point"``), or paper points ``{"op": "valley", "through":
  [[x, y], [x, y]], "moving": [x, y], "scope": "flap", "flap": [x, y]}``; also
  ``{"op": "turn_over"}`` and ``{"op": "rotate", "angle": 90}``. The episode is written
  on the final crease pattern in canonical form.

One line per step gives its validity and reason (``--json``: a JSON report with per-step
``valid``, ``reason``, ``attribution``, ``time_ms``). The run stops at the first invalid
step; OUT receives the multi-frame FOLD of the valid prefix (frame 0 the final crease
pattern, ``file_frames[i]`` the state after step i, written atomically); ``--gif`` an
animation of it (needs imageio, the ``render`` extra). A ``stop`` action ends the episode.

Exit status: 0 every step valid, 1 a step was invalid (the valid prefix is written),
2 bad input (unreadable CP or program, a malformed step: nothing is run or written).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from fold_env.cp import canonicalize, load
from fold_env.cp.errors import FormatError
from fold_env.render.episode_gif import save_episode_gif
from fold_env.sim.actions import FoldAction
from fold_env.sim.episode import save_episode_fold
from fold_env.sim.program import LineStep, unit_square
from fold_env.sim.program_io import (
    Episode,
    LineFoldStep,
    ProgramError,
    parse_line_program,
    parse_token_program,
    record_line_episode,
    record_token_episode,
)
from fold_env.sim.state import FoldState

from ._args import non_negative_int, one_line_errors, positive_int

#: Largest program file read (bytes).
MAX_PROGRAM_BYTES = 16 * 1024 * 1024


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fold",
        help="run a folding program, export the episode as multi-frame FOLD (and a GIF)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("file", help="a .fold, .cp, .opx or .svg crease pattern ('square' in line mode)")
    p.add_argument("--program", required=True, metavar="P.json", help="the program (JSON list)")
    p.add_argument(
        "--line-mode",
        action="store_true",
        help="the program is line-mode steps (folds along arbitrary lines, new creases)",
    )
    p.add_argument("--out", required=True, metavar="OUT.fold", help="the episode's FOLD file")
    p.add_argument("--gif", default=None, metavar="OUT.gif", help="also write an animation")
    p.add_argument(
        "--canonical", action="store_true", help="canonicalize the input CP before running"
    )
    p.add_argument(
        "--frame", type=non_negative_int, default=None, help="FOLD frame to read (default: the CP)"
    )
    p.add_argument("--title", default=None, help="file_title of the episode")
    p.add_argument(
        "--frame-ms",
        type=positive_int,
        default=800,
        help="GIF frame duration in ms (default: %(default)s)",
    )
    p.add_argument("--json", action="store_true", help="print a JSON report instead of text")
    p.set_defaults(run=run)


def _read_program(path: str) -> Any:
    p = Path(path)
    if p.stat().st_size > MAX_PROGRAM_BYTES:
        raise ProgramError(f"the program is larger than {MAX_PROGRAM_BYTES} bytes", source=path)
    try:
        return json.loads(p.read_bytes())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ProgramError(f"the program is not valid JSON ({exc})", source=path) from None
    except RecursionError:
        raise ProgramError("the program is nested too deeply", source=path) from None


def _start(args: argparse.Namespace) -> FoldState:
    if args.file == "square" and not Path(args.file).exists():
        if not args.line_mode:
            raise FormatError(
                "the blank square starts line-mode programs only: add --line-mode (a token "
                "program needs a crease-pattern file)",
                source=args.file,
            )
        cp = unit_square()
    else:
        cp = load(args.file, frame=args.frame)
    if args.canonical:
        cp = canonicalize(cp)[0]
    return FoldState.initial(cp)


def describe(step: Any) -> str:
    """A short one-line form of a program step."""
    if isinstance(step, FoldAction):
        return step.to_text()
    if isinstance(step, LineStep):
        if step.op == "rotate":
            return f"rotate {step.angle:g}"
        if step.through is None:
            return step.op
        (a, b), m = step.through, step.moving
        text = f"{step.op} through {_pt(a)} {_pt(b)} moving {_pt(m)}"
        if step.scope == "flap":
            text += f" flap {_pt(step.flap or m)}"
        return text
    if isinstance(step, LineFoldStep):
        if step.line is None:
            return step.op if step.angle is None else f"{step.op} {step.angle:g}"
        (ux, uy), d = step.line
        text = f"{step.op} line [[{ux:.4g}, {uy:.4g}], {d:.4g}]"
        if step.scope == "flap":
            where = step.flap_point or step.flap_paper_point
            kind = "flap_point" if step.flap_point is not None else "flap_paper_point"
            text += f" flap {kind} {_pt(where)}"
        return text
    return str(step)


def _short(step: Any) -> str:
    """A GIF frame title: the op, the scope, the note."""
    text = describe(step) if isinstance(step, FoldAction) else step.op
    if not isinstance(step, FoldAction) and getattr(step, "scope", "all") == "flap":
        text += " (flap)"
    note = getattr(step, "note", "")
    return f"{text}: {note}"[:48] if note else text[:48]


def _pt(p: Any) -> str:
    return "(" + ", ".join(f"{float(x):.4g}" for x in p) + ")"


def run(args: argparse.Namespace) -> int:
    if args.gif is not None:
        try:
            import imageio  # noqa: F401
        except ImportError:
            print(
                "learn2fold fold: error: --gif needs imageio: install the render extra "
                "(pip install 'learn2fold[render]', or pip install imageio)",
                file=sys.stderr,
            )
            return 2
    for target in (args.out, args.gif):
        if target is not None and not Path(target).resolve().parent.is_dir():
            print(
                f"learn2fold fold: error: no such directory for {target}",
                file=sys.stderr,
            )
            return 2
    data = _read_program(args.program)
    start = _start(args)
    if args.line_mode:
        steps: list[Any] = parse_line_program(data, source=args.program)
        episode = record_line_episode(steps, start=start)
        final_cp = canonicalize(episode.final.cp)[0]
    else:
        steps = parse_token_program(data, n_edges=start.cp.n_edges, source=args.program)
        episode = record_token_episode(start.cp, steps, start=start)
        final_cp = start.cp
    title = args.title or f"{Path(args.file).stem} + {Path(args.program).stem}"
    save_episode_fold(args.out, episode.states, episode.actions, title=title, final_cp=final_cp)
    if args.gif is not None:
        done = steps[: len(episode.states) - 1]
        titles = ["start"] + [
            f"step {k}/{len(done)}: {_short(s)}" for k, s in enumerate(done, start=1)
        ]
        save_episode_gif(args.gif, episode.states, titles=titles, frame_ms=args.frame_ms)
    report = _report(args, steps, episode, final_cp)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(_text(report))
    return 0 if episode.valid else 1


def _report(
    args: argparse.Namespace, steps: list[Any], episode: Episode, final_cp: Any
) -> dict[str, Any]:
    rows = []
    for k, (step, result) in enumerate(
        zip(steps[: len(episode.results)], episode.results, strict=True), start=1
    ):
        rows.append(
            {
                "step": k,
                "action": step.to_dict(),
                "text": describe(step),
                "valid": bool(result.valid),
                "reason": result.reason.value,
                "attribution": result.info.get("attribution", {}),
                "time_ms": float(result.info.get("time_ms", 0.0)),
            }
        )
    return {
        "file": str(args.file),
        "program": str(args.program),
        "mode": "line" if args.line_mode else "token",
        "valid": episode.valid,
        "failed_step": episode.failed_step,
        "steps_run": len(episode.results),
        "steps_total": len(steps),
        "ignored_after_stop": len(steps) - len(episode.results) if episode.stopped else 0,
        "steps": rows,
        "states_written": len(episode.states),
        "final_cp": {
            "vertices": final_cp.n_vertices,
            "edges": final_cp.n_edges,
            "faces": final_cp.n_faces,
        },
        "out": str(args.out),
        "gif": None if args.gif is None else str(args.gif),
    }


def _text(r: dict[str, Any]) -> str:
    lines = []
    for row in r["steps"]:
        head = f"step {row['step']}: {row['text']}: "
        if row["valid"]:
            lines.append(head + f"ok ({row['time_ms']:.1f} ms)")
            continue
        att = row["attribution"]
        where = ", ".join(f"{k} {att[k]}" for k in ("vertices", "edges", "faces") if att.get(k))
        msg = "; ".join(x for x in (where, att.get("message", "")) if x)
        lines.append(head + f"INVALID {row['reason']}" + (f" ({msg})" if msg else ""))
    if r["ignored_after_stop"]:
        lines.append(f"stopped: {r['ignored_after_stop']} step(s) after 'stop' not run")
    cp = r["final_cp"]
    lines.append(
        f"wrote {r['out']}: {r['states_written']} state(s) on a CP with "
        f"{cp['vertices']} vertices, {cp['edges']} edges, {cp['faces']} faces"
        + (f"; {r['gif']}" if r["gif"] else "")
    )
    if not r["valid"]:
        lines.append(f"step {r['failed_step']} is invalid: the valid prefix was written")
    return "\n".join(lines)
