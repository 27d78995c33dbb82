"""π_θ(a_t | g, G*, s_t): a small decoder-only transformer over the prompt, the CP and the
state, emitting the five action slots (nanoGPT style: one config, one file).

**Context.** ``[prompt tokens ; state token ; one token per CP edge]``. The prompt's words
(:mod:`agents.proposer.tokenizer`) go through one transformer block and are pooled into
``prompt_tokens`` tokens by learned queries (``prompt_tokens=0`` keeps every word in the
sequence instead: ~30 more tokens in every layer, for CPU training time). The edge tokens come
from a graph encoder: every edge's canonical features, its two endpoints' features and its
canonical index (as a fraction of the edge count: grounding picks seeds by index order), then
``gnn_layers`` rounds of edge → vertex → edge message passing, so an edge knows its
vertices' other creases. The state token carries the global features (ψ, b, t) and the
previous action (its op, side, scope and angle embeddings plus the embedding of its edge).

**Decoder.** The transformer is a prefix LM: context tokens attend to each other (both
ways); the slot tokens ``[BOS, op, edge, side, scope]`` attend to the whole context and
causally to each other; the slot at position j predicts slot j of ``[op, edge, side, scope,
angle]``. The context's keys and values do not depend on the slots, so they are computed once
per (prompt, state) and shared by every sample (:meth:`ProposerLM.encode` →
:class:`Context`, then :meth:`ProposerLM.slot_logits`).

**Edge slot = pointer.** The edge head scores the query against every edge token of *this*
CP (plus a learned NONE score), and a chosen edge is fed back as its own edge token: there
are no edge-id embeddings, so the model applies to CPs it never saw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional

from fold_env.envs.origami.specs import EDGE_FEATURES, Z_CLASSES

from .config import ModelConfig
from .features import N_EDGE_FEATURES, N_GLOBAL_FEATURES, N_NODE_FEATURES
from .vocab import N_ANGLE, N_OP, N_SCOPE, N_SIDE

__all__ = ["Batch", "Context", "ProposerLM"]

NEG = -1e9  # a masked logit (finite: a fully masked row stays NaN-free)
_SHARED_ROWS = 16


@dataclass
class Batch:
    """A padded batch of contexts. B rows; P prompt, V vertex, E edge positions."""

    prompt: torch.Tensor  # (B, P) int64, 0 = pad
    nodes: torch.Tensor  # (B, V, N_NODE_FEATURES) float32
    node_mask: torch.Tensor  # (B, V) bool
    edges: torch.Tensor  # (B, E, N_EDGE_FEATURES) float32
    links: torch.Tensor  # (B, E, 2) int64 vertex ids (0 on padding)
    edge_mask: torch.Tensor  # (B, E) bool
    glob: torch.Tensor  # (B, N_GLOBAL_FEATURES) float32
    prev: torch.Tensor  # (B, 5) int64 previous action's slot ids (op -1: none)
    geo: torch.Tensor | None = None  # (B, E, N_GEOMETRY): edge_geometry, when precomputed

    def to(self, device: torch.device) -> Batch:
        return Batch(**{k: None if v is None else v.to(device) for k, v in self.__dict__.items()})


@dataclass
class Context:
    """An encoded batch: per-layer keys/values of the context and the edge tokens."""

    kv: list[tuple[torch.Tensor, torch.Tensor]]  # per layer (B, H, C, dh) each
    mask: torch.Tensor  # (B, C) bool
    edge_h: torch.Tensor  # (B, E, d): final edge tokens (slot inputs)
    ptr_keys: torch.Tensor  # (B, E, d): the edge tokens as pointer keys
    edge_mask: torch.Tensor  # (B, E) bool
    n_edges: torch.Tensor  # (B,) int64

    def select(self, idx: torch.Tensor) -> Context:
        """The contexts of rows ``idx`` (one context per slot row). A context of batch 1
        need not be selected: every method broadcasts it over any number of rows."""
        return Context(
            [(k[idx], v[idx]) for k, v in self.kv],
            self.mask[idx],
            self.edge_h[idx],
            self.ptr_keys[idx],
            self.edge_mask[idx],
            self.n_edges[idx],
        )


#: Derived per-edge geometry (:func:`edge_geometry`), computed from the canonical features.
N_GEOMETRY = 18 + 3 * 8
_TOL = 1e-5  # collinearity / side tolerance in diameter units (features are float32)
_Z = [EDGE_FEATURES.index(f"z_{c}") for c in Z_CLASSES]
_Z0 = [EDGE_FEATURES.index(f"z0_{c}") for c in Z_CLASSES]


def _lex_order(
    a: torch.Tensor, b: torch.Tensor, tol_a: float, tol_b: float, valid: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per row, the lexicographic order of the pairs (a, b) with tolerances — values within
    ``tol`` of their sorted neighbour count as equal (as rounding would, but with no bin
    boundaries to split them) — and each element's group of equal pairs (group ids ascend
    in that order). Invalid elements sort last, each in a group of its own."""
    big = torch.finfo(a.dtype).max / 4
    pos = torch.arange(a.shape[1], device=a.device).expand_as(a)
    a = torch.where(valid, a, big)
    sa, oa = torch.sort(a, dim=1, stable=True)
    new_a = torch.ones_like(sa, dtype=torch.bool)
    new_a[:, 1:] = (sa[:, 1:] - sa[:, :-1] > tol_a) | ~valid.gather(1, oa)[:, 1:]
    ga = torch.empty_like(pos).scatter_(1, oa, new_a.long().cumsum(1))
    bb = torch.where(valid, b, big)
    ob = torch.sort(bb, dim=1, stable=True)[1]
    order = ob.gather(1, torch.sort(ga.gather(1, ob), dim=1, stable=True)[1])
    sg, sb = ga.gather(1, order), bb.gather(1, order)
    new = torch.ones_like(sg, dtype=torch.bool)
    new[:, 1:] = (sg[:, 1:] != sg[:, :-1]) | (sb[:, 1:] - sb[:, :-1] > tol_b)
    group = torch.empty_like(pos).scatter_(1, order, new.long().cumsum(1) - 1)
    return order, group


