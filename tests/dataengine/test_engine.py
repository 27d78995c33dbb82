"""The data engine: deterministic, resumable, checksummed shards and the graph loader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from fold_env.dataengine.engine import KIND_NAMES, REASONS, DataConfig, generate, make_plan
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
        state = next(
            s
            for s in (*inst.states, *_swapped(inst))
            if np.array_equal(s.alpha.astype(np.float32), item["alpha"].numpy())
            and np.array_equal(s.rho.astype(np.float32), item["rho"].numpy())
        )
        action = FoldAction.from_vector(item["action"].tolist(), n_edges=inst.cp.n_edges)
        r = sim.step(inst.cp, state, action)
        assert bool(item["valid"]) == r.valid
        assert REASONS[int(item["reason"])] == r.reason.value
        assert np.array_equal(item["mask"].numpy(), r.mask)
        assert np.array_equal(item["next_alpha"].numpy(), r.next_state.alpha.astype(np.float32))
        if kind == "expert":
            assert r.valid
    assert "expert" in seen_kinds and len(seen_kinds) >= 3


def _swapped(inst):  # type: ignore[no-untyped-def]
    sim = Level0Sim()
    out = []
    for k in range(len(inst.actions) - 1):
        r = sim.step(inst.cp, inst.states[k], inst.actions[k + 1])
        if r.valid:
            out.append(r.next_state)
    return out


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


def test_collate_batches_graphs_without_padding(dataset: Path) -> None:
    ds = TransitionDataset(dataset)
    items = [ds[i] for i in (0, 1, 2)]
    b = collate_graphs(items)
    n_nodes = [it["coords"].shape[0] for it in items]
    n_edges = [it["alpha"].shape[0] for it in items]
    assert b["coords"].shape == (sum(n_nodes), 2) and b["alpha"].shape == (sum(n_edges),)
    assert b["edge_index"].max() < sum(n_nodes)
    assert b["edge_index"][:, n_edges[0]].min() >= n_nodes[0]  # second graph is offset
    assert torch.equal(b["node_batch"].bincount(), torch.tensor(n_nodes))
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
            state = inst.states[k]
            if kind == "swap":
                state = sim.step(inst.cp, state, inst.actions[k + 1]).next_state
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
            att = r.info["attribution"]
            for key in ("vertices", "edges", "faces"):
                assert rag(f"attr_{key}", i).tolist() == list(att[key])
            if kind == "expert":
                assert r.valid
                assert r.next_state.key == inst.states[k + 1].key
            rows += 1
    assert rows > 0
    assert {"collapse"} & ops_seen, ops_seen  # the compound path is exercised
