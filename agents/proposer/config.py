"""The proposer's configs: the model's shape (:class:`ModelConfig`, stored in every
checkpoint's sidecar) and a training run (:class:`TrainConfig`, ``configs/lm.yaml``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

__all__ = ["ModelConfig", "TrainConfig"]


@dataclass(frozen=True)
class ModelConfig:
    """Shape of :class:`~agents.proposer.model.ProposerLM` (nanoGPT's ``GPTConfig``)."""

    vocab_size: int = 360  # prompt words (the tokenizer's size)
    max_prompt: int = 64  # prompt words kept (longer prompts are cut)
    prompt_tokens: int = 4  # the words pooled into this many context tokens (0: keep words)
    d_model: int = 64
    n_layer: int = 2  # transformer blocks over [prompt; state; edges] ⊕ slots
    n_head: int = 2
    gnn_layers: int = 2  # message-passing rounds of the graph encoder before the blocks
    mlp_ratio: int = 2
    dropout: float = 0.0
    use_prompt: bool = True  # False: the prompt is left out of the context (an ablation)
    use_history: bool = True  # the previous action is part of the state token


@dataclass(frozen=True)
class TrainConfig:
    """One training run (every key can be overridden on the command line: ``lr=1e-3``)."""

    # model (see ModelConfig)
    d_model: int = 64
    n_layer: int = 2
    n_head: int = 2
    gnn_layers: int = 2
    mlp_ratio: int = 2
    dropout: float = 0.0
    max_prompt: int = 64
    prompt_tokens: int = 4
    use_prompt: bool = True
    use_history: bool = True
    # data
    cache_dir: str = "data/lm"  # feature cache (built on first use, git-ignored)
    workers: int = 2  # processes that build the cache
    max_instances: int = 0  # 0: every train instance; else the first N (a quick run)
    vocab_min_count: int = 1
    negatives: str = ""  # a data-engine dataset dir: its invalid rows as unlikelihood terms
    unlikelihood_weight: float = 0.0
    # optimization
    epochs: int = 6
    batch_size: int = 64
    lr: float = 2e-3
    min_lr_ratio: float = 0.05  # cosine decays to lr * this
    warmup_steps: int = 200
    weight_decay: float = 0.05
    grad_clip: float = 1.0
    max_minutes: float = 0.0  # 0: no wall-clock limit; else stop (and save) after this
    max_steps: int = 0  # 0: no limit; else stop (and save) after this many steps
    # run
    seed: int = 0
    device: str = "cpu"  # cpu | cuda | auto
    threads: int = 1  # torch threads (0: torch's default; 1 is fastest on a shared 2-core box)
    log_every: int = 50
    save_every: int = 500  # optimizer steps between resumable states
    val_prompts: int = 200  # val prompts scored at the end of each epoch (0: none)
    progress: bool = True

    def model_config(self, vocab_size: int) -> ModelConfig:
        names = {f.name for f in dataclasses.fields(ModelConfig)} - {"vocab_size"}
        return ModelConfig(vocab_size=vocab_size, **{n: getattr(self, n) for n in names})
