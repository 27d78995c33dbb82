"""State cards: the crease pattern beside the 3-D view, with the step's action and reason.

A card is what a person wants to see of one environment step: on the left the crease
pattern (mountain red, valley blue, boundary black, flat grey; the creases that are
folded in this state underlaid in pale yellow), on the right :func:`~.view3d.render_state`,
and below them the action that led here and the simulator's verdict (green when the step
was valid, red otherwise). Drawn with matplotlib's Agg canvas directly (no pyplot
figure manager), so it is safe in worker processes and leaves no global state.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import numpy as np

from .cp_plot import plot_cp
from .view3d import render_state

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.state import FoldState

__all__ = ["action_text", "state_card", "state_pattern"]

#: Height of the text strip under the pictures, as a fraction of the card.
TEXT_STRIP = 0.16
#: Underlay of the creases folded in the state: pale, so red and blue stay readable on it.
HIGHLIGHT = "#ffd36b"


def action_text(action: Any) -> str:
    """A one-line form of an action: a token action's text form, a line step's JSON,
    a dict's JSON, or ``str(action)``."""
    if action is None:
        return "start"
    to_text = getattr(action, "to_text", None)
    if callable(to_text):
        return str(to_text())
    to_dict = getattr(action, "to_dict", None)
    data = to_dict() if callable(to_dict) else action
    if isinstance(data, dict):
        data = {k: _rounded(v) for k, v in data.items() if v is not None}
        return json.dumps(data, separators=(", ", ": "), default=str)
    return str(action)


def _rounded(x: Any) -> Any:
    """Numbers to 4 significant digits (cards are for reading), containers recursively."""
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, bool) or isinstance(x, (int, str)):
        return x
    if isinstance(x, float):
        return float(f"{x:.4g}")
    if isinstance(x, (list, tuple)):
        return [_rounded(v) for v in x]
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    return x


def state_pattern(state: FoldState) -> Any:
    """The state's crease pattern labelled as the state has it: every crease the state
    has made (α ≠ 0 or ρ > 0) carries its current type and angle (``state.z``,
    ``state.alpha``); an edge never touched keeps the pattern's own label (the target
    crease in a token-mode episode, U in line mode) — the rule of the episode FOLD's
    frame 0."""
    cp = state.cp
    made = (state.alpha != 0) | (state.rho > 0) | cp.edges_is_boundary
    if not made.any():
        return cp
    return cp.replace(
        edges_assignment=np.where(made, state.z, cp.edges_assignment),
        edges_foldAngle=np.where(made, state.alpha, cp.edges_foldAngle),
    )


def _shorten(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: max(limit - 1, 1)] + "…"


def state_card(
    state: FoldState,
    action: Any = None,
    reason: Any = None,
    width: int = 640,
    height: int = 320,
    *,
    background: tuple[int, int, int] = (255, 255, 255),
    backend: str | None = None,
) -> np.ndarray:
    """The card of ``state`` as an (height, width, 3) uint8 image.

    ``action`` is what led to the state (a :class:`~fold_env.sim.actions.FoldAction`, a
    line step, a dict or text; None for the start), ``reason`` the step's verdict (a
    :class:`~fold_env.sim.reasons.Reason` or text; None leaves the line out).
    ``backend`` is passed to :func:`~.view3d.render_state`.
    """
    if width < 64 or height < 48:
        raise ValueError(f"a state card needs at least 64x48 pixels, got {width}x{height}")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    fig.patch.set_facecolor(tuple(c / 255 for c in background))
    top = 1 - 0.07  # room for the panel titles
    bottom = TEXT_STRIP
    panel_w = 0.48
    ax_cp = fig.add_axes((0.01, bottom, panel_w, top - bottom))
    folded = np.flatnonzero(state.alpha != 0)
    plot_cp(
        state_pattern(state),
        ax_cp,
        highlight_edges=folded,
        linewidth=0.9,
        highlight_width=3.2,
        highlight_color=HIGHLIGHT,
    )
    ax_cp.set_title("crease pattern", fontsize=8, pad=2)

    ax_3d = fig.add_axes((0.51, bottom, panel_w, top - bottom))
    ax_3d.set_axis_off()
    px_w = max(round(panel_w * width), 8)
    px_h = max(round((top - bottom) * height), 8)
    view = render_state(state, px_w, px_h, background=background, backend=backend)
    ax_3d.imshow(view, interpolation="nearest")
    ax_3d.set_title(f"folded (t = {state.t})", fontsize=8, pad=2)

    chars = max(int(width / 6.5), 20)
    fig.text(
        0.015,
        TEXT_STRIP * 0.62,
        _shorten(f"action: {action_text(action)}", chars),
        fontsize=8,
        family="monospace",
        va="center",
    )
    if reason is not None:
        value = getattr(reason, "value", reason)
        ok = str(value) == "ok"
        fig.text(
            0.015,
            TEXT_STRIP * 0.22,
            _shorten(f"reason: {value}", chars),
            fontsize=8,
            family="monospace",
            va="center",
            color="#1a7f37" if ok else "#c62828",
        )
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
    return img
