"""Atomic file writes: write a temporary file beside the target, then rename.

A crash or a full disk never leaves a half-written file under the target's name.
"""

from __future__ import annotations

import os
import tempfile

__all__ = ["atomic_write_bytes", "atomic_write_text", "replace_marked_section"]


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=directory)
    try:
        # mkstemp makes the file private (0600); give it the usual mode for new files.
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def replace_marked_section(
    path: str | os.PathLike[str], name: str, section: str, *, header: str = ""
) -> None:
    """Put ``section`` in place of the text between ``<!-- begin NAME -->`` and
    ``<!-- end NAME -->`` (markers included) in the file at ``path``, or append it; a
    missing file starts as ``header``. Written atomically. Generated Markdown pages (the
    benchmark, dataset and results pages) keep each generated table between markers, so
    one command rewrites its own section and leaves the others alone. ``section`` must
    carry its own markers."""
    import re

    p = os.fspath(path)
    text = open(p, encoding="utf-8").read() if os.path.exists(p) else header
    pat = re.compile(rf"<!-- begin {re.escape(name)} -->.*?<!-- end {re.escape(name)} -->\n", re.S)
    if pat.search(text):
        text = pat.sub(lambda _: section, text)
    else:
        text = text.rstrip() + "\n\n" + section
    atomic_write_text(p, text)
