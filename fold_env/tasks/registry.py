"""The category registry: every OrigamiCode category, by name, in tier order.

Categories live one per module in :mod:`fold_env.tasks.catalog`; each module defines a
``CATEGORY`` (:class:`~fold_env.tasks.types.Category`). The list below is the benchmark's
fixed order (ids, splits and prompts depend on it), so new categories go at the end of
their tier and a version bump of the split files follows.
"""

from __future__ import annotations

from functools import cache
from importlib import import_module

from .types import TIERS, Category

__all__ = ["CATEGORY_MODULES", "all_categories", "get_category"]

#: Module names under ``fold_env.tasks.catalog``, tier by tier.
CATEGORY_MODULES: tuple[str, ...] = (
    # simple
    "dog_face",
    "airplane",
    "cup",
    "heart",
    "kabuto",
    "cicada",
    "swan",
    "house",
    "pinwheel",
    "fortune_teller",
    # intermediate
    "waterbomb",
    "flapping_bird",
    "fish",
    "masu_box",
    "square_twist",
    "miura_ori",
    "box_pleat_relief",
    "lily",
    "tulip",
    "sailboat",
    # complex
    "crane",
    "twist_tessellation",
    "traditional_frog",
    "box_pleat_insect",
)


@cache
def all_categories() -> tuple[Category, ...]:
    """Every registered category, simple tier first."""
    cats = [import_module(f"{__package__}.catalog.{m}").CATEGORY for m in CATEGORY_MODULES]
    names = [c.name for c in cats]
    if len(set(names)) != len(names):
        raise RuntimeError(f"duplicate category names: {names}")
    return tuple(sorted(cats, key=lambda c: TIERS.index(c.tier)))


def get_category(name: str) -> Category:
    """The category called ``name`` (``KeyError`` lists the known names)."""
    for c in all_categories():
        if c.name == name:
            return c
    known = ", ".join(c.name for c in all_categories())
    raise KeyError(f"unknown category {name!r}; known: {known}")
