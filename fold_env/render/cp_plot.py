"""2-D crease-pattern picture with matplotlib (no GL needed).

Colours follow the usual convention: mountain red, valley blue, boundary black, flat
grey, unassigned purple, cut green, join gold. Partial fold angles are drawn with the
line's alpha proportional to |angle| / 180 (as Origami Simulator's SVG opacity).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from ..cp.pattern import CreasePattern
from .png import save_axes_png

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["ASSIGNMENT_COLORS", "plot_cp", "save_cp_png"]

ASSIGNMENT_COLORS = {
    "M": "#d62728",
    "V": "#1f4fd6",
    "B": "#000000",
    "F": "#9a9a9a",
    "U": "#8e44ad",
    "C": "#2ca02c",
    "J": "#d4a017",
}


def plot_cp(
    cp: CreasePattern,
    ax: Axes | None = None,
    *,
    highlight_vertices: np.ndarray | list[int] | None = None,
    highlight_edges: np.ndarray | list[int] | None = None,
    title: str | None = None,
    linewidth: float = 1.6,
    highlight_width: float = 4.0,
    highlight_color: str = "#ff9f1c",
) -> Axes:
    """Draw the crease pattern on ``ax`` (a new figure if None) and return the axes.

    ``highlight_edges`` are underlaid in ``highlight_color`` (orange), ``highlight_width``
    points wide.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5), dpi=100)
    segs = cp.vertices_coords[cp.edges_vertices]
    alpha = np.clip(np.abs(cp.edges_foldAngle) / 180.0, 0.25, 1.0)
    # Draw flat and boundary lines first so folded creases sit on top.
    order = np.argsort([{"F": 0, "U": 1, "J": 1, "B": 2}.get(a, 3) for a in cp.edges_assignment])
    colors = []
    for e in order:
        a = str(cp.edges_assignment[e])
        rgba = list(matplotlib.colors.to_rgba(ASSIGNMENT_COLORS.get(a, "#8e44ad")))
        if a in ("M", "V"):
            rgba[3] = float(alpha[e])
        colors.append(rgba)
    widths = [linewidth * (1.3 if cp.edges_assignment[e] == "B" else 1.0) for e in order]
    ax.add_collection(LineCollection(segs[order], colors=colors, linewidths=widths))
    if highlight_edges is not None and len(highlight_edges):
        ax.add_collection(
            LineCollection(
                segs[np.asarray(highlight_edges)],
                colors=highlight_color,
                linewidths=highlight_width,
                zorder=0,
            )
        )
    if highlight_vertices is not None and len(highlight_vertices):
        p = cp.vertices_coords[np.asarray(highlight_vertices)]
        ax.scatter(p[:, 0], p[:, 1], s=60, facecolors="none", edgecolors="#ff9f1c", linewidths=2)
    if cp.n_vertices:
        lo, hi = cp.vertices_coords.min(axis=0), cp.vertices_coords.max(axis=0)
        pad = 0.03 * max(float((hi - lo).max()), 1e-12)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if title:
        ax.set_title(title)
    return ax


def save_cp_png(cp: CreasePattern, path: str | os.PathLike[str], **kwargs: Any) -> None:
    """Render the crease pattern to a PNG file (written atomically)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    save_axes_png(plot_cp(cp, **kwargs), path)
