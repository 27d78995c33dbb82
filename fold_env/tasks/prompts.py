"""Natural-language prompts for OrigamiCode instances (SPEC §6).

A prompt is a template filled with a category's noun and the instance's words: its
parameter phrases (``Param.words``, each read after "with": "big ears", "a long neck") and
its orientation (the symmetry), e.g. "Fold a dog face with big ears and a long chin,
mirrored left to right." Every instance has :data:`TEMPLATES` ×
``len(category.nouns)`` phrasings; each one has a stable id ``<instance id>#<k>``, so the
prompt → instance mapping is the id itself and never depends on a model.

The test prompts are :data:`N_TEST_PROMPTS` phrasings drawn from the instances of the
``test`` and ``test_ood`` splits by a seeded hash; the validation subset is the first
:data:`N_VAL_PROMPTS` of them in that order (the paper's 3,840 and 1,150).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass

from .build import instance_id
from .registry import all_categories
from .symmetry import SYMMETRY_NAMES
from .types import Category, Setting

__all__ = [
    "N_TEST_PROMPTS",
    "N_VAL_PROMPTS",
    "ORIENTATION_WORDS",
    "PROMPT_SEED",
    "TEMPLATES",
    "Prompt",
    "instance_prompts",
    "test_prompts",
    "validation_prompts",
]

#: Phrasings; ``{a}`` is the article for ``{noun}``, ``{details}`` the words (may be empty).
TEMPLATES: tuple[str, ...] = (
    "Fold {a} {noun}{details}.",
    "Make an origami {noun}{details}.",
    "Fold {a} {noun}{details}, from one square sheet.",
    "Origami {noun}{details}, please.",
    "I would like a paper {noun}{details}.",
    "Show me how to fold {a} {noun}{details}.",
)

#: How a prompt says the instance's orientation (the symmetry applied to the program).
ORIENTATION_WORDS: dict[str, str] = {
    "identity": "",
    "rot90": "turned a quarter turn to the left",
    "rot180": "turned upside down",
    "rot270": "turned a quarter turn to the right",
    "flip_x": "mirrored left to right",
    "flip_y": "mirrored top to bottom",
    "flip_diag": "mirrored across the diagonal",
    "flip_antidiag": "mirrored across the other diagonal",
}

N_TEST_PROMPTS = 3840
N_VAL_PROMPTS = 1150
PROMPT_SEED = 38401150


@dataclass(frozen=True)
class Prompt:
    id: str  # "<instance id>#<k>"
    instance: str
    text: str


def _article(noun: str) -> str:
    return "an" if noun[:1].lower() in "aeiou" else "a"


def _details(words: list[str], orientation: str) -> str:
    """ " with small ears and a long chin, mirrored left to right" (one "with" at the front)."""
    phrases = [w.removeprefix("with ") for w in words]
    out = ""
    if phrases:
        joined = (
            phrases[0] if len(phrases) == 1 else ", ".join(phrases[:-1]) + " and " + phrases[-1]
        )
        out = " with " + joined
    if orientation:
        out += ", " + orientation
    return out


def instance_prompts(category: Category, setting: Setting, symmetry: str) -> list[Prompt]:
    """Every phrasing of one instance, in a fixed order."""
    iid = instance_id(category.name, setting, symmetry)
    words = category.words(setting)
    details = _details(words, ORIENTATION_WORDS[symmetry])
    out = []
    k = 0
    for noun in category.nouns:
        for t in TEMPLATES:
            text = t.format(a=_article(noun), noun=noun, details=details)
            out.append(Prompt(id=f"{iid}#{k}", instance=iid, text=text))
            k += 1
    return out


def _rank(prompt_id: str) -> bytes:
    return hashlib.sha256(f"{PROMPT_SEED}:{prompt_id}".encode()).digest()


def _phrasings(splits, names) -> list[Prompt]:
    out = []
    for name in names:
        for iid in splits.get(name, ()):
            from .suite import parse_instance_id

            cat, setting, g = parse_instance_id(iid)
            out.extend(instance_prompts(cat, setting, g))
    return out


def test_prompts(splits, n: int = N_TEST_PROMPTS) -> list[Prompt]:
    pool = _phrasings(splits, ("test_iid", "test_ood"))
    pool.sort(key=lambda p: _rank(p.id))
    return pool[:n]


def validation_prompts(splits, n: int = N_VAL_PROMPTS) -> list[Prompt]:
    pool = _phrasings(splits, ("val",))
    pool.sort(key=lambda p: _rank(p.id))
    return pool[:n]


def training_prompts(splits) -> list[Prompt]:
    return _phrasings(splits, ("train",))
