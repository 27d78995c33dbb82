"""Versioned OrigamiCode release files: split membership, hashes and prompts.

A split by crease pattern needs every instance built (:mod:`.splits`), so a *release*
writes the result down: ``fold_env/data/origamicode/v<N>.json.gz`` holds, per instance,
its split, its CP geometry hash (canonical, reduced over the 8 symmetries), its token
program hash and how often each op occurs in that program (v3 on), and the prompts of every split (test over ``test_iid`` and ``test_ood``,
validation over ``val``, training over ``train``). Published numbers refer to this fixed
list even if a later version of the code changes a category.

* :func:`compute_hashes` builds instances (in parallel) and hashes them;
* :func:`make_release` turns the hashes into splits and prompts;
* :func:`check_release` says where the stored release and the code disagree, using only
  what the release stores (fast: a test runs it); ``learn2fold tasks verify`` rebuilds
  instances and compares their hashes with the stored ones (:func:`hash_problems`).

Write a release with ``learn2fold tasks release --write --workers 2``.
"""

from __future__ import annotations

import gzip
import json
from collections import Counter, defaultdict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import cache
from pathlib import Path
from typing import Any

from ..cp.io.atomic import atomic_write_bytes
from .build import setting_key
from .prompts import PROMPT_SEED, Prompt, test_prompts, training_prompts, validation_prompts
from .registry import all_categories, get_category
from .splits import (
    SPLIT_SEED,
    InstanceHashes,
    assign_splits,
    cp_geometry_hash,
    program_hash,
)
from .suite import SPLITS, list_instances, parse_instance_id
from .symmetry import SYMMETRY_NAMES

__all__ = [
    "OOD_NOVELTY_TARGET",
    "RELEASE",
    "RELEASE_DIR",
    "check_release",
    "compute_hashes",
    "hash_problems",
    "load_prompts",
    "load_release",
    "make_release",
    "release_membership",
    "release_path",
    "write_release",
]

#: The current release version (what changed in each: docs/dataset.md, "Releases").
RELEASE = 3
RELEASE_DIR = Path(__file__).resolve().parent.parent / "data" / "origamicode"
#: SPEC §6: at least this share of test_ood instances need a token program no train
#: instance has.
OOD_NOVELTY_TARGET = 0.95
#: The prompt sets a release stores, by the split their instances come from.
PROMPT_SETS = {"test": ("test_iid", "test_ood"), "val": ("val",), "train": ("train",)}


def release_path(version: int = RELEASE) -> Path:
    return RELEASE_DIR / f"v{version}.json.gz"


# ----------------------------------------------------------------------------- hashes
def _hash_setting(key: tuple[str, str]) -> list[dict[str, Any]]:
    """Build and hash the 8 instances of one setting (one job: they share the identity
    instance's grounding)."""
    from .build import build_instance

    cat = get_category(key[0])
    setting = next(s for s in cat.settings() if setting_key(s) == key[1])
    out = []
    for g in SYMMETRY_NAMES:
        inst = build_instance(cat, setting, g)
        out.append(
            {
                "id": inst.id,
                "category": cat.name,
                "tier": cat.tier,
                "ood": cat.is_ood(setting),
                "cp_hash": cp_geometry_hash(inst.cp),
                "program_hash": program_hash(inst.actions),
                "steps": inst.n_steps,
                "edges": inst.cp.n_edges,
                "ops": dict(sorted(Counter(a.op.value for a in inst.actions).items())),
            }
        )
    return out


