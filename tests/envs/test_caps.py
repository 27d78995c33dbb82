"""Env caps that fit every task, cap errors that say what fits, and cached tasks.

The default caps size themselves from the tasks an env can draw (the per-category sizes
of the benchmark release): every tier resets on its instances, the largest included; caps
set too small name the cap and the smallest value that fits; a reset draws a built task
from the process's or the disk's cache instead of building it again."""

from __future__ import annotations

import gzip
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fold_env.envs.origami.generator as generator_module
from fold_env.envs import CapExceededError, OrigamiEnv
from fold_env.envs.origami.generator import TaskCache, TaskGenerator
from fold_env.envs.origami.specs import (
    CATEGORY_SIZES,
    DEFAULT_E_MAX,
    DEFAULT_N_MAX,
    SIZES_RELEASE,
    SpaceSpec,
    caps_for,
)
from fold_env.tasks import TIERS, get_instance, list_instances
from fold_env.tasks.release import RELEASE, release_path

ROOT = Path(__file__).resolve().parents[2]


def release_rows() -> list[dict]:
    with gzip.open(release_path(), "rt", encoding="utf-8") as fh:
        return json.load(fh)["instances"]


ROWS = release_rows()


def largest(tier: str) -> str:
    """The tier's instance with the most edges (the release stores every instance's)."""
    return max((r for r in ROWS if r["tier"] == tier), key=lambda r: (r["edges"], r["id"]))["id"]


def test_category_sizes_match_the_release() -> None:
    assert SIZES_RELEASE == RELEASE
    code = {i.split("/", 1)[0] for i in list_instances()}
    assert code == set(CATEGORY_SIZES)
    for cat, (v, e) in CATEGORY_SIZES.items():
        assert max(r["edges"] for r in ROWS if r["category"] == cat) == e, cat
        assert 3 <= v <= e


@pytest.mark.parametrize("tier", TIERS)
def test_the_largest_instance_of_each_tier_has_its_measured_size(tier: str) -> None:
    iid = largest(tier)
    cp = get_instance(iid).cp
    v, e = CATEGORY_SIZES[iid.split("/", 1)[0]]
    assert cp.n_edges == e and cp.n_vertices <= v


def test_default_caps_grow_only_where_the_tasks_need_it() -> None:
    assert caps_for(None) == (DEFAULT_N_MAX, DEFAULT_E_MAX) == (128, 256)
    got = {t: OrigamiEnv(tier=t, mask_in_obs=False).space_spec for t in TIERS}
    assert (got["simple"].n_max, got["simple"].e_max) == (128, 256)
    assert (got["intermediate"].n_max, got["intermediate"].e_max) == (128, 256)
    # twist_tessellation 3x1: 159 vertices, 322 edges, rounded up to multiples of 64
    assert (got["complex"].n_max, got["complex"].e_max) == (192, 384)
    crane = OrigamiEnv(task="crane", mask_in_obs=False).space_spec
    assert (crane.n_max, crane.e_max) == (128, 256)


@pytest.mark.parametrize("tier", TIERS)
def test_every_tier_resets_on_its_instances_with_the_default_caps(tier: str) -> None:
    env = OrigamiEnv(tier=tier, split=None, mask_in_obs=False)
    ids = list_instances(tier=tier)
    rng = np.random.default_rng(2026)
    sample = [ids[k] for k in rng.choice(len(ids), size=3, replace=False)] + [largest(tier)]
    for iid in sample:
        obs, info = env.reset(seed=0, options={"instance": iid})
        assert info["instance"] == iid
        assert env.observation_space.contains(obs)
        cp = env.task.cp
        assert int(obs["node_mask"].sum()) == cp.n_vertices <= env.space_spec.n_max
        assert int(obs["edge_mask"].sum()) == cp.n_edges <= env.space_spec.e_max
    # and what a seeded reset draws (train split, the registered id)
    import gymnasium as gym

    made = gym.make("Origami-v0", tier=tier, mask_in_obs=False)
    for s in range(2):
        obs, _ = made.reset(seed=s)
        assert made.observation_space.contains(obs)


def test_caps_set_too_small_name_the_cap_and_the_smallest_fit() -> None:
    iid = largest("complex")
    env = OrigamiEnv(instance=iid, n_max=128, mask_in_obs=False)
    with pytest.raises(
        CapExceededError, match=r"n_max=128; the smallest n_max that fits it is n_max=159"
    ) as exc:
        env.reset(seed=0)
    assert (exc.value.arg, exc.value.smallest) == ("n_max", 159)
    beetle = max((r for r in ROWS if r["category"] == "stag_beetle"), key=lambda r: r["edges"])
    env = OrigamiEnv(tier="complex", e_max=150, mask_in_obs=False)
    with pytest.raises(CapExceededError, match=r"e_max=322 fits every task this env can draw"):
        env.reset(seed=0, options={"instance": beetle["id"]})
    with pytest.raises(CapExceededError, match=rf"is e_max={beetle['edges']} "):
        env.reset(seed=0, options={"instance": beetle["id"]})
    with pytest.raises(CapExceededError, match="the smallest n_max that fits it is n_max=58"):
        OrigamiEnv(cp=ROOT / "fold_env" / "data" / "crane.fold", n_max=5)


