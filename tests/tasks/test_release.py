"""The OrigamiCode release: splits by crease pattern, structural OOD, hashes that are true.

The shipped release stores, per instance, its split and the hashes the split was computed
from. These tests check SPEC §6 from those hashes (no leak, no shared pattern, novel OOD
programs, the prompt counts), that the stored splits are what the hashes assign, and —
rebuilding a seeded sample — that the stored hashes are the instances' real ones.
"""

from __future__ import annotations

import copy
import random
from collections import Counter

import pytest

from fold_env.cp.canonical import SYMMETRIES, apply_symmetry
from fold_env.cp.pattern import CreasePattern
from fold_env.tasks import SPLITS, all_categories, list_instances
from fold_env.tasks.release import (
    OOD_NOVELTY_TARGET,
    check_release,
    compute_hashes,
    hash_problems,
    leakage,
    load_prompts,
    load_release,
    ood_novelty,
)
from fold_env.tasks.splits import InstanceHashes, SplitError, assign_splits, cp_geometry_hash


@pytest.fixture(scope="module")
def release() -> dict:
    return load_release()


def test_the_shipped_release_agrees_with_the_code(release: dict) -> None:
    assert check_release(release=release) == []


def test_no_evaluation_instance_shares_a_crease_pattern_with_train(release: dict) -> None:
    insts = release["instances"]
    assert leakage(insts) == {
        "eval_sharing_train_cp": 0,
        "cp_in_two_categories": 0,
        "cp_in_two_splits": 0,
    }
    # The same, counted directly: every CP hash lives in one split and one category.
    splits_of: dict[str, set[str]] = {}
    cats_of: dict[str, set[str]] = {}
    for r in insts:
        splits_of.setdefault(r["cp_hash"], set()).add(r["split"])
        cats_of.setdefault(r["cp_hash"], set()).add(r["category"])
    assert all(len(s) == 1 for s in splits_of.values())
    assert all(len(c) == 1 for c in cats_of.values())


def test_test_ood_programs_are_new_and_ood_is_the_structural_holdout(release: dict) -> None:
    novel, n = ood_novelty(release["instances"])
    assert n > 0 and novel / n >= OOD_NOVELTY_TARGET
    for r in release["instances"]:
        if r["ood"]:
            assert r["split"] == "test_ood"
    # Every category is trained, validated, tested IID and tested OOD.
    per_cat = Counter((r["category"], r["split"]) for r in release["instances"])
    for cat in all_categories():
        for s in SPLITS:
            assert per_cat[(cat.name, s)] > 0, (cat.name, s)


def test_suite_size_and_prompt_counts(release: dict) -> None:
    cats = all_categories()
    assert len(cats) == 25
    assert Counter(c.tier for c in cats) == {"simple": 10, "intermediate": 10, "complex": 5}
    assert len(release["instances"]) >= 5760
    test, val, train = (load_prompts(k) for k in ("test", "val", "train"))
    assert len(test) == 3840 and len(val) == 1150 and train
    split = {r["id"]: r["split"] for r in release["instances"]}
    assert {split[p.instance] for p in test} <= {"test_iid", "test_ood"}
    assert {split[p.instance] for p in val} == {"val"}
    assert {split[p.instance] for p in train} == {"train"}
    assert not {p.text for p in test} & {p.text for p in train}
    assert not {p.instance for p in val} & {p.instance for p in test}


def test_stored_hashes_are_true_for_a_seeded_sample(release: dict) -> None:
    ids = list_instances()
    sample = random.Random(17).sample(ids, 12)
    records = list(compute_hashes(sample))
    assert [r["id"] for r in records] == sample
    assert hash_problems(records, release=release) == []


