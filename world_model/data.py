"""Training data of the world model: data-engine datasets turned into fast graph batches.

Each split's dataset is a data-engine directory (:mod:`fold_env.dataengine.engine`),
generated on demand under ``data_dir/<split>`` (:func:`ensure_dataset`). Training reads it
through a *feature cache* made once per dataset (:func:`build_cache`, a file
``wm-features-v<N>.npz`` next to the shards):

* every row's state is rebuilt exactly (the instance's expert state s_k, then the row's
  ``prefix`` action through Level-0 for ``swap`` / ``after_partial`` rows) and checked
  against the row's stored α and ρ;
* the env's own per-vertex / per-edge features of that state are taken from
  :func:`fold_env.envs.origami.observation.node_edge_features` (the features the proposer
  and the RL baselines see). The CP constants (paper position, labels, length, direction,
  and G*'s faces, which the model reads for face orientations) are kept once per
  instance, the state's columns (α, ρ, z, folded position and direction) once per row;
* the goal-progress target (the goal distance of the next state to the instance's target,
  :func:`fold_env.envs.origami.reward.goal_distance`) and whether the action is in the
  env's cheap candidate mask (:class:`~fold_env.envs.origami.masks.CandidateMasker`, for
  the baseline) are computed per row.

Rebuilding states is what costs (building the instances, a Level-0 step per prefix row):
4–6 minutes for the default dataset on two processes of a busy 2-core machine, once. A batch is then a few
numpy gathers (:meth:`FeatureStore.batch`), concatenated graphs with offsets, no padding.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
import weakref
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from fold_env.cp.io.atomic import atomic_write_bytes
from fold_env.dataengine.engine import REASONS, DataConfig, generate
from fold_env.dataengine.loader import DatasetError, TransitionDataset
from fold_env.envs.origami.generator import TaskGenerator
from fold_env.envs.origami.masks import CandidateMasker, action_table
from fold_env.envs.origami.observation import node_edge_features
from fold_env.envs.origami.reward import goal_distance
from fold_env.envs.origami.specs import EDGE_FEATURES, NODE_FEATURES, Z_CLASSES, SpaceSpec
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import OPS, FoldAction
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.state import FoldState

__all__ = [
    "CACHE_VERSION",
    "EVAL_TRANSITIONS",
    "FEATURE_SPEC",
    "FeatureStore",
    "build_cache",
    "ensure_dataset",
    "graph_inputs",
    "predict_inputs",
    "task_for",
]

#: Version of the feature cache's layout (a cache of another version is rebuilt).
CACHE_VERSION = 2
#: Transitions of each evaluation split's dataset (val, test_iid, test_ood): enough for one
#: setting (8 instances) of every category. The engine's plan takes one setting per
#: category per round, in registry order, so 10,000 would stop after 14 of the 25 and
#: leave the complex tier (listed last) out.
EVAL_TRANSITIONS = 30_000
#: The env's feature spec the world model reads (not goal-conditioned: the target is not
#: an input; the goal head predicts the remaining distance from the state and G*).
FEATURE_SPEC = SpaceSpec(n_max=1 << 16, e_max=1 << 16)

_N_NODE, _N_EDGE = len(NODE_FEATURES), len(EDGE_FEATURES)
#: Columns of the edge features that depend on the state (the rest are CP constants).
_ALPHA, _RHO, _Z, _FDIR = 0, 1, slice(2, 7), slice(15, 17)
_FOLD_XY = slice(2, 4)


# ----------------------------------------------------------------------------- datasets
def ensure_dataset(
    data_dir: str | Path,
    split: str,
    *,
    transitions: int | None = None,
    seed: int = 0,
    workers: int = 2,
) -> Path:
    """The data-engine dataset of ``split`` under ``data_dir/split``, generated if missing.

    ``transitions`` defaults to the engine's default (76,000) for ``train`` and
    :data:`EVAL_TRANSITIONS` for the evaluation splits. An existing directory is reused
    (and finished, if a run was interrupted); one made with another config is an error."""
    root = Path(data_dir) / split
    n = transitions or (DataConfig.target_transitions if split == "train" else EVAL_TRANSITIONS)
    config = DataConfig(target_transitions=n, seed=seed, split=split)
    mpath = root / "manifest.json"
    if mpath.exists():
        manifest = json.loads(mpath.read_text())
        if len(manifest.get("shards", {})) == len(manifest.get("plan", [None])):
            if manifest.get("config") != config.to_dict():
                raise DatasetError(
                    f"{root} was made with {manifest.get('config')}, not {config.to_dict()}; "
                    "remove it or point data_dir elsewhere"
                )
            return root
    print(
        f"world model: generating the {split} dataset ({n} transitions) in {root} ...",
        file=sys.stderr,
    )
    rep = generate(root, config, workers=workers)
    print(f"world model: {rep.transitions} transitions in {rep.seconds:.0f} s", file=sys.stderr)
    return root


def task_for(iid: str) -> EnvTask:
    """The env's :class:`EnvTask` of an OrigamiCode instance (G*, start, target), built the
    way the env builds it (:meth:`TaskGenerator.get`), with caps that fit any CP."""
    global _GENERATOR
    if _GENERATOR is None:
        _GENERATOR = TaskGenerator(FEATURE_SPEC, split="train")
    return _GENERATOR.get(iid)


_GENERATOR: TaskGenerator | None = None


# ----------------------------------------------------------------------------- cache
def _rows_of_shards(ds: TransitionDataset) -> list[tuple[int, int]]:
    """Row ranges of the dataset's shards (its items are numbered shard by shard)."""
    out, start = [], 0
    for name in sorted(ds.manifest["shards"]):
        n = int(ds.manifest["shards"][name]["transitions"])
        out.append((start, start + n))
        start += n
    return out


