"""Natural-language prompts for OrigamiCode instances (SPEC §6).

**A prompt** asks for one instance (category, parameter setting, symmetry) in English. It is
a template filled with three things:

* a *noun* of the category (``Category.nouns``: "crane", "paper crane", "orizuru"), with
  its article, and "paper" or "origami" in front where the template wants it and the noun
  does not say so already ("a paper crane", never "a paper paper crane");
* the *details*: the setting's parameter phrases (``Param.words``) and the orientation
  (:data:`ORIENTATION_WORDS`, empty for the identity), normalized into one clause (below);
* for the description templates, a *description of the finished shape*
  (:mod:`.phrasing`: "a bird with long pointed wings, a thin neck and a tail").

**Templates.** :data:`TEMPLATES` (imperatives, requests, questions, goals) take the noun and
the details; :data:`DESCRIPTION_TEMPLATES` add a sentence with a description. An
instance's phrasings are, noun by noun, one per template and then one per description ×
description template, with repeats removed (a noun that already says "paper" makes two
templates read the same): 42 to 72 per instance in the current catalog. Phrasing ``k`` (from 0, in that order)
has the id ``<instance id>#<k>``.

**Prompt → instance.** The id names the instance (``crane/neck=0.4,.../rot90#17``): the
mapping never depends on a model or on the text. The texts are also unambiguous: two
instances never share a text (a test checks every phrasing of the suite).

**Details.** Each parameter phrase is sorted into one of four kinds
(:data:`PHRASE_OVERRIDES` first, then these rules):

* "with ..." → the *with* list; "without ..." → the *without* list;
* "N columns wide" (a number, a unit, wide/long/tall/high/deep) → *with* "N columns";
* "a/an ... <the category's own noun>" ("a wide heart", "a low house") → an *adjective*
  put before the noun ("a wide heart", "a low cottage");
* a phrase that starts with a preposition or a participle followed by one ("off centre",
  "folded on the front only", "starting from the book folds", "crossed by two horizontal
  pleats") → a *clause* of its own;
* anything else, a noun phrase bare or with an article ("a long chin", "big ears"),
  → the *with* list.

The details then read: ``<adjectives> <noun> with A, B and C but without D or E, <clause>,
<clause>, <orientation>``, e.g. "Fold a house with narrow walls but without the centre
crease, turned upside down."

**Which prompts.** Every draw is deterministic by :data:`PROMPT_SEED` (a SHA-256 of the seed,
a purpose and an id orders everything):

* :func:`test_prompts`: :data:`N_TEST_PROMPTS` from the instances of ``test_iid`` and
  ``test_ood``, in rounds: the instances in a seeded order, one phrasing each per round
  (each instance's phrasings in a seeded order), until there are ``n``: every test
  instance gets a prompt when ``n`` is at least their number, no instance gets more than
  one prompt more than another, and a smaller ``n`` gives a prefix of the same list;
* :func:`validation_prompts`: :data:`N_VAL_PROMPTS` from ``val`` alone, the same way;
* :func:`training_prompts`: up to :data:`TRAIN_PROMPTS_PER_INSTANCE` phrasings of each
  ``train`` instance, in a seeded order, leaving out every text that any phrasing of a
  ``val``, ``test_iid`` or ``test_ood`` instance has (so no training text equals a test or
  validation text, whatever ``n`` those were drawn with).

**Grammar.** :func:`grammar_problems` says what is wrong with a text (an empty list when
nothing is): it starts with a capital and ends with ".", "!" or "?"; no double spaces, no
space before punctuation and none missing after it, no empty comma slots (", ,"); no word
twice in a row ("paper paper", "the the"); "a"/"an" agree with the next word; no "with"
directly before "with"/"without" (also "with a with") and no two "with" phrases stacked
in one clause ("insect with mandibles with steep mandibles"); an item of a "with" list is
a noun phrase (not "with two columns wide", "with off centre", "with folded on the front
only"); no contradiction: the same thing "with" and "without" ("with a big tail fin,
without a tail fin"), two values of one parameter (any category's phrases, as the details
render them, matched longest first: "a low neck" and "a tall neck"), or two orientations.
"""

