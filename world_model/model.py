"""The graph world model M_φ(G*, s_t, a_t) → (Δŝ_t, m̂_t, ĉ_{t+1}) (paper §3.3, eq. 2).

The crease pattern G* is the graph (CP vertices as nodes, CP edges as edges); the state
lives on the edges. One forward pass handles a batch of graphs of any sizes, concatenated
(``edge_index`` offset by the nodes before, ``node_batch``/``edge_batch`` naming each row's
graph): message passing gathers with indexing and sums with ``index_add_``, pooling uses
``index_add_`` / ``scatter_reduce``; nothing is padded.

**Inputs** (:func:`world_model.data.graph_inputs`): the env's node features (paper and
folded position, outline flag) and edge features (α/180, ρ, z and z₀ one-hots, length,
paper and folded direction), the view (cos ψ, sin ψ, b), and the action on the graph: op,
side, scope and angle tokens (a "none" token for unused slots) embedded into the global
latent, the seed edge marked, and every vertex's signed distance to the seed's line, in the
folded view (its sign made independent of the turn-over mirror) and on the paper (times
the side's sign, so positive is the side that is asked to move), with on-line flags, and
per edge whether its folded image lies on the line or crosses it, its turn from the
paper direction to the folded one (cos, sin), and whether its two faces show their front
or their back to the viewer (signed areas of G*'s faces, paper against folded), which
decides the sign of a fold's Δα.

**Network**: encoders (node, edge, global) → ``layers`` residual blocks, each updating the
edges from their two endpoints and the global latent, the nodes from the mean of their
edges, and the global latent from the edges' mean and the seed edge → heads:

* per edge: Δŝ (Δα/180, Δρ), the locality-mask logit m̂ and the violation logit ĉ;
  ŝ_{t+1} = s_t + Δŝ ⊙ expand(m̂) (:meth:`WorldModel.next_state`);
* per graph: step validity (logit), reason class (logits over ``REASONS``, ``ok`` among
  them), goal progress (the goal distance after the step, in [0, 1]).

:meth:`WorldModel.predict` is the planner's entry point: one state, K candidate actions,
one forward pass.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 (the torch convention)
from torch import nn

from fold_env.dataengine.engine import REASONS
from fold_env.envs.origami.specs import EDGE_FEATURES, NODE_FEATURES
from fold_env.sim.actions import OPS, FoldAction, Op, uses_slots

__all__ = ["Prediction", "WMConfig", "WorldModel"]

#: Token vocabularies: side (left, right, none), scope (all, flap, none), angle (8 fold
#: bins, then 7 rotation bins, then none).
N_SIDE, N_SCOPE, N_ANGLE = 3, 3, 16
_ROTATE = OPS.index(Op.ROTATE)
_N_NODE_EXTRA, _N_EDGE_EXTRA = 4, 10


@dataclass
class WMConfig:
    """The model's shape (stored in every checkpoint's sidecar)."""

    hidden: int = 64
    layers: int = 4
    n_ops: int = len(OPS)
    n_reasons: int = len(REASONS)
    node_features: int = len(NODE_FEATURES)
    edge_features: int = len(EDGE_FEATURES)
    #: |distance| to the seed line (in units of the CP's diameter) that counts as on it
    line_tol: float = 1e-5

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> WMConfig:
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def mlp(d_in: int, d: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d), nn.LayerNorm(d), nn.ReLU(), nn.Linear(d, d_out))


class Block(nn.Module):
    """One round of message passing: edges ← (edge, both endpoints, global); nodes ← (node,
    mean of incident edges, global); global ← (global, mean of edges, seed edge). Each
    update is residual, its first layer a sum of per-part linear maps (the node and
    global parts computed once per node / graph, then gathered). The last block updates
    no nodes (the heads read edges and the global latent only)."""

    def __init__(self, h: int, *, last: bool = False) -> None:
        super().__init__()
        self.last = last
        self.e_self = nn.Linear(h, h)
        self.e_ends = nn.Linear(h, 2 * h, bias=False)
        self.g_proj = nn.Linear(h, (2 if last else 3) * h, bias=False)  # → edges, global, nodes
        self.e_out = nn.Sequential(nn.LayerNorm(h), nn.ReLU(), nn.Linear(h, h))
        if not last:
            self.n_self = nn.Linear(h, h)
            self.n_agg = nn.Linear(h, h, bias=False)
            self.n_out = nn.Sequential(nn.LayerNorm(h), nn.ReLU(), nn.Linear(h, h))
        self.g_edges = nn.Linear(2 * h, h, bias=False)
        self.g_out = nn.Sequential(nn.LayerNorm(h), nn.ReLU(), nn.Linear(h, h))

    def forward(
        self, e: torch.Tensor, n: torch.Tensor, g: torch.Tensor, gr: dict[str, torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        src, dst = gr["src"], gr["dst"]
        gp = self.g_proj(g).chunk(2 if self.last else 3, dim=-1)
        hs, hd = self.e_ends(n).chunk(2, dim=-1)
        e = e + self.e_out(
            self.e_self(e) + _at(hs, src) + _at(hd, dst) + _at(gp[0], gr["edge_batch"])
        )
        if not self.last:
            agg = torch.zeros_like(n).index_add_(0, src, e).index_add_(0, dst, e)
            agg = agg * gr["inv_degree"]
            n = n + self.n_out(self.n_self(n) + self.n_agg(agg) + _at(gp[2], gr["node_batch"]))
        pooled = torch.cat([_mean(e, gr["edge_batch"], gr["inv_n_edges"]), _seed(e, gr)], -1)
        g = g + self.g_out(gp[1] + self.g_edges(pooled))
        return e, n, g


def _at(x: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """``x[index]`` for an index vector (``index_select``: cheaper than advanced indexing)."""
    return x.index_select(0, index)


def _mean(x: torch.Tensor, batch: torch.Tensor, inv_count: torch.Tensor) -> torch.Tensor:
    out = x.new_zeros(inv_count.shape[0], x.shape[1]).index_add_(0, batch, x)
    return out * inv_count


def _seed(e: torch.Tensor, gr: dict[str, torch.Tensor]) -> torch.Tensor:
    """Each graph's seed-edge row (zeros for an action without a seed edge)."""
    return _at(e, gr["seed"]) * gr["has_seed"]


