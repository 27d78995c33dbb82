"""Which code produced a record: the git revision of the checkout the package runs from."""

from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["checkout_revision"]


def checkout_revision() -> str:
    """The checked-out commit, with ``+dirty`` when tracked files have changes; ``unknown``
    outside a git checkout (an installed wheel). Benchmarks and verification logs record
    it beside their figures."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except OSError:
        return "unknown"
    return (head or "unknown") + ("+dirty" if dirty else "")
