"""Size limits applied by every importer before any heavy work is done.

The defaults accept every real crease pattern we know of (the largest box-pleated
designs have a few tens of thousands of creases) while refusing inputs that would
take minutes or gigabytes to planarize. Pass a custom :class:`Limits` to the loaders
to change them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DEFAULT_LIMITS", "Limits"]


@dataclass(frozen=True)
class Limits:
    max_bytes: int = 64 * 1024 * 1024
    max_vertices: int = 100_000
    max_edges: int = 200_000
    max_faces: int = 100_000
    max_frames: int = 10_000
    #: Line soup with more crossings than this is refused before it is split (planarizing
    #: 160,000 crossings takes seconds; real crease patterns have far fewer).
    max_intersections: int = 200_000


DEFAULT_LIMITS = Limits()