def edge_geometry(b: Batch) -> torch.Tensor:
    """(B, E, N_GEOMETRY) features of each edge's line, from the canonical features alone —
    in the paper (CP) frame and in the folded frame: the fractions of the CP's vertices, of
    its edges (by midpoint) and of its *unfinished* edges (current crease type z differing
    from the CP's final label z₀) strictly left / right of the directed edge u → v (what a
    fold along it would move: the ``side`` slot), and among the edges lying on the same
    line, how many there are (/10) and the rank of this one by canonical index (its
    fraction, and whether it is the first: grounding names a fold by the lowest-index seed
    on its line). Lines are compared by (angle mod π, offset) with tolerances
    (:func:`_lex_order`): no rounding bins to split a line at a bin boundary."""
    n_b, n_e = b.links.shape[:2]
    n_v = b.nodes.shape[1]
    dev = b.links.device
    # the paper frame and the folded frame as one batch of 2B rows
    pos = torch.cat([b.nodes[..., 0:2], b.nodes[..., 2:4]]).double()  # (2B, V, 2)
    links = b.links.repeat(2, 1, 1)
    emask = b.edge_mask.repeat(2, 1)
    vmask = b.node_mask.repeat(2, 1).float()
    z_now, z_final = b.edges[..., _Z], b.edges[..., _Z0]
    unfinished = ((z_now.argmax(-1) != z_final.argmax(-1)) & b.edge_mask).repeat(2, 1)
    nv = vmask.sum(-1, keepdim=True).clamp(min=1)
    ne = emask.sum(-1, keepdim=True).clamp(min=1).float()
    # per point (V vertices, then E edge midpoints): weights of the three side counts
    weights = torch.cat(
        [
            torch.stack([vmask, torch.zeros_like(vmask), torch.zeros_like(vmask)], -1),
            torch.stack(
                [torch.zeros_like(ne).expand_as(emask), emask.float(), unfinished.float()], -1
            ),
        ],
        1,
    )  # (2B, V + E, 3)
    m = 2 * n_b
    off = torch.arange(m, device=dev)[:, None] * n_v
    flat = pos.reshape(m * n_v, 2)
    a = flat[(links[..., 0] + off).reshape(-1)].reshape(m, n_e, 2)
    c = flat[(links[..., 1] + off).reshape(-1)].reshape(m, n_e, 2)
    d = c - a
    d = d / d.norm(dim=-1, keepdim=True).clamp(min=1e-12)
    pts = torch.cat([pos, (a + c) / 2], 1)  # (2B, V + E, 2)
    # signed distance of every vertex and edge midpoint to every edge's line
    cross = torch.baddbmm(
        (d[..., 1] * a[..., 0] - d[..., 0] * a[..., 1])[..., None],
        torch.stack([-d[..., 1], d[..., 0]], -1),
        pts.transpose(1, 2),
    )  # (2B, E, V + E)
    scale = torch.cat([nv, ne, ne], -1)[:, None, :]
    left = torch.bmm((cross > _TOL).double(), weights.double()) / scale  # (2B, E, 3)
    right = torch.bmm((cross < -_TOL).double(), weights.double()) / scale
    # edges on one line share (angle mod π, offset) up to a tolerance; a stable sort by
    # line keeps index order inside a line, so a position minus its line's start is the
    # rank by canonical index
    theta = torch.atan2(d[..., 1], d[..., 0]) % math.pi  # the line's angle mod π
    theta = torch.where(theta > math.pi - 1e-4, theta - math.pi, theta)
    ux, uy = torch.cos(theta), torch.sin(theta)  # its direction, the same for u→v, v→u
    offset = ux * a[..., 1] - uy * a[..., 0]
    pos_e = torch.arange(n_e, device=dev).expand(m, n_e)
    _, gid = _lex_order(theta, offset, 1e-4, _TOL, emask)  # each edge's line
    order = torch.sort(gid, dim=1, stable=True)[1]
    group = gid.gather(1, order)
    new = torch.ones_like(group, dtype=torch.bool)
    new[:, 1:] = group[:, 1:] != group[:, :-1]
    start = torch.where(new, pos_e, 0).cummax(1).values
    count_g = torch.zeros(m, n_e, device=dev).scatter_add_(1, group, torch.ones(m, n_e, device=dev))
    rank = torch.empty(m, n_e, device=dev).scatter_(1, order, (pos_e - start).float())
    count = torch.empty(m, n_e, device=dev).scatter_(1, order, count_g.gather(1, group))
    out = []
    for half in (slice(0, n_b), slice(n_b, m)):  # paper, then folded
        lf, rt = left[half].float(), right[half].float()
        out += [lf[..., 0], rt[..., 0], lf[..., 1], lf[..., 2], rt[..., 1], rt[..., 2]]
        cnt, rk = count[half], rank[half]
        out += [(cnt / 10).clamp(max=2), rk / cnt, (rk == 0).float()]
    out += _symmetry_ranks(b, gid[n_b:], count[n_b:])  # the folded frame's lines
    return torch.stack(out, -1) * b.edge_mask[..., None]


