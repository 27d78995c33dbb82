"""Reading and writing crease patterns: one entry point per direction.

``load(path)`` picks the importer by file suffix (``.fold``/``.json``, ``.cp``, ``.opx``,
``.svg``); ``save(cp, path)`` writes FOLD or SVG by suffix, atomically. Every failure is
a :class:`~fold_env.cp.errors.CreasePatternError` naming the file; nothing half-loaded
is ever returned.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import FormatError
from ..limits import DEFAULT_LIMITS, Limits
from ..pattern import CreasePattern
from .fold import cp_from_fold, fold_frames, parse_fold_text, read_fold, write_fold

__all__ = [
    "READ_FORMATS",
    "WRITE_FORMATS",
    "cp_from_fold",
    "fold_frames",
    "load",
    "parse_fold_text",
    "read_fold",
    "save",
    "write_fold",
]

READ_FORMATS = (".fold", ".json", ".cp", ".opx", ".svg")
WRITE_FORMATS = (".fold", ".svg")


def load(
    path: str | os.PathLike[str], *, frame: int | None = None, limits: Limits = DEFAULT_LIMITS
) -> CreasePattern:
    """Load a crease pattern from any supported file."""
    p = os.fspath(path)
    suffix = Path(p).suffix.lower()
    if suffix in (".fold", ".json"):
        return read_fold(p, frame=frame, limits=limits)
    if frame is not None:
        raise FormatError("only FOLD files have frames", source=p)
    if suffix == ".cp":
        from .oripa import read_cp

        return read_cp(p, limits=limits)
    if suffix == ".opx":
        from .oripa import read_opx

        return read_opx(p, limits=limits)
    if suffix == ".svg":
        from .svg import read_svg

        return read_svg(p, limits=limits)
    raise FormatError(
        f"unknown file type {suffix or '(none)'!r}; expected one of {', '.join(READ_FORMATS)}",
        source=p,
    )


def save(cp: CreasePattern, path: str | os.PathLike[str]) -> None:
    """Write a crease pattern as FOLD or SVG (by suffix), atomically."""
    p = os.fspath(path)
    suffix = Path(p).suffix.lower()
    if suffix in (".fold", ".json"):
        write_fold(cp, p, indent=1)
    elif suffix == ".svg":
        from .svg import write_svg

        write_svg(cp, p)
    else:
        raise FormatError(
            f"cannot write {suffix or '(none)'!r}; expected one of {', '.join(WRITE_FORMATS)}",
            source=p,
        )
