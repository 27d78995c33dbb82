"""Optional: a Hugging Face causal LM with LoRA as the proposer's transformer (``[hf]`` extra).

For users with pretrained weights and a GPU (SPEC §8; the paper fine-tunes an LM with LoRA).
:class:`HFProposerLM` keeps the proposer's *token interface* — the same context (prompt
tokens; a state token; one token per CP edge from the same graph encoder, fed to the LM as
input embeddings), the same five slots, heads, edge pointer and grammar — and swaps the
small transformer for the LM's body, adapted with LoRA (:mod:`peft`). It is a drop-in for
:class:`~agents.proposer.model.ProposerLM`: :class:`~agents.proposer.proposer.Proposer`,
the decoders of :mod:`agents.proposer.decode` and the training loss work on it unchanged.

Differences from the small model: the LM is causal over the context (no prefix-LM
attention), and each slot step re-runs the LM over context + slots (no key/value cache:
caches differ between ``transformers`` versions; this adapter favours robustness). The
prompt goes through ``tokenizer`` — a Hugging Face tokenizer (wrapped by
:class:`HFTokenizer`) for pretrained weights, or the project's
:class:`~agents.proposer.tokenizer.WordTokenizer` (the LM's input embeddings are then
resized to its vocabulary).

Nothing here downloads anything: ``lm`` is a model object the caller made (e.g.
``AutoModelForCausalLM.from_pretrained(local_dir)``). :func:`save_adapter` writes only the
trainable tensors (LoRA, graph encoder, heads) as safetensors with a JSON sidecar.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from learnkit.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

from .config import ModelConfig
from .model import Batch, Context, ProposerLM

__all__ = [
    "HF_CHECKPOINT_KIND",
    "HFContext",
    "HFProposerLM",
    "HFTokenizer",
    "load_adapter",
    "save_adapter",
]

HF_CHECKPOINT_KIND = "learn2fold-lm-proposer-hf"


class HFTokenizer:
    """A Hugging Face tokenizer behind the ``encode`` / ``len`` interface the proposer uses."""

    def __init__(self, tokenizer: Any, max_len: int = 64) -> None:
        self.tok = tokenizer
        self.max_len = max_len

    def __len__(self) -> int:
        return len(self.tok)

    def encode(self, text: str) -> list[int]:
        return list(self.tok(text, add_special_tokens=False)["input_ids"])[: self.max_len]


@dataclass
class HFContext(Context):
    """A context for the HF adapter: its input embeddings stand in for cached keys/values."""

    embeds: torch.Tensor | None = None  # (B, C, D)

    def select(self, idx: torch.Tensor) -> HFContext:
        base = super().select(idx)
        return HFContext(**base.__dict__, embeds=self.embeds[idx])


class HFProposerLM(ProposerLM):
    """The proposer with a (LoRA-adapted) Hugging Face causal LM as its transformer."""

    def __init__(
        self,
        lm: nn.Module,
        *,
        vocab_size: int | None = None,
        lora_r: int = 8,
        lora_alpha: int = 16,
        lora_dropout: float = 0.0,
        target_modules: list[str] | None = None,
        gnn_layers: int = 2,
        use_history: bool = True,
    ) -> None:
        d = int(lm.config.hidden_size)
        cfg = ModelConfig(
            vocab_size=1,
            d_model=d,
            n_layer=0,
            n_head=1,
            prompt_tokens=0,
            gnn_layers=gnn_layers,
            use_history=use_history,
        )
        super().__init__(cfg)
        if vocab_size is not None and lm.get_input_embeddings().num_embeddings != vocab_size:
            lm.resize_token_embeddings(vocab_size)
        if lora_r:
            from peft import LoraConfig, get_peft_model

            lcfg = LoraConfig(
                r=lora_r,
                lora_alpha=lora_alpha,
                lora_dropout=lora_dropout,
                target_modules=target_modules,
            )
            lm = get_peft_model(lm, lcfg)
        if vocab_size is not None:  # the project's words: their embeddings are learned
            lm.get_input_embeddings().weight.requires_grad_(True)
        for unused in (self.wte, self.wpe, self.kind):  # the LM embeds the prompt itself
            unused.requires_grad_(False)
        self.lm = lm
        self.hf_info = {
            "base": getattr(lm.config, "_name_or_path", "") or type(lm).__name__,
            "lora_r": lora_r,
            "lora_alpha": lora_alpha,
            "gnn_layers": gnn_layers,
            "use_history": use_history,
        }

    def _run(self, embeds: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        pos = (mask.long().cumsum(1) - 1).clamp(min=0)
        out = self.lm(
            inputs_embeds=embeds,
            attention_mask=mask.long(),
            position_ids=pos,
            output_hidden_states=True,
        )
        return out.hidden_states[-1]

    def encode(self, b: Batch) -> HFContext:
        h_e = self.graph(b)
        n_b = h_e.shape[0]
        state = self.glob_in(b.glob)
        if self.cfg.use_history:
            state = state + self._prev_embedding(b.prev, h_e)
        words = self.lm.get_input_embeddings()(b.prompt)
        embeds = torch.cat([words, state[:, None], h_e], 1)
        ones = torch.ones(n_b, 1, dtype=torch.bool, device=h_e.device)
        mask = torch.cat([b.prompt > 0, ones, b.edge_mask], 1)
        hidden = self._run(embeds, mask)
        n_e = h_e.shape[1]
        edge_h = self.ln_f(hidden[:, -n_e:])
        return HFContext(
            kv=[],
            mask=mask,
            edge_h=edge_h,
            ptr_keys=self.ptr_k(edge_h),
            edge_mask=b.edge_mask,
            n_edges=b.edge_mask.sum(1),
            embeds=embeds,
        )

    def slot_hidden(self, ctx: Context, tokens: torch.Tensor) -> torch.Tensor:
        assert isinstance(ctx, HFContext) and ctx.embeds is not None
        x = self.slot_inputs(ctx, tokens)
        r, t, _ = x.shape
        emb, mask = ctx.embeds, ctx.mask
        if emb.shape[0] != r:
            emb, mask = emb.expand(r, -1, -1), mask.expand(r, -1)
        seq = torch.cat([emb, x], 1)
        full = torch.cat([mask, torch.ones(r, t, dtype=torch.bool, device=x.device)], 1)
        return self.ln_f(self._run(seq, full)[:, -t:])


def _trainable(model: HFProposerLM) -> dict[str, torch.Tensor]:
    return {n: p for n, p in model.named_parameters() if p.requires_grad}


def save_adapter(model: HFProposerLM, path: str | Path, **extra: Any) -> Path:
    """Write the trainable tensors (LoRA, graph encoder, heads) and a sidecar."""
    meta = {**extra, "kind": HF_CHECKPOINT_KIND, "hf": model.hf_info}
    return save_checkpoint(path, _trainable(model), meta)


def load_adapter(model: HFProposerLM, path: str | Path) -> dict:
    """Load :func:`save_adapter`'s tensors into ``model`` (built on the same base LM)."""
    tensors, meta = load_checkpoint(path)
    if meta.get("kind") != HF_CHECKPOINT_KIND:
        raise CheckpointError(f"{path}: not an HF proposer adapter (kind {meta.get('kind')!r})")
    want = _trainable(model)
    if set(tensors) != set(want):
        raise CheckpointError(f"{path}: its tensors do not match this model's trainable ones")
    with torch.no_grad():
        for name, value in tensors.items():
            want[name].copy_(value)
    return meta