# ----------------------------------------------------------------------------- task cache
@pytest.fixture
def fresh_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("L2F_TASK_CACHE", str(tmp_path))
    monkeypatch.setattr(TaskCache, "_default", False)
    monkeypatch.setattr(generator_module, "_BUILT", {})
    return tmp_path


def _gen() -> TaskGenerator:
    return TaskGenerator(SpaceSpec(n_max=1 << 20, e_max=1 << 20))


IIDS = (
    "crane/neck=0.46194,tail=0.46194,head=0.114701/rot90",
    "swan/neck=0.5625,head=0.0625,head_fold=inside/identity",
)


def test_a_cached_task_is_the_built_one(fresh_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for iid in IIDS:
        _gen().get(iid)  # builds and stores
    assert len(list(fresh_cache.rglob("*.json.gz"))) == len(IIDS)
    monkeypatch.setattr(generator_module, "_BUILT", {})

    def no_build(iid: str) -> None:
        raise AssertionError(f"{iid} was built again")

    monkeypatch.setattr(generator_module, "get_instance", no_build)
    for iid in IIDS:
        got = _gen().get(iid)
        inst = get_instance(iid)
        for name in ("vertices_coords", "edges_vertices", "edges_assignment", "edges_foldAngle"):
            a, b = getattr(got.cp, name), getattr(inst.cp, name)
            assert np.array_equal(a, b) and a.dtype == b.dtype, name
        assert got.cp.faces_vertices == inst.cp.faces_vertices
        assert got.start.key == inst.start.key and got.target.key == inst.target.key
        assert np.array_equal(got.target.pairs, inst.target.pairs)
        assert np.array_equal(got.target.above, inst.target.above)
        assert got.target.t == inst.target.t
        assert np.array_equal(got.target_alpha, inst.target.alpha)
        assert tuple(got.expert_actions) == tuple(inst.expert_actions)


def test_a_reset_draws_a_cached_task(fresh_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    iid = IIDS[1]
    OrigamiEnv(instance=iid, mask_in_obs=False).reset(seed=0)
    calls = []
    real = generator_module.get_instance
    monkeypatch.setattr(generator_module, "get_instance", lambda i: calls.append(i) or real(i))
    for _ in range(3):  # another env of the process, then a new process's view of the disk
        OrigamiEnv(instance=iid, mask_in_obs=False).reset(seed=0)
    monkeypatch.setattr(generator_module, "_BUILT", {})
    OrigamiEnv(instance=iid, mask_in_obs=False).reset(seed=1)
    assert calls == []


def test_a_damaged_entry_is_built_again(fresh_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    iid = IIDS[1]
    _gen().get(iid)
    (path,) = fresh_cache.rglob("*.json.gz")
    doc = json.loads(gzip.decompress(path.read_bytes()))
    doc["edges_assignment"] = ["V" if a == "M" else a for a in doc["edges_assignment"]]
    path.write_bytes(gzip.compress(json.dumps(doc).encode()))
    monkeypatch.setattr(generator_module, "_BUILT", {})
    got = _gen().get(iid)  # the target no longer carries the labels: rebuilt
    assert list(got.cp.edges_assignment) == list(get_instance(iid).cp.edges_assignment)
    path.write_bytes(b"not gzip")
    monkeypatch.setattr(generator_module, "_BUILT", {})
    assert _gen().get(iid).id == iid


def test_the_cache_can_be_turned_off(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("L2F_TASK_CACHE", "0")
    monkeypatch.setattr(TaskCache, "_default", False)
    assert TaskCache.default() is None


def test_importing_fold_env_defers_gymnasium_until_it_is_imported() -> None:
    code = (
        "import sys, fold_env; before = 'gymnasium' in sys.modules; "
        "import gymnasium as gym; "
        "env = gym.make('Origami-v0', task='dog_face', mask_in_obs=False); env.reset(seed=0); "
        "print(before, 'Origami-v0' in gym.registry, 'OrigamiGraph-v0' in gym.registry)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True", "True"]
    code = "import gymnasium as gym, fold_env; print('Origami-v0' in gym.registry)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
