"""Grammar-constrained decoding: scoring, nucleus sampling under bans, exact top-k.

All three work on an encoded :class:`~agents.proposer.model.Context` and the slot tokens of
:mod:`agents.proposer.vocab`.

**The model's distribution** π_θ(a | C) is the product over the five slots of the softmax of
the slot's logits *restricted to the tokens the grammar admits* (:func:`vocab.slot_mask`,
:func:`vocab.op_mask`); a slot the op does not use admits only NONE, so it contributes
log 1 = 0. :func:`score_ids` computes log π_θ(a | C) teacher-forced: the sum of the five
constrained slot log-probabilities. This is the ``logp`` every proposal carries (the MPC's
(1/|a|) log π term) — it does not depend on temperature, top-p or bans.

**Sampling** (:func:`sample_ids`): slot by slot, from the constrained softmax at temperature
T, with the planner's constraints applied *before* sampling and renormalized exactly over
whole actions: the sampled action's law is Q(a) ∝ Π_j q_T(a_j | a_<j) over the actions that
are not banned (a banned edge bans every action on it). Slot by slot that means weighting
each token x by A(P + x), the q_T-mass of the allowed completions of the prefix P + x
(1 minus the mass of the banned actions below it, computed from the banned actions'
own slot distributions in one batched pass); then top-p keeps the smallest set of tokens
whose mass reaches ``top_p`` and renormalizes. ``sample_logp`` is the log-probability of
the sample under that actual sampling law.

**Top-k** (:func:`top_k_ids`): the k most likely whole actions under π_θ, exactly, by
best-first search over the slot tree: prefixes are kept in a priority queue by their
probability; a complete action is emitted only when it tops the queue (every other prefix
is at most as likely, and extending a prefix never raises its probability), so the emitted
actions are the exact top-k in order (ties broken by token ids). Banned edges remove their
subtrees; banned complete actions are skipped.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import torch

from .model import NEG, Context, ProposerLM
from .vocab import OP_USES, op_mask, slot_mask

__all__ = [
    "constrained_logits",
    "sample_ids",
    "score_ids",
    "slot_argmax",
    "slot_logps",
    "top_k_ids",
]


#: A prefix whose allowed share of its probability is below this is treated as banned.
_MIN_ALLOWED = 1e-6


def _e_max(ctx: Context) -> int:
    return ctx.edge_h.shape[1]


def constrained_logits(
    j: int,
    logits: torch.Tensor,
    prefix: torch.Tensor,
    ctx: Context,
    banned_edges: torch.Tensor | None = None,
) -> torch.Tensor:
    """Slot ``j``'s logits with every token the grammar refuses set to ``NEG``.

    ``prefix`` (R, j) holds the row's earlier slot tokens (its op in column 0)."""
    if j == 0:
        mask = op_mask(ctx.n_edges, _e_max(ctx), banned_edges)
    else:
        mask = slot_mask(j, prefix[:, 0], ctx.n_edges, _e_max(ctx), banned_edges)
    return logits.masked_fill(~mask, NEG)


def score_ids(model: ProposerLM, ctx: Context, ids: torch.Tensor) -> torch.Tensor:
    """Per-slot log π_θ (R, 5) of complete actions ``ids`` (R, 5) on rows aligned with
    ``ctx`` (or all of one context of batch 1); their sum over slots is the action's
    log-likelihood. An action the grammar refuses gets a slot log-probability near ``NEG``
    (−1e9)."""
    return slot_logps(model.slot_logits(ctx, ids[:, :4]), ids, ctx)


def slot_logps(logits: Sequence[torch.Tensor], ids: torch.Tensor, ctx: Context) -> torch.Tensor:
    """(R, 5) constrained log-probabilities of ``ids`` from the five slots' raw logits."""
    out = []
    for j in range(5):
        lp = torch.log_softmax(constrained_logits(j, logits[j], ids[:, :j], ctx), -1)
        out.append(lp.gather(1, ids[:, j : j + 1])[:, 0])
    return torch.stack(out, 1)


def slot_argmax(logits: Sequence[torch.Tensor], ids: torch.Tensor, ctx: Context) -> torch.Tensor:
    """(R, 5) the most likely token of each slot given the *given* earlier slots (teacher
    forcing), under the grammar."""
    return torch.stack(
        [constrained_logits(j, logits[j], ids[:, :j], ctx).argmax(1) for j in range(5)], 1
    )


def _banned_tensor(banned: Sequence[Sequence[int]], device: torch.device) -> torch.Tensor:
    uniq = sorted({tuple(int(x) for x in b) for b in banned})
    return torch.tensor(uniq, dtype=torch.int64, device=device).reshape(-1, 5)