#: The 8 symmetries of the square about its centre, as (x, y) → (sx·(x|y), sy·(y|x)).
_SYMMETRIES = ((False, 1, 1), (True, -1, 1), (False, -1, -1), (True, 1, -1))
_SYMMETRIES += ((False, -1, 1), (False, 1, -1), (True, 1, 1), (True, -1, -1))


def _symmetry_ranks(b: Batch, gid: torch.Tensor, count: torch.Tensor) -> list[torch.Tensor]:
    """Per symmetry g of the square (8), per edge: whether it comes first, and its rank
    fraction, among the edges on its folded-frame line when edges are ordered as the
    canonical order Φ would order them on the CP mapped by g (vertices lexicographic by
    coordinates, edges by their sorted endpoint ranks); and whether g reverses its
    direction u → v. An instance built by a symmetry names each seed as the identity
    instance named its preimage (``fold_env.tasks.build``): the first of the equivalent
    seeds in one of these orders, with the side flipped where g reverses the edge or is a
    mirror. The prompt tells the model which g it faces."""
    n_b, n_e = b.links.shape[:2]
    n_v = b.nodes.shape[1]
    n_s = len(_SYMMETRIES)
    dev = b.nodes.device
    xy = b.nodes[..., :2].double()
    swap = torch.tensor([g[0] for g in _SYMMETRIES], device=dev)[:, None, None]
    sx = torch.tensor([g[1] for g in _SYMMETRIES], dtype=xy.dtype, device=dev)[:, None, None]
    sy = torch.tensor([g[2] for g in _SYMMETRIES], dtype=xy.dtype, device=dev)[:, None, None]
    x = sx * torch.where(swap, xy[..., 1], xy[..., 0])  # (S, B, V): the mapped coordinates
    y = sy * torch.where(swap, xy[..., 0], xy[..., 1])
    valid = b.node_mask.expand(n_s, n_b, n_v).reshape(n_s * n_b, n_v)
    order_v, _ = _lex_order(x.reshape(n_s * n_b, n_v), y.reshape(n_s * n_b, n_v), 1e-6, 1e-6, valid)
    pos_v = torch.arange(n_v, device=dev).expand(n_s * n_b, n_v)
    rank_v = torch.empty_like(order_v).scatter_(1, order_v, pos_v)  # Φ's vertex order under g
    off = torch.arange(n_s * n_b, device=dev)[:, None] * n_v
    links = b.links.repeat(n_s, 1, 1)  # (S·B, E, 2)
    flat = rank_v.reshape(-1)
    ru = flat[(links[..., 0] + off).reshape(-1)].reshape(n_s * n_b, n_e)
    rv = flat[(links[..., 1] + off).reshape(-1)].reshape(n_s * n_b, n_e)
    ekey = torch.minimum(ru, rv) * n_v + torch.maximum(ru, rv)
    gid_s = gid.repeat(n_s, 1)
    comp = gid_s * (n_v * n_v) + ekey
    order = torch.sort(comp, dim=1, stable=True)[1]
    g_sorted = gid_s.gather(1, order)
    new = torch.ones_like(g_sorted, dtype=torch.bool)
    new[:, 1:] = g_sorted[:, 1:] != g_sorted[:, :-1]
    pos_e = torch.arange(n_e, device=dev).expand(n_s * n_b, n_e)
    start = torch.where(new, pos_e, 0).cummax(1).values
    rank = torch.empty(n_s * n_b, n_e, device=dev).scatter_(1, order, (pos_e - start).float())
    rank = rank.reshape(n_s, n_b, n_e)
    out_first = list((rank == 0).float().unbind(0))
    out_frac = list((rank / count).unbind(0))
    out_dir = list((ru > rv).float().reshape(n_s, n_b, n_e).unbind(0))
    return out_first + out_frac + out_dir


