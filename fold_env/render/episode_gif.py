"""Animated GIF of an episode's states (matplotlib frames, imageio; the ``render`` extra)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.state import FoldState

__all__ = ["save_episode_gif"]


def save_episode_gif(
    path: str | os.PathLike[str],
    states: Sequence[FoldState],
    *,
    titles: Sequence[str] | None = None,
    frame_ms: int = 800,
    size_px: int = 400,
) -> None:
    """An animated GIF of the states (one :func:`~fold_env.render.folded2d.plot_folded`
    frame each, common axes), written atomically. Needs ``imageio`` (the ``render``
    extra); raises ImportError saying so when it is missing."""
    try:
        import imageio.v3 as iio
    except ImportError:
        raise ImportError(
            "writing a GIF needs imageio: pip install 'learn2fold[render]' (or pip install imageio)"
        ) from None
    import io

    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..cp.io.atomic import atomic_write_bytes
    from .folded2d import plot_folded

    if not states:
        raise ValueError("no states to draw")
    pts = np.concatenate([s.vertices_view for s in states])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(float((hi - lo).max()), 1e-12)
    dpi = 100
    fig, ax = plt.subplots(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
    frames = []
    try:
        for k, state in enumerate(states):
            ax.clear()
            plot_folded(state, ax, title=None if titles is None else titles[k])
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
            fig.canvas.draw()
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    finally:
        plt.close(fig)
    buf = io.BytesIO()
    iio.imwrite(buf, np.stack(frames), extension=".gif", duration=frame_ms, loop=0)
    atomic_write_bytes(path, buf.getvalue())