def sample_ids(
    model: ProposerLM,
    ctx: Context,
    k: int,
    *,
    temperature: float = 1.0,
    top_p: float = 1.0,
    banned_edges: torch.Tensor | None = None,
    banned: Sequence[Sequence[int]] = (),
    generator: torch.Generator | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``k`` samples from one context (``ctx`` of batch 1), in one batched pass per slot.

    ``banned_edges`` (1, E) bool; ``banned`` whole actions as slot ids. Returns ``ids``
    (k, 5), ``logp`` (k,) = log π_θ (see the module docstring) and ``sample_logp`` (k,);
    no rows when every action is banned."""
    if temperature <= 0:
        raise ValueError("temperature must be positive (use greedy decoding for argmax)")
    if not 0 < top_p <= 1:
        raise ValueError("top_p must be in (0, 1]")
    dev = ctx.mask.device
    rows = ctx  # batch 1: broadcast over the k sample rows
    be = None if banned_edges is None else banned_edges.expand(k, -1)
    ban = _banned_tensor(banned, dev)
    if be is not None and len(ban):  # an action on a banned edge is banned already
        on_edge = (ban[:, 1] > 0) & banned_edges[0, (ban[:, 1] - 1).clamp(min=0)]
        ban = ban[~on_edge]
    # suffix masses S_b[j] = prod_{i > j} q_T(b_i | b_<i) of the banned actions
    suffix = None
    if len(ban):
        one = ctx
        lg = model.slot_logits(one, ban[:, :4])
        q = torch.stack(
            [
                torch.softmax(
                    constrained_logits(j, lg[j], ban[:, :j], one) / temperature, -1
                ).gather(1, ban[:, j : j + 1])[:, 0]
                for j in range(5)
            ],
            1,
        )
        suffix = torch.ones_like(q)
        for j in range(3, -1, -1):
            suffix[:, j] = suffix[:, j + 1] * q[:, j + 1]
    # banned-edge mass below each op: q_T(banned edges | op) for the edge-using ops
    edge_mass = None
    if be is not None and bool(banned_edges.any()):
        one = ctx
        ops = torch.arange(model.head_op.out_features, device=dev)[:, None]
        lg = model.next_logits(one, ops)
        q_e = torch.softmax(constrained_logits(1, lg, ops, one) / temperature, -1)
        edge_mass = (q_e[:, 1:] * banned_edges[0, : q_e.shape[1] - 1].float()).sum(1)
        edge_mass = torch.where(OP_USES[:, 0].to(dev), edge_mass, 0.0)
    tokens = torch.zeros(k, 0, dtype=torch.int64, device=dev)
    logp = torch.zeros(k, device=dev)
    slogp = torch.zeros(k, device=dev)
    e_max = _e_max(ctx)
    weighted = suffix is not None or edge_mass is not None
    dead = torch.zeros(k, dtype=torch.bool, device=dev)
    for j in range(5):
        if j == 0:
            gram = op_mask(ctx.n_edges, e_max)
        else:  # a slot every row's op leaves unused is NONE: no model pass needed
            gram = slot_mask(j, tokens[:, 0], ctx.n_edges, e_max)
            if bool((gram.sum(1) == 1).all()):
                tokens = torch.cat([tokens, gram.float().argmax(1, keepdim=True)], 1)
                continue
        raw = model.next_logits(rows, tokens)
        masked = raw.masked_fill(~gram, NEG)
        lp = torch.log_softmax(masked, -1)
        if be is not None and j <= 1:
            masked = constrained_logits(j, raw, tokens, rows, be)
        w = torch.softmax(masked if temperature == 1 else masked / temperature, -1)
        # a row whose every token is masked (NEG is finite) softmaxes to uniform: zero the
        # masked tokens explicitly (elsewhere their weight is exactly 0 already)
        w = w * (masked > NEG / 2)
        if weighted:
            allowed = torch.ones_like(w)
            if j == 0 and edge_mass is not None:
                allowed = allowed - edge_mass[None, :]
            if suffix is not None:
                match = (tokens[:, None, :] == ban[None, :, :j]).all(-1).float()  # (k, nb)
                sub = torch.zeros_like(w)
                sub.scatter_add_(1, ban[:, j].expand(k, -1), match * suffix[:, j][None, :])
                allowed = allowed - sub
            # A(P + x) = 1 - (banned mass) suffers cancellation: below _MIN_ALLOWED the
            # whole subtree counts as banned
            w = w * torch.where(allowed < _MIN_ALLOWED, 0.0, allowed)
            total = w.sum(1, keepdim=True)
            if j == 0 and float(total.max()) <= 0:
                return tokens.new_zeros(0, 5), logp[:0], slogp[:0]
            w = w / total.clamp(min=1e-30)
        elif j == 0 and not bool(gram.any()):  # banned edges left no op at all
            return tokens.new_zeros(0, 5), logp[:0], slogp[:0]
        # a row can reach a prefix none of whose continuations is allowed (its allowed
        # share was above _MIN_ALLOWED, every child's below): that sample is dropped
        stuck = ~(w.sum(1) > 0)
        if bool(stuck.any()):
            dead |= stuck
            w = torch.where(stuck[:, None], gram.float(), w)  # any token: the row is dropped
        if top_p < 1:
            w = _nucleus(w, top_p)
        x = torch.multinomial(w, 1, generator=generator)
        logp = logp + lp.gather(1, x)[:, 0]
        slogp = slogp + torch.log(w.gather(1, x)[:, 0])
        tokens = torch.cat([tokens, x], 1)
    if bool(dead.any()):
        keep = ~dead
        return tokens[keep], logp[keep], slogp[keep]
    return tokens, logp, slogp


def _nucleus(p: torch.Tensor, top_p: float) -> torch.Tensor:
    """Keep, per row, the most likely tokens until their mass reaches ``top_p``."""
    sp, order = p.sort(1, descending=True)
    before = sp.cumsum(1) - sp  # mass of the strictly more likely tokens
    keep_sorted = (before < top_p) & (sp > 0)
    keep = torch.zeros_like(keep_sorted).scatter(1, order, keep_sorted)
    p = p * keep
    return p / p.sum(1, keepdim=True)


def top_k_ids(
    model: ProposerLM,
    ctx: Context,
    k: int,
    *,
    banned_edges: torch.Tensor | None = None,
    banned: Sequence[Sequence[Sequence[int]]] | None = None,
) -> list[list[tuple[tuple[int, ...], float]]]:
    """The exact ``k`` most likely actions of every context in ``ctx`` (B rows), as lists of
    (slot ids, log π_θ), most likely first (see the module docstring). ``banned_edges``
    (B, E) bool; ``banned[b]`` the banned actions of context b."""
    n_b = ctx.mask.shape[0]
    dev = ctx.mask.device
    heaps: list[list[tuple[float, tuple[int, ...]]]] = [[(0.0, ())] for _ in range(n_b)]
    out: list[list[tuple[tuple[int, ...], float]]] = [[] for _ in range(n_b)]
    skip = [
        set() if banned is None else {tuple(map(int, a)) for a in banned[b]} for b in range(n_b)
    ]
    while True:
        expand: list[tuple[int, tuple[int, ...], float]] = []  # (context, prefix, log-prob)
        for b in range(n_b):
            h = heaps[b]
            while h and len(out[b]) < k and len(h[0][1]) == 5:
                neg, ids = heapq.heappop(h)
                if ids not in skip[b]:
                    out[b].append((ids, -neg))
            need = k - len(out[b])
            if need <= 0 or not h:
                continue
            complete = []
            for _ in range(min(need, len(h))):  # expand the prefixes among the top `need`
                neg, ids = heapq.heappop(h)
                if len(ids) == 5:
                    complete.append((neg, ids))
                else:
                    expand.append((b, ids, -neg))
            for item in complete:
                heapq.heappush(h, item)
        if not expand:
            return out
        for s in sorted({len(e[1]) for e in expand}):
            group = [e for e in expand if len(e[1]) == s]
            idx = torch.tensor([g[0] for g in group], dtype=torch.int64, device=dev)
            sub = ctx.select(idx)
            toks = torch.tensor([g[1] for g in group], dtype=torch.int64, device=dev)
            toks = toks.reshape(len(group), s)
            lg = model.next_logits(sub, toks)
            lp = torch.log_softmax(constrained_logits(s, lg, toks, sub), -1)
            be = None if banned_edges is None else banned_edges[idx]
            ok = constrained_logits(s, lg, toks, sub, be) > NEG / 2
            lp = lp.masked_fill(~ok, float("-inf")).cpu()
            for (b, ids, base), row in zip(group, lp, strict=True):
                good = torch.nonzero(torch.isfinite(row))[:, 0]
                for x, v in zip(good.tolist(), row[good].tolist(), strict=True):
                    heapq.heappush(heaps[b], (-(base + v), (*ids, x)))