def _mlp(d_in: int, d: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d), nn.GELU(), nn.Linear(d, d_out))


class GraphEncoder(nn.Module):
    """Edge tokens of a CP graph: input MLPs and ``n`` rounds of edge ↔ vertex messages."""

    def __init__(self, d: int, n: int) -> None:
        super().__init__()
        self.node_in = _mlp(N_NODE_FEATURES + 1, d, d)
        self.edge_in = _mlp(N_EDGE_FEATURES + 2 * N_NODE_FEATURES + 1 + N_GEOMETRY, d, d)
        self.to_vertex = nn.ModuleList(_mlp(2 * d, d, d) for _ in range(n))
        self.to_edge = nn.ModuleList(_mlp(3 * d, d, d) for _ in range(n))
        self.norms = nn.ModuleList(nn.LayerNorm(d) for _ in range(2 * n))

    def forward(self, b: Batch) -> torch.Tensor:
        n_b, n_v, _ = b.nodes.shape
        n_e = b.edges.shape[1]
        nv = b.node_mask.sum(1, keepdim=True).clamp(min=1)
        ne = b.edge_mask.sum(1, keepdim=True).clamp(min=1)
        v_idx = torch.arange(n_v, device=b.nodes.device).expand(n_b, n_v) / nv
        e_idx = torch.arange(n_e, device=b.nodes.device).expand(n_b, n_e) / ne
        ends = b.links + torch.arange(n_b, device=b.links.device)[:, None, None] * n_v  # flat ids
        flat_nodes = b.nodes.reshape(n_b * n_v, -1)
        ends_feat = flat_nodes[ends.reshape(-1)].reshape(n_b, n_e, -1)
        h_v = self.node_in(torch.cat([b.nodes, v_idx[..., None]], -1))
        geo = edge_geometry(b) if b.geo is None else b.geo.float()
        h_e = self.edge_in(torch.cat([b.edges, ends_feat, e_idx[..., None], geo], -1))
        em = b.edge_mask[..., None].float()
        h_e = h_e * em
        deg = torch.zeros(n_b * n_v, 1, device=h_e.device)
        deg.index_add_(0, ends.reshape(-1), em.repeat_interleave(2, 1).reshape(-1, 1))
        deg = deg.clamp(min=1)
        for i, (tv, te) in enumerate(zip(self.to_vertex, self.to_edge, strict=True)):
            agg = torch.zeros(n_b * n_v, h_e.shape[-1], device=h_e.device)
            msg = (h_e * em).repeat_interleave(2, 1).reshape(-1, h_e.shape[-1])
            agg.index_add_(0, ends.reshape(-1), msg)
            agg = (agg / deg).reshape(n_b, n_v, -1)
            h_v = self.norms[2 * i](h_v + tv(torch.cat([h_v, agg], -1)))
            hv_flat = h_v.reshape(n_b * n_v, -1)
            hu, hw = hv_flat[ends[..., 0]], hv_flat[ends[..., 1]]
            h_e = self.norms[2 * i + 1](h_e + te(torch.cat([h_e, hu, hw], -1))) * em
        return h_e


