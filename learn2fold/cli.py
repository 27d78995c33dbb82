"""``learn2fold`` entry point: parses the command line and dispatches to a command.

Each command is a module in :mod:`learn2fold.commands` with ``add_parser(subparsers)``
and ``run(args) -> int``. Exit codes scripts can trust:

* 0 — the command did its job (a report that finds problems is still a success,
  except where a command says otherwise, e.g. ``check``),
* 1 — the command ran and its verdict is negative (documented per command),
* 2 — bad input or usage: the message on stderr names the problem and where it is.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from fold_env import __version__
from fold_env.cp.errors import CreasePatternError

from .commands import (
    check,
    convert,
    data,
    demo,
    evaluate,
    fold,
    info,
    render,
    render_cp,
    solve,
    tasks,
    train,
)

COMMANDS = (
    demo,
    info,
    check,
    convert,
    render_cp,
    fold,
    render,
    solve,
    tasks,
    data,
    train,
    evaluate,
)

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="learn2fold",
        description="Origami crease patterns, folding simulation and planning.",
    )
    parser.add_argument("--version", action="version", version=f"learn2fold {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except CreasePatternError as exc:
        print(f"learn2fold {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"learn2fold {args.command}: error: {exc.strerror}: {exc.filename}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