def _canonical_flat(action: np.ndarray, n_edges: int) -> int:
    """Index of an action vector in the joint mask of ``action_table(OPS, n_edges)``."""
    vec = FoldAction.from_vector(action.tolist()).to_vector()
    return int(np.ravel_multi_index(vec, action_table(OPS, n_edges).joint_shape))


def _featurize_range(args: tuple[str, int, int]) -> dict[str, Any]:
    """Rows ``start:stop`` of the dataset at ``root``: rebuilt states, features, targets."""
    root, start, stop = args
    ds = TransitionDataset(root, check=False)  # the parent checked the checksums
    sim = Level0Sim()
    masker = CandidateMasker(FEATURE_SPEC, sim)
    insts: dict[str, dict[str, Any]] = {}
    rows: dict[str, list[Any]] = {k: [] for k in _ROW_KEYS}
    nodes: list[np.ndarray] = []
    edges: dict[str, list[np.ndarray]] = {k: [] for k in _EDGE_ROW_KEYS}
    states: dict[tuple[str, int, tuple[int, ...]], FoldState] = {}
    feats: dict[int, tuple[np.ndarray, np.ndarray, frozenset[int]]] = {}
    mismatches = 0
    for i in range(start, stop):
        item = ds[i]
        iid = ds.instance_id(i)
        task = task_for(iid)
        cp = task.cp
        if iid not in insts:
            n_nodes, n_edges = node_edge_features(task, task.start, FEATURE_SPEC)
            n_nodes[:, _FOLD_XY] = 0.0
            n_edges[:, [_ALPHA, _RHO]] = 0.0
            n_edges[:, _Z] = 0.0
            n_edges[:, _FDIR] = 0.0
            insts[iid] = {
                "nodes": n_nodes,
                "edges": n_edges,
                "edge_index": np.asarray(cp.edges_vertices, dtype=np.int32),
                **face_arrays(cp),
                "b_label": np.asarray(cp.edges_assignment == "B"),
                "target_alpha": np.asarray(task.target_alpha, dtype=np.float32),
                "creases": np.asarray(task.creases),
            }
        k = int(item["step"])
        prefix = tuple(int(x) for x in item["prefix"])
        key = (iid, k, prefix)
        state = states.get(key)
        if state is None:
            inst_states = task_states(iid)
            state = inst_states[k]
            if prefix[0] >= 0:
                res = sim.step(cp, state, FoldAction.from_vector(list(prefix)))
                if not res.valid:
                    raise DatasetError(f"{root}: row {i}: its prefix action is invalid")
                state = res.next_state
            states[key] = state
        if not (
            np.array_equal(state.alpha.astype(np.float32), item["alpha"].numpy())
            and np.array_equal(state.rho.astype(np.float32), item["rho"].numpy())
        ):
            mismatches += 1
        got = feats.get(id(state))
        if got is None:
            nf, ef = node_edge_features(task, state, FEATURE_SPEC)
            cand = frozenset(action_table(OPS, cp.n_edges).flat[masker.rows(cp, state)].tolist())
            got = feats[id(state)] = (nf[:, _FOLD_XY].copy(), ef, cand)
        fold_xy, ef, cand = got
        action = item["action"].numpy()
        next_alpha = item["next_alpha"].numpy()
        inst = insts[iid]
        rows["iid"].append(iid)
        rows["action"].append(action.astype(np.int32))
        for name in ("valid", "noop", "reason", "kind", "step", "psi", "flipped"):
            rows[name].append(item[name].item())
        rows["t"].append(state.t)
        rows["goal_now"].append(
            goal_distance(item["alpha"].numpy(), inst["target_alpha"], inst["creases"])
        )
        rows["goal_next"].append(goal_distance(next_alpha, inst["target_alpha"], inst["creases"]))
        rows["in_cheap"].append(_canonical_flat(action, cp.n_edges) in cand)
        nodes.append(fold_xy.astype(np.float32))
        edges["alpha"].append(item["alpha"].numpy())
        edges["rho"].append(item["rho"].numpy())
        edges["z"].append(ef[:, _Z].argmax(axis=1).astype(np.int8))
        edges["fold_dir"].append(ef[:, _FDIR].astype(np.float32))
        edges["next_alpha"].append(next_alpha)
        edges["next_rho"].append(item["next_rho"].numpy())
        edges["mask"].append(item["mask"].numpy())
        edges["violation"].append(item["violation"].numpy())
    return {"insts": insts, "rows": rows, "nodes": nodes, "edges": edges, "bad": mismatches}


