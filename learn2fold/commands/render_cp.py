"""``learn2fold render-cp FILE OUT.png``: a picture of the crease pattern.

Mountain red, valley blue, boundary black, flat grey, unassigned purple. With
``--mark-violations`` the vertices failing a local check are circled.
"""

from __future__ import annotations

import argparse

import numpy as np

from fold_env.cp import load, local_checks
from fold_env.render import save_cp_png

from ._args import non_negative_int, one_line_errors


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "render-cp",
        help="draw a crease pattern to PNG",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("file", help="a .fold, .cp, .opx or .svg file")
    p.add_argument("output", help="the .png file to write")
    p.add_argument(
        "--mark-violations",
        action="store_true",
        help="circle vertices that fail Kawasaki, Maekawa or the degree check",
    )
    p.add_argument("--frame", type=non_negative_int, default=None, help="FOLD frame to read")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    cp = load(args.file, frame=args.frame)
    marks = None
    if args.mark_violations:
        r = local_checks(cp)
        marks = np.unique(np.concatenate([r.kawasaki_failures, r.maekawa_failures, r.odd_degree]))
    title = cp.metadata.get("file_title") or cp.metadata.get("frame_title")
    save_cp_png(cp, args.output, highlight_vertices=marks, title=title)
    print(f"wrote {args.output}")
    return 0
