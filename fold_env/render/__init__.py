"""Pictures of crease patterns and folded states (matplotlib 2-D views for now)."""

from .cp_plot import ASSIGNMENT_COLORS, plot_cp, save_cp_png

__all__ = ["ASSIGNMENT_COLORS", "plot_cp", "save_cp_png"]
