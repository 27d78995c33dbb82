"""Prompts: phrasings, the grammar check, and the test / validation / training draws."""

from __future__ import annotations

import hashlib
from collections import Counter

import pytest

from fold_env.tasks import get_category, instance_id, parse_instance_id
from fold_env.tasks.phrasing import DESCRIPTIONS
from fold_env.tasks.prompts import (
    DESCRIPTION_TEMPLATES,
    N_TEST_PROMPTS,
    N_VAL_PROMPTS,
    ORIENTATION_WORDS,
    TEMPLATES,
    TRAIN_PROMPTS_PER_INSTANCE,
    details_clause,
    grammar_problems,
    instance_prompts,
    training_prompts,
    validation_prompts,
)
from fold_env.tasks.prompts import test_prompts as draw_test_prompts
from fold_env.tasks.registry import CATEGORY_MODULES, PENDING_MODULES, all_categories
from fold_env.tasks.suite import SPLITS, list_instances
from fold_env.tasks.symmetry import SYMMETRY_NAMES
from fold_env.tasks.types import Category, Param

ALL_NAMES = (*CATEGORY_MODULES, *PENDING_MODULES)


def _category(name: str) -> Category:
    return get_category(name)


# ----------------------------------------------------------------------------- phrasings
@pytest.mark.parametrize("name", ALL_NAMES)
def test_every_phrasing_of_every_instance_is_grammatical(name: str) -> None:
    cat = _category(name)
    bad: list[str] = []
    texts: dict[str, str] = {}
    for setting in cat.settings():
        for g in SYMMETRY_NAMES:
            iid = instance_id(cat.name, setting, g)
            prompts = instance_prompts(cat, setting, g)
            assert [p.id for p in prompts] == [f"{iid}#{k}" for k in range(len(prompts))]
            assert all(p.instance == iid for p in prompts)
            assert len({p.text for p in prompts}) == len(prompts)
            for p in prompts:
                other = texts.setdefault(p.text, iid)
                assert other == iid, f"{p.text!r} names both {other} and {iid}"
                problems = grammar_problems(p.text)
                if problems:
                    bad.append(f"{p.id}: {p.text!r}: {problems}")
    assert not bad, f"{len(bad)} ungrammatical phrasings, e.g.\n" + "\n".join(bad[:20])


def test_no_two_instances_of_the_suite_share_a_text() -> None:
    owner: dict[bytes, str] = {}
    for cat in all_categories():
        for setting in cat.settings():
            for g in SYMMETRY_NAMES:
                for p in instance_prompts(cat, setting, g):
                    key = hashlib.blake2b(p.text.encode(), digest_size=12).digest()
                    assert owner.setdefault(key, p.instance) == p.instance, p.text


def test_phrasings_per_instance_cover_templates_nouns_and_descriptions() -> None:
    assert len(TEMPLATES) + len(DESCRIPTION_TEMPLATES) >= 12
    cat = _category("crane")
    setting = cat.settings()[0]
    prompts = instance_prompts(cat, setting, "rot180")
    most = len(cat.nouns) * (
        len(TEMPLATES) + len(DESCRIPTIONS["crane"]) * len(DESCRIPTION_TEMPLATES)
    )
    assert len(TEMPLATES) * len(cat.nouns) <= len(prompts) <= most
    texts = [p.text for p in prompts]
    for noun in cat.nouns:
        assert any(noun in t for t in texts)
    for desc in DESCRIPTIONS["crane"]:
        assert any(desc in t for t in texts)
    assert all(ORIENTATION_WORDS["rot180"] in t for t in texts)
    assert instance_prompts(cat, setting, "rot180") == prompts  # deterministic
    assert texts[0] == f"Fold a crane{details_clause(cat, setting, 'rot180')}."


def _toy(nouns: tuple[str, ...], *phrases: str) -> tuple[Category, dict]:
    params = tuple(
        Param(name=f"p{i}", values=(0, 1), words={1: phrase}) for i, phrase in enumerate(phrases)
    )
    cat = Category(
        name="toy",
        tier="simple",
        title="Toy",
        nouns=nouns,
        source="",
        final="flat",
        params=params,
        program=lambda setting: (),
    )
    return cat, {p.name: 1 for p in params}