class Block(nn.Module):
    """Pre-LN transformer block whose attention can take precomputed context keys/values."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        d = cfg.d_model
        self.n_head = cfg.n_head
        self.ln1, self.ln2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.mlp = _mlp(d, cfg.mlp_ratio * d, d)
        self.drop = nn.Dropout(cfg.dropout)

    def _heads(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        b, t, d = x.shape
        q, k, v = self.qkv(self.ln1(x)).split(d, dim=2)
        return tuple(z.view(b, t, self.n_head, d // self.n_head).transpose(1, 2) for z in (q, k, v))

    def forward(
        self,
        x: torch.Tensor,
        mask: torch.Tensor,
        past: tuple[torch.Tensor, torch.Tensor] | None = None,
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """``mask`` (B, 1, T, K) bool: which keys each query sees; ``past``: context k/v
        prepended to this block's own keys (the slot pass)."""
        q, k, v = self._heads(x)
        kv = (k, v)
        if past is not None:
            k, v = torch.cat([past[0], k], 2), torch.cat([past[1], v], 2)
        y = functional.scaled_dot_product_attention(q, k, v, attn_mask=mask)
        y = y.transpose(1, 2).reshape(x.shape)
        x = x + self.drop(self.proj(y))
        x = x + self.drop(self.mlp(self.ln2(x)))
        return x, kv


