"""Training and evaluation examples: one per expert step, cached as features under ``data/lm``.

An example is (instance, step k): the features of the expert state s_k on G*
(:func:`~agents.proposer.features.step_features`), the previous expert action, and the
expert action a_k, with ``stop`` after the last step (``TaskInstance.expert_actions``).
Prompts are not cached: each example is paired with one of its instance's prompts when a
batch is made.

**Cache.** Building an instance replays and grounds its program (0.05 s to a few s), so the
features are computed once, in parallel over processes, and kept under
``<cache_dir>/v<CACHE_VERSION>-<layout hash>/``: one ``.npz`` part per parameter setting
(its 8 symmetric instances build together, sharing the identity instance's grounding),
named by a hash of the setting, plain arrays read with ``allow_pickle=False``. Parts are
shared by every split and subset; a missing part is built, an existing one never again (an
interrupted build resumes where it stopped). A change of the release, the feature layout
or :data:`CACHE_VERSION` changes the folder, so stale features are never read.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from fold_env.cp.io.atomic import atomic_write_bytes, atomic_write_text
from fold_env.envs.origami.specs import EDGE_FEATURES, GLOBAL_FEATURES, NODE_FEATURES
from fold_env.tasks.release import RELEASE
from fold_env.tasks.suite import get_instance, list_instances

from .features import T_HORIZON, step_features
from .model import Batch
from .vocab import action_to_ids

__all__ = [
    "CACHE_VERSION",
    "StepData",
    "bucketed_batches",
    "build_cache",
    "cache_root",
    "collate",
    "load_examples",
    "load_split",
    "make_batch",
    "precompute_geometry",
]

#: Bumped when the cached arrays change meaning.
CACHE_VERSION = 1


def _layout() -> dict:
    return {
        "cache_version": CACHE_VERSION,
        "release": RELEASE,
        "node_features": list(NODE_FEATURES),
        "edge_features": list(EDGE_FEATURES),
        "global_features": list(GLOBAL_FEATURES),
        "t_horizon": T_HORIZON,
    }


def _instance_rows(iid: str) -> dict[str, list]:
    inst = get_instance(iid)
    acts = inst.expert_actions
    out: dict[str, list] = {k: [] for k in ("step", "action", "prev", "glob", "nodes", "edges")}
    out["links"] = []
    for k, action in enumerate(acts):
        f = step_features(inst, inst.states[k], acts[:k])
        out["step"].append(k)
        out["action"].append(action_to_ids(action))
        out["prev"].append(f.prev)
        out["glob"].append(f.glob)
        out["nodes"].append(f.nodes)
        out["edges"].append(f.edges)
        out["links"].append(f.links)
    return out


def _make_part(ids: Sequence[str]) -> tuple[dict[str, np.ndarray], float]:
    """Build the instances ``ids`` and return their rows as arrays (and the seconds)."""
    t0 = time.perf_counter()
    inst_col, rows = (
        [],
        {k: [] for k in ("step", "action", "prev", "glob", "nodes", "edges", "links")},
    )
    for i, iid in enumerate(ids):
        r = _instance_rows(iid)
        inst_col += [i] * len(r["step"])
        for k in rows:
            rows[k] += r[k]
    n_v = np.array([len(x) for x in rows["nodes"]], dtype=np.int64)
    n_e = np.array([len(x) for x in rows["edges"]], dtype=np.int64)
    arrays = {
        "ids": np.array(list(ids)),
        "inst": np.array(inst_col, dtype=np.int32),
        "step": np.array(rows["step"], dtype=np.int32),
        "action": np.array(rows["action"], dtype=np.int32).reshape(-1, 5),
        "prev": np.array(rows["prev"], dtype=np.int32).reshape(-1, 5),
        "glob": np.array(rows["glob"], dtype=np.float32).reshape(-1, len(GLOBAL_FEATURES)),
        "node_off": np.concatenate([[0], np.cumsum(n_v)]),
        "edge_off": np.concatenate([[0], np.cumsum(n_e)]),
        "nodes": np.concatenate(rows["nodes"]).astype(np.float32),
        "edges": np.concatenate(rows["edges"]).astype(np.float32),
        "links": np.concatenate(rows["links"]).astype(np.int32),
    }
    return arrays, time.perf_counter() - t0


def _csr_index(off: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Indices of the CSR values of ``rows`` (offsets ``off``), concatenated in row order."""
    starts, lens = off[rows], off[rows + 1] - off[rows]
    if not len(rows):
        return np.zeros(0, dtype=np.int64)
    base = np.repeat(starts - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens)
    return base + np.arange(int(lens.sum()))


