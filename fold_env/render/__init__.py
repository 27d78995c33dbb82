"""Pictures of crease patterns and folded states.

* :mod:`.cp_plot` — the 2-D crease pattern (matplotlib);
* :mod:`.folded2d` — a flat state as stacked 2-D polygons (matplotlib);
* :mod:`.view3d` — the 3-D view (pyrender offscreen, matplotlib fallback):
  :func:`render_state`, :func:`release_renderer`;
* :mod:`.card` — :func:`state_card`, the crease pattern beside the 3-D view;
* :mod:`.episode` — :func:`save_episode`, animated GIF/MP4 or multi-frame FOLD.

Importing this package chooses ``PYOPENGL_PLATFORM`` (``egl`` when unset and headless)
before anything imports OpenGL; pyrender itself is imported on first render.
"""

from .card import state_card
from .cp_plot import ASSIGNMENT_COLORS, plot_cp, save_cp_png
from .episode import episode_frames, save_episode
from .view3d import release_renderer, render_state

__all__ = [
    "ASSIGNMENT_COLORS",
    "episode_frames",
    "plot_cp",
    "release_renderer",
    "render_state",
    "save_cp_png",
    "save_episode",
    "state_card",
]
