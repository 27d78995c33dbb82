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
import importlib
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

#: The commands' modules (in :mod:`learn2fold.commands`) by command name, in help order.
#: A command's module is imported only when that command runs (or for ``--help``): the
#: modules import what their command needs, and ``learn2fold check FILE`` should not
#: wait for torch or the data engine.
_COMMAND_MODULES = {
    "demo": "demo",
    "info": "info",
    "check": "check",
    "convert": "convert",
    "render-cp": "render_cp",
    "fold": "fold",
    "render": "render",
    "solve": "solve",
    "tasks": "tasks",
    "data": "data",
    "train": "train",
    "eval": "evaluate",
}

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2


def _module(name: str) -> ModuleType:
    return importlib.import_module(f"learn2fold.commands.{_COMMAND_MODULES[name]}")


def __getattr__(name: str) -> Any:
    # ``COMMANDS``: every command's module, imported on first use of the name.
    if name == "COMMANDS":
        commands = tuple(_module(n) for n in _COMMAND_MODULES)
        globals()["COMMANDS"] = commands
        return commands
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of the one named ``only``."""
    from fold_env import __version__

    parser = argparse.ArgumentParser(
        prog="learn2fold",
        description="Origami crease patterns, folding simulation and planning.",
    )
    parser.add_argument("--version", action="version", version=f"learn2fold {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in [only] if only is not None else list(_COMMAND_MODULES):
        _module(name).add_parser(sub)
    return parser


def _command_of(argv: Sequence[str]) -> str | None:
    """The command ``argv`` runs, if it names one first (else the full parser decides)."""
    if argv and argv[0] in _COMMAND_MODULES:
        return argv[0]
    return None


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command_of(argv))
    args = parser.parse_args(argv)
    from fold_env.cp.errors import CreasePatternError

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
    except BrokenPipeError:
        # The reader stopped early (`learn2fold tasks show crane | head`): not an error of
        # ours. Point stdout at devnull so the interpreter's final flush does not fail too.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