def test_parameter_phrases_are_normalized_into_one_clause() -> None:
    cat, setting = _toy(
        ("heart", "paper heart"),
        "a wide heart",  # an adjective of the noun
        "with square lobes",
        "a long chin",  # a bare noun phrase joins the with list
        "two columns wide",  # a measure becomes "two columns"
        "without the side folds",
        "without a tail fin",
        "folded on the front only",  # clauses of their own
        "off centre",
    )
    assert details_clause(cat, setting, "rot180") == (
        " with square lobes, a long chin and two columns but without the side folds or a "
        "tail fin, folded on the front only, placed off centre, turned upside down"
    )
    texts = [p.text for p in instance_prompts(cat, setting, "identity")]
    assert texts[0].startswith("Fold a wide heart with square lobes, ")
    assert "Make a wide origami heart with " in texts[1]
    assert "Please fold a wide paper heart with " in texts[2]
    assert not any("paper paper" in t for t in texts)
    assert all(grammar_problems(t) == [] for t in texts)
    bare, _ = _toy(("crane",))
    assert [p.text for p in instance_prompts(bare, {}, "identity")][:2] == [
        "Fold a crane.",
        "Make an origami crane.",
    ]


def test_every_parameter_phrase_reads_well_in_a_prompt() -> None:
    """Each phrase of each parameter, alone and with an orientation, in every template."""
    bad = []
    for name in ALL_NAMES:
        cat = _category(name)
        for param in cat.params:
            for value, phrase in param.words.items():
                if not phrase:
                    continue
                setting = {p.name: p.values[0] for p in cat.params}
                setting[param.name] = value
                for g in ("identity", "flip_x"):
                    for p in instance_prompts(cat, setting, g):
                        if grammar_problems(p.text):
                            bad.append((phrase, p.text, grammar_problems(p.text)))
    assert not bad, bad[:10]


def test_nouns_and_descriptions_are_clean() -> None:
    owners: dict[str, str] = {}
    for name in ALL_NAMES:
        cat = _category(name)
        assert len(set(cat.nouns)) == len(cat.nouns)
        for noun in cat.nouns:
            words = noun.lower().split()
            assert "with" not in words and "without" not in words, noun
            assert owners.setdefault(noun.lower(), name) == name, f"{noun!r} in two categories"
        descs = DESCRIPTIONS[name]
        assert len(descs) >= 2
        for d in descs:
            assert d.split()[0] in ("a", "an", "the"), d
            assert "without" not in d.split() and d.split().count("with") <= 1, d
            assert not d.endswith((".", "!", "?")), d


# ----------------------------------------------------------------------------- grammar
@pytest.mark.parametrize(
    ("text", "problem"),
    [
        # the audit's four
        ("I would like a paper paper crane.", "doubled word 'paper paper'"),
        ("Fold a waterbomb with without the side folds.", "stacked 'with without'"),
        ("Fold an insect with mandibles with steep mandibles.", "two 'with' phrases"),
        ("Fold a Miura-ori with two columns wide.", "'with' before a measure"),
        # and the other rules
        ("Fold the the crane.", "doubled word"),
        ("Make a origami crane.", "wrong article"),
        ("Make an paper crane.", "wrong article"),
        ("Fold a crane with a with neck.", "stacked 'with a with'"),
        ("Fold a square twist with off centre.", "'with' before a clause"),
        ("Fold a waterbomb with folded on the front only.", "'with' before a clause"),
        ("Fold a fish with a big tail fin, without a tail fin.", "both 'with' and 'without'"),
        ("Fold a jumping frog with long back legs but without back legs.", "both 'with'"),
        ("Fold a crane with a low neck and a tall neck.", "two values of crane.neck"),
        ("Fold a cup with very low side flaps and low side flaps.", "two values of cup.reach"),
        ("Fold a crane, turned upside down, mirrored left to right.", "two values of orientation"),
        ("fold a crane.", "capital"),
        ("Fold a crane", "does not end"),
        ("Fold  a crane.", "double space"),
        ("Fold a crane , please.", "space before ','"),
        ("Fold a crane,please.", "no space after ','"),
        ("Fold a crane, , please.", "empty slot"),
    ],
)
def test_grammar_check_catches(text: str, problem: str) -> None:
    problems = grammar_problems(text)
    assert any(problem in p for p in problems), problems


