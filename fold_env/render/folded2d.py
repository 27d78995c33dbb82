"""2-D picture of a flat folded state (matplotlib; no GL).

Faces are drawn in view coordinates from the bottom of the stack to the top, as the
viewer sees them: front sides cream, back sides a darker colour, each slightly
translucent so that layers show through; folded edges are drawn on top. The stacking
is a topological order of the pairwise layer order (cycles, which flat states may have,
are broken at the first remaining face).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from .png import save_axes_png

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..sim.state import FoldState

__all__ = ["plot_folded", "save_folded_png", "stacking_order"]

FRONT = "#f3e9d2"
BACK = "#8fb3d9"


def stacking_order(state: FoldState) -> list[int]:
    """Faces from the one farthest from the viewer to the nearest."""
    n = state.cp.n_faces
    below: list[set[int]] = [set() for _ in range(n)]  # below[f]: faces under f (viewer)
    viewer = -1 if state.flipped else 1
    for (i, j), a in zip(state.pairs.tolist(), state.above.tolist(), strict=True):
        if a * viewer > 0:
            below[i].add(j)
        else:
            below[j].add(i)
    order: list[int] = []
    placed = np.zeros(n, dtype=bool)
    while len(order) < n:
        ready = [f for f in range(n) if not placed[f] and all(placed[g] for g in below[f])]
        if not ready:  # a cycle: break it deterministically
            ready = [int(np.flatnonzero(~placed)[0])]
        for f in ready:
            placed[f] = True
            order.append(f)
    return order


def plot_folded(
    state: FoldState, ax: Axes | None = None, *, title: str | None = None, alpha: float = 0.85
) -> Axes:
    """Draw the folded state on ``ax`` (a new figure if None) and return the axes."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as MplPolygon

    if ax is None:
        _, ax = plt.subplots(figsize=(4, 4), dpi=100)
    cp = state.cp
    pts = state.vertices_view
    orient = state.faces_orientation * (-1 if state.flipped else 1)
    for f in stacking_order(state):
        cyc = list(cp.faces_vertices[f])
        ax.add_patch(
            MplPolygon(
                pts[cyc],
                closed=True,
                facecolor=FRONT if orient[f] > 0 else BACK,
                edgecolor="#555555",
                linewidth=0.6,
                alpha=alpha,
            )
        )
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(float((hi - lo).max()), 1e-12)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def save_folded_png(state: FoldState, path: str | os.PathLike[str], **kwargs: Any) -> None:
    """Render the folded state to a PNG file (written atomically)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    save_axes_png(plot_folded(state, **kwargs), path)
