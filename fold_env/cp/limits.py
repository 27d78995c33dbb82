"""Size limits applied by every importer before any heavy work is done.

The defaults accept every real crease pattern we know of (the largest box-pleated
designs have a few tens of thousands of creases) while refusing inputs that would
take minutes or gigabytes to planarize. Every limit is checked before the work it
bounds: sizes as the file is read, pairs of segments before any crossing is computed
(estimated from a sample first, so a soup of long crossing lines is refused at once).
Pass a custom :class:`Limits` to the loaders to change them.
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
    #: Pairs of segments whose bounding boxes overlap (the candidates of the crossing and
    #: planarity tests), and pairs of points within the merge radius. A planar crease
    #: pattern has a few per edge; 20,000 random long lines have about 10^8.
    max_candidate_pairs: int = 2_000_000


DEFAULT_LIMITS = Limits()