@pytest.mark.parametrize(
    "text",
    [
        "Fold a crane.",
        "Fold a crane with a low neck.",
        "Make an origami orizuru with a low neck and a small head, turned upside down.",
        "Fold a house with narrow walls but without the centre crease, turned upside down.",
        "Fold a waterbomb without the side folds, folded on the front only.",
        "Could you make an origami crane, mirrored left to right, please?",
        "Fold a crane. It should look like a bird with long pointed wings, a thin neck and a tail.",
        "Let's make a wide paper heart with square lobes!",
    ],
)
def test_grammar_check_accepts(text: str) -> None:
    assert grammar_problems(text) == []


# ----------------------------------------------------------------------------- draws
@pytest.fixture(scope="module")
def splits() -> dict[str, list[str]]:
    return {s: list_instances(split=s) for s in SPLITS}


@pytest.fixture(scope="module")
def drawn(splits):
    return {
        "test": draw_test_prompts(splits),
        "val": validation_prompts(splits),
        "train": training_prompts(splits),
    }


def _check_draw(prompts, instances: list[str], n: int) -> None:
    assert len(prompts) == (n if instances else 0)
    assert len({p.id for p in prompts}) == len(prompts)
    assert {p.instance for p in prompts} <= set(instances)
    assert all(p.id.rsplit("#", 1)[0] == p.instance for p in prompts)
    per = Counter(p.instance for p in prompts)
    if len(instances) <= n:  # spread in rounds: everyone once, then everyone twice, ...
        assert set(per) == set(instances)
        assert max(per.values()) - min(per.values()) <= 1


def test_test_and_validation_prompts(splits, drawn) -> None:
    held_out = [*splits["test_iid"], *splits["test_ood"]]
    _check_draw(drawn["test"], held_out, N_TEST_PROMPTS)
    _check_draw(drawn["val"], splits["val"], N_VAL_PROMPTS)
    assert not {p.text for p in drawn["test"]} & {p.text for p in drawn["val"]}


def test_training_prompts_are_capped_and_disjoint_from_evaluation(splits, drawn) -> None:
    train = drawn["train"]
    per = Counter(p.instance for p in train)
    assert set(per) == set(splits["train"])
    assert max(per.values()) <= TRAIN_PROMPTS_PER_INSTANCE
    assert len({p.id for p in train}) == len(train)
    evaluation = {p.text for p in drawn["test"]} | {p.text for p in drawn["val"]}
    assert not evaluation & {p.text for p in train}


def test_drawn_prompts_are_phrasings_of_their_instance_and_grammatical(drawn) -> None:
    for which, prompts in drawn.items():
        assert all(grammar_problems(p.text) == [] for p in prompts), which
        for p in prompts[:: max(1, len(prompts) // 50)]:
            cat, setting, g = parse_instance_id(p.instance)
            assert p in instance_prompts(cat, setting, g)


def test_draws_are_deterministic_and_nested(splits, drawn) -> None:
    assert draw_test_prompts(splits, n=500) == drawn["test"][:500]
    assert validation_prompts(splits, n=100) == drawn["val"][:100]
    assert draw_test_prompts({}) == [] and training_prompts({}) == []


def test_training_filter_is_exact() -> None:
    cat = _category("crane")
    ids = [instance_id(cat.name, s, "identity") for s in cat.settings()[:3]]
    # An instance in both train and test gives no training prompt: all its texts are held out.
    both = {"train": ids[:2], "test_iid": ids[1:]}
    train = training_prompts(both)
    assert {p.instance for p in train} == {ids[0]}
    assert len(train) == TRAIN_PROMPTS_PER_INSTANCE
    assert training_prompts({"train": ids[:1]}, per_instance=3) == train[:3]
