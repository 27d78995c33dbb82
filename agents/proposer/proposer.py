"""The proposer as the planner uses it: prompt, CP and state in, K structured actions out.

``Proposer.propose(prompt, task, state, k=8)`` returns K :class:`Proposal` s (the action,
its log-likelihood log π_θ(a | C) under the grammar-constrained distribution, and |a|, its
number of non-NONE slots), sampled in one batched call per slot; ``greedy=True`` returns the
K most likely distinct actions instead (exact). ``banned_edges`` / ``banned_actions`` are
the planner's negative constraints: never sampled, the distribution renormalized over what
is left. ``score`` gives log π_θ of given actions. See :mod:`agents.proposer.decode` for the
exact definitions.

The encoded context of the last few (prompt, state, previous action) is kept, so that a
planner re-sampling at the same state pays only for the slot passes.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from fold_env.sim.actions import FoldAction
from fold_env.sim.state import FoldState
from learnkit.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

from .config import ModelConfig
from .data import make_batch
from .decode import sample_ids, score_ids, top_k_ids
from .features import as_env_task, step_features
from .model import Context, ProposerLM
from .tokenizer import WordTokenizer
from .vocab import action_to_ids, ids_to_action, n_slots_used

__all__ = ["CHECKPOINT_KIND", "DEFAULT_CHECKPOINT", "Proposal", "Proposer", "load_default"]

CHECKPOINT_KIND = "learn2fold-lm-proposer"
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "checkpoints" / "lm_default.safetensors"
TOKENIZER_FILE = "tokenizer.json"


@dataclass(frozen=True)
class Proposal:
    """One proposed action. ``logp`` = log π_θ(a | C) (grammar-constrained, temperature 1,
    no top-p, no bans: the MPC's term); ``n_slots`` = |a|; ``sample_logp`` = its
    log-probability under the law it was drawn from (temperature, top-p and bans; equal
    to ``logp`` for greedy proposals)."""

    action: FoldAction
    logp: float
    n_slots: int
    sample_logp: float

    @property
    def mean_logp(self) -> float:
        """(1/|a|) log π_θ(a | C)."""
        return self.logp / self.n_slots


class Proposer:
    """A trained :class:`ProposerLM` with its tokenizer, on one device."""

    def __init__(
        self,
        model: ProposerLM,
        tokenizer: WordTokenizer,
        *,
        device: str | torch.device = "cpu",
        meta: dict | None = None,
        cache_size: int = 8,
    ) -> None:
        self.device = torch.device(device)
        self.model = model.to(self.device).eval()
        self.tokenizer = tokenizer
        self.meta = dict(meta or {})
        self._cache: OrderedDict[tuple, tuple[Any, Context]] = OrderedDict()
        self._cache_size = cache_size

    # ------------------------------------------------------------------ files
    @classmethod
    def load(cls, path: str | Path | None = None, *, device: str = "cpu") -> Proposer:
        """Load a checkpoint written by :meth:`save` (default: the shipped one)."""
        path = Path(DEFAULT_CHECKPOINT if path is None else path)
        tensors, meta = load_checkpoint(path)
        if meta.get("kind") != CHECKPOINT_KIND:
            raise CheckpointError(
                f"{path}: not an LM proposer checkpoint (kind {meta.get('kind')!r})"
            )
        tok_path = path.parent / meta.get("tokenizer", TOKENIZER_FILE)
        if not tok_path.exists():
            raise CheckpointError(f"{path}: its tokenizer {tok_path.name} is missing")
        tokenizer = WordTokenizer.load(tok_path)
        cfg = ModelConfig(**meta["model"])
        if cfg.vocab_size != len(tokenizer):
            raise CheckpointError(
                f"{path}: the model has {cfg.vocab_size} words, its tokenizer {len(tokenizer)}"
            )
        model = ProposerLM(cfg)
        try:
            model.load_state_dict(tensors)
        except RuntimeError as exc:
            raise CheckpointError(f"{path}: weights do not fit the config ({exc})") from None
        return cls(model, tokenizer, device=device, meta=meta)

    def save(self, path: str | Path, **extra: Any) -> Path:
        """Write the weights, the sidecar (config, tokenizer file name, ``extra``) and the
        tokenizer beside them."""
        path = Path(path)
        meta = {
            **self.meta,
            **extra,
            "kind": CHECKPOINT_KIND,
            "model": dataclasses.asdict(self.model.cfg),
            "tokenizer": TOKENIZER_FILE,
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        self.tokenizer.save(path.parent / TOKENIZER_FILE)
        return save_checkpoint(path, self.model.state_dict(), meta)

    # ------------------------------------------------------------------ context
    def encode(
        self,
        prompt: str,
        task: Any,
        state: FoldState,
        history: Sequence[FoldAction] | None = None,
    ) -> Context:
        """The encoded context of one (prompt, CP, state, previous action), cached."""
        env_task = as_env_task(task)
        prev = action_to_ids(history[-1]) if history else None
        # by the state's content (its canonical key counts the step, which the features
        # read): the planner's imagined next state and the env's real one share an entry
        key = (prompt, id(env_task.cp), state.key, prev)
        hit = self._cache.get(key)
        if hit is not None and hit[0] is env_task.cp:
            self._cache.move_to_end(key)
            return hit[1]
        f = step_features(env_task, state, history)
        batch = make_batch(
            [f.nodes],
            [f.edges],
            [f.links],
            f.glob[None],
            np.array([f.prev]),
            [self.tokenizer.encode(prompt)],
        ).to(self.device)
        with torch.inference_mode():
            ctx = self.model.encode(batch)
        self._cache[key] = (env_task.cp, ctx)
        while len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return ctx

    # ------------------------------------------------------------------ API
    def propose(
        self,
        prompt: str,
        task: Any,
        state: FoldState,
        history: Sequence[FoldAction] | None = None,
        *,
        k: int = 8,
        temperature: float = 1.0,
        top_p: float = 0.95,
        banned_edges: Iterable[int] = (),
        banned_actions: Iterable[FoldAction] = (),
        greedy: bool = False,
        seed: int | torch.Generator | None = None,
    ) -> list[Proposal]:
        """K proposals for the next action (fewer only when every action is banned, or,
        greedy, when fewer than K distinct actions remain).

        Sampling: nucleus sampling at ``temperature`` / ``top_p``, K samples in one batched
        pass (repeats possible). ``greedy``: the K most likely distinct actions, exactly,
        most likely first. ``seed`` makes sampling repeatable."""
        ctx = self.encode(prompt, task, state, history)
        n_e = int(ctx.n_edges[0])
        be = None
        banned_edges = [int(e) for e in banned_edges]
        if banned_edges:
            be = torch.zeros(1, ctx.edge_h.shape[1], dtype=torch.bool, device=self.device)
            be[0, [e for e in banned_edges if 0 <= e < n_e]] = True
        # an action on an edge this CP lacks can never be drawn: nothing to ban
        banned = [action_to_ids(a) for a in banned_actions if a.edge is None or a.edge < n_e]
        with torch.inference_mode():
            if greedy:
                found = top_k_ids(self.model, ctx, k, banned_edges=be, banned=[banned])[0]
                return [self._proposal(ids, lp, lp, n_e) for ids, lp in found]
            gen = seed
            if isinstance(seed, int):
                gen = torch.Generator(device=self.device).manual_seed(seed)
            ids, logp, slogp = sample_ids(
                self.model,
                ctx,
                k,
                temperature=temperature,
                top_p=top_p,
                banned_edges=be,
                banned=banned,
                generator=gen,
            )
        return [
            self._proposal(tuple(r), float(a), float(b), n_e)
            for r, a, b in zip(ids.tolist(), logp.tolist(), slogp.tolist(), strict=True)
        ]

    def score(
        self,
        prompt: str,
        task: Any,
        state: FoldState,
        actions: Sequence[FoldAction],
        history: Sequence[FoldAction] | None = None,
    ) -> np.ndarray:
        """log π_θ(a | C) of each action (−1e9 or less for one the grammar refuses: an edge
        outside this CP)."""
        return self.slot_logprobs(prompt, task, state, actions, history).sum(1)

    def slot_logprobs(
        self,
        prompt: str,
        task: Any,
        state: FoldState,
        actions: Sequence[FoldAction],
        history: Sequence[FoldAction] | None = None,
    ) -> np.ndarray:
        """(len(actions), 5): each action's constrained log-probability per slot."""
        if not actions:
            return np.zeros((0, 5))
        ctx = self.encode(prompt, task, state, history)
        ids = torch.tensor([action_to_ids(a) for a in actions], device=self.device)
        n_e = ctx.edge_h.shape[1]
        ids[:, 1] = ids[:, 1].clamp(max=n_e)  # an out-of-range edge scores as masked
        with torch.inference_mode():
            lp = score_ids(self.model, ctx, ids)
        out = lp.double().cpu().numpy()
        n_cp = int(ctx.n_edges[0])
        bad = np.array([a.edge is not None and a.edge >= n_cp for a in actions])
        out[bad, 1] = -1e9
        return out

    @staticmethod
    def _proposal(ids: Sequence[int], logp: float, slogp: float, n_edges: int) -> Proposal:
        action = ids_to_action(ids, n_edges=n_edges)
        return Proposal(action, logp, n_slots_used(action), slogp)


def load_default(device: str = "cpu") -> Proposer:
    """The shipped default proposer (``agents/proposer/checkpoints/lm_default``)."""
    return Proposer.load(None, device=device)