def _settings(ids: Sequence[str]) -> dict[str, list[str]]:
    """Instance ids grouped by setting (``category/setting``), in order."""
    groups: dict[str, list[str]] = {}
    for iid in ids:
        groups.setdefault(iid.rsplit("/", 1)[0], []).append(iid)
    return groups


def cache_root(cache_dir: str | Path) -> Path:
    """The cache's folder for this feature layout (another layout gets another folder)."""
    digest = hashlib.sha1(json.dumps(_layout(), sort_keys=True).encode()).hexdigest()[:10]
    return Path(cache_dir) / f"v{CACHE_VERSION}-{digest}"


def _part_path(root: Path, setting: str) -> Path:
    return root / f"{hashlib.sha1(setting.encode()).hexdigest()[:16]}.npz"


def build_cache(
    cache_dir: str | Path,
    ids: Sequence[str],
    *,
    workers: int = 2,
    progress: bool = True,
) -> dict[str, Path]:
    """Make sure the features of every instance of ``ids`` are cached; returns setting →
    part file. One part per setting holds all its symmetries (they build together, sharing
    the identity instance's grounding) — parts are shared by every split and subset."""
    root = cache_root(cache_dir)
    root.mkdir(parents=True, exist_ok=True)
    meta = root / "layout.json"
    if not meta.exists():
        atomic_write_text(meta, json.dumps(_layout(), indent=1) + "\n")
    groups = _settings(ids)
    from fold_env.tasks.suite import list_instances as _all

    paths = {g: _part_path(root, g) for g in groups}
    todo = [g for g, p in paths.items() if not p.exists()]
    if not todo:
        return paths
    # a part holds every symmetry of its setting, not only the asked ones
    members: dict[str, list[str]] = {g: [] for g in todo}
    for iid in _all(category=None):
        g = iid.rsplit("/", 1)[0]
        if g in members:
            members[g].append(iid)
    from tqdm import tqdm

    bar = tqdm(total=len(todo), desc="lm feature cache", unit="setting", disable=not progress)
    t0 = time.perf_counter()

    def done(g: str, arrays: dict[str, np.ndarray], secs: float) -> None:
        import io

        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays, seconds=np.float64(secs))
        atomic_write_bytes(paths[g], buf.getvalue())
        bar.update(1)

    if workers <= 1:
        for g in todo:
            done(g, *_make_part(members[g]))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(_make_part, members[g]): g for g in todo}
            for fut in as_completed(futs):
                done(futs[fut], *fut.result())
    bar.close()
    log = root / "build_log.jsonl"
    with log.open("a") as fh:
        fh.write(
            json.dumps(
                {"settings": len(todo), "workers": workers, "seconds": time.perf_counter() - t0}
            )
            + "\n"
        )
    return paths


