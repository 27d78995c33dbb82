"""Write a matplotlib figure to PNG atomically (shared by every 2-D picture)."""

from __future__ import annotations

import io
import os
from typing import Any

from ..cp.io.atomic import atomic_write_bytes

__all__ = ["save_axes_png"]


def save_axes_png(ax: Any, path: str | os.PathLike[str]) -> None:
    """Save the figure holding ``ax`` as a PNG (temp file + rename) and close it."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    ax.figure.savefig(buf, format="png", bbox_inches="tight")
    plt.close(ax.figure)
    atomic_write_bytes(path, buf.getvalue())