def compute_hashes(ids: Iterable[str] | None = None, *, workers: int = 1) -> Iterator[dict]:
    """Build every instance of ``ids`` (default: the whole suite) and yield its hash record
    (``id``, ``category``, ``tier``, ``ood``, ``cp_hash``, ``program_hash``, ``steps``,
    ``edges``, ``ops``: how often each op occurs in its token program), a setting's 8 symmetries at a time. Raises ``TaskBuildError`` on an instance
    that does not build."""
    wanted = list(ids) if ids is not None else list_instances()
    keep = set(wanted)
    keys = []
    for iid in wanted:
        cat, setting, _ = parse_instance_id(iid)
        keys.append((cat.name, setting_key(setting)))
    keys = list(dict.fromkeys(keys))  # one job per setting, in suite order
    if workers <= 1:
        results: Iterable[list[dict]] = map(_hash_setting, keys)
        for rows in results:
            yield from (r for r in rows if r["id"] in keep)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for rows in pool.map(_hash_setting, keys, chunksize=1):
            yield from (r for r in rows if r["id"] in keep)


# ----------------------------------------------------------------------------- release
def _splits_of(membership: Mapping[str, str], order: Sequence[str]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {s: [] for s in SPLITS}
    for iid in order:
        out[membership[iid]].append(iid)
    return out


def _prompt_rows(prompts: Sequence[Prompt]) -> list[dict[str, str]]:
    return [{"id": p.id, "instance": p.instance, "text": p.text} for p in prompts]


def _prompt_sets(splits: Mapping[str, Sequence[str]]) -> dict[str, list[dict[str, str]]]:
    return {
        "test": _prompt_rows(test_prompts(splits)),
        "val": _prompt_rows(validation_prompts(splits)),
        "train": _prompt_rows(training_prompts(splits)),
    }


def make_release(records: Sequence[Mapping[str, Any]], version: int = RELEASE) -> dict[str, Any]:
    """The release for these hash records (one per suite instance, in suite order)."""
    order = [r["id"] for r in records]
    membership = assign_splits(
        InstanceHashes(r["id"], r["category"], bool(r["ood"]), r["cp_hash"]) for r in records
    )
    splits = _splits_of(membership, order)
    prompts = _prompt_sets(splits)
    instances = [{**r, "split": membership[r["id"]]} for r in records]
    return {
        "version": version,
        "split_seed": SPLIT_SEED,
        "prompt_seed": PROMPT_SEED,
        "counts": {
            **{s: len(v) for s, v in splits.items()},
            "instances": len(instances),
            **{f"{k}_prompts": len(v) for k, v in prompts.items()},
        },
        "ood": {c.name: c.ood_doc for c in all_categories()},
        "instances": instances,
        "prompts": prompts,
    }


def write_release(release: Mapping[str, Any], version: int = RELEASE) -> Path:
    """Write the release file atomically (gzip without a timestamp: reproducible bytes)."""
    data = json.dumps(release, indent=None, sort_keys=True).encode()
    path = release_path(version)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, gzip.compress(data, mtime=0))
    load_release.cache_clear()
    release_membership.cache_clear()
    return path


@cache
def load_release(version: int = RELEASE) -> dict[str, Any]:
    """The stored release (``FileNotFoundError`` if this version was never written)."""
    with gzip.open(release_path(version), "rt", encoding="utf-8") as fh:
        return json.load(fh)


@cache
def release_membership(version: int = RELEASE) -> dict[str, str]:
    """Instance id → split in the stored release."""
    return {r["id"]: r["split"] for r in load_release(version)["instances"]}


def load_prompts(which: str, version: int = RELEASE) -> list[Prompt]:
    """The stored prompts of one set: ``test``, ``val`` or ``train``."""
    if which not in PROMPT_SETS:
        raise ValueError(f"unknown prompt set {which!r}; expected one of {tuple(PROMPT_SETS)}")
    return [Prompt(**row) for row in load_release(version)["prompts"][which]]


# ----------------------------------------------------------------------------- checks
def ood_novelty(instances: Sequence[Mapping[str, Any]]) -> tuple[int, int]:
    """(test_ood instances whose token program no train instance has, test_ood instances)."""
    train = {r["program_hash"] for r in instances if r["split"] == "train"}
    ood = [r for r in instances if r["split"] == "test_ood"]
    return sum(r["program_hash"] not in train for r in ood), len(ood)