from __future__ import annotations

import hashlib
import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache

from .build import instance_id
from .phrasing import descriptions
from .registry import CATEGORY_MODULES, PENDING_MODULES, all_categories, get_category
from .symmetry import SYMMETRY_NAMES
from .types import Category, Setting

__all__ = [
    "DESCRIPTION_TEMPLATES",
    "N_TEST_PROMPTS",
    "N_VAL_PROMPTS",
    "ORIENTATION_WORDS",
    "PHRASE_OVERRIDES",
    "PROMPT_SEED",
    "TEMPLATES",
    "TRAIN_PROMPTS_PER_INSTANCE",
    "Prompt",
    "details_clause",
    "grammar_problems",
    "instance_prompts",
    "test_prompts",
    "training_prompts",
    "validation_prompts",
]

#: Phrasings of the noun and the details. ``{np}`` is the noun phrase with its article
#: ("a crane", "a wide heart"), ``{np_paper}`` / ``{np_origami}`` the same with "paper" /
#: "origami" before the noun unless it says "paper" or "origami" already, ``{Np_paper}``
#: that one capitalized; ``{details}`` is the details clause (may be empty), which always
#: ends the sentence or comes before ", please".
TEMPLATES: tuple[str, ...] = (
    "Fold {np}{details}.",
    "Make {np_origami}{details}.",
    "Please fold {np_paper}{details}.",
    "I would like {np_paper}{details}.",
    "Can you fold {np}{details}?",
    "Could you make {np_origami}{details}, please?",
    "Show me how to fold {np}{details}.",
    "From one square sheet, fold {np}{details}.",
    "How do I fold {np}{details}?",
    "Turn a square of paper into {np}{details}.",
    "The goal is {np_origami}{details}.",
    "Your task: fold {np}{details}.",
    "Let's make {np_paper}{details}!",
    "{Np_paper}{details}, please.",
    "Starting from a blank square, make {np}{details}.",
    "Fold the square into {np}{details}.",
)

