"""``learn2fold convert IN OUT``: any supported crease-pattern format to FOLD or SVG.

The output format follows OUT's suffix (``.fold`` or ``.svg``). Line formats (ORIPA,
SVG) are planarized on the way in. With ``--canonical`` the pattern is written in the
canonical index order Φ.
"""

from __future__ import annotations

import argparse

from fold_env.cp import canonicalize, load, save

from ._args import non_negative_int, one_line_errors


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "convert",
        help="convert a crease pattern to FOLD or SVG",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("input", help="a .fold, .cp, .opx or .svg file")
    p.add_argument("output", help="the .fold or .svg file to write")
    p.add_argument("--canonical", action="store_true", help="reindex in canonical order")
    p.add_argument("--frame", type=non_negative_int, default=None, help="FOLD frame to read")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    cp = load(args.input, frame=args.frame)
    if args.canonical:
        cp, _ = canonicalize(cp)
    save(cp, args.output)
    print(f"wrote {args.output}: {cp!r}")
    return 0
