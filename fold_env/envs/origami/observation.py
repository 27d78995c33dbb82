"""State → observation: the padded Dict view and the native graph view.

Both are built from the same per-CP constant features (paper positions, lengths, labels:
computed once per CP and cached) and per-state features (angles, crease memory, folded
positions). Every call returns freshly allocated arrays: Gymnasium 1.4's checker rejects
observations that share memory with earlier ones, and callers may keep them.
"""

from __future__ import annotations

import weakref

import numpy as np
from gymnasium.spaces import GraphInstance

from ...cp.pattern import CreasePattern
from ...sim.state import FoldState
from .specs import EDGE_FEATURES, FEATURE_BOUND, NODE_FEATURES, Z_CLASSES, SpaceSpec
from .types import EnvTask

__all__ = ["ObservationBuilder", "graph_observation", "node_edge_features", "padded_observation"]

_N_E = len(EDGE_FEATURES)
_Z_INDEX = {c: i for i, c in enumerate(Z_CLASSES)}

#: Per CP: (paper node features, constant edge features, diameter, outline mask); CP-only.
_CP_CACHE: weakref.WeakKeyDictionary[CreasePattern, tuple] = weakref.WeakKeyDictionary()


def _one_hot(labels: np.ndarray) -> np.ndarray:
    idx = np.array([_Z_INDEX.get(str(z), _Z_INDEX["U"]) for z in labels], dtype=np.int64)
    return _one_hot_index(idx)


def _one_hot_index(idx: np.ndarray) -> np.ndarray:
    out = np.zeros((len(idx), len(Z_CLASSES)), dtype=np.float32)
    out[np.arange(len(idx)), idx] = 1.0
    return out


def _z_index(state: FoldState, boundary: np.ndarray) -> np.ndarray:
    """Index into :data:`Z_CLASSES` of every edge's current crease type, from α and ρ
    with array ops (the same classes as :attr:`FoldState.z`, without its per-edge string
    array: building the one-hot from strings was the observation's main cost)."""
    alpha = state.alpha
    flat = np.where(state.rho > 0, _Z_INDEX["F"], _Z_INDEX["U"])
    flat[boundary] = _Z_INDEX["B"]
    return np.where(alpha > 0, _Z_INDEX["V"], np.where(alpha < 0, _Z_INDEX["M"], flat))


def _cp_constants(cp: CreasePattern) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    got = _CP_CACHE.get(cp)
    if got is None:
        xy = np.asarray(cp.vertices_coords, dtype=float)[:, :2]
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        diam = float(np.hypot(*(hi - lo))) or 1.0
        nodes = np.zeros((cp.n_vertices, len(NODE_FEATURES)), dtype=np.float32)
        nodes[:, 0:2] = (xy - (lo + hi) / 2) / diam
        nodes[:, 4] = np.asarray(cp.vertices_is_boundary, dtype=np.float32)
        edges = np.zeros((cp.n_edges, _N_E), dtype=np.float32)
        z0 = np.where(np.asarray(cp.edges_is_boundary), "B", cp.edges_assignment)
        edges[:, 7:12] = _one_hot(z0)
        length = np.asarray(cp.edges_length, dtype=float)
        edges[:, 12] = length / diam
        vec = np.asarray(cp.edges_vector, dtype=float)[:, :2]
        edges[:, 13:15] = vec / np.maximum(length, 1e-300)[:, None]
        # FoldState.z's B: a flat edge labelled B (outline flags alone do not make a B)
        b_label = np.asarray(cp.edges_assignment == "B")
        for a in (nodes, edges, b_label):
            a.setflags(write=False)
        got = (nodes, edges, diam, b_label)
        _CP_CACHE[cp] = got
    return got


