"""The OrigamiCode suite: every instance id, its split, and building instances on demand.

An instance id is ``category/setting/symmetry`` (:func:`~fold_env.tasks.build.instance_id`).
Ids follow from the registry alone (settings × the 8 symmetries); :func:`get_instance`
builds (replays and grounds) one on first use and keeps it for the process.

Splits (SPEC §6) are by crease pattern, never by id: instances whose CP geometry agrees up
to the square's 8 symmetries share one split (:mod:`.splits` assigns them from the
instances' CP hashes), and ``test_ood`` holds the categories' structural holdouts
(:meth:`Category.is_ood`). Computing a split needs every instance built, so the
membership is read from the current release file (:mod:`.release`), which records it with
the hashes it was computed from.
"""

from __future__ import annotations

from functools import lru_cache

from .build import build_instance, instance_id
from .registry import all_categories, get_category
from .symmetry import SYMMETRY_NAMES
from .types import Category, TaskInstance

__all__ = [
    "SPLITS",
    "get_instance",
    "instance_split",
    "list_instances",
    "parse_instance_id",
]

#: The split names: training, validation (instances of its own, for tuning), the IID test
#: (unseen settings of crease structures seen in train) and the structural OOD test.
SPLITS = ("train", "val", "test_iid", "test_ood")


def _membership() -> dict[str, str]:
    from .release import release_membership  # the release imports this module

    return release_membership()


def instance_split(iid: str) -> str:
    """The split of one instance id in the current release (``KeyError`` if it has none:
    an unknown id, or a pending category's)."""
    try:
        return _membership()[iid]
    except KeyError:
        raise KeyError(f"instance {iid!r} is not in the current OrigamiCode release") from None


def _category_ids(cat: Category) -> list[str]:
    return [instance_id(cat.name, s, g) for s in cat.settings() for g in SYMMETRY_NAMES]


def list_instances(
    *, split: str | None = None, category: str | None = None, tier: str | None = None
) -> list[str]:
    """Instance ids in suite order (category, setting, symmetry), filtered.

    A pending category (not in the suite, see ``registry.PENDING_MODULES``) is listed only
    when it is named by ``category`` and no split is asked: its instances can be verified,
    but they are not part of the benchmark.
    """
    if split is not None and split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
    cats = all_categories()
    if category is not None and category not in {c.name for c in cats}:
        cats = (get_category(category),)  # pending, or KeyError naming the known ones
    member = _membership() if split is not None else {}
    out = []
    for cat in cats:
        if category is not None and cat.name != category:
            continue
        if tier is not None and cat.tier != tier:
            continue
        ids = _category_ids(cat)
        out.extend(ids if split is None else [i for i in ids if member.get(i) == split])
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
