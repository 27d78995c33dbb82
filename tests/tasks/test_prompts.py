"""Prompts: templates, deterministic ids, the test and validation sets."""

from __future__ import annotations

from fold_env.tasks import get_category, parse_instance_id
from fold_env.tasks import prompts as prompt_sets
from fold_env.tasks.prompts import N_TEST_PROMPTS, N_VAL_PROMPTS, TEMPLATES, instance_prompts
from fold_env.tasks.suite import instance_split


def test_phrasings_say_the_noun_the_words_and_the_orientation() -> None:
    cat = get_category("dog_face")
    setting = {"ear": 0.3, "tilt": 0.0, "chin": 0.3}
    prompts = instance_prompts(cat, setting, "flip_x")
    assert len(prompts) == len(TEMPLATES) * len(cat.nouns)
    assert len({p.text for p in prompts}) == len(prompts)
    first = prompts[0].text
    assert first.startswith("Fold a dog face with ")
    for w in cat.words(setting):
        assert w.removeprefix("with ") in first
    assert "mirrored left to right" in first
    assert all(p.id.split("#")[0] == p.instance for p in prompts)


def test_test_prompts_are_deterministic_and_come_from_held_out_instances() -> None:
    a, b = prompt_sets.test_prompts(), prompt_sets.test_prompts()
    assert [p.id for p in a] == [p.id for p in b]
    assert len(a) <= N_TEST_PROMPTS and len({p.id for p in a}) == len(a)
    for p in a[:: max(1, len(a) // 100)]:
        cat, setting, g = parse_instance_id(p.instance)
        assert instance_split(cat, setting, g) in ("test", "test_ood")
    val = prompt_sets.validation_prompts()
    assert [p.id for p in val] == [p.id for p in a[: len(val)]]
    assert len(val) == min(N_VAL_PROMPTS, len(a))
