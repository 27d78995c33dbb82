"""The OrigamiCode suite: every instance id, its split, and building instances on demand.

An instance id is ``category/setting/symmetry`` (:func:`~fold_env.tasks.build.instance_id`).
Ids follow from the registry alone (settings × the 8 symmetries), so listing and splitting
need no folding; :func:`get_instance` builds (replays and grounds) one on first use and
keeps it for the process.

Splits (SPEC §6): an instance with an OOD parameter value is in ``test_ood``; every other
instance is ``train`` or ``test`` (80/20), decided by a seeded hash of its id, so the split
of an id never depends on which other categories exist. The split files under
``fold_env/data/origamicode/`` record the membership of each released version.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache

from .build import build_instance, instance_id
from .registry import all_categories, get_category
from .symmetry import SYMMETRY_NAMES
from .types import Category, TaskInstance

__all__ = [
    "SPLITS",
    "SPLIT_SEED",
    "get_instance",
    "instance_split",
    "list_instances",
    "parse_instance_id",
]

#: The split names: IID train and test, and the OOD crease-pattern holdout.
SPLITS = ("train", "test", "test_ood")
#: The seed of the IID train/test draw (changing it is a new split version).
SPLIT_SEED = 20260
TEST_FRACTION = 0.2


def _unit(text: str, seed: int) -> float:
    h = hashlib.sha256(f"{seed}:{text}".encode()).digest()
    return int.from_bytes(h[:8], "big") / 2.0**64


def instance_split(category: Category, setting: dict, symmetry: str) -> str:
    """``train``, ``test`` or ``test_ood`` for one instance."""
    if category.is_ood(setting):
        return "test_ood"
    iid = instance_id(category.name, setting, symmetry)
    return "test" if _unit(iid, SPLIT_SEED) < TEST_FRACTION else "train"


def list_instances(
    *, split: str | None = None, category: str | None = None, tier: str | None = None
) -> list[str]:
    """Instance ids in suite order (category, setting, symmetry), filtered.

    A pending category (not in the suite, see ``registry.PENDING_MODULES``) is listed only
    when it is named by ``category``: its instances can be verified, but they are not part
    of the benchmark.
    """
    if split is not None and split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
    out = []
    cats = all_categories()
    if category is not None and category not in {c.name for c in cats}:
        cats = (get_category(category),)  # pending, or KeyError naming the known ones
    for cat in cats:
        if category is not None and cat.name != category:
            continue
        if tier is not None and cat.tier != tier:
            continue
        for setting in cat.settings():
            for g in SYMMETRY_NAMES:
                if split is None or instance_split(cat, setting, g) == split:
                    out.append(instance_id(cat.name, setting, g))
    return out


def parse_instance_id(iid: str) -> tuple[Category, dict, str]:
    """The category, setting and symmetry named by ``iid`` (``KeyError`` if unknown)."""
    parts = iid.split("/")
    if len(parts) != 3:
        raise KeyError(f"instance id {iid!r} is not 'category/setting/symmetry'")
    cat = get_category(parts[0])
    for setting in cat.settings():
        if instance_id(cat.name, setting, parts[2]) == iid:
            return cat, setting, parts[2]
    raise KeyError(f"no instance {iid!r} in category {cat.name!r}")


@lru_cache(maxsize=4096)
def get_instance(iid: str) -> TaskInstance:
    """Build (once per process) the instance with this id."""
    cat, setting, g = parse_instance_id(iid)
    return build_instance(cat, setting, g)
