"""The category registry: every OrigamiCode category, by name, in tier order.

Categories live one per module in :mod:`fold_env.tasks.catalog`; each module defines a
``CATEGORY`` (:class:`~fold_env.tasks.types.Category`). The list below is the benchmark's
fixed order (ids, splits and prompts depend on it), so new categories go at the end of
their tier and a version bump of the split files follows.

A category is in the suite only when its instances verify (``learn2fold tasks verify``).
Modules that are written but still have instances that do not verify are listed in
:data:`PENDING_MODULES` with the reason: they are importable and tested on their own
(their tests state the failure as a strict expected failure), but they are not part of the
benchmark's ids, splits, prompts or datasets until the reason is fixed.
"""

from __future__ import annotations

from functools import cache
from importlib import import_module

from .types import TIERS, Category

__all__ = ["CATEGORY_MODULES", "PENDING_MODULES", "all_categories", "get_category"]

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
    "tulip",
    "sailboat",
    "jumping_frog",
    "miura_ori",
    "box_pleat_relief",
    # complex
    "crane",
    "twist_tessellation",
    "stag_beetle",
    "long_tail_bird",
    "dove",
)


#: Written, not yet in the suite: module name → why (see the module docstring above).
PENDING_MODULES: dict[str, str] = {
    "dragon": "grounding fails at step 13 (the front petal fold): the petal search finds the "
    "step but cannot prove it the least-cost completion within its node cap (the back flaps' "
    "blintz-layer precreases leave 36 more edges that could lower the cost)",
    "lily": "grounding fails at step 17 (the preliminary-base collapse): on the final CP the "
    "midlines end V, so the preliminary base is not the least-cost completion, and its other "
    "compound steps exceed the completion caps at the 32-edge centre vertex",
    "traditional_frog": "grounding fails at step 9 (the preliminary-base collapse): on the final "
    "CP the midlines end V, so the preliminary base is not the least-cost completion; the frog "
    "base's squashes and petal folds exceed the completion caps at the 16-edge centre vertex",
}


@cache
def all_categories() -> tuple[Category, ...]:
    """Every registered category, simple tier first."""
    cats = [import_module(f"{__package__}.catalog.{m}").CATEGORY for m in CATEGORY_MODULES]
    names = [c.name for c in cats]
    if len(set(names)) != len(names):
        raise RuntimeError(f"duplicate category names: {names}")
    return tuple(sorted(cats, key=lambda c: TIERS.index(c.tier)))


def get_category(name: str) -> Category:
    """The category called ``name``, in the suite or pending (``KeyError`` lists the known
    names)."""
    for c in all_categories():
        if c.name == name:
            return c
    if name in PENDING_MODULES:  # written but not in the suite: still buildable by name
        return import_module(f"{__package__}.catalog.{name}").CATEGORY
    known = ", ".join(c.name for c in all_categories())
    raise KeyError(f"unknown category {name!r}; known: {known}")