def test_every_traditional_move_occurs_in_the_expert_programs(release: dict) -> None:
    # The count over every expert program (each instance's op counts, stored by the
    # release and checked against rebuilt instances by the sample above and by
    # `learn2fold tasks verify`): each named move occurs, and every crane has two petals.
    total = Counter()
    for r in release["instances"]:
        total.update(r["ops"])
    for op in ("squash", "petal", "sink", "rabbit_ear", "outside_reverse", "inside_reverse"):
        assert total[op] > 0, op
    cranes = [r["ops"] for r in release["instances"] if r["category"] == "crane"]
    assert cranes and all(ops.get("petal") == 2 for ops in cranes)
    assert all(sum(r["ops"].values()) == r["steps"] for r in release["instances"])


def test_a_changed_op_under_the_same_id_is_caught(release: dict) -> None:
    rel = copy.deepcopy(release)
    rel["instances"][0]["ops"] = {"collapse": 99}
    (record,) = compute_hashes([rel["instances"][0]["id"]])
    assert any("ops" in p for p in hash_problems([record], release=rel))


def test_a_geometry_change_under_the_same_id_is_caught(release: dict) -> None:
    tampered = copy.deepcopy(release)
    row = next(r for r in tampered["instances"] if r["category"] == "dog_face")
    rebuilt = list(compute_hashes([row["id"]]))
    assert hash_problems(rebuilt, release=tampered) == []
    row["cp_hash"] = "0" * 32
    assert any("cp_hash" in p for p in hash_problems(rebuilt, release=tampered))
    # The split check sees it too: the instance now forms a group of its own.
    assert check_release(release=tampered) != []


def test_a_moved_instance_is_caught(release: dict) -> None:
    tampered = copy.deepcopy(release)
    row = next(r for r in tampered["instances"] if r["split"] == "test_iid")
    row["split"] = "train"
    problems = check_release(release=tampered)
    assert any("not in the split their hashes assign" in p for p in problems)


# ----------------------------------------------------------------------------- hashes
def _square(extra: list[tuple[tuple[float, float], tuple[float, float]]]) -> CreasePattern:
    from fold_env.cp.io.soup import cp_from_segments

    outline = [((0, 0), (1, 0)), ((1, 0), (1, 1)), ((1, 1), (0, 1)), ((0, 1), (0, 0))]
    return cp_from_segments(outline + extra, ["B"] * 4 + ["V"] * len(extra))


def test_cp_hash_is_the_same_for_every_orientation_and_ignores_labels() -> None:
    cp = _square([((0, 0), (1, 1)), ((0.25, 0), (0.25, 1))])
    h = cp_geometry_hash(cp)
    assert {cp_geometry_hash(apply_symmetry(cp, g)) for g in SYMMETRIES} == {h}
    relabelled = cp.replace(edges_assignment=["M" if a == "V" else a for a in cp.edges_assignment])
    assert cp_geometry_hash(relabelled) == h
    other = _square([((0, 0), (1, 1)), ((0.3, 0), (0.3, 1))])
    assert cp_geometry_hash(other) != h


def test_assign_splits_keeps_groups_whole_and_refuses_shared_patterns() -> None:
    recs = [
        InstanceHashes(f"c/s{k}/{g}", "c", k == 0, f"h{k}")
        for k in range(40)
        for g in ("identity", "rot90")
    ]
    recs.append(InstanceHashes("c/dup/identity", "c", False, "h5"))  # another setting, same CP
    m = assign_splits(recs)
    assert assign_splits(list(reversed(recs))) == m
    by_hash: dict[str, set[str]] = {}
    for r in recs:
        by_hash.setdefault(r.cp_hash, set()).add(m[r.id])
    assert all(len(s) == 1 for s in by_hash.values())
    assert m["c/s0/identity"] == "test_ood"
    sizes = Counter(m[r.id] for r in recs if r.id.endswith("identity"))
    assert sizes["val"] == 4 and sizes["test_iid"] == 6
    with pytest.raises(SplitError, match="two categories"):
        assign_splits([*recs, InstanceHashes("d/x/identity", "d", False, "h3")])


def test_hash_of_a_mirror_image_pattern_equals_the_original() -> None:
    cp = _square([((0.1, 0), (0.6, 1))])
    assert cp_geometry_hash(apply_symmetry(cp, "flip_x")) == cp_geometry_hash(cp)
