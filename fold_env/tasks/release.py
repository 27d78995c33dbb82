"""Versioned OrigamiCode release files: split membership and the test prompts.

The split of an id and the test prompts follow from the registry and two seeds
(:mod:`.suite`, :mod:`.prompts`). A *release* writes them down, so that published numbers
refer to a fixed list even if a later version of the code adds or changes categories:
``fold_env/data/origamicode/v<N>.json.gz`` holds the version, the seeds, the counts, the
ids of every split, and the test prompts (id, instance, text) with the validation subset.
:func:`check_release` says where the code and a stored release disagree (a test runs it
on the shipped release: changing a category without a new release fails the suite).

Write a release with ``learn2fold tasks release --write``.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Any

from ..cp.io.atomic import atomic_write_bytes
from .prompts import N_VAL_PROMPTS, PROMPT_SEED, test_prompts
from .suite import SPLIT_SEED, SPLITS, list_instances

__all__ = [
    "RELEASE",
    "RELEASE_DIR",
    "check_release",
    "load_release",
    "make_release",
    "write_release",
]

#: The current release version.
RELEASE = 1
RELEASE_DIR = Path(__file__).resolve().parent.parent / "data" / "origamicode"


def release_path(version: int = RELEASE) -> Path:
    return RELEASE_DIR / f"v{version}.json.gz"


def make_release(version: int = RELEASE) -> dict[str, Any]:
    """The release computed from the code as it is now."""
    splits = {s: list_instances(split=s) for s in SPLITS}
    prompts = test_prompts()
    return {
        "version": version,
        "split_seed": SPLIT_SEED,
        "prompt_seed": PROMPT_SEED,
        "counts": {
            **{s: len(v) for s, v in splits.items()},
            "instances": sum(len(v) for v in splits.values()),
            "test_prompts": len(prompts),
            "validation_prompts": min(N_VAL_PROMPTS, len(prompts)),
        },
        "splits": splits,
        "test_prompts": [{"id": p.id, "instance": p.instance, "text": p.text} for p in prompts],
        "validation_prompts": min(N_VAL_PROMPTS, len(prompts)),
    }


def write_release(version: int = RELEASE) -> Path:
    """Write the release file atomically (gzip without a timestamp: reproducible bytes)."""
    data = json.dumps(make_release(version), indent=None, sort_keys=True).encode()
    path = release_path(version)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, gzip.compress(data, mtime=0))
    return path


def load_release(version: int = RELEASE) -> dict[str, Any]:
    """The stored release (``FileNotFoundError`` if this version was never written)."""
    with gzip.open(release_path(version), "rt", encoding="utf-8") as fh:
        return json.load(fh)


def check_release(version: int = RELEASE) -> list[str]:
    """Differences between the stored release and the code (empty: they agree)."""
    stored, now = load_release(version), make_release(version)
    problems = []
    for key in ("split_seed", "prompt_seed", "counts"):
        if stored[key] != now[key]:
            problems.append(f"{key}: stored {stored[key]} != code {now[key]}")
    for s in SPLITS:
        a, b = set(stored["splits"][s]), set(now["splits"][s])
        if a != b:
            problems.append(f"split {s}: {len(a - b)} ids only stored, {len(b - a)} only in code")
    if stored["test_prompts"] != now["test_prompts"]:
        problems.append("the test prompts differ")
    return problems
