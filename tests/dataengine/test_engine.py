"""The data engine: deterministic, resumable, checksummed shards and the graph loader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from fold_env.dataengine.engine import (
    FORMAT_VERSION,
    KIND_NAMES,
    REASONS,
    DataConfig,
    generate,
    make_plan,
    violation_target,
)
from fold_env.dataengine.loader import DatasetError, TransitionDataset, collate_graphs
from fold_env.sim.actions import FoldAction
from fold_env.sim.level0 import Level0Sim
from fold_env.tasks import get_instance

CONFIG = DataConfig(target_transitions=120, instances_per_shard=1, categories=("dog_face",))


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ds")
    generate(out, CONFIG)
    return out


def test_plan_is_deterministic_and_reaches_the_target() -> None:
    plan = make_plan(CONFIG)
    assert plan == make_plan(CONFIG)
    ids = [i for shard in plan for i in shard]
    assert len(ids) == len(set(ids)) and all(i.startswith("dog_face/") for i in ids)
    assert make_plan(DataConfig(target_transitions=120, seed=1, categories=("dog_face",))) != plan


def test_generation_is_deterministic(dataset: Path, tmp_path: Path) -> None:
    generate(tmp_path, CONFIG, workers=2)
    a = json.loads((dataset / "manifest.json").read_text())["shards"]
    b = json.loads((tmp_path / "manifest.json").read_text())["shards"]
    assert {k: v["sha256"] for k, v in a.items()} == {k: v["sha256"] for k, v in b.items()}


def test_resume_makes_only_missing_or_damaged_shards(tmp_path: Path) -> None:
    first = generate(tmp_path, CONFIG)
    names = sorted(p.name for p in tmp_path.glob("shard-*.npz"))
    assert first.made == len(names) >= 2
    (tmp_path / names[0]).unlink()
    (tmp_path / names[1]).write_bytes(b"garbage")
    again = generate(tmp_path, CONFIG)
    assert again.made == 2 and again.skipped == len(names) - 2
    assert again.transitions == first.transitions
    with pytest.raises(ValueError, match="another config"):
        generate(tmp_path, DataConfig(target_transitions=99, categories=("dog_face",)))


def row_state(inst, step: int, prefix: list[int]):  # type: ignore[no-untyped-def]
    """The state a row is labelled at: s_step, or the result of its prefix action there."""
    state = inst.states[step]
    if prefix[0] < 0:
        return state
    r = Level0Sim().step(inst.cp, state, FoldAction.from_vector(prefix, n_edges=inst.cp.n_edges))
    assert r.valid  # the engine makes no row behind an invalid prefix
    return r.next_state


def test_every_transition_is_what_level0_says(dataset: Path) -> None:
    ds = TransitionDataset(dataset)
    assert len(ds) > 0
    sim = Level0Sim()
    seen_kinds = set()
    for i in range(0, len(ds), 7):
        item = ds[i]
        inst = get_instance(ds.instance_id(i))
        kind = KIND_NAMES[int(item["kind"])]
        seen_kinds.add(kind)
        state = row_state(inst, int(item["step"]), item["prefix"].tolist())
        assert np.array_equal(state.alpha.astype(np.float32), item["alpha"].numpy())
        assert np.array_equal(state.rho.astype(np.float32), item["rho"].numpy())
        action = FoldAction.from_vector(item["action"].tolist(), n_edges=inst.cp.n_edges)
        r = sim.step(inst.cp, state, action)
        assert bool(item["valid"]) == r.valid
        assert REASONS[int(item["reason"])] == r.reason.value
        assert np.array_equal(item["mask"].numpy(), r.mask)
        assert np.array_equal(item["next_alpha"].numpy(), r.next_state.alpha.astype(np.float32))
        assert int(item["next_psi"]) == r.next_state.psi
        assert bool(item["next_flipped"]) == r.next_state.flipped
        assert float(item["next_view"][2]) == r.next_state.t
        if kind == "expert":
            assert r.valid
    assert "expert" in seen_kinds and len(seen_kinds) >= 3


def test_an_older_format_is_refused(dataset: Path, tmp_path: Path) -> None:
    """A format-1 dataset has no violation or noop columns: the loader and a resumed
    generation refuse it rather than mixing formats."""
    for p in dataset.iterdir():
        (tmp_path / p.name).write_bytes(p.read_bytes())
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert m["format"] == FORMAT_VERSION
    m["format"] = FORMAT_VERSION - 1
    (tmp_path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(DatasetError, match="format"):
        TransitionDataset(tmp_path)
    with pytest.raises(ValueError, match="format"):
        generate(tmp_path, CONFIG)


def test_loader_refuses_damaged_and_incomplete_datasets(dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="manifest"):
        TransitionDataset(tmp_path)
    for p in dataset.iterdir():
        (tmp_path / p.name).write_bytes(p.read_bytes())
    shard = sorted(tmp_path.glob("shard-*.npz"))[0]
    data = bytearray(shard.read_bytes())
    data[-10] ^= 0xFF
    shard.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match="checksum"):
        TransitionDataset(tmp_path)
    shard.unlink()
    m = json.loads((tmp_path / "manifest.json").read_text())
    del m["shards"][shard.name]
    (tmp_path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(DatasetError, match="incomplete"):
        TransitionDataset(tmp_path)


def test_loader_items_have_the_documented_shapes(dataset: Path) -> None:
    ds = TransitionDataset(dataset)
    inst = get_instance(ds.instance_id(0))
    cp = inst.cp
    V, E, F = cp.n_vertices, cp.n_edges, cp.n_faces
    shapes = {
        "coords": ((V, 2), torch.float32),
        "edge_index": ((2, E), torch.int64),
        "assignment": ((E,), torch.int64),
        "alpha": ((E,), torch.float32),
        "rho": ((E,), torch.float32),
        "next_alpha": ((E,), torch.float32),
        "next_rho": ((E,), torch.float32),
        "mask": ((E,), torch.bool),
        "violation": ((E,), torch.bool),
        "attr_vertex_mask": ((V,), torch.bool),
        "attr_edge_mask": ((E,), torch.bool),
        "attr_face_mask": ((F,), torch.bool),
        "action": ((5,), torch.int64),
        "prefix": ((5,), torch.int64),
        "valid": ((), torch.bool),
        "noop": ((), torch.bool),
        "reason": ((), torch.int64),
        "kind": ((), torch.int64),
        "step": ((), torch.int64),
        "psi": ((), torch.int64),
        "flipped": ((), torch.bool),
        "next_psi": ((), torch.int64),
        "next_flipped": ((), torch.bool),
        "view": ((3,), torch.float32),
        "next_view": ((3,), torch.float32),
    }
    seen_invalid = False
    for i in range(len(ds)):
        if ds.instance_id(i) != ds.instance_id(0):
            continue
        item = ds[i]
        assert set(item) == set(shapes)
        for key, (shape, dtype) in shapes.items():
            assert tuple(item[key].shape) == shape and item[key].dtype == dtype, key
        if not item["valid"]:
            seen_invalid = True
            assert item["violation"].any() and not item["mask"].any()
            # the masks are the attribution, and the target covers its edges
            assert not (item["attr_edge_mask"] & ~item["violation"]).any()
        else:
            assert not item["violation"].any() and not item["attr_face_mask"].any()
            assert float(item["next_view"][2]) == float(item["view"][2]) + 1
        assert 0 <= int(item["step"]) < len(inst.actions)
    assert seen_invalid


def test_collate_batches_graphs_without_padding(dataset: Path) -> None:
    ds = TransitionDataset(dataset)
    items = [ds[i] for i in (0, 1, 2)]
    b = collate_graphs(items)
    n_nodes = [it["coords"].shape[0] for it in items]
    n_edges = [it["alpha"].shape[0] for it in items]
    n_faces = [it["attr_face_mask"].shape[0] for it in items]
    assert b["coords"].shape == (sum(n_nodes), 2) and b["alpha"].shape == (sum(n_edges),)
    assert b["violation"].shape == (sum(n_edges),)
    assert b["attr_vertex_mask"].shape == (sum(n_nodes),)
    assert b["attr_face_mask"].shape == (sum(n_faces),)
    assert b["edge_index"].max() < sum(n_nodes)
    assert b["edge_index"][:, n_edges[0]].min() >= n_nodes[0]  # second graph is offset
    assert torch.equal(b["node_batch"].bincount(), torch.tensor(n_nodes))
    assert torch.equal(b["face_batch"].bincount(), torch.tensor(n_faces))
    assert b["next_view"].shape == (3, 3) and b["step"].shape == b["noop"].shape == (3,)
    for j, it in enumerate(items):
        row = int(b["action_edge"][j])
        assert b["alpha"][row] == it["alpha"][int(it["action"][1])]


def test_every_row_of_a_compound_dataset_is_a_fresh_level0_step(tmp_path: Path) -> None:
    """Every transition (not a sample) of a dataset with compound ops equals what
    ``Level0Sim.step`` returns for it with the completion caches dropped: verdict, reason,
    mask, next state and attribution. The engine reuses results (the expert step is the
    instance's own next state, ``skip`` and the first half of ``swap`` are one step, the
    completion search shares options and refolds between searches); none of that may
    change a label."""
    from fold_env.sim.completion import clear_caches

    config = DataConfig(target_transitions=260, instances_per_shard=4, categories=("waterbomb",))
    generate(tmp_path, config)
    sim = Level0Sim()
    ops_seen = set()
    rows = 0
    for shard in sorted(tmp_path.glob("shard-*.npz")):
        with np.load(shard, allow_pickle=False) as z:
            a = {k: z[k] for k in z.files}

        def rag(key: str, i: int, a: dict = a) -> np.ndarray:
            off = a[f"{key}_offsets"]
            return a[key][off[i] : off[i + 1]]

        insts = [get_instance(str(i)) for i in a["instance_ids"]]
        for i in range(len(a["kind"])):
            inst = insts[int(a["instance"][i])]
            k, kind = int(a["step"][i]), KIND_NAMES[int(a["kind"][i])]
            state = row_state(inst, k, a["prefix"][i].tolist())
            action = FoldAction.from_vector(a["action"][i].tolist(), n_edges=inst.cp.n_edges)
            ops_seen.add(action.op.value)
            clear_caches()
            r = sim.step(inst.cp, state, action)
            assert bool(a["valid"][i]) == r.valid, (kind, action)
            assert REASONS[int(a["reason"][i])] == r.reason.value, (kind, action)
            assert np.array_equal(rag("mask", i), r.mask)
            assert np.array_equal(rag("next_alpha", i), r.next_state.alpha.astype(np.float32))
            assert np.array_equal(rag("next_rho", i), r.next_state.rho.astype(np.float32))
            assert int(a["next_psi"][i]) == r.next_state.psi
            assert bool(a["next_flipped"][i]) == r.next_state.flipped
            assert int(a["next_t"][i]) == r.next_state.t
            att = r.info["attribution"]
            for key in ("vertices", "edges", "faces"):
                assert rag(f"attr_{key}", i).tolist() == list(att[key])
            want = np.zeros(inst.cp.n_edges, bool) if r.valid else violation_target(inst.cp, att)
            assert np.array_equal(rag("violation", i), want)
            same = r.next_state.evolve(t=0).key == state.evolve(t=0).key
            assert bool(a["noop"][i]) == (r.valid and same)
            if kind == "expert":
                assert r.valid
                assert r.next_state.key == inst.states[k + 1].key
            rows += 1
    assert rows > 0
    assert {"collapse"} & ops_seen, ops_seen  # the compound path is exercised


def test_data_stats_counts_noops_and_violation_targets(
    dataset: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from learn2fold.cli import main

    assert main(["data", "stats", str(dataset), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ds = TransitionDataset(dataset)
    items = [ds[i] for i in range(len(ds))]
    invalid = [it for it in items if not it["valid"]]
    assert out["transitions"] == len(items)
    assert out["noop"] == sum(bool(it["noop"]) for it in items)
    assert sum(out["reasons"].values()) == len(items)
    vio = out["violation"]
    assert vio["invalid_rows"] == len(invalid) > 0
    assert vio["empty"] == {}  # every invalid dog-face row is localized
    sizes = [int(it["violation"].sum()) for it in invalid]
    assert vio["mean_edges"] == pytest.approx(np.mean(sizes))
    assert main(["data", "stats", str(dataset)]) == 0
    assert "violation target" in capsys.readouterr().out
