"""Splits by crease pattern: the hashes that define them and the seeded assignment.

SPEC §6: instances whose CP geometry agrees up to the square's 8 symmetries — in any
category — share one split, so no orientation (or mirror image, or coincidence of two
settings) of a training CP is ever evaluated on.

* :func:`cp_geometry_hash`: the CP's geometry (vertex coordinates and edges, *not* the
  M/V labels: two patterns with the same creases are the same sheet to a learner) on its
  canonical form Φ, minimized over the 8 symmetries, so every orientation of a pattern
  has one hash;
* :func:`program_hash`: the token program's text (what a policy has to emit);
* :func:`assign_splits`: instances grouped by CP hash; a group with a structural-holdout
  instance (:meth:`Category.is_ood`) is ``test_ood``; the other groups of each category,
  ordered by a seeded hash of their CP hash, give :data:`VAL_FRACTION` to ``val``,
  :data:`TEST_IID_FRACTION` to ``test_iid`` and the rest to ``train``. A CP hash shared by
  two categories is an error (:class:`SplitError`): a benchmark that names one sheet two
  ways cannot say which category an episode was.
"""

from __future__ import annotations

import hashlib
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..cp.canonical import SYMMETRIES, apply_symmetry, canonicalize
from ..cp.pattern import CreasePattern
from ..sim.actions import FoldAction

__all__ = [
    "SPLIT_SEED",
    "TEST_IID_FRACTION",
    "VAL_FRACTION",
    "InstanceHashes",
    "SplitError",
    "assign_splits",
    "cp_geometry_hash",
    "program_hash",
]

#: The seed of the group draw (changing it is a new release version).
SPLIT_SEED = 20261225
VAL_FRACTION = 0.10
TEST_IID_FRACTION = 0.15
#: Coordinates are compared at this many decimals of the sheet's size (Φ's own rounding).
DECIMALS = 8


class SplitError(ValueError):
    """The instances cannot be split as SPEC §6 asks (a CP shared between categories)."""


def _geometry_digest(cp: CreasePattern) -> str:
    canon, _ = canonicalize(cp, decimals=DECIMALS)
    coords = canon.vertices_coords
    origin = coords.min(axis=0)
    key = np.round((coords - origin) / canon.scale, DECIMALS) + 0.0  # + 0.0: no -0.0
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(key, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(canon.edges_vertices, dtype=np.int64).tobytes())
    return h.hexdigest()


def cp_geometry_hash(cp: CreasePattern) -> str:
    """The smallest geometry digest over the 8 symmetric images of ``cp`` (32 hex digits)."""
    return min(_geometry_digest(apply_symmetry(cp, g)) for g in SYMMETRIES)[:32]


def program_hash(actions: Sequence[FoldAction]) -> str:
    """A hash of the token program (its text form, one action after another)."""
    return hashlib.sha256("|".join(a.to_text() for a in actions).encode()).hexdigest()[:32]


@dataclass(frozen=True)
class InstanceHashes:
    """What the split needs of one built instance."""

    id: str
    category: str
    ood: bool
    cp_hash: str


def _rank(seed: int, cp_hash: str) -> bytes:
    return hashlib.sha256(f"{seed}:{cp_hash}".encode()).digest()


def _shares(n: int) -> tuple[int, int]:
    """How many of a category's ``n`` IID groups go to val and to test_iid (at least one
    each once there are three groups, so every category is tuned and tested on)."""
    if n < 3:
        return 0, 0
    return max(1, round(n * VAL_FRACTION)), max(1, round(n * TEST_IID_FRACTION))


def assign_splits(records: Iterable[InstanceHashes], seed: int = SPLIT_SEED) -> dict[str, str]:
    """Instance id → split (see the module docstring). Deterministic in the records' set."""
    groups: dict[str, list[InstanceHashes]] = defaultdict(list)
    for r in records:
        groups[r.cp_hash].append(r)
    shared = {
        h: sorted({r.category for r in g})
        for h, g in groups.items()
        if len({r.category for r in g}) > 1
    }
    if shared:
        lines = "; ".join(f"{h}: {', '.join(c)}" for h, c in sorted(shared.items()))
        raise SplitError(f"{len(shared)} crease patterns occur in two categories: {lines}")
    out: dict[str, str] = {}
    iid_groups: dict[str, list[str]] = defaultdict(list)
    for h, g in groups.items():
        if any(r.ood for r in g):
            out.update((r.id, "test_ood") for r in g)
        else:
            iid_groups[g[0].category].append(h)
    for hashes in iid_groups.values():
        hashes.sort(key=lambda h: _rank(seed, h))
        n_val, n_test = _shares(len(hashes))
        for k, h in enumerate(hashes):
            split = "val" if k < n_val else "test_iid" if k < n_val + n_test else "train"
            out.update((r.id, split) for r in groups[h])
    return out


def split_sizes(membership: Mapping[str, str]) -> dict[str, int]:
    """Instances per split."""
    sizes: dict[str, int] = defaultdict(int)
    for s in membership.values():
        sizes[s] += 1
    return dict(sizes)
