"""OrigamiCode: the benchmark's categories, instances, splits and prompts (SPEC §6).

* :mod:`.types` — Category, Param, TaskInstance (plain values);
* :mod:`.catalog` — one module per category (its line-mode program generator);
* :mod:`.registry` — the categories in the benchmark's fixed order;
* :mod:`.symmetry` — the 8 symmetries of the square acting on programs;
* :mod:`.build` — one instance: replay through Level-0 and ground on the final CP;
* :mod:`.suite` — instance ids, splits, building on demand.
"""

from .build import TaskBuildError, build_instance, instance_id
from .registry import all_categories, get_category
from .suite import SPLITS, get_instance, instance_split, list_instances, parse_instance_id
from .types import TIERS, Category, Param, TaskInstance

__all__ = [
    "SPLITS",
    "TIERS",
    "Category",
    "Param",
    "TaskBuildError",
    "TaskInstance",
    "all_categories",
    "build_instance",
    "get_category",
    "get_instance",
    "instance_id",
    "instance_split",
    "list_instances",
    "parse_instance_id",
]
