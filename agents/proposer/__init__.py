"""The LM proposer π_θ(a_t | g, G*, s_t) (SPEC §8, paper §3.2).

A small decoder-only transformer over the goal prompt, the crease pattern and the folding
state that emits the five action slots ``[op, edge, side, scope, angle]`` under a grammar,
with the edge slot a pointer over this CP's edges. See ``docs/design/proposer.md``.

* :class:`Proposer` — ``propose`` (K samples or the exact top-K, with bans) and ``score``;
  :func:`load_default` — the shipped checkpoint;
* :mod:`.model` (the network), :mod:`.decode` (grammar-constrained decoding), :mod:`.vocab`
  (the slot vocabularies and grammar), :mod:`.tokenizer` (prompt words),
  :mod:`.features` (the env's canonical features), :mod:`.data` (cached examples),
  :mod:`.train` / :mod:`.evaluate` (``learn2fold train lm`` / ``eval lm``), :mod:`.hf`
  (optional Hugging Face + LoRA adapter).
"""

from .config import ModelConfig, TrainConfig
from .model import ProposerLM
from .proposer import DEFAULT_CHECKPOINT, Proposal, Proposer, load_default
from .tokenizer import WordTokenizer

__all__ = [
    "DEFAULT_CHECKPOINT",
    "ModelConfig",
    "Proposal",
    "Proposer",
    "ProposerLM",
    "TrainConfig",
    "WordTokenizer",
    "load_default",
]