def node_edge_features(
    task: EnvTask, state: FoldState, spec: SpaceSpec
) -> tuple[np.ndarray, np.ndarray]:
    """Unpadded ``(node_feats (V, F_N), edge_feats (E, F_E))`` of a state, fresh arrays."""
    cp = task.cp
    nodes_c, edges_c, diam, b_label = _cp_constants(cp)
    nodes = nodes_c.copy()
    # a 3-D state (open partial fold): the viewer's orthographic projection of the pose
    fv = np.asarray(
        state.vertices_view if state.is_flat else state.vertices_view3d[:, :2], dtype=float
    )
    lo, hi = fv.min(axis=0), fv.max(axis=0)
    nodes[:, 2:4] = np.clip((fv - (lo + hi) / 2) / diam, -FEATURE_BOUND, FEATURE_BOUND)
    edges = np.zeros((cp.n_edges, len(spec.edge_feature_names)), dtype=np.float32)
    edges[:, :_N_E] = edges_c
    edges[:, 0] = state.alpha / 180.0
    edges[:, 1] = state.rho
    edges[:, 2:7] = _one_hot_index(_z_index(state, b_label))
    ev = cp.edges_vertices
    fvec = fv[ev[:, 1]] - fv[ev[:, 0]]
    flen = np.hypot(fvec[:, 0], fvec[:, 1])
    edges[:, 15:17] = fvec / np.maximum(flen, 1e-300)[:, None]
    if spec.goal_conditioned:
        edges[:, _N_E] = task.target_alpha / 180.0
    return nodes, edges


def global_features(
    task: EnvTask, state: FoldState, spec: SpaceSpec, elapsed: int, t_max: int | None
) -> np.ndarray:
    """ψ, b, the env's step count t / T (clipped to 1), and the CP's size over the caps."""
    a = np.pi / 4 * state.psi
    t_frac = min(elapsed / t_max, 1.0) if t_max else 0.0
    return np.array(
        [
            np.cos(a),
            np.sin(a),
            float(state.flipped),
            t_frac,
            task.cp.n_vertices / spec.n_max,
            task.cp.n_edges / spec.e_max,
        ],
        dtype=np.float32,
    )


def pad_graph(
    nodes: np.ndarray, edges: np.ndarray, links: np.ndarray, spec: SpaceSpec
) -> dict[str, np.ndarray]:
    """Node/edge feature rows and edge endpoints padded to the caps, with their masks."""
    n_v, n_e = len(nodes), len(edges)
    node_feats = np.zeros((spec.n_max, nodes.shape[1]), dtype=np.float32)
    node_feats[:n_v] = nodes
    edge_feats = np.zeros((spec.e_max, edges.shape[1]), dtype=np.float32)
    edge_feats[:n_e] = edges
    edge_index = np.zeros((spec.e_max, 2), dtype=np.int64)
    edge_index[:n_e] = links
    node_mask = np.zeros(spec.n_max, dtype=np.int8)
    node_mask[:n_v] = 1
    edge_mask = np.zeros(spec.e_max, dtype=np.int8)
    edge_mask[:n_e] = 1
    return {
        "node_feats": node_feats,
        "edge_feats": edge_feats,
        "edge_index": edge_index,
        "node_mask": node_mask,
        "edge_mask": edge_mask,
    }


def padded_observation(
    task: EnvTask,
    state: FoldState,
    spec: SpaceSpec,
    action_mask: np.ndarray,
    elapsed: int,
    t_max: int | None,
) -> dict[str, np.ndarray]:
    """The ``Origami-v0`` observation (a flat Dict padded to the caps)."""
    nodes, edges = node_edge_features(task, state, spec)
    return {
        **pad_graph(nodes, edges, task.cp.edges_vertices, spec),
        "global": global_features(task, state, spec, elapsed, t_max),
        "goal_tokens": np.array(task.goal_tokens, dtype=np.int64),
        "action_mask": np.asarray(action_mask, dtype=np.int8).copy(),
    }


