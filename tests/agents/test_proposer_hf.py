"""The optional Hugging Face + LoRA adapter of the proposer, on a tiny randomly initialized
GPT-2 made here (no weights are downloaded). Skipped when transformers / peft are missing
(the ``[hf]`` extra; scripts/test.sh does not install it: see docs/design/proposer.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

transformers = pytest.importorskip(
    "transformers", reason="the [hf] extra (transformers, peft) is not installed"
)
pytest.importorskip("peft", reason="the [hf] extra (transformers, peft) is not installed")

from agents.proposer import Proposer, WordTokenizer  # noqa: E402
from agents.proposer.data import collate, load_examples  # noqa: E402
from agents.proposer.decode import slot_logps  # noqa: E402
from agents.proposer.hf import HFProposerLM, load_adapter, save_adapter  # noqa: E402
from agents.proposer.vocab import n_slots_used  # noqa: E402
from fold_env.tasks import get_instance  # noqa: E402

DOG = "dog_face/ear=0.3,tilt=5,chin=0.25/identity"
PROMPT = "Fold an origami dog's face with large ears."


def _tiny(tok: WordTokenizer, seed: int = 0) -> HFProposerLM:
    torch.manual_seed(seed)
    cfg = transformers.GPT2Config(
        n_layer=1, n_embd=32, n_head=2, vocab_size=len(tok), n_positions=256
    )
    lm = transformers.GPT2LMHeadModel(cfg)
    return HFProposerLM(lm, vocab_size=len(tok), lora_r=4, lora_alpha=8, gnn_layers=1)


@pytest.mark.filterwarnings("ignore:fan_in_fan_out")
def test_hf_adapter_trains_proposes_and_scores_on_the_same_interface(tmp_path):
    tok = WordTokenizer.build([PROMPT])
    model = _tiny(tok)
    lora = [n for n, p in model.lm.named_parameters() if p.requires_grad and "lora" in n]
    frozen = [n for n, p in model.lm.named_parameters() if not p.requires_grad]
    assert lora and frozen  # LoRA adapts the LM; its base weights stay frozen
    data = load_examples(tmp_path / "cache", [DOG], workers=1, progress=False)
    rows = np.arange(len(data))
    batch = collate(data, rows, [tok.encode(PROMPT)] * len(rows))
    ids = torch.from_numpy(data.action.astype(np.int64))
    opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=3e-3)
    losses = []
    for _ in range(30):
        logits, ctx = model(batch, ids)
        loss = -slot_logps(logits, ids, ctx).sum(1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert losses[-1] < losses[0]

    prop = Proposer(model, tok)
    inst = get_instance(DOG)
    state, hist = inst.states[1], inst.actions[:1]
    props = prop.propose(PROMPT, inst, state, hist, k=8, seed=0, banned_edges=[0, 1])
    assert len(props) == 8
    scored = prop.score(PROMPT, inst, state, [p.action for p in props], hist)
    for p, s in zip(props, scored, strict=True):
        assert p.action.edge not in (0, 1)
        assert p.n_slots == n_slots_used(p.action)
        assert math.isclose(p.logp, s, abs_tol=1e-4)
    greedy = prop.propose(PROMPT, inst, state, hist, k=3, greedy=True)
    assert [p.logp for p in greedy] == sorted((p.logp for p in greedy), reverse=True)

    path = save_adapter(model, tmp_path / "adapter.safetensors")
    other = _tiny(tok)  # the same base LM (the adapter holds only the trained tensors)
    load_adapter(other, path)
    again = Proposer(other, tok)
    np.testing.assert_allclose(
        again.score(PROMPT, inst, state, [p.action for p in props], hist), scored, atol=1e-5
    )