_ROW_KEYS = (
    "iid",
    "action",
    "valid",
    "noop",
    "reason",
    "kind",
    "step",
    "psi",
    "flipped",
    "t",
    "goal_now",
    "goal_next",
    "in_cheap",
)
_EDGE_ROW_KEYS = (
    "alpha",
    "rho",
    "z",
    "fold_dir",
    "next_alpha",
    "next_rho",
    "mask",
    "violation",
)


def task_states(iid: str) -> tuple[FoldState, ...]:
    """The expert states s_0 … s_n of an instance (built once per process)."""
    from fold_env.tasks import get_instance

    return get_instance(iid).states


def cache_path(root: str | Path) -> Path:
    return Path(root) / f"wm-features-v{CACHE_VERSION}.npz"


def _manifest_digest(root: Path) -> str:
    return hashlib.sha256((root / "manifest.json").read_bytes()).hexdigest()


def build_cache(root: str | Path, *, workers: int = 2, progress: bool = True) -> Path:
    """Make the feature cache of the dataset at ``root`` (see the module docstring) unless
    a current one exists; returns its path. ``workers`` processes split the shards."""
    root = Path(root)
    path = cache_path(root)
    digest = _manifest_digest(root)
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            if str(z["manifest_sha256"]) == digest:
                return path
    ds = TransitionDataset(root)  # checks the format and every shard's checksum
    ranges = _rows_of_shards(ds)
    jobs = [(str(root), a, b) for a, b in ranges]
    if progress:
        print(
            f"world model: featurizing {len(ds)} rows of {root} ({len(jobs)} shards) ...",
            file=sys.stderr,
        )
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(_featurize_range, jobs))
    else:
        parts = [_featurize_range(j) for j in jobs]
    bad = sum(p["bad"] for p in parts)
    if bad:
        raise DatasetError(f"{root}: {bad} rows whose rebuilt state differs from the row's α/ρ")
    arrays = _assemble(parts)
    arrays["manifest_sha256"] = np.array(digest)
    arrays["reasons"] = np.array(list(ds.reasons))
    arrays["kinds"] = np.array(list(ds.kinds))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())
    return path


