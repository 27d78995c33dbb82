"""The 8 symmetries of the square acting on line-mode programs.

A program is written in paper points, so a symmetry g of the square maps it by mapping
every point (``through``, ``moving``, ``flap``, ``hold``, the ends of collapse creases) about
the square's centre. Valley and mountain stay as they are: g acts in the plane of the
paper, so the mirrored program folds the mirror-image model on the mirrored crease pattern
with the same M/V labels (as :func:`fold_env.cp.canonical.apply_symmetry` does for CPs). A
reflection reverses the sense of an in-plane rotation, so ``rotate`` angles change sign.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..cp.canonical import SYMMETRIES
from ..sim.program import LineStep

__all__ = ["SYMMETRY_NAMES", "transform_program"]

#: Symmetry names in a fixed order (identity first).
SYMMETRY_NAMES: tuple[str, ...] = tuple(SYMMETRIES)

_CENTRE = np.array([0.5, 0.5])


def _point(g: np.ndarray, p: Sequence[float] | None) -> tuple[float, float] | None:
    if p is None:
        return None
    q = g @ (np.asarray(p, dtype=float) - _CENTRE) + _CENTRE
    # Exact images stay exact: 1 - x computed in floats can differ from the literal by an ulp,
    # which is far below every tolerance, but rounding to 15 digits keeps ids reproducible.
    return (float(np.round(q[0], 15)), float(np.round(q[1], 15)))


def transform_program(steps: Sequence[LineStep], symmetry: str) -> tuple[LineStep, ...]:
    """The program mapped by ``symmetry`` (one of :data:`SYMMETRY_NAMES`)."""
    if symmetry not in SYMMETRIES:
        raise ValueError(f"unknown symmetry {symmetry!r}; expected one of {SYMMETRY_NAMES}")
    g = SYMMETRIES[symmetry].astype(float)
    if symmetry == "identity":
        return tuple(steps)
    mirror = np.linalg.det(g) < 0
    out = []
    for s in steps:
        through = None if s.through is None else (_point(g, s.through[0]), _point(g, s.through[1]))
        creases = tuple((_point(g, p), _point(g, q), label) for p, q, label in s.creases)
        angle = s.angle
        if angle is not None and mirror:
            angle = (-angle) % 360.0
        out.append(
            replace(
                s,
                through=through,
                moving=_point(g, s.moving),
                flap=_point(g, s.flap),
                hold=_point(g, s.hold),
                creases=creases,
                angle=angle,
            )
        )
    return tuple(out)