class PromptPool(nn.Module):
    """The prompt's words → ``n`` context tokens: one transformer block over the words, then
    ``n`` learned queries attend over them (a Perceiver-style pooling). The words stay
    available to the decoder through these tokens at a fraction of the cost of ~30 word
    tokens in every layer."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        d = cfg.d_model
        self.block = Block(cfg)
        self.queries = nn.Parameter(torch.randn(cfg.prompt_tokens, d) * 0.02)
        self.ln_q, self.ln_kv = nn.LayerNorm(d), nn.LayerNorm(d)
        self.kv = nn.Linear(d, 2 * d)
        self.proj = nn.Linear(d, d)
        self.n_head = cfg.n_head

    def forward(self, words: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        b, t, d = words.shape
        mask = mask.clone()
        mask[:, 0] |= ~mask.any(1)  # an empty prompt attends to its (zero) pad token
        x, _ = self.block(words, mask[:, None, None, :])
        h, dh = self.n_head, d // self.n_head
        q = self.ln_q(self.queries).view(1, -1, h, dh).transpose(1, 2).expand(b, -1, -1, -1)
        k, v = self.kv(self.ln_kv(x)).split(d, 2)
        k, v = (z.view(b, t, h, dh).transpose(1, 2) for z in (k, v))
        y = functional.scaled_dot_product_attention(q, k, v, attn_mask=mask[:, None, None, :])
        return self.queries + self.proj(y.transpose(1, 2).reshape(b, -1, d))


class ProposerLM(nn.Module):
    """The proposer network. ``encode`` a batch of contexts, then ``slot_logits``."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.d_model
        self.wte = nn.Embedding(cfg.vocab_size, d, padding_idx=0)
        self.wpe = nn.Embedding(cfg.max_prompt, d)
        self.kind = nn.Embedding(3, d)  # prompt, state, edge tokens
        self.prompt_pool = PromptPool(cfg) if cfg.prompt_tokens else None
        self.graph = GraphEncoder(d, cfg.gnn_layers)
        self.glob_in = _mlp(N_GLOBAL_FEATURES, d, d)
        self.op_emb = nn.Embedding(N_OP + 1, d)  # + "no previous action"
        self.side_emb = nn.Embedding(N_SIDE, d)
        self.scope_emb = nn.Embedding(N_SCOPE, d)
        self.angle_emb = nn.Embedding(N_ANGLE, d)
        self.none_edge = nn.Parameter(torch.zeros(d))
        self.edge_feed = nn.Linear(d, d)  # a chosen edge's token → slot input
        self.bos = nn.Parameter(torch.zeros(d))
        self.slot_pos = nn.Embedding(5, d)
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.n_layer))
        self.ln_f = nn.LayerNorm(d)
        self.head_op = nn.Linear(d, N_OP)
        self.ptr_q, self.ptr_k = nn.Linear(d, d), nn.Linear(d, d)
        self.head_none = nn.Linear(d, 1)
        self.head_side = nn.Linear(d, N_SIDE)
        self.head_scope = nn.Linear(d, N_SCOPE)
        self.head_angle = nn.Linear(d, N_ANGLE)
        self.apply(self._init)
        self._block_masks: dict[tuple, torch.Tensor] = {}  # slot_hidden's masks, by shape

    @staticmethod
    def _init(m: nn.Module) -> None:
        if isinstance(m, nn.Linear):
            nn.init.normal_(m.weight, std=0.02)
            nn.init.zeros_(m.bias)
        elif isinstance(m, nn.Embedding):
            nn.init.normal_(m.weight, std=0.02)

    def n_params(self) -> int:
        return sum(p.numel() for p in self.parameters())

    # ------------------------------------------------------------------ context
    def _edge_input(self, edge_h: torch.Tensor, e_tok: torch.Tensor) -> torch.Tensor:
        """Slot-input embedding of edge tokens ``e_tok`` (R, ...) (0 NONE, 1 + e) of rows
        whose edge tokens are ``edge_h`` (R, E, d)."""
        shape = e_tok.shape
        flat = e_tok.reshape(shape[0], -1)
        idx = (flat - 1).clamp(min=0)
        edge_h = edge_h.expand(shape[0], -1, -1)
        picked = torch.gather(edge_h, 1, idx[..., None].expand(-1, -1, edge_h.shape[-1]))
        out = torch.where((flat > 0)[..., None], self.edge_feed(picked), self.none_edge)
        return out.reshape(*shape, -1)

    def _prev_embedding(self, prev: torch.Tensor, edge_h: torch.Tensor) -> torch.Tensor:
        op = torch.where(prev[:, 0] < 0, N_OP, prev[:, 0])
        e = self._edge_input(edge_h, prev[:, 1:2])[:, 0]
        return (
            self.op_emb(op)
            + e
            + self.side_emb(prev[:, 2])
            + self.scope_emb(prev[:, 3])
            + self.angle_emb(prev[:, 4])
        )

    def encode(self, b: Batch) -> Context:
        cfg = self.cfg
        h_e = self.graph(b)
        n_b = h_e.shape[0]
        state = self.glob_in(b.glob)
        if cfg.use_history:
            state = state + self._prev_embedding(b.prev, h_e)
        parts = [state[:, None] + self.kind.weight[1], h_e + self.kind.weight[2]]
        masks = [torch.ones(n_b, 1, dtype=torch.bool, device=h_e.device), b.edge_mask]
        if cfg.use_prompt and b.prompt.shape[1] > 0:
            p = b.prompt[:, : cfg.max_prompt]
            pos = torch.arange(p.shape[1], device=p.device)
            words = self.wte(p) + self.wpe(pos)
            if self.prompt_pool is not None:
                pooled = self.prompt_pool(words, p > 0)
                parts.insert(0, pooled + self.kind.weight[0])
                masks.insert(0, torch.ones(n_b, pooled.shape[1], dtype=torch.bool, device=p.device))
            else:
                parts.insert(0, words + self.kind.weight[0])
                masks.insert(0, p > 0)
        x = torch.cat(parts, 1)
        mask = torch.cat(masks, 1)
        attn = mask[:, None, None, :]
        kvs = []
        for blk in self.blocks:
            x, kv = blk(x, attn)
            kvs.append(kv)
        n_e = h_e.shape[1]
        edge_h = self.ln_f(x[:, -n_e:]) if n_e else x[:, :0]
        return Context(kvs, mask, edge_h, self.ptr_k(edge_h), b.edge_mask, b.edge_mask.sum(1))

    # ------------------------------------------------------------------ slots
    def slot_inputs(self, ctx: Context, tokens: torch.Tensor) -> torch.Tensor:
        """Input embeddings (R, 1 + s, d) of slot tokens ``tokens`` (R, s), s ≤ 4, for rows
        aligned with ``ctx`` (or all of one context of batch 1)."""
        r, s = tokens.shape
        embs = [self.bos.expand(r, -1)]
        tables = (self.op_emb, None, self.side_emb, self.scope_emb)
        for j in range(s):
            if j == 1:
                embs.append(self._edge_input(ctx.edge_h, tokens[:, j : j + 1])[:, 0])
            else:
                embs.append(tables[j](tokens[:, j]))
        x = torch.stack(embs, 1)
        return x + self.slot_pos.weight[: s + 1]

    def slot_hidden(self, ctx: Context, tokens: torch.Tensor) -> torch.Tensor:
        """Final hidden states (R, 1 + s, d) of the slot positions. With a context of batch
        1 and a few rows (≤ 16, e.g. K = 8 samples), the R slot sequences run as one
        sequence of R·(1 + s) queries with a block-causal mask, so the context's keys and
        values are never copied per row (more rows: the mask's cost grows with R², copies
        win)."""
        x = self.slot_inputs(ctx, tokens)
        r, t, d = x.shape
        causal = torch.ones(t, t, dtype=torch.bool, device=x.device).tril()
        shared = ctx.mask.shape[0] == 1 and 1 < r <= _SHARED_ROWS
        if ctx.mask.shape[0] == 1 and r > _SHARED_ROWS:  # many rows: per-row copies win
            ctx = ctx.select(torch.zeros(r, dtype=torch.int64, device=x.device))
        if shared:
            blocks = self._block_masks.get((r, t, x.device))
            if blocks is None:
                blocks = torch.block_diag(*([causal] * r))
                self._block_masks[(r, t, x.device)] = blocks
            x = x.reshape(1, r * t, d)
            mask = torch.cat([ctx.mask.expand(r * t, -1), blocks], 1)[None, None]
        else:
            mask = torch.cat([ctx.mask[:, None, :].expand(-1, t, -1), causal.expand(r, -1, -1)], 2)[
                :, None
            ]
        for blk, past in zip(self.blocks, ctx.kv, strict=True):
            x, _ = blk(x, mask, past)
        return self.ln_f(x).reshape(r, t, d)

    def head(self, j: int, h: torch.Tensor, ctx: Context) -> torch.Tensor:
        """Unconstrained logits of slot ``j`` from hidden states ``h`` (R, d) (edge slot:
        (R, 1 + E), NONE first)."""
        if j == 0:
            return self.head_op(h)
        if j == 1:
            q = self.ptr_q(h)[:, None, :]
            scores = (q * ctx.ptr_keys).sum(-1) / math.sqrt(h.shape[-1])
            scores = scores.masked_fill(~ctx.edge_mask, NEG)
            return torch.cat([self.head_none(h), scores], 1)
        return (self.head_side, self.head_scope, self.head_angle)[j - 2](h)

    def slot_logits(self, ctx: Context, tokens: torch.Tensor) -> list[torch.Tensor]:
        """Logits of slots 0 … s given the first s slot tokens (R, s): s + 1 tensors."""
        h = self.slot_hidden(ctx, tokens)
        return [self.head(j, h[:, j], ctx) for j in range(h.shape[1])]

    def forward(self, b: Batch, ids: torch.Tensor) -> tuple[list[torch.Tensor], Context]:
        """Teacher-forced raw logits of the five slots of actions ``ids`` (B, 5), and the
        context (the training pass; grammar masks are applied by the caller)."""
        ctx = self.encode(b)
        return self.slot_logits(ctx, ids[:, :4]), ctx

    def next_logits(self, ctx: Context, tokens: torch.Tensor) -> torch.Tensor:
        """Logits of slot s only, given the first s slot tokens (R, s)."""
        h = self.slot_hidden(ctx, tokens)
        return self.head(tokens.shape[1], h[:, -1], ctx)
