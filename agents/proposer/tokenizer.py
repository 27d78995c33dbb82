"""A word-level tokenizer for goal prompts, built from the released training prompts.

Why word level (and not bytes or a downloaded BPE): the prompts are short, templated English
(``fold_env.tasks.prompts``) over a small closed vocabulary of a few hundred words, so a word
vocabulary gives short sequences (about 20–40 tokens where bytes would give 100–200, and
attention cost grows with the square), needs no download, and every word the test prompts
use is one the training prompts use too (measured in ``docs/design/proposer.md``); a word
never seen in training maps to ``<unk>``. The vocabulary is a JSON file shipped in the
package (``agents/proposer/checkpoints/tokenizer.json``), built only from the *training*
prompts so that no evaluation text leaks into the model.

Normalization: lower case; words are runs of letters and digits (with an inner apostrophe
or decimal point: ``dog's``, ``0.5``); every other non-space character is its own token.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

__all__ = ["PAD", "UNK", "WordTokenizer"]

PAD, UNK = "<pad>", "<unk>"
_TOKEN = re.compile(r"[a-z0-9]+(?:['.][a-z0-9]+)*|[^\sa-z0-9]")


class WordTokenizer:
    """Words ↔ ids. Id 0 is ``<pad>``, id 1 ``<unk>``; the rest by descending frequency."""

    def __init__(self, words: Iterable[str], max_len: int = 64) -> None:
        self.words: list[str] = [PAD, UNK, *(w for w in words if w not in (PAD, UNK))]
        self.index = {w: i for i, w in enumerate(self.words)}
        self.max_len = max_len

    def __len__(self) -> int:
        return len(self.words)

    @staticmethod
    def split(text: str) -> list[str]:
        """The normalized word tokens of a text."""
        return _TOKEN.findall(text.lower())

    def encode(self, text: str) -> list[int]:
        """Token ids of ``text``, cut to ``max_len`` (unknown words → ``<unk>``)."""
        unk = self.index[UNK]
        return [self.index.get(w, unk) for w in self.split(text)][: self.max_len]

    def decode(self, ids: Iterable[int]) -> str:
        return " ".join(self.words[i] for i in ids if i != 0)

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 1, max_len: int = 64) -> WordTokenizer:
        """The vocabulary of ``texts``: words seen at least ``min_count`` times, most
        frequent first (ties alphabetical, so the file is reproducible)."""
        counts = Counter(w for t in texts for w in cls.split(t))
        words = sorted(
            (w for w, c in counts.items() if c >= min_count), key=lambda w: (-counts[w], w)
        )
        return cls(words, max_len=max_len)

    def to_json(self) -> str:
        return json.dumps({"kind": "word", "max_len": self.max_len, "words": self.words}, indent=0)

    def save(self, path: str | Path) -> None:
        from fold_env.cp.io.atomic import atomic_write_text

        atomic_write_text(Path(path), self.to_json() + "\n")

    @classmethod
    def from_dict(cls, data: dict) -> WordTokenizer:
        if data.get("kind") != "word" or not isinstance(data.get("words"), list):
            raise ValueError("not a word tokenizer file (expected kind 'word' and a word list)")
        words = data["words"]
        if words[:2] != [PAD, UNK]:
            raise ValueError(f"a word tokenizer starts with {PAD!r} and {UNK!r}")
        return cls(words, max_len=int(data.get("max_len", 64)))

    @classmethod
    def load(cls, path: str | Path) -> WordTokenizer:
        return cls.from_dict(json.loads(Path(path).read_text()))
