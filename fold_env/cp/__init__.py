"""Crease patterns: the FOLD data model, file formats, planarization, canonical form.

Everything here is plain numpy/shapely; nothing imports torch or gymnasium.

>>> from fold_env.cp import load, local_checks
>>> cp = load("crane.fold")                       # doctest: +SKIP
>>> local_checks(cp).kawasaki_max_error_deg       # doctest: +SKIP
"""

from .canonical import (
    SYMMETRIES,
    IndexMap,
    apply_symmetry,
    canonical_orbit,
    canonicalize,
    symmetry_map,
)
from .checks import LocalCheckReport, local_checks
from .errors import (
    BoundaryError,
    CreasePatternError,
    DanglingIndexError,
    FormatError,
    GeometryError,
    NotACreasePatternError,
    PlanarityError,
    SizeLimitError,
)
from .io import READ_FORMATS, WRITE_FORMATS, load, save
from .limits import DEFAULT_LIMITS, Limits
from .pattern import ASSIGNMENTS, CreasePattern
from .planarize import planarize

__all__ = [
    "ASSIGNMENTS",
    "DEFAULT_LIMITS",
    "READ_FORMATS",
    "SYMMETRIES",
    "WRITE_FORMATS",
    "BoundaryError",
    "CreasePattern",
    "CreasePatternError",
    "DanglingIndexError",
    "FormatError",
    "GeometryError",
    "IndexMap",
    "Limits",
    "LocalCheckReport",
    "NotACreasePatternError",
    "PlanarityError",
    "SizeLimitError",
    "apply_symmetry",
    "canonical_orbit",
    "canonicalize",
    "load",
    "local_checks",
    "planarize",
    "save",
    "symmetry_map",
]
