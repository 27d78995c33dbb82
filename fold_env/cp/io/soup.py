"""Line soup -> crease pattern: the shared last step of every line-based importer.

ORIPA ``.cp``/``.opx`` and SVG files describe a crease pattern as independent lines.
They all end here: planarize (see :mod:`fold_env.cp.planarize`), trace faces, and
relabel the outline: an edge with paper on one side only is the paper's border, so it
becomes ``B`` whatever line type drew it (Flat-Folder does the same).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import CreasePatternError, FormatError
from ..limits import DEFAULT_LIMITS, Limits
from ..pattern import CreasePattern
from ..planarize import planarize

__all__ = ["cp_from_segments"]


def cp_from_segments(
    segments: Any,
    assignments: Sequence[str],
    fold_angles: Sequence[float] | None = None,
    *,
    metadata: Mapping[str, Any] | None = None,
    source: str | None = None,
    limits: Limits = DEFAULT_LIMITS,
    eps: float | None = None,
) -> CreasePattern:
    """Planarize ``(N, 2, 2)`` segments with their assignments into a crease pattern."""
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 2, 2)
    if len(seg) == 0:
        raise FormatError("the file contains no lines", source=source)
    try:
        coords, edges, assign, angles, report = planarize(
            seg,
            list(assignments),
            None if fold_angles is None else np.asarray(fold_angles),
            eps=eps,
            limits=limits,
        )
        if len(edges) == 0:
            raise FormatError(
                f"planarization left no edges (merge radius {report.eps:.3g} swallowed every line)"
            )
        prov = {"planarized": report}
        cp = CreasePattern.from_arrays(
            coords, edges, assign, angles, metadata=metadata, provenance=prov, limits=limits
        )
        outline = cp.edges_is_boundary
        if outline.any() and (cp.edges_assignment[outline] != "B").any():
            assign = cp.edges_assignment.copy()
            fa = cp.edges_foldAngle.copy()
            assign[outline] = "B"
            fa[outline] = 0.0
            cp = CreasePattern.from_arrays(
                cp.vertices_coords,
                cp.edges_vertices,
                assign,
                fa,
                cp.faces_vertices,
                metadata=metadata,
                provenance=prov,
                limits=limits,
            )
    except CreasePatternError as exc:
        if source:
            exc.with_source(source)
        raise
    return cp
