"""Typed errors for bad crease-pattern input.

Every problem with a file or an in-memory crease pattern raises a subclass of
:class:`CreasePatternError`. The message names the problem and, where there is one,
the place: the file, the line (text formats) and the element (``vertex 3``,
``edge 17``, ``face 2``). Callers that want to report the place programmatically read
the attributes instead of parsing the message.
"""

from __future__ import annotations

__all__ = [
    "BoundaryError",
    "CreasePatternError",
    "DanglingIndexError",
    "FormatError",
    "GeometryError",
    "NotACreasePatternError",
    "PlanarityError",
    "SizeLimitError",
]


class CreasePatternError(ValueError):
    """Base class: the input is not a usable crease pattern.

    Attributes:
        source: file path (or ``None`` for in-memory data).
        line: 1-based line number in a text file, where it applies.
        element: ``("vertex" | "edge" | "face", index)`` where it applies.
    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None = None,
        line: int | None = None,
        element: tuple[str, int] | None = None,
    ) -> None:
        self.problem = message
        self.source = source
        self.line = line
        self.element = element
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.source is not None:
            where.append(str(self.source))
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.element is not None:
            where.append(f"{self.element[0]} {self.element[1]}")
        prefix = ": ".join([", ".join(where)]) + ": " if where else ""
        return prefix + self.problem

    def with_source(self, source: str) -> CreasePatternError:
        """Return the same error with the file name filled in (used by loaders)."""
        if self.source is None:
            self.source = source
            self.args = (self._format(),)
        return self


class FormatError(CreasePatternError):
    """The file is not valid in its format: not JSON/XML, a missing key, a wrong type."""


class SizeLimitError(CreasePatternError):
    """The input is larger than the configured limits (bytes, vertices, edges)."""


class DanglingIndexError(CreasePatternError):
    """An element refers to a vertex/edge/face that does not exist."""


class GeometryError(CreasePatternError):
    """Non-finite coordinates, zero-length edges, duplicate edges, degenerate faces."""


class PlanarityError(CreasePatternError):
    """Edges cross or overlap although the file claims a planar embedding (faces given)."""


class BoundaryError(CreasePatternError):
    """The paper's boundary is not one simple polygon."""


class NotACreasePatternError(CreasePatternError):
    """The file is valid but holds no crease pattern (for example only a 3-D folded form)."""