class WorldModel(nn.Module):
    """The graph world model (see the module docstring)."""

    def __init__(self, config: WMConfig) -> None:
        super().__init__()
        self.config = c = config
        h = c.hidden
        self.node_enc = mlp(c.node_features + _N_NODE_EXTRA, h, h)
        self.edge_enc = mlp(c.edge_features + _N_EDGE_EXTRA, h, h)
        self.view_enc = nn.Linear(3, h)
        self.op_emb = nn.Embedding(c.n_ops, h)
        self.side_emb = nn.Embedding(N_SIDE, h)
        self.scope_emb = nn.Embedding(N_SCOPE, h)
        self.angle_emb = nn.Embedding(N_ANGLE, h)
        self.global_enc = nn.Sequential(nn.LayerNorm(h), nn.ReLU(), nn.Linear(h, h))
        self.blocks = nn.ModuleList(Block(h, last=i == c.layers - 1) for i in range(c.layers))
        self.edge_head_g = nn.Linear(h, h, bias=False)
        self.edge_head = mlp(h, h, 4)  # Δα/180, Δρ, mask logit, violation logit
        self.graph_head = mlp(4 * h, h, 2 + c.n_reasons)  # validity, goal, reasons
        slots = torch.tensor([uses_slots(op) for op in OPS[: c.n_ops]], dtype=torch.bool)
        self.register_buffer("uses", slots, persistent=False)

    # ------------------------------------------------------------------ inputs
    def _tokens(self, action: torch.Tensor) -> tuple[torch.Tensor, ...]:
        op = action[:, 0]
        uses = self.uses[op]
        side = torch.where(uses[:, 1], action[:, 2], N_SIDE - 1)
        scope = torch.where(uses[:, 2], action[:, 3], N_SCOPE - 1)
        angle = torch.where(op == _ROTATE, action[:, 4] + 8, action[:, 4])
        angle = torch.where(uses[:, 3], angle, N_ANGLE - 1)
        return op, side, scope, angle, uses[:, 0]

    def _graph(self, x: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Index tensors shared by the blocks (degrees, counts, the seed rows)."""
        src, dst = x["edge_index"][0], x["edge_index"][1]
        n_nodes, b = x["node_x"].shape[0], x["graph_x"].shape[0]
        eb, nb = x["edge_batch"], x["node_batch"]
        deg = torch.bincount(src, minlength=n_nodes) + torch.bincount(dst, minlength=n_nodes)
        n_e = torch.bincount(eb, minlength=b)
        op, side, scope, angle, has_seed = self._tokens(x["action"])
        local = torch.where(has_seed, x["action"][:, 1], 0)
        return {
            "src": src,
            "dst": dst,
            "edge_batch": eb,
            "node_batch": nb,
            "inv_degree": (1.0 / deg.clamp(min=1).float())[:, None],
            "inv_n_edges": (1.0 / n_e.clamp(min=1).float())[:, None],
            "seed": x["edge_offset"] + local,
            "has_seed": has_seed[:, None].float(),
            "op": op,
            "side": side,
            "scope": scope,
            "angle": angle,
        }

    def _line_features(
        self, x: dict[str, torch.Tensor], gr: dict[str, torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per vertex and per edge: where it lies relative to the seed edge's line, on the
        paper (moving side positive) and folded (viewer's frame, mirror undone); both
        frames at once, as the two rows of ``xy`` (N, 2 frames, 2 coordinates)."""
        nb, src, dst, ex = gr["node_batch"], gr["src"], gr["dst"], x["edge_x"]
        xy = x["node_x"][:, 0:4].reshape(-1, 2, 2)
        u, v = _at(src, gr["seed"]), _at(dst, gr["seed"])
        d = _at(xy, v) - _at(xy, u)
        d = d / d.norm(dim=-1, keepdim=True).clamp(min=1e-9)
        normal = torch.stack([-d[..., 1], d[..., 0]], -1)  # (B, 2, 2): left of u → v
        # sign per graph and frame: the side asked for (paper), the mirror undone (folded)
        sign = torch.stack(
            [torch.where(gr["side"] == 1, -1.0, 1.0), 1.0 - 2.0 * x["graph_x"][:, 2]], -1
        )
        sign = sign * gr["has_seed"]
        dist = ((xy - _at(_at(xy, u), nb)) * _at(normal, nb)).sum(-1) * _at(sign, nb)  # (N, 2)
        tol = self.config.line_tol
        on = (dist.abs() < tol).float() * _at(gr["has_seed"], nb)
        node = torch.cat([dist, on], -1)  # paper, folded, on paper line, on folded line
        is_seed = torch.zeros(len(src), device=src.device)
        is_seed = is_seed.index_fill_(0, gr["seed"][gr["has_seed"][:, 0] > 0], 1.0)
        ds, dd, os_, od = _at(dist, src), _at(dist, dst), _at(on, src), _at(on, dst)
        edge = torch.cat(
            [
                is_seed[:, None],
                os_ * od,  # the edge lies on the line (paper, folded)
                (ds + dd) / 2,
                # the folded edge crosses the line (its ends strictly on both sides)
                ((ds[:, 1:] * dd[:, 1:]) < -(tol * tol)).float(),
                # the edge's turn from paper to folded view (cos, sin): equal on the
                # edges of a face that kept its orientation
                (ex[:, 13:15] * ex[:, 15:17]).sum(-1, keepdim=True),
                (ex[:, 13] * ex[:, 16] - ex[:, 14] * ex[:, 15])[:, None],
                self._face_orientation(x),
            ],
            -1,
        )
        return node, edge

    @staticmethod
    def _face_orientation(x: dict[str, torch.Tensor]) -> torch.Tensor:
        """Per edge, its left and right face's orientation as the viewer sees it: +1 where
        the face shows its front (its folded outline turns the way its paper outline
        does), −1 where its back, 0 for no face. The sign of a fold's Δα follows it."""
        xy = x["node_x"][:, 0:4]
        a, b = _at(xy, x["face_vertex"]), _at(xy, x["face_next"])
        cross = a[:, 0::2] * b[:, 1::2] - a[:, 1::2] * b[:, 0::2]  # (corners, paper/folded)
        n_f = int(x["n_faces"].sum())
        area = cross.new_zeros(n_f, 2).index_add_(0, x["face_of"], cross)
        orient = torch.cat([torch.sign(area[:, 0] * area[:, 1]), area.new_zeros(1)])
        ef = torch.where(x["edge_faces"] >= 0, x["edge_faces"], n_f)  # −1 → the zero row
        return orient[ef]

    # ------------------------------------------------------------------ forward
    def forward(self, x: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Raw outputs of a batch (see :func:`world_model.data.graph_inputs` for ``x``):
        ``delta`` (E, 2), ``mask_logit``/``violation_logit`` (E,), ``valid_logit`` (B,),
        ``reason_logits`` (B, R), ``goal`` (B,) in [0, 1]."""
        gr = self._graph(x)
        node_extra, edge_extra = self._line_features(x, gr)
        n = self.node_enc(torch.cat([x["node_x"], node_extra], -1))
        e = self.edge_enc(torch.cat([x["edge_x"], edge_extra], -1))
        g = self.view_enc(x["graph_x"]) + self.op_emb(gr["op"]) + self.side_emb(gr["side"])
        g = self.global_enc(g + self.scope_emb(gr["scope"]) + self.angle_emb(gr["angle"]))
        for block in self.blocks:
            e, n, g = block(e, n, g, gr)
        eb = gr["edge_batch"]
        edge_out = self.edge_head(e + _at(self.edge_head_g(g), eb))
        emax = torch.full_like(g, -1e4).scatter_reduce(
            0, eb[:, None].expand_as(e), e, "amax", include_self=True
        )
        pooled = torch.cat([g, _mean(e, eb, gr["inv_n_edges"]), emax, _seed(e, gr)], -1)
        graph_out = self.graph_head(pooled)
        return {
            "delta": edge_out[:, :2],
            "mask_logit": edge_out[:, 2],
            "violation_logit": edge_out[:, 3],
            "valid_logit": graph_out[:, 0],
            "goal": torch.sigmoid(graph_out[:, 1]),
            "reason_logits": graph_out[:, 2:],
        }

    @staticmethod
    def next_state(
        alpha: torch.Tensor, rho: torch.Tensor, out: dict[str, torch.Tensor]
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """ŝ_{t+1} = s_t + Δŝ_t ⊙ expand(m̂_t) (eq. 2) on the two channels: α in degrees
        (its channel is α/180), ρ."""
        m = torch.sigmoid(out["mask_logit"])
        return alpha + 180.0 * out["delta"][:, 0] * m, rho + out["delta"][:, 1] * m

    # ------------------------------------------------------------------ inference
    @torch.inference_mode()
    def predict(self, task: Any, state: Any, actions: list[FoldAction]) -> Prediction:
        """The K candidates' predictions on one state in one forward pass.

        ``task`` is an env :class:`~fold_env.envs.origami.types.EnvTask`, a
        :class:`~fold_env.tasks.types.TaskInstance` or anything with a ``cp`` (G*);
        ``state`` a :class:`~fold_env.sim.state.FoldState` of it; ``actions`` K
        :class:`FoldAction` values. Every candidate is predicted as if it were applied
        (the planner weighs ``next_alpha``/``next_rho`` by ``valid`` itself)."""
        from .data import predict_inputs  # fold_env featurization, imported on use

        # (no dropout or batch norm: train and eval mode compute the same)
        x = predict_inputs(task, state, actions, device=self.device)
        out = self(x)
        k, n_e = len(actions), state.cp.n_edges
        alpha = 180.0 * x["edge_x"][:, 0]  # the state's α, as featurized (α/180)
        rho = x["edge_x"][:, 1]
        na, nr = self.next_state(alpha, rho, out)

        def per(t: torch.Tensor) -> np.ndarray:
            return t.reshape(k, n_e).cpu().numpy()

        return Prediction(
            next_alpha=per(na),
            next_rho=per(nr),
            mask=per(torch.sigmoid(out["mask_logit"])),
            violation=per(torch.sigmoid(out["violation_logit"])),
            valid=torch.sigmoid(out["valid_logit"]).cpu().numpy(),
            reason=F.softmax(out["reason_logits"], -1).cpu().numpy(),
            goal=out["goal"].cpu().numpy(),
            reasons=REASONS[: self.config.n_reasons],
        )

    @property
    def device(self) -> torch.device:
        return next(self.parameters()).device


@dataclass
class Prediction:
    """Per candidate k (K rows): ``next_alpha`` (K, E) degrees and ``next_rho`` (K, E),
    ŝ_{t+1}; ``mask`` (K, E) m̂; ``violation`` (K, E) ĉ; ``valid`` (K,) P(valid);
    ``reason`` (K, R) probabilities over ``reasons``; ``goal`` (K,) the predicted goal
    distance after the step (the MPC's U_goal)."""

    next_alpha: np.ndarray
    next_rho: np.ndarray
    mask: np.ndarray
    violation: np.ndarray
    valid: np.ndarray
    reason: np.ndarray
    goal: np.ndarray
    reasons: tuple[str, ...]

    def snapped_alpha(self, step: float = 22.5) -> np.ndarray:
        """``next_alpha`` rounded to the nearest multiple of ``step`` degrees (the angle
        bins): eq. 2's soft gate leaves e.g. 179.3° where the step folds to 180°, which
        an exact comparison with a target (0.5° tolerance) would count as a miss."""
        return np.clip(np.round(self.next_alpha / step) * step, -180.0, 180.0)