@dataclass
class StepData:
    """Every cached example of a split, concatenated (CSR for the per-vertex/edge rows)."""

    ids: list[str]  # instance ids; ``inst`` indexes them
    inst: np.ndarray
    step: np.ndarray
    action: np.ndarray  # (N, 5)
    prev: np.ndarray  # (N, 5)
    glob: np.ndarray  # (N, G)
    node_off: np.ndarray
    edge_off: np.ndarray
    nodes: np.ndarray
    edges: np.ndarray
    links: np.ndarray
    geo: np.ndarray | None = None  # (sum E, N_GEOMETRY) float16: precomputed edge geometry

    def __len__(self) -> int:
        return len(self.inst)

    @property
    def n_edges(self) -> np.ndarray:
        return np.diff(self.edge_off)

    def rows_of(self) -> dict[str, np.ndarray]:
        """Instance id → its example rows (in step order)."""
        order = np.argsort(self.inst, kind="stable")
        bounds = np.searchsorted(self.inst[order], np.arange(len(self.ids) + 1))
        return {iid: order[bounds[i] : bounds[i + 1]] for i, iid in enumerate(self.ids)}


def load_examples(
    cache_dir: str | Path,
    ids: Sequence[str],
    *,
    workers: int = 2,
    progress: bool = True,
) -> StepData:
    """The examples of the instances ``ids`` (building missing cache parts first), with
    ``ids`` in the given order."""
    paths = build_cache(cache_dir, ids, workers=workers, progress=progress)
    want = {iid: i for i, iid in enumerate(ids)}
    cols: dict[str, list[np.ndarray]] = {}
    for path in paths.values():
        with np.load(path, allow_pickle=False) as z:
            a = {k: z[k] for k in z.files if k != "seconds"}
        local = np.array([want.get(str(x), -1) for x in a.pop("ids")], dtype=np.int64)
        keep = local[a["inst"]] >= 0
        if not keep.any():
            continue
        rows = np.nonzero(keep)[0]
        nv = np.diff(a["node_off"])[rows]
        ne = np.diff(a["edge_off"])[rows]
        node_idx = _csr_index(a["node_off"], rows)
        edge_idx = _csr_index(a["edge_off"], rows)
        part = {
            "inst": local[a["inst"][rows]],
            "step": a["step"][rows],
            "action": a["action"][rows],
            "prev": a["prev"][rows],
            "glob": a["glob"][rows],
            "n_v": nv,
            "n_e": ne,
            "nodes": a["nodes"][node_idx],
            "edges": a["edges"][edge_idx],
            "links": a["links"][edge_idx],
        }
        for k, v in part.items():
            cols.setdefault(k, []).append(v)
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    order = np.lexsort((cat["step"], cat["inst"]))  # instance order, then step order
    nv, ne = cat.pop("n_v"), cat.pop("n_e")
    n_off = np.concatenate([[0], np.cumsum(nv)])
    e_off = np.concatenate([[0], np.cumsum(ne)])
    node_idx = _csr_index(n_off, order)
    edge_idx = _csr_index(e_off, order)
    return StepData(
        ids=list(ids),
        inst=cat["inst"][order].astype(np.int64),
        step=cat["step"][order],
        action=cat["action"][order],
        prev=cat["prev"][order],
        glob=cat["glob"][order],
        node_off=np.concatenate([[0], np.cumsum(nv[order])]),
        edge_off=np.concatenate([[0], np.cumsum(ne[order])]),
        nodes=cat["nodes"][node_idx],
        edges=cat["edges"][edge_idx],
        links=cat["links"][edge_idx],
    )


def load_split(
    cache_dir: str | Path, split: str, *, workers: int = 2, progress: bool = True
) -> StepData:
    """Every example of one split."""
    return load_examples(cache_dir, list_instances(split=split), workers=workers, progress=progress)