def _assemble(parts: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """One set of flat arrays (per instance, per row, per row-node, per row-edge)."""
    iids: list[str] = []
    index: dict[str, int] = {}
    inst_parts: dict[str, list[np.ndarray]] = {
        k: []
        for k in (
            "nodes",
            "edges",
            "edge_index",
            "b_label",
            "target_alpha",
            "creases",
            "face_vertex",
            "face_next",
            "face_len",
            "edge_faces",
        )
    }
    for p in parts:
        for iid, inst in p["insts"].items():
            if iid in index:
                continue
            index[iid] = len(iids)
            iids.append(iid)
            for k in inst_parts:
                inst_parts[k].append(inst[k])
    out: dict[str, np.ndarray] = {"instance_ids": np.array(iids)}
    out["inst_n_nodes"] = np.array([len(a) for a in inst_parts["nodes"]], dtype=np.int64)
    out["inst_n_edges"] = np.array([len(a) for a in inst_parts["edges"]], dtype=np.int64)
    out["inst_n_faces"] = np.array([len(a) for a in inst_parts["face_len"]], dtype=np.int64)
    for k, v in inst_parts.items():
        out[f"inst_{k}"] = np.concatenate(v)
    rows = {k: [x for p in parts for x in p["rows"][k]] for k in _ROW_KEYS}
    out["row_instance"] = np.array([index[i] for i in rows.pop("iid")], dtype=np.int64)
    out["row_action"] = np.stack(rows.pop("action")).astype(np.int64)
    for k, v in rows.items():
        dtype = {"goal_now": np.float32, "goal_next": np.float32}.get(k)
        if k in ("valid", "noop", "flipped", "in_cheap"):
            dtype = bool
        out[f"row_{k}"] = np.array(v, dtype=dtype or np.int64)
    out["node_fold_xy"] = np.concatenate([x for p in parts for x in p["nodes"]])
    for k in _EDGE_ROW_KEYS:
        out[f"edge_{k}"] = np.concatenate([x for p in parts for x in p["edges"][k]])
    return out


# ----------------------------------------------------------------------------- batches
def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """``concatenate([arange(s, s + c) for s, c in zip(starts, counts)])``, vectorized."""
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.cumsum(counts)
    out = np.ones(total, dtype=np.int64)
    out[0] = starts[0]
    nz = counts > 0
    first = (ends - counts)[nz][1:]
    prev_end = (starts + counts)[nz][:-1]
    out[first] = starts[nz][1:] - prev_end + 1
    return np.cumsum(out)


@dataclass
class FeatureStore:
    """A dataset's feature cache in memory; :meth:`batch` assembles graph batches."""

    arrays: dict[str, np.ndarray]
    root: Path

    @classmethod
    def open(cls, root: str | Path, *, workers: int = 2, progress: bool = True) -> FeatureStore:
        """The cache of the dataset at ``root`` (made first if missing or stale)."""
        path = build_cache(root, workers=workers, progress=progress)
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        store = cls(arrays, Path(root))
        store._index()
        return store

    def _index(self) -> None:
        a = self.arrays
        self.instance_ids: list[str] = [str(x) for x in a["instance_ids"]]
        self.reasons: list[str] = [str(x) for x in a["reasons"]]
        if tuple(self.reasons) != REASONS:
            raise DatasetError(f"{self.root}: its reason codes differ from this engine's")
        nv, ne = a["inst_n_nodes"], a["inst_n_edges"]
        self.inst_v_off = np.concatenate([[0], np.cumsum(nv)])
        self.inst_e_off = np.concatenate([[0], np.cumsum(ne)])
        self.inst_f_off = np.concatenate([[0], np.cumsum(a["inst_n_faces"])])
        fv = np.bincount(
            np.repeat(np.arange(len(nv)), a["inst_n_faces"]),
            weights=a["inst_face_len"],
            minlength=len(nv),
        ).astype(np.int64)
        self.inst_fv = fv
        self.inst_fv_off = np.concatenate([[0], np.cumsum(fv)])
        ri = a["row_instance"]
        self.row_nv, self.row_ne = nv[ri], ne[ri]
        self.row_v_off = np.concatenate([[0], np.cumsum(self.row_nv)])
        self.row_e_off = np.concatenate([[0], np.cumsum(self.row_ne)])

    def __len__(self) -> int:
        return len(self.arrays["row_instance"])

    def rows_of_instances(self, limit: int | None) -> np.ndarray:
        """The rows of the first ``limit`` instances (all rows when ``None``)."""
        if limit is None:
            return np.arange(len(self))
        return np.flatnonzero(self.arrays["row_instance"] < limit)

    def batch(self, rows: Sequence[int] | np.ndarray) -> dict[str, torch.Tensor]:
        """Rows as one batch of concatenated graphs (see :func:`graph_inputs`), with the
        targets: ``next_alpha``/``next_rho``/``mask``/``violation`` per edge, ``valid``,
        ``reason``, ``goal`` (goal distance after the step) per graph."""
        a = self.arrays
        rows = np.asarray(rows, dtype=np.int64)
        inst = a["row_instance"][rows]
        nv, ne = self.row_nv[rows], self.row_ne[rows]
        v_const = _ranges(self.inst_v_off[inst], nv)
        e_const = _ranges(self.inst_e_off[inst], ne)
        v_row = _ranges(self.row_v_off[rows], nv)
        e_row = _ranges(self.row_e_off[rows], ne)
        nodes = a["inst_nodes"][v_const]
        nodes[:, _FOLD_XY] = a["node_fold_xy"][v_row]
        edges = a["inst_edges"][e_const]
        alpha = a["edge_alpha"][e_row]
        rho = a["edge_rho"][e_row]
        edges[:, _ALPHA] = alpha / 180.0
        edges[:, _RHO] = rho
        edges[np.arange(len(e_row)), 2 + a["edge_z"][e_row].astype(np.int64)] = 1.0
        edges[:, _FDIR] = a["edge_fold_dir"][e_row]
        node_off = np.repeat(np.cumsum(nv) - nv, ne)
        edge_index = a["inst_edge_index"][e_const].astype(np.int64) + node_off[:, None]
        nf, nfv = a["inst_n_faces"][inst], self.inst_fv[inst]
        fv_const = _ranges(self.inst_fv_off[inst], nfv)
        fv_off = np.repeat(np.cumsum(nv) - nv, nfv)
        f_off = np.cumsum(nf) - nf
        edge_faces = a["inst_edge_faces"][e_const].astype(np.int64)
        edge_faces = np.where(edge_faces >= 0, edge_faces + np.repeat(f_off, ne)[:, None], -1)
        faces = (
            a["inst_face_vertex"][fv_const].astype(np.int64) + fv_off,
            a["inst_face_next"][fv_const].astype(np.int64) + fv_off,
            np.repeat(
                np.arange(int(nf.sum())), a["inst_face_len"][_ranges(self.inst_f_off[inst], nf)]
            ),
            edge_faces,
            nf,
        )
        out = graph_inputs(
            nodes,
            edges,
            edge_index,
            nv,
            ne,
            a["row_action"][rows],
            a["row_psi"][rows],
            a["row_flipped"][rows],
            faces,
        )
        out["next_alpha"] = torch.from_numpy(a["edge_next_alpha"][e_row])
        out["next_rho"] = torch.from_numpy(a["edge_next_rho"][e_row])
        out["alpha_deg"] = torch.from_numpy(alpha)
        out["mask"] = torch.from_numpy(a["edge_mask"][e_row])
        out["violation"] = torch.from_numpy(a["edge_violation"][e_row])
        out["valid"] = torch.from_numpy(a["row_valid"][rows])
        out["reason"] = torch.from_numpy(a["row_reason"][rows])
        out["goal"] = torch.from_numpy(a["row_goal_next"][rows])
        return out

    def batches(
        self, batch_size: int, *, rows: np.ndarray | None = None
    ) -> Iterator[tuple[np.ndarray, dict[str, torch.Tensor]]]:
        """In-order batches of ``rows`` (all rows by default), for evaluation."""
        rows = np.arange(len(self)) if rows is None else rows
        for i in range(0, len(rows), batch_size):
            sel = rows[i : i + batch_size]
            yield sel, self.batch(sel)


def graph_inputs(
    nodes: np.ndarray,
    edges: np.ndarray,
    edge_index: np.ndarray,
    n_nodes: np.ndarray,
    n_edges: np.ndarray,
    actions: np.ndarray,
    psi: np.ndarray,
    flipped: np.ndarray,
    faces: tuple[np.ndarray, ...],
) -> dict[str, torch.Tensor]:
    """The model's input tensors from concatenated graphs (numpy, batch-local indices).

    ``nodes`` (ΣV, F_N) and ``edges`` (ΣE, F_E) are the env's features, ``edge_index``
    (ΣE, 2) the endpoints offset by the nodes of the graphs before, ``actions`` (B, 5) the
    action vectors, ``psi``/``flipped`` (B,) the state's view. ``faces`` is G*'s faces:
    ``(face_vertex, face_next, face_of, edge_faces, n_faces)`` — per corner of every face
    (in order), its vertex, the next corner's vertex and its face; per edge its
    ``[left, right]`` face (−1 for none); faces per graph (all batch-local indices)."""
    b = len(n_nodes)
    n_nodes = np.asarray(n_nodes, dtype=np.int64)
    n_edges = np.asarray(n_edges, dtype=np.int64)
    edge_off = np.cumsum(n_edges) - n_edges
    ang = np.pi / 4 * np.asarray(psi, dtype=np.float64)
    graph = np.stack([np.cos(ang), np.sin(ang), np.asarray(flipped, dtype=np.float64)], 1)
    return {
        "node_x": torch.from_numpy(np.ascontiguousarray(nodes, dtype=np.float32)),
        "edge_x": torch.from_numpy(np.ascontiguousarray(edges, dtype=np.float32)),
        "edge_index": torch.from_numpy(np.ascontiguousarray(edge_index.T, dtype=np.int64)),
        "node_batch": torch.from_numpy(np.repeat(np.arange(b), n_nodes)),
        "edge_batch": torch.from_numpy(np.repeat(np.arange(b), n_edges)),
        "edge_offset": torch.from_numpy(edge_off),
        "graph_x": torch.from_numpy(graph.astype(np.float32)),
        "action": torch.from_numpy(np.asarray(actions, dtype=np.int64).reshape(b, 5)),
        "face_vertex": torch.from_numpy(np.ascontiguousarray(faces[0], dtype=np.int64)),
        "face_next": torch.from_numpy(np.ascontiguousarray(faces[1], dtype=np.int64)),
        "face_of": torch.from_numpy(np.ascontiguousarray(faces[2], dtype=np.int64)),
        "edge_faces": torch.from_numpy(np.ascontiguousarray(faces[3], dtype=np.int64)),
        "n_faces": torch.from_numpy(np.asarray(faces[4], dtype=np.int64)),
    }


def face_arrays(cp: Any) -> dict[str, np.ndarray]:
    """G*'s faces as flat arrays (local ids): each face's corners in order
    (``face_vertex``), the next corner's vertex (``face_next``), the faces' corner counts
    (``face_len``) and every edge's ``[left, right]`` face (``edge_faces``, −1: none)."""
    got = _FACES.get(cp)
    if got is None:
        faces = [np.asarray(f, dtype=np.int64) for f in cp.faces_vertices]
        got = {
            "face_vertex": np.concatenate(faces).astype(np.int32),
            "face_next": np.concatenate([np.roll(f, -1) for f in faces]).astype(np.int32),
            "face_len": np.array([len(f) for f in faces], dtype=np.int64),
            "edge_faces": np.asarray(cp.edges_faces, dtype=np.int32),
        }
        _FACES[cp] = got
    return got


_FACES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def default_workers() -> int:
    """Processes for dataset generation and featurization: the machine's cores, at most 2
    (the default machine; more is allowed with ``data_workers``)."""
    return max(1, min(2, os.cpu_count() or 1))


Z_CLASS_COUNT = len(Z_CLASSES)


def _as_env_task(task: Any) -> EnvTask:
    """An :class:`EnvTask` for the features: the task itself, or one around a ``cp``."""
    if isinstance(task, EnvTask):
        return task
    cp = task.cp
    got = _TASKS.get(cp)
    if got is None:
        start = getattr(task, "start", None) or FoldState.initial(cp)
        got = EnvTask(
            id=str(getattr(task, "id", "cp")),
            cp=cp,
            start=start,
            target_alpha=np.zeros(cp.n_edges),
            goal_tokens=np.zeros(3, dtype=np.int64),
        )
        _TASKS[cp] = got
    return got


_TASKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def predict_inputs(
    task: Any, state: FoldState, actions: Sequence[FoldAction], *, device: Any = "cpu"
) -> dict[str, torch.Tensor]:
    """The model's input batch for K candidate actions on one state: the state's env
    features (computed once), repeated K times, each copy with its own action."""
    env_task = _as_env_task(task)
    nodes, edges = node_edge_features(env_task, state, FEATURE_SPEC)
    k = len(actions)
    n_v, n_e = len(nodes), len(edges)
    ei = np.asarray(env_task.cp.edges_vertices, dtype=np.int64)
    edge_index = np.tile(ei, (k, 1)) + np.repeat(np.arange(k) * n_v, n_e)[:, None]
    vecs = np.array([a.to_vector() for a in actions], dtype=np.int64).reshape(k, 5)
    fa = face_arrays(env_task.cp)
    n_f, n_fv = len(fa["face_len"]), len(fa["face_vertex"])
    v_off = np.repeat(np.arange(k) * n_v, n_fv)
    ef = np.tile(fa["edge_faces"].astype(np.int64), (k, 1))
    ef = np.where(ef >= 0, ef + np.repeat(np.arange(k) * n_f, n_e)[:, None], -1)
    face_of = np.repeat(np.arange(k * n_f), np.tile(fa["face_len"], k))
    faces = (
        np.tile(fa["face_vertex"], k) + v_off,
        np.tile(fa["face_next"], k) + v_off,
        face_of,
        ef,
        np.full(k, n_f),
    )
    x = graph_inputs(
        np.tile(nodes, (k, 1)),
        np.tile(edges, (k, 1)),
        edge_index,
        np.full(k, n_v),
        np.full(k, n_e),
        vecs,
        np.full(k, state.psi),
        np.full(k, bool(state.flipped)),
        faces,
    )
    return {key: v.to(device) for key, v in x.items()}