def leakage(instances: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """Counts that must be zero: evaluation instances sharing CP geometry with train, CP
    hashes in two categories, CP hashes in two splits."""
    by_hash: dict[str, set[tuple[str, str]]] = defaultdict(set)
    for r in instances:
        by_hash[r["cp_hash"]].add((r["category"], r["split"]))
    train = {h for h, s in by_hash.items() if any(sp == "train" for _, sp in s)}
    return {
        "eval_sharing_train_cp": sum(
            r["split"] != "train" and r["cp_hash"] in train for r in instances
        ),
        "cp_in_two_categories": sum(len({c for c, _ in s}) > 1 for s in by_hash.values()),
        "cp_in_two_splits": sum(len({sp for _, sp in s}) > 1 for s in by_hash.values()),
    }


def check_release(version: int = RELEASE, *, release: Mapping[str, Any] | None = None) -> list[str]:
    """Where the stored release (or ``release``, a release object) and the code disagree,
    or the release breaks SPEC §6 (empty: all is well). Uses the stored hashes;
    :func:`hash_problems` checks those against rebuilt instances."""
    stored = load_release(version) if release is None else release
    problems = []
    if stored.get("version") != version:
        problems.append(f"version: stored {stored.get('version')} != {version}")
    insts = stored["instances"]
    ids = [r["id"] for r in insts]
    code_ids = list_instances()
    if ids != code_ids:
        a, b = set(ids), set(code_ids)
        problems.append(
            f"instance ids: {len(a - b)} only stored, {len(b - a)} only in the code"
            + ("" if a != b else " (same ids, another order)")
        )
        return problems
    for key, now in (("split_seed", SPLIT_SEED), ("prompt_seed", PROMPT_SEED)):
        if stored[key] != now:
            problems.append(f"{key}: stored {stored[key]} != code {now}")
    for r in insts:
        cat, setting, _ = parse_instance_id(r["id"])
        if r["category"] != cat.name or bool(r["ood"]) != cat.is_ood(setting):
            problems.append(f"{r['id']}: stored category or OOD flag differs from the code")
            break
    membership = assign_splits(
        InstanceHashes(r["id"], r["category"], bool(r["ood"]), r["cp_hash"]) for r in insts
    )
    moved = sum(membership[r["id"]] != r["split"] for r in insts)
    if moved:
        problems.append(f"{moved} instances are not in the split their hashes assign")
    for name, n in leakage(insts).items():
        if n:
            problems.append(f"{name}: {n}")
    novel, n_ood = ood_novelty(insts)
    if n_ood and novel / n_ood < OOD_NOVELTY_TARGET:
        problems.append(
            f"only {novel}/{n_ood} test_ood instances have a token program no train instance has"
        )
    splits = _splits_of({r["id"]: r["split"] for r in insts}, ids)
    now = _prompt_sets(splits)
    for k in PROMPT_SETS:
        if stored["prompts"][k] != now[k]:
            problems.append(f"the {k} prompts differ from the code's")
    counts = Counter(r["split"] for r in insts)
    for s in SPLITS:
        if stored["counts"][s] != counts[s]:
            problems.append(f"counts: {s} stored {stored['counts'][s]} != {counts[s]}")
    return problems


def hash_problems(
    records: Iterable[Mapping[str, Any]],
    version: int = RELEASE,
    *,
    release: Mapping[str, Any] | None = None,
) -> list[str]:
    """Rebuilt instances (:func:`compute_hashes` records) whose hashes differ from the
    stored ones (of ``release`` where given)."""
    rel = load_release(version) if release is None else release
    stored = {r["id"]: r for r in rel["instances"]}
    out = []
    for r in records:
        s = stored.get(r["id"])
        if s is None:
            out.append(f"{r['id']}: not in release v{version}")
            continue
        for key in ("cp_hash", "program_hash", "ops"):
            if key in s and key in r and s[key] != r[key]:
                out.append(f"{r['id']}: {key} stored {s[key]} != rebuilt {r[key]}")
    return out