def make_batch(
    nodes: Sequence[np.ndarray],
    edges: Sequence[np.ndarray],
    links: Sequence[np.ndarray],
    glob: np.ndarray,
    prev: np.ndarray,
    prompts: Sequence[Sequence[int]],
) -> Batch:
    """A padded :class:`Batch` from per-row arrays (one CP and state per row)."""
    n_b = len(nodes)
    nv = np.array([len(x) for x in nodes])
    ne = np.array([len(x) for x in edges])
    v_max, e_max = int(max(nv.max(), 1)), int(max(ne.max(), 1))
    p_max = max(1, max(len(p) for p in prompts))
    nodes_p = np.zeros((n_b, v_max, nodes[0].shape[1]), np.float32)
    edges_p = np.zeros((n_b, e_max, edges[0].shape[1]), np.float32)
    links_p = np.zeros((n_b, e_max, 2), np.int64)
    prompt = np.zeros((n_b, p_max), np.int64)
    for i in range(n_b):
        nodes_p[i, : nv[i]] = nodes[i]
        edges_p[i, : ne[i]] = edges[i]
        links_p[i, : ne[i]] = links[i]
        prompt[i, : len(prompts[i])] = prompts[i]
    return Batch(
        prompt=torch.from_numpy(prompt),
        nodes=torch.from_numpy(nodes_p),
        node_mask=torch.from_numpy(np.arange(v_max)[None, :] < nv[:, None]),
        edges=torch.from_numpy(edges_p),
        links=torch.from_numpy(links_p),
        edge_mask=torch.from_numpy(np.arange(e_max)[None, :] < ne[:, None]),
        glob=torch.from_numpy(np.asarray(glob, dtype=np.float32).reshape(n_b, -1)),
        prev=torch.from_numpy(np.asarray(prev, dtype=np.int64).reshape(n_b, 5)),
    )


def collate(data: StepData, rows: Sequence[int], prompts: Sequence[Sequence[int]]) -> Batch:
    """A padded :class:`Batch` of cached examples ``rows`` with the prompt token ids
    ``prompts`` (one list per row), with their edge geometry when it is precomputed."""
    rows = np.asarray(rows)
    no, eo = data.node_off, data.edge_off
    b = make_batch(
        [data.nodes[no[r] : no[r + 1]] for r in rows],
        [data.edges[eo[r] : eo[r + 1]] for r in rows],
        [data.links[eo[r] : eo[r + 1]] for r in rows],
        data.glob[rows],
        data.prev[rows],
        prompts,
    )
    if data.geo is not None:
        geo = np.zeros((*b.edges.shape[:2], data.geo.shape[1]), np.float16)
        for i, r in enumerate(rows):
            geo[i, : eo[r + 1] - eo[r]] = data.geo[eo[r] : eo[r + 1]]
        b.geo = torch.from_numpy(geo)
    return b


def precompute_geometry(data: StepData, batch_size: int = 256) -> None:
    """Fill ``data.geo`` with every example's :func:`~agents.proposer.model.edge_geometry`
    (it depends on the example only, not on the weights: training computes it once rather
    than once per epoch). Stored as float16: the features are fractions and 0/1 flags."""
    from .model import N_GEOMETRY, edge_geometry

    data.geo = None
    out = np.zeros((len(data.edges), N_GEOMETRY), np.float16)
    order = np.argsort(data.n_edges, kind="stable")
    with torch.inference_mode():
        for s in range(0, len(order), batch_size):
            rows = order[s : s + batch_size]
            g = edge_geometry(collate(data, rows, [[]] * len(rows))).numpy()
            for i, r in enumerate(rows):
                e0, e1 = data.edge_off[r], data.edge_off[r + 1]
                out[e0:e1] = g[i, : e1 - e0]
    data.geo = out


def bucketed_batches(
    n_edges: np.ndarray, batch_size: int, rng: np.random.Generator, pool: int = 32
) -> Iterator[np.ndarray]:
    """Shuffled batches of example indices, each of similar edge counts (less padding): the
    shuffled order is cut into pools of ``pool`` batches, each pool sorted by edge count
    and cut into batches, and the batches are shuffled again."""
    order = rng.permutation(len(n_edges))
    batches = []
    step = batch_size * pool
    for s in range(0, len(order), step):
        chunk = order[s : s + step]
        chunk = chunk[np.argsort(n_edges[chunk], kind="stable")]
        batches += [chunk[i : i + batch_size] for i in range(0, len(chunk), batch_size)]
    for i in rng.permutation(len(batches)):
        yield batches[i]