def graph_observation(
    task: EnvTask,
    state: FoldState,
    spec: SpaceSpec,
    action_mask: np.ndarray,
    elapsed: int,
    t_max: int | None,
) -> dict[str, object]:
    """The ``OrigamiGraph-v0`` observation: a GraphInstance plus global, goal and mask."""
    nodes, edges = node_edge_features(task, state, spec)
    return {
        "graph": GraphInstance(
            nodes=nodes, edges=edges, edge_links=np.array(task.cp.edges_vertices, dtype=np.int64)
        ),
        "global": global_features(task, state, spec, elapsed, t_max),
        "goal_tokens": np.array(task.goal_tokens, dtype=np.int64),
        "action_mask": np.asarray(action_mask, dtype=np.int8).copy(),
    }


class ObservationBuilder:
    """Builds one env's observations, reusing the state-dependent rows while the state
    object stays the same (an invalid action is a no-op: the next observation differs only
    in ``global``'s t/T and in the mask) and the per-task padded constants across states.

    Every call still hands out fresh arrays (copies of the kept ones): Gymnasium's checker
    and callers that keep observations need that. The kept arrays are never handed out.
    """

    def __init__(self, spec: SpaceSpec, mode: str = "dict") -> None:
        if mode not in ("dict", "graph"):
            raise ValueError(f"mode must be 'dict' or 'graph', got {mode!r}")
        self.spec = spec
        self.mode = mode
        self._task: EnvTask | None = None
        self._task_parts: dict[str, np.ndarray] = {}
        self._state: FoldState | None = None
        self._state_parts: dict[str, np.ndarray] = {}

    def __call__(
        self,
        task: EnvTask,
        state: FoldState,
        action_mask: np.ndarray,
        elapsed: int,
        t_max: int | None,
    ) -> dict[str, object]:
        spec = self.spec
        if task is not self._task:
            self._task, self._state = task, None
            self._task_parts = {"goal_tokens": np.array(task.goal_tokens, dtype=np.int64)}
            if self.mode == "dict":
                n_v, n_e = task.cp.n_vertices, task.cp.n_edges
                edge_index = np.zeros((spec.e_max, 2), dtype=np.int64)
                edge_index[:n_e] = task.cp.edges_vertices
                node_mask = np.zeros(spec.n_max, dtype=np.int8)
                node_mask[:n_v] = 1
                edge_mask = np.zeros(spec.e_max, dtype=np.int8)
                edge_mask[:n_e] = 1
                self._task_parts.update(
                    edge_index=edge_index, node_mask=node_mask, edge_mask=edge_mask
                )
            else:
                self._task_parts["edge_links"] = np.array(task.cp.edges_vertices, dtype=np.int64)
        if state is not self._state:
            nodes, edges = node_edge_features(task, state, spec)
            if self.mode == "dict":
                node_feats = np.zeros((spec.n_max, nodes.shape[1]), dtype=np.float32)
                node_feats[: len(nodes)] = nodes
                edge_feats = np.zeros((spec.e_max, edges.shape[1]), dtype=np.float32)
                edge_feats[: len(edges)] = edges
                nodes, edges = node_feats, edge_feats
            self._state, self._state_parts = state, {"nodes": nodes, "edges": edges}
        sp, tp = self._state_parts, self._task_parts
        common = {
            "global": global_features(task, state, spec, elapsed, t_max),
            "goal_tokens": tp["goal_tokens"].copy(),
            "action_mask": np.array(action_mask, dtype=np.int8),
        }
        if self.mode == "graph":
            graph = GraphInstance(
                nodes=sp["nodes"].copy(),
                edges=sp["edges"].copy(),
                edge_links=tp["edge_links"].copy(),
            )
            return {"graph": graph, **common}
        return {
            "node_feats": sp["nodes"].copy(),
            "edge_feats": sp["edges"].copy(),
            "edge_index": tp["edge_index"].copy(),
            "node_mask": tp["node_mask"].copy(),
            "edge_mask": tp["edge_mask"].copy(),
            **common,
        }