#: Phrasings that also describe the finished shape: ``{desc}`` is one of the category's
#: descriptions (:mod:`.phrasing`).
DESCRIPTION_TEMPLATES: tuple[str, ...] = (
    "Fold {np}{details}. It should look like {desc}.",
    "Make {np_origami}{details}. The finished model is {desc}.",
    "Picture {desc}. Now fold {np}{details}.",
    "I want {desc}: please fold {np_paper}{details}.",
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
#: At most this many training prompts per train instance (the release stores them all).
TRAIN_PROMPTS_PER_INSTANCE = 8
PROMPT_SEED = 20260603

#: Parameter phrases that the rules below would read badly: phrase → (kind, text), kind
#: one of "with", "without", "clause", "adjective".
PHRASE_OVERRIDES: dict[str, tuple[str, str]] = {
    "ears turned out": ("with", "the ears turned out"),
    "ears turned in": ("with", "the ears turned in"),
    "off centre": ("clause", "placed off centre"),
    "towards a corner": ("clause", "placed towards a corner"),
    "the horizontal pleats facing down": ("clause", "with the horizontal pleating facing down"),
}

_KINDS = ("with", "without", "clause", "adjective")
_NUMBER = r"(?:one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|\d+)"
_MEASURE = re.compile(rf"^({_NUMBER}) (\w+) (?:wide|long|tall|high|deep|across)$", re.I)
#: Words that make a phrase an adverbial clause when they start it (or follow its first
#: word when that is a participle): "off centre", "folded on the front only".
_PREPOSITIONS = frozenset(
    "about above across after against along around at before behind below beneath beside "
    "between beyond by down from in inside into near of off on onto out outside over past "
    "through to toward towards under until up upon upside within".split()
)
_PARTICIPLE_FOLLOWERS = _PREPOSITIONS | {"left", "right", "a", "an", "the", "back", "flat"}


@dataclass(frozen=True)
class Prompt:
    id: str  # "<instance id>#<k>"
    instance: str
    text: str


# ----------------------------------------------------------------------------- phrasing
def _is_participle(word: str) -> bool:
    return len(word) > 4 and word.endswith(("ed", "ing"))


def _classify(phrase: str, heads: frozenset[str]) -> tuple[str, str]:
    """(kind, text) of one parameter phrase; ``heads`` are the last words of the nouns."""
    phrase = " ".join(phrase.split()).rstrip(".,")
    if phrase in PHRASE_OVERRIDES:
        return PHRASE_OVERRIDES[phrase]
    for kind in ("without", "with"):
        if phrase.startswith(kind + " "):
            return kind, phrase[len(kind) + 1 :]
    m = _MEASURE.match(phrase)
    if m:
        return "with", f"{m.group(1)} {m.group(2)}"
    words = phrase.split()
    first = words[0].lower()
    if first in ("a", "an") and len(words) >= 3 and words[-1].lower() in heads:
        return "adjective", " ".join(words[1:-1])
    if first in _PREPOSITIONS or (
        _is_participle(first) and len(words) > 1 and words[1].lower() in _PARTICIPLE_FOLLOWERS
    ):
        return "clause", phrase
    return "with", phrase


def _heads(category: Category) -> frozenset[str]:
    return frozenset(n.split()[-1].lower() for n in category.nouns)


def _pieces(category: Category, setting: Setting) -> list[tuple[str, str]]:
    heads = _heads(category)
    out = []
    for p in category.params:
        phrase = p.words.get(setting[p.name], "")
        if phrase:
            out.append(_classify(phrase, heads))
    return out


def _join(items: Sequence[str], conj: str) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + f" {conj} " + items[-1]


def _details(pieces: Sequence[tuple[str, str]], orientation: str) -> str:
    w = [t for k, t in pieces if k == "with"]
    wo = [t for k, t in pieces if k == "without"]
    out = ""
    if w:
        out += " with " + _join(w, "and")
    if wo:
        out += (" but without " if w else " without ") + _join(wo, "or")
    for k, t in pieces:
        if k == "clause":
            out += ", " + t
    if orientation:
        out += ", " + orientation
    return out


def details_clause(category: Category, setting: Setting, symmetry: str) -> str:
    """What follows the noun: " with big ears and a long chin, mirrored left to right"."""
    return _details(_pieces(category, setting), ORIENTATION_WORDS[symmetry])


def _article(word: str) -> str:
    w = word.lower()
    if w.startswith(("one", "uni", "use", "usu", "eu")):
        return "a"
    return "an" if w[:1] in "aeiou" else "a"


def _np(adjectives: Sequence[str], noun: str, modifier: str = "") -> str:
    """The noun phrase with its article: "a wide paper heart"."""
    words = noun.lower().replace("-", " ").split()
    mod = [modifier] if modifier and "paper" not in words and "origami" not in words else []
    phrase = " ".join([*adjectives, *mod, noun])
    return f"{_article(phrase)} {phrase}"


def _fill(template: str, nps: Mapping[str, str], details: str, desc: str = "") -> str:
    return template.format(**nps, details=details, desc=desc)


def instance_prompts(category: Category, setting: Setting, symmetry: str) -> list[Prompt]:
    """Every phrasing of one instance, in a fixed order, repeats removed (ids ``#0``, ...)."""
    iid = instance_id(category.name, setting, symmetry)
    pieces = _pieces(category, setting)
    adjectives = [t for k, t in pieces if k == "adjective"]
    details = _details(pieces, ORIENTATION_WORDS[symmetry])
    texts: list[str] = []
    for noun in category.nouns:
        paper = _np(adjectives, noun, "paper")
        nps = {
            "np": _np(adjectives, noun),
            "np_paper": paper,
            "np_origami": _np(adjectives, noun, "origami"),
            "Np_paper": paper[:1].upper() + paper[1:],
        }
        texts.extend(_fill(t, nps, details) for t in TEMPLATES)
        for desc in descriptions(category.name):
            texts.extend(_fill(t, nps, details, desc) for t in DESCRIPTION_TEMPLATES)
    unique = list(dict.fromkeys(texts))
    return [Prompt(id=f"{iid}#{k}", instance=iid, text=t) for k, t in enumerate(unique)]


# ----------------------------------------------------------------------------- drawing
def _rank(purpose: str, key: str) -> bytes:
    return hashlib.sha256(f"{PROMPT_SEED}:{purpose}:{key}".encode()).digest()


@cache
def _instances_of(name: str) -> dict[str, tuple[Category, dict, str]]:
    cat = get_category(name)
    return {
        instance_id(cat.name, s, g): (cat, s, g) for s in cat.settings() for g in SYMMETRY_NAMES
    }


def _phrasings(iid: str) -> list[Prompt]:
    try:
        cat, setting, g = _instances_of(iid.split("/", 1)[0])[iid]
    except KeyError:
        raise KeyError(f"no instance {iid!r} in the registry") from None
    return instance_prompts(cat, setting, g)


def _ids(splits: Mapping[str, Sequence[str]], names: Iterable[str]) -> list[str]:
    return list(dict.fromkeys(i for name in names for i in splits.get(name, ())))


def _draw(ids: Sequence[str], n: int, purpose: str) -> list[Prompt]:
    """``n`` prompts in rounds over ``ids`` (seeded instance order, seeded phrasing order)."""
    order = sorted(ids, key=lambda i: _rank(purpose, i))
    queues = {i: sorted(_phrasings(i), key=lambda p: _rank(purpose, p.id)) for i in order}
    out: list[Prompt] = []
    r = 0
    while len(out) < n:
        row = [queues[i][r] for i in order if r < len(queues[i])]
        if not row:
            break
        out.extend(row[: n - len(out)])
        r += 1
    return out


def test_prompts(splits: Mapping[str, Sequence[str]], n: int = N_TEST_PROMPTS) -> list[Prompt]:
    """``n`` test prompts from the instances of ``test_iid`` and ``test_ood``."""
    return _draw(_ids(splits, ("test_iid", "test_ood")), n, "test")


def validation_prompts(splits: Mapping[str, Sequence[str]], n: int = N_VAL_PROMPTS) -> list[Prompt]:
    """``n`` validation prompts from the instances of ``val``."""
    return _draw(_ids(splits, ("val",)), n, "val")


def training_prompts(
    splits: Mapping[str, Sequence[str]], per_instance: int = TRAIN_PROMPTS_PER_INSTANCE
) -> list[Prompt]:
    """Up to ``per_instance`` prompts of each ``train`` instance (in the order given), none
    with the text of any phrasing of a ``val``, ``test_iid`` or ``test_ood`` instance."""
    held_out = {
        p.text for i in _ids(splits, ("val", "test_iid", "test_ood")) for p in _phrasings(i)
    }
    out: list[Prompt] = []
    for iid in _ids(splits, ("train",)):
        phrasings = sorted(_phrasings(iid), key=lambda p: _rank("train", p.id))
        out.extend([p for p in phrasings if p.text not in held_out][:per_instance])
    return out


# ----------------------------------------------------------------------------- grammar
_PUNCTUATION = re.compile(r"([,.!?;:—])")
_WITH_WITH = re.compile(r"\bwith(?:out)?\s+(?:(?:a|an|the)\s+)?with(?:out)?\b", re.I)
_WITH = re.compile(r"\b(with|without)\b", re.I)
_CLAUSE_END = re.compile(r"[,.!?:;—]")
_AND_OR_BUT = re.compile(r"\b(?:and|or|but)\b", re.I)
_LIST_END = re.compile(r"[.!?:;—]|\b(?:with|without|but)\b", re.I)
_CONJ = re.compile(r"\s(?:and|or)\s")
_TOKEN = re.compile(r"[a-z][a-z'-]*")


def _clause_like(words: Sequence[str]) -> bool:
    first = words[0].lower()
    return first in _PREPOSITIONS or (
        _is_participle(first) and len(words) > 1 and words[1].lower() in _PARTICIPLE_FOLLOWERS
    )


def _list_items(text: str) -> list[tuple[str, list[str]]]:
    """Each "with"/"without" list of ``text`` and its items ("A, B and C"; "A or B").

    A list runs over commas up to the part with its "and"/"or" (with none, it is its first
    part), and ends at a part that starts like a clause, at a "with", "without" or "but",
    and at the end of a sentence.
    """
    out = []
    for m in _WITH.finditer(text):
        rest = text[m.end() :]
        end = _LIST_END.search(rest)
        parts = [p.strip() for p in (rest[: end.start()] if end else rest).split(",")]
        last = 0
        for j, part in enumerate(parts):
            if j and part and _clause_like(part.split()):
                break
            if _CONJ.search(part):
                last = j
                break
        items = [x.strip() for part in parts[: last + 1] for x in _CONJ.split(part)]
        out.append((m.group(1).lower(), [x for x in items if x]))
    return out


def _head(item: str) -> str:
    """The last word of a list item, singular: "back legs" → "leg"."""
    word = item.split()[-1].lower().strip("'")
    return word[:-1] if len(word) > 3 and word.endswith("s") and not word.endswith("ss") else word


@lru_cache(maxsize=65536)
def _with_problems(tail: str) -> tuple[str, ...]:
    """The problems of the "with" phrases of a text from its first "with" on (what they say
    depends only on what follows them)."""
    out = [f"stacked {m.group(0)!r}" for m in _WITH_WITH.finditer(tail)]
    for clause in _CLAUSE_END.split(tail):
        withs = list(_WITH.finditer(clause))
        for a, b in itertools.pairwise(withs):
            between = clause[a.end() : b.start()]
            if between.strip() and not _AND_OR_BUT.search(between):
                out.append(f"two 'with' phrases in one clause: {clause.strip()!r}")
    heads: dict[str, set[str]] = {"with": set(), "without": set()}
    for kind, items in _list_items(tail):
        for item in items:
            if _clause_like(item.split()):
                out.append(f"'{kind}' before a clause, not a noun phrase: {kind} {item!r}")
            elif _MEASURE.match(item):
                out.append(f"'{kind}' before a measure, not a noun phrase: {kind} {item!r}")
            heads[kind].add(_head(item))
    out.extend(f"both 'with' and 'without' {h!r}" for h in sorted(heads["with"] & heads["without"]))
    return tuple(out)


@cache
def _value_phrases() -> tuple[dict[str, list[tuple[str, ...]]], dict[str, dict]]:
    """Every rendered parameter phrase of two words or more and every orientation: the
    phrases as word tuples keyed by their first two words ("a low"), longest first, and
    what each says: ``{(category, parameter): {value, ...}}``."""
    table: dict[str, dict[tuple[str, str], set[str]]] = {}
    cats = {c.name: c for c in all_categories()}
    for name in (*CATEGORY_MODULES, *PENDING_MODULES):
        cat = cats.get(name) or get_category(name)
        heads = _heads(cat)
        for p in cat.params:
            for v, phrase in p.words.items():
                if not phrase:
                    continue
                kind, text = _classify(phrase, heads)
                words = _TOKEN.findall(text.lower())
                if kind != "adjective" and len(words) >= 2:
                    says = table.setdefault(" ".join(words), {})
                    says.setdefault((cat.name, p.name), set()).add(repr(v))
    for g, text in ORIENTATION_WORDS.items():
        if text:
            table.setdefault(text, {}).setdefault(("", "orientation"), set()).add(g)
    by_start: dict[str, list[tuple[str, ...]]] = {}
    for phrase in sorted(table, key=lambda x: len(x.split()), reverse=True):
        words = tuple(phrase.split())
        by_start.setdefault(" ".join(words[:2]), []).append(words)
    return by_start, table


@lru_cache(maxsize=1 << 17)
def _segment_facts(segment: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """One stretch between punctuation marks: its word problems (a word twice in a row, a
    wrong "a"/"an") and the parameter phrases it says, longest first, none inside another."""
    problems = []
    tokens = segment.split()
    for a, b in itertools.pairwise(tokens):
        la, lb = a.lower(), b.lower()
        if la == lb and la.isalpha():
            problems.append(f"doubled word {a + ' ' + b!r}")
        elif la in ("a", "an") and lb[:1].isalpha():
            if la != _article(lb) and not (la == "an" and lb.startswith("hour")):
                problems.append(f"wrong article: {a + ' ' + b!r}")
    by_start = _value_phrases()[0]
    words = _TOKEN.findall(segment.lower())
    found: list[str] = []
    i, n = 0, len(words) - 1
    while i < n:
        for phrase in by_start.get(words[i] + " " + words[i + 1], ()):
            if tuple(words[i : i + len(phrase)]) == phrase:
                found.append(" ".join(phrase))
                i += len(phrase) - 1
                break
        i += 1
    return tuple(problems), tuple(found)


@lru_cache(maxsize=1 << 16)
def _contradictions(found: tuple[str, ...]) -> tuple[str, ...]:
    """Two values of one parameter (or two orientations) among the phrases found."""
    if len(found) < 2:
        return ()
    table = _value_phrases()[1]
    seen: dict[tuple[str, str], list[tuple[str, set[str]]]] = {}
    for phrase in found:
        for key, values in table[phrase].items():
            seen.setdefault(key, []).append((phrase, values))
    clashes: dict[tuple[str, ...], list[str]] = {}
    for (cat, param), hits in seen.items():
        if len(hits) > 1 and not set.intersection(*(v for _, v in hits)):
            name = "orientation" if param == "orientation" else f"{cat}.{param}"
            clashes.setdefault(tuple(p for p, _ in hits), []).append(name)
    return tuple(
        f"two values of {', '.join(names)}: " + " / ".join(repr(p) for p in phrases)
        for phrases, names in clashes.items()
    )


def grammar_problems(text: str) -> list[str]:
    """What is wrong with a prompt's text (empty when nothing is); see the module doc."""
    t = text.strip()
    if not t:
        return ["empty text"]
    out = []
    if text != t:
        out.append("leading or trailing space")
    if not t[0].isupper():
        out.append("does not start with a capital letter")
    if t[-1] not in ".!?":
        out.append("does not end with '.', '!' or '?'")
    if "  " in t:
        out.append("double space")
    pieces = _PUNCTUATION.split(t)  # segment, mark, segment, mark, ..., segment
    found: list[str] = []
    for k in range(0, len(pieces), 2):
        segment = pieces[k]
        if k + 1 < len(pieces):  # a mark follows
            mark = pieces[k + 1]
            if segment[-1:].isspace() and mark != "—":
                out.append(f"space before {mark!r}")
            if k and not segment.strip() and pieces[k - 1] in ",;:":
                out.append(f"an empty slot between {pieces[k - 1]!r} and {mark!r}")
        if k and segment[:1].isalpha() and pieces[k - 1] != "—":
            out.append(f"no space after {pieces[k - 1]!r}")
        problems, phrases = _segment_facts(segment)
        out.extend(problems)
        found.extend(phrases)
    if pieces[0] == "" and len(pieces) > 1:
        out.append(f"starts with {pieces[1]!r}")
    first = t.lower().find("with")
    if first >= 0:
        out.extend(_with_problems(t[first:]))
    out.extend(_contradictions(tuple(found)))
    return out
