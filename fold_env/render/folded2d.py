"""2-D picture of a folded state (matplotlib; no GL).

Faces are drawn in view coordinates from the bottom of the stack to the top, as the
viewer sees them: front sides cream, back sides a darker colour, each slightly
translucent so that layers show through; folded edges are drawn on top. The stacking
is a topological order of the pairwise layer order (cycles, which flat states may have,
are broken at the first remaining face).

A 3-D state (an open partial fold) is drawn as the viewer sees it from above: every face
at its 3-D pose projected onto the view plane (a face standing at 90° is a line), the
side facing the viewer coloured, the open fold's faces painted after the flat stack when
they swing towards the viewer and before it when they swing away.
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
    viewer = state.viewer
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


def _view_faces(state: FoldState) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Vertex positions in the view plane, per face the side the viewer sees (+1 front),
    and the painting order (see the module docstring)."""
    order = stacking_order(state)
    if state.is_flat:
        return state.vertices_view, state.faces_orientation * state.viewer, order
    from ..sim.state import view_matrix3d

    of = state.open_fold
    assert of is not None
    rot, _ = state.faces_transform3d()
    normal_z = (rot[:, :, 2] @ view_matrix3d(state.psi, state.flipped).T)[:, 2]
    orient = np.where(normal_z >= 0.0, 1, -1)
    moving = np.asarray(of.moving, dtype=bool)
    # The open fold's faces lie above the flat stack (towards the viewer) or below it.
    up = float((state.vertices_view3d[:, 2]).max(initial=0.0)) > 1e-12 * state.cp.scale
    still = [f for f in order if not moving[f]]
    lifted = [f for f in order if moving[f]]
    return state.vertices_view3d[:, :2], orient, still + lifted if up else lifted + still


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
    pts, orient, order = _view_faces(state)
    for f in order:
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
