"""A graph features extractor for stable-baselines3 on ``Origami-v0``'s padded observation.

Dense message passing over the padded CP graph (no PyG needed): node and edge encoders,
``layers`` rounds of edge messages ``MLP([h_u, h_v, h_e])`` summed into both endpoints,
then a readout of masked means of node and edge states, the global features, and a small
per-edge projection flattened in edge order (SB3's policy head is one linear layer over the
features, so it can only point at edge *slots* if the features keep them apart).

Lives in ``agents/`` because it needs torch; ``fold_env`` stays free of torch.
"""

from __future__ import annotations

import gymnasium as gym
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

__all__ = ["OrigamiGraphExtractor"]


def _mlp(d_in: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d_out), nn.ReLU(), nn.Linear(d_out, d_out), nn.ReLU())


class OrigamiGraphExtractor(BaseFeaturesExtractor):
    """Message passing on the padded CP graph (see the module docstring)."""

    def __init__(
        self,
        observation_space: gym.spaces.Dict,
        hidden: int = 64,
        layers: int = 2,
        per_edge: int = 8,
    ) -> None:
        _n_max, f_n = observation_space["node_feats"].shape
        e_max, f_e = observation_space["edge_feats"].shape
        f_g = observation_space["global"].shape[0]
        features = 2 * hidden + f_g + e_max * per_edge
        super().__init__(observation_space, features_dim=features)
        self.node_in = _mlp(f_n, hidden)
        self.edge_in = _mlp(f_e, hidden)
        self.messages = nn.ModuleList(_mlp(3 * hidden, hidden) for _ in range(layers))
        self.updates = nn.ModuleList(_mlp(2 * hidden, hidden) for _ in range(layers))
        self.edge_out = nn.Linear(hidden, per_edge)

    def forward(self, obs: dict[str, th.Tensor]) -> th.Tensor:
        nm = obs["node_mask"].float().unsqueeze(-1)  # (B, N, 1)
        em = obs["edge_mask"].float().unsqueeze(-1)  # (B, E, 1)
        ei = obs["edge_index"].long()  # (B, E, 2); padding rows point at node 0, masked
        h = self.node_in(obs["node_feats"]) * nm
        he = self.edge_in(obs["edge_feats"]) * em
        b, _, d = h.shape
        src = ei[..., 0:1].expand(-1, -1, d)
        dst = ei[..., 1:2].expand(-1, -1, d)
        for msg, upd in zip(self.messages, self.updates, strict=True):
            hu, hv = th.gather(h, 1, src), th.gather(h, 1, dst)
            he = msg(th.cat([hu, hv, he], dim=-1)) * em
            agg = th.zeros_like(h).scatter_add(1, src, he).scatter_add(1, dst, he)
            h = (h + upd(th.cat([h, agg], dim=-1))) * nm
        pooled_n = h.sum(1) / nm.sum(1).clamp(min=1.0)
        pooled_e = he.sum(1) / em.sum(1).clamp(min=1.0)
        slots = (self.edge_out(he) * em).reshape(b, -1)
        return th.cat([pooled_n, pooled_e, obs["global"].float(), slots], dim=-1)
