"""Load a data-engine dataset for training: a torch ``Dataset`` and a graph collate.

Both training issues (world model, proposer) read datasets through this module. Each item
is one labelled transition on its instance's crease pattern G*, as tensors:

====================  ============  ===================================================
key                   shape         meaning
====================  ============  ===================================================
``coords``            (V, 2) f32    vertex coordinates of G* (paper frame)
``edge_index``        (2, E) i64    edge endpoints (one column per CP edge, u → v)
``assignment``        (E,) i64      z₀ label index in ``ASSIGNMENTS`` (B, M, V, F, U)
``alpha, rho``        (E,) f32      fold angle (degrees) and crease memory before the step
``next_alpha/rho``    (E,) f32      after the step (equal to before when invalid)
``mask``              (E,) bool     the affected-edge mask: the edges whose α or ρ the
                                    step changes; all false on an invalid row (an
                                    invalid step changes nothing; see ``violation``)
``violation``         (E,) bool     the violation target (ĉ, SPEC §7) of an invalid row:
                                    the attributed edges, the edges of attributed faces
                                    and the edges at attributed vertices; all false on a
                                    valid row
``attr_vertex_mask``  (V,) bool     the attribution's vertices, edges and faces as masks
``attr_edge_mask``    (E,) bool     over G*'s vertices, edges and faces (all false on a
``attr_face_mask``    (F,) bool     valid row); faces in the CP's face order
``action``            (5,) i64      ``[op, edge, side, scope, angle]`` indices
``prefix``            (5,) i64      the action applied at s_k (k = ``step``) to reach
                                    the row's state (``swap``, ``after_partial``); all
                                    -1 when the row's state is s_k itself
``valid``             () bool       Level-0's verdict; ``reason`` () i64 index in REASONS
``noop``              () bool       valid, and the next state equals the state
``kind``              () i64        0 expert, else the perturbation kind (KIND_NAMES)
``step``              () i64        the expert step k of the program the row is about
                                    (its state is s_k, or the result of a prefix action
                                    at s_k for ``swap`` and ``after_partial``)
``psi, flipped``      () i64, bool  the state's frame rotation ψ (eighth turns, 0 … 7)
                                    and turn-over flag b
``next_psi/flipped``  () i64, bool  the next state's ψ and b (the next orientation)
``view``              (3,) f32      ψ/8, flipped, t
``next_view``         (3,) f32      the same after the step (t + 1 when valid)
====================  ============  ===================================================

:func:`collate_graphs` batches variable-size graphs without padding, as graph libraries
do: node, edge and face tensors are concatenated, ``edge_index`` is offset by the nodes
before it, ``node_batch``/``edge_batch``/``face_batch`` say which item each row belongs
to, ``n_nodes``/``n_edges``/``n_faces`` count them, and ``action_edge`` is the action's
edge as a row of the batched edge tensors.

Shards are checked against the manifest's SHA-256 before use and loaded with
``allow_pickle=False``: a dataset is data, never code. A dataset of another format version
(:data:`~fold_env.dataengine.schema.FORMAT_VERSION`) is refused: regenerate it.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from .schema import FORMAT_VERSION

__all__ = ["ASSIGNMENTS", "DatasetError", "TransitionDataset", "collate_graphs", "make_loader"]

ASSIGNMENTS = ("B", "M", "V", "F", "U")
_ASSIGN_INDEX = np.full(256, ASSIGNMENTS.index("U"), dtype=np.int64)
for _i, _a in enumerate(ASSIGNMENTS):
    _ASSIGN_INDEX[ord(_a)] = _i


class DatasetError(ValueError):
    """A dataset directory is missing, incomplete or fails its checksums."""


def _ragged(arrs: Any, key: str, i: int) -> np.ndarray:
    off = arrs[f"{key}_offsets"]
    return arrs[key][off[i] : off[i + 1]]


class TransitionDataset(Dataset):
    """Every transition of every shard listed in ``root/manifest.json``."""

    def __init__(self, root: str | Path, *, check: bool = True) -> None:
        self.root = Path(root)
        mpath = self.root / "manifest.json"
        if not mpath.exists():
            raise DatasetError(f"{self.root} has no manifest.json (not a dataset directory)")
        self.manifest = json.loads(mpath.read_text())
        if self.manifest.get("format") != FORMAT_VERSION:
            raise DatasetError(
                f"{self.root} is a dataset of format {self.manifest.get('format')}; this "
                f"loader reads format {FORMAT_VERSION}: generate it again"
            )
        self.reasons: list[str] = self.manifest["reasons"]
        self.kinds: list[str] = self.manifest["kinds"]
        names = sorted(self.manifest["shards"])
        if len(names) < len(self.manifest["plan"]):
            raise DatasetError(
                f"{self.root} is incomplete ({len(names)}/{len(self.manifest['plan'])} shards);"
                " run the generator again to finish it"
            )
        self._arrays: list[Any] = []
        index = []
        for s, name in enumerate(names):
            path = self.root / name
            data = path.read_bytes()
            if (
                check
                and hashlib.sha256(data).hexdigest() != self.manifest["shards"][name]["sha256"]
            ):
                raise DatasetError(f"{path} does not match its checksum in the manifest")
            with np.load(path, allow_pickle=False) as z:
                arrs = {k: z[k] for k in z.files}
            self._arrays.append(arrs)
            index.extend((s, r) for r in range(len(arrs["kind"])))
        self._index = index

    def __len__(self) -> int:
        return len(self._index)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        s, r = self._index[i]
        a = self._arrays[s]
        inst = int(a["instance"][r])
        coords = _ragged(a, "cp_coords", inst).reshape(-1, 2)
        edges = _ragged(a, "cp_edges", inst).reshape(-1, 2)
        assign = _ASSIGN_INDEX[_ragged(a, "cp_assign", inst)]
        n_faces = int(_ragged(a, "cp_faces", inst)[0])
        psi, flipped, t = int(a["psi"][r]), bool(a["flipped"][r]), int(a["t"][r])
        npsi, nflipped = int(a["next_psi"][r]), bool(a["next_flipped"][r])
        return {
            "coords": torch.from_numpy(coords.astype(np.float32)),
            "edge_index": torch.from_numpy(edges.T.astype(np.int64)),
            "assignment": torch.from_numpy(assign),
            "alpha": torch.from_numpy(_ragged(a, "alpha", r).copy()),
            "rho": torch.from_numpy(_ragged(a, "rho", r).copy()),
            "next_alpha": torch.from_numpy(_ragged(a, "next_alpha", r).copy()),
            "next_rho": torch.from_numpy(_ragged(a, "next_rho", r).copy()),
            "mask": torch.from_numpy(_ragged(a, "mask", r).copy()),
            "violation": torch.from_numpy(_ragged(a, "violation", r).copy()),
            "attr_vertex_mask": _index_mask(_ragged(a, "attr_vertices", r), len(coords)),
            "attr_edge_mask": _index_mask(_ragged(a, "attr_edges", r), len(edges)),
            "attr_face_mask": _index_mask(_ragged(a, "attr_faces", r), n_faces),
            "action": torch.from_numpy(a["action"][r].astype(np.int64)),
            "prefix": torch.from_numpy(a["prefix"][r].astype(np.int64)),
            "valid": torch.tensor(bool(a["valid"][r])),
            "noop": torch.tensor(bool(a["noop"][r])),
            "reason": torch.tensor(int(a["reason"][r])),
            "kind": torch.tensor(int(a["kind"][r])),
            "step": torch.tensor(int(a["step"][r])),
            "psi": torch.tensor(psi),
            "flipped": torch.tensor(flipped),
            "next_psi": torch.tensor(npsi),
            "next_flipped": torch.tensor(nflipped),
            "view": torch.tensor([psi / 8.0, float(flipped), float(t)], dtype=torch.float32),
            "next_view": torch.tensor(
                [npsi / 8.0, float(nflipped), float(a["next_t"][r])], dtype=torch.float32
            ),
        }

    def instance_id(self, i: int) -> str:
        s, r = self._index[i]
        return str(self._arrays[s]["instance_ids"][int(self._arrays[s]["instance"][r])])


def _index_mask(ids: np.ndarray, n: int) -> torch.Tensor:
    """A length-``n`` bool mask, true at ``ids``."""
    out = torch.zeros(n, dtype=torch.bool)
    out[torch.from_numpy(ids.astype(np.int64))] = True
    return out


_NODE_KEYS = ("coords", "attr_vertex_mask")
_EDGE_KEYS = (
    "assignment",
    "alpha",
    "rho",
    "next_alpha",
    "next_rho",
    "mask",
    "violation",
    "attr_edge_mask",
)
_FACE_KEYS = ("attr_face_mask",)
_GRAPH_KEYS = (
    "action",
    "prefix",
    "valid",
    "noop",
    "reason",
    "kind",
    "step",
    "psi",
    "flipped",
    "next_psi",
    "next_flipped",
    "view",
    "next_view",
)


def collate_graphs(items: Sequence[dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
    """Batch graphs without padding (see the module docstring)."""
    n_nodes = torch.tensor([it["coords"].shape[0] for it in items])
    n_edges = torch.tensor([it["alpha"].shape[0] for it in items])
    n_faces = torch.tensor([it["attr_face_mask"].shape[0] for it in items])
    node_off = torch.cumsum(n_nodes, 0) - n_nodes
    edge_off = torch.cumsum(n_edges, 0) - n_edges
    out: dict[str, torch.Tensor] = {}
    for k in _NODE_KEYS:
        out[k] = torch.cat([it[k] for it in items])
    for k in _EDGE_KEYS:
        out[k] = torch.cat([it[k] for it in items])
    for k in _FACE_KEYS:
        out[k] = torch.cat([it[k] for it in items])
    out["edge_index"] = torch.cat([it["edge_index"] + node_off[j] for j, it in enumerate(items)], 1)
    for k in _GRAPH_KEYS:
        out[k] = torch.stack([it[k] for it in items])
    out["node_batch"] = torch.repeat_interleave(torch.arange(len(items)), n_nodes)
    out["edge_batch"] = torch.repeat_interleave(torch.arange(len(items)), n_edges)
    out["face_batch"] = torch.repeat_interleave(torch.arange(len(items)), n_faces)
    out["action_edge"] = out["action"][:, 1] + edge_off
    out["n_nodes"], out["n_edges"], out["n_faces"] = n_nodes, n_edges, n_faces
    return out


def make_loader(
    root: str | Path,
    *,
    batch_size: int = 32,
    shuffle: bool = True,
    seed: int = 0,
    num_workers: int = 0,
) -> DataLoader:
    """A ``DataLoader`` over ``root`` with :func:`collate_graphs` and a seeded shuffle."""
    gen = torch.Generator().manual_seed(seed)
    return DataLoader(
        TransitionDataset(root),
        batch_size=batch_size,
        shuffle=shuffle,
        generator=gen,
        num_workers=num_workers,
        collate_fn=collate_graphs,
    )
