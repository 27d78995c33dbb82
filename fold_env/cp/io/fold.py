"""FOLD 1.2 reading and writing (single and multi-frame).

Reading is strict about structure (JSON, key types, NaN, indices, sizes) and follows
the FOLD spec for frames: frame 0 is the top level, ``file_frames[i]`` is frame ``i+1``,
and a frame with ``frame_inherit: true`` inherits every key it does not override from
``frame_parent``. Which frame becomes the crease pattern:

* an explicit ``frame=`` index, else
* the first frame whose ``frame_classes`` contains ``"creasePattern"``, else frame 0.

A frame without ``faces_vertices`` is treated as line soup when it is not already a
planar embedding (crossing edges, zero-length edges, coincident vertices) and is
planarized; a frame *with* faces claims an embedding and is validated strictly. A
folded form (``"foldedForm"`` class or 3-D coordinates) is developed back into the
plane (:mod:`fold_env.cp.develop`), keeping its vertex, edge and face indices.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..develop import develop_folded_form
from ..errors import CreasePatternError, FormatError, PlanarityError, SizeLimitError
from ..limits import DEFAULT_LIMITS, Limits
from ..pattern import CreasePattern
from .atomic import atomic_write_text
from .soup import cp_from_segments

__all__ = [
    "cp_from_fold",
    "dumps_fold",
    "fold_frames",
    "parse_fold_text",
    "read_fold",
    "write_fold",
]

#: Primary keys a CreasePattern models; all other keys of the frame pass through.
PRIMARY_KEYS = (
    "vertices_coords",
    "edges_vertices",
    "edges_assignment",
    "edges_foldAngle",
    "faces_vertices",
)
#: Keys indexed by vertex/edge/face: they cannot survive a re-indexing (planarize,
#: canonicalize, symmetry), so transformations drop them.
INDEXED_PREFIXES = ("vertices_", "edges_", "faces_", "faceOrders", "edgeOrders")


def _reject_constant(name: str) -> Any:
    raise FormatError(f"{name} is not a valid JSON number (FOLD needs finite numbers)")


#: A JSON string or one of the non-standard constants Python's json module accepts.
_STRING_OR_CONSTANT = re.compile(r'"(?:[^"\\]|\\.)*"|NaN|-?Infinity')


def _constant_line(text: str | bytes) -> int | None:
    """1-based line of the first NaN/Infinity token outside a string (the one the parser
    rejected: everything before it parsed, so strings delimit exactly)."""
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    for m in _STRING_OR_CONSTANT.finditer(text):
        if not m.group(0).startswith('"'):
            return text.count("\n", 0, m.start()) + 1
    return None


def parse_fold_text(
    text: str | bytes, *, source: str | None = None, limits: Limits = DEFAULT_LIMITS
) -> dict[str, Any]:
    """Parse FOLD JSON text into a dict, with size and syntax checks."""
    size = len(text)
    if size > limits.max_bytes:
        raise SizeLimitError(f"{size} bytes exceed the limit of {limits.max_bytes}", source=source)
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except FormatError as exc:
        exc.line = _constant_line(text)
        exc.args = (exc._format(),)
        if source:
            exc.with_source(source)
        raise
    except json.JSONDecodeError as exc:
        raise FormatError(f"not valid JSON ({exc.msg})", source=source, line=exc.lineno) from None
    except (UnicodeDecodeError, RecursionError) as exc:
        raise FormatError(f"not valid JSON ({type(exc).__name__})", source=source) from None
    if not isinstance(data, dict):
        raise FormatError("a FOLD file must be a JSON object", source=source)
    frames = data.get("file_frames", [])
    if not isinstance(frames, list) or not all(isinstance(f, dict) for f in frames):
        raise FormatError("file_frames must be a list of objects", source=source)
    if len(frames) > limits.max_frames:
        raise SizeLimitError(
            f"{len(frames)} frames exceed the limit of {limits.max_frames}", source=source
        )
    return data


def fold_frames(data: Mapping[str, Any]) -> list[dict[str, Any]]:
    """All frames of a FOLD document with ``frame_inherit`` resolved (frame 0 first)."""
    top = {k: v for k, v in data.items() if k != "file_frames"}
    raw = [top, *data.get("file_frames", [])]
    resolved: list[dict[str, Any] | None] = [None] * len(raw)

    def resolve(i: int, depth: int = 0) -> dict[str, Any]:
        if resolved[i] is not None:
            return resolved[i]  # type: ignore[return-value]
        frame = dict(raw[i])
        if i > 0 and frame.get("frame_inherit"):
            parent = frame.get("frame_parent", 0)
            if not isinstance(parent, int) or not 0 <= parent < len(raw) or parent == i:
                raise FormatError(f"frame {i}: frame_parent {parent!r} does not exist")
            if depth > len(raw):
                raise FormatError(f"frame {i}: frame_parent chain has a cycle")
            base = {
                k: v for k, v in resolve(parent, depth + 1).items() if not k.startswith("file_")
            }
            base.update(frame)
            frame = base
        resolved[i] = frame
        return frame

    try:
        return [resolve(i) for i in range(len(raw))]
    except RecursionError:
        raise FormatError("the frame_parent chain is too deep (or has a cycle)") from None


def _classes(frame: Mapping[str, Any]) -> list[str]:
    c = frame.get("frame_classes", [])
    return [c] if isinstance(c, str) else list(c) if isinstance(c, list) else []


def _is_folded_form(frame: Mapping[str, Any]) -> bool:
    if "foldedForm" in _classes(frame):
        return True
    coords = frame.get("vertices_coords")
    if not isinstance(coords, list):
        return False  # not a list at all: from_arrays reports the FormatError
    return any(isinstance(p, list) and len(p) == 3 and p[2] not in (0, 0.0) for p in coords)


def cp_from_fold(
    data: Mapping[str, Any],
    *,
    frame: int | None = None,
    source: str | None = None,
    limits: Limits = DEFAULT_LIMITS,
) -> CreasePattern:
    """The crease pattern of a parsed FOLD document (see the module docstring)."""
    try:
        frames = fold_frames(data)
        if frame is None:
            idx = next((i for i, f in enumerate(frames) if "creasePattern" in _classes(f)), 0)
        elif not 0 <= frame < len(frames):
            raise FormatError(f"there is no frame {frame} (the file has {len(frames)})")
        else:
            idx = frame
        fr = frames[idx]
        for key in ("vertices_coords", "edges_vertices"):
            if key not in fr:
                raise FormatError(
                    f"missing required key {key!r}" + (f" in frame {idx}" if idx else "")
                )
        meta = {k: v for k, v in fr.items() if k not in PRIMARY_KEYS}
        if idx > 0:
            meta = {k: v for k, v in meta.items() if not k.startswith("frame_")} | {
                k: v
                for k, v in fr.items()
                if k.startswith("frame_") and k not in ("frame_parent", "frame_inherit")
            }
        kwargs = dict(
            edges_assignment=fr.get("edges_assignment"),
            edges_foldAngle=fr.get("edges_foldAngle"),
            limits=limits,
        )
        if _is_folded_form(fr):
            if "faces_vertices" not in fr:
                raise FormatError("a folded form without faces_vertices cannot be developed")
            coords2 = develop_folded_form(fr["vertices_coords"], fr["faces_vertices"])
            meta = {k: v for k, v in meta.items() if not k.startswith(INDEXED_PREFIXES)}
            meta["frame_classes"] = ["creasePattern"]
            return CreasePattern.from_arrays(
                coords2,
                fr["edges_vertices"],
                faces_vertices=fr["faces_vertices"],
                metadata=meta,
                provenance={"developed": f"frame {idx} was a folded form"},
                **kwargs,
            )
        if "faces_vertices" in fr:
            return CreasePattern.from_arrays(
                fr["vertices_coords"],
                fr["edges_vertices"],
                faces_vertices=fr["faces_vertices"],
                metadata=meta,
                **kwargs,
            )
        try:
            return CreasePattern.from_arrays(
                fr["vertices_coords"], fr["edges_vertices"], metadata=meta, **kwargs
            )
        except (PlanarityError, CreasePatternError) as exc:
            if not _repairable(exc):
                raise
        # Line soup: planarize. Index-bound metadata cannot survive the re-indexing.
        cp0 = _soup_arrays(fr, limits)
        meta = {k: v for k, v in meta.items() if not k.startswith(INDEXED_PREFIXES)}
        return cp_from_segments(*cp0, metadata=meta, limits=limits)
    except CreasePatternError as exc:
        if source:
            exc.with_source(source)
        raise


def _repairable(exc: CreasePatternError) -> bool:
    """Defects of line soup that planarization repairs (not malformed data)."""
    from ..errors import GeometryError

    if isinstance(exc, PlanarityError):
        return True
    return isinstance(exc, GeometryError) and exc.problem.startswith(
        ("has zero length", "duplicates edge", "joins a vertex to itself")
    )


def _soup_arrays(
    fr: Mapping[str, Any], limits: Limits
) -> tuple[np.ndarray, list[str], np.ndarray | None]:
    from ..pattern import _as_angles, _as_assignment, _as_coords, _as_edges

    coords = _as_coords(fr["vertices_coords"], limits)
    raw_edges = fr["edges_vertices"]
    # Validate indices but allow what planarization repairs (loops, duplicates).
    try:
        edges = _as_edges(raw_edges, len(coords), limits)
    except CreasePatternError as exc:
        if not _repairable(exc) and "to itself" not in exc.problem:
            raise
        edges = np.asarray(raw_edges, dtype=np.int64).reshape(-1, 2)
    n_e = len(edges)
    assign = (
        _as_assignment(fr["edges_assignment"], n_e).tolist()
        if fr.get("edges_assignment") is not None
        else ["U"] * n_e
    )
    angles = (
        _as_angles(fr["edges_foldAngle"], n_e) if fr.get("edges_foldAngle") is not None else None
    )
    return coords[edges], assign, angles


def read_fold(
    path: str, *, frame: int | None = None, limits: Limits = DEFAULT_LIMITS
) -> CreasePattern:
    """Load the crease pattern of a ``.fold`` file."""
    data = _read_bytes(path, limits)
    return cp_from_fold(
        parse_fold_text(data, source=path, limits=limits), frame=frame, source=path, limits=limits
    )


def _read_bytes(path: str, limits: Limits) -> bytes:
    import os

    size = os.path.getsize(path)
    if size > limits.max_bytes:
        raise SizeLimitError(f"{size} bytes exceed the limit of {limits.max_bytes}", source=path)
    with open(path, "rb") as fh:
        return fh.read()


def dumps_fold(data: Mapping[str, Any], *, indent: int | None = None) -> str:
    """Serialize a FOLD dict; refuses NaN/inf so the output is valid JSON."""
    return json.dumps(data, indent=indent, allow_nan=False)


def write_fold(
    data: Mapping[str, Any] | CreasePattern, path: str, *, indent: int | None = None
) -> None:
    """Write FOLD atomically (temp file + rename)."""
    if isinstance(data, CreasePattern):
        data = data.to_fold()
    atomic_write_text(path, dumps_fold(data, indent=indent))
