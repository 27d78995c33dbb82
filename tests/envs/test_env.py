"""Origami-v0 / OrigamiGraph-v0: the Gymnasium and SB3 contracts, determinism, tasks."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import fold_env
from fold_env.envs import CapExceededError, OrigamiEnv
from fold_env.envs.origami.generator import TaskSelectionError
from fold_env.sim.actions import FoldAction
from fold_env.tasks import list_instances

REF = Path(__file__).resolve().parents[1] / "reference_models"
DOG = list_instances(category="dog_face", split="train")[0]
SMALL = {"n_max": 24, "e_max": 32}


def make(env_id: str = "Origami-v0", **kwargs):
    kw = {"instance": DOG, **SMALL, **kwargs}
    return gym.make(env_id, **kw)


def test_registered_on_import_without_torch():
    code = (
        "import sys, fold_env, gymnasium as gym;"
        "assert 'Origami-v0' in gym.registry and 'OrigamiGraph-v0' in gym.registry;"
        "assert 'torch' not in sys.modules and 'fold_env.envs' not in sys.modules"
    )
    import subprocess

    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).parents[2])


def test_make_with_module_prefix():
    env = gym.make("fold_env:Origami-v0", instance=DOG, **SMALL)
    obs, info = env.reset(seed=0)
    assert info["instance"] == DOG and obs["edge_mask"].sum() == env.unwrapped.task.cp.n_edges
    assert isinstance(env.unwrapped, OrigamiEnv)
    assert env.spec.max_episode_steps == 32
    gym.register_envs(fold_env)


@pytest.mark.parametrize("env_id", ["Origami-v0", "OrigamiGraph-v0"])
def test_gymnasium_check_env(env_id):
    env = make(env_id, render_mode=None)
    gym_check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", ["Origami-v0", "OrigamiGraph-v0"])
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(make(env_id).unwrapped, warn=True, skip_render_check=True)


def test_render_modes():
    env = make(render_mode="ansi")
    env.reset(seed=0)
    text = env.render()
    assert DOG in text and "goal distance: 1.000" in text
    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    env.close()
    env.close()  # idempotent


def test_observation_in_space_and_fresh():
    env = make()
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs2, *_ = env.step(env.unwrapped.encode_action(FoldAction.make("turn_over")))
    assert env.observation_space.contains(obs2)
    for k in obs:
        assert not np.shares_memory(obs[k], obs2[k]), k
    assert obs2["global"][2] == 1.0  # turned over
    np.testing.assert_array_equal(obs["action_mask"], env.unwrapped.action_masks().astype(np.int8))
    assert info["action_mask"] is not obs["action_mask"]


def test_expert_program_succeeds_with_rewards():
    env = make(mask_in_obs=False)
    env.reset(seed=0)
    task = env.unwrapped.task
    total, dists = 0.0, []
    for act in task.expert_actions:
        _, r, term, trunc, info = env.step(env.unwrapped.encode_action(act))
        total += r
        dists.append(info["goal_distance"])
        assert info["valid"] and info["reason"] == "ok"
    assert term and not trunc and info["success"] and info["is_success"]
    assert dists[-1] == 0.0 and dists == sorted(dists, reverse=True)
    assert total == pytest.approx(2.0)  # progress 1 + success bonus 1
    # affected mask of the last fold: exactly the creases the simulator changed
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.unwrapped.encode_action(task.expert_actions[0]))
    assert info["affected_mask"].sum() > 0
    assert np.all(
        np.abs(env.unwrapped.state.alpha[info["affected_mask"][: task.cp.n_edges]]) == 180
    )


def test_stop_before_goal_terminates_without_success():
    env = make()
    env.reset(seed=0)
    _, r, term, _, info = env.step(env.unwrapped.encode_action(FoldAction.make("stop")))
    assert term and not info["success"] and r == 0.0


def test_time_limit_truncates():
    env = make(max_episode_steps=3)
    env.reset(seed=0)
    bad = np.array([0, 0, 0, 0, 0])  # valley on an outline edge: invalid, never ends
    outs = [env.step(bad) for _ in range(3)]
    assert [o[3] for o in outs] == [False, False, True]
    assert not any(o[2] for o in outs)


def test_random_unmasked_steps_never_raise_or_change_state_when_invalid():
    env = make(mask_in_obs=False, max_episode_steps=40).unwrapped
    rng = np.random.default_rng(0)
    env.reset(seed=1)
    env.action_space.seed(2)
    n_invalid = n_valid = 0
    for _ in range(2000):
        before = env.state
        _, r, term, _, info = env.step(env.action_space.sample())
        if info["valid"]:
            n_valid += 1
        else:
            n_invalid += 1
            assert env.state is before and r < 0 and not info["affected_mask"].any()
        if term or env.state.t > 30:
            env.reset(seed=int(rng.integers(1 << 30)))
    # garbage of every kind is a bad_token no-op, never an exception
    for junk in ([1, 2], "valley", [99, 0, 0, 0, 0], [0, 10**6, 0, 0, 7], [np.nan] * 5, None):
        _, _, _, _, info = env.step(junk)
        assert info["reason"] == "bad_token" and not info["valid"]
    assert n_valid > 0 and n_invalid > 0


def test_seeded_episodes_are_identical():
    def run(seed):
        env = gym.make("Origami-v0", task="dog_face", **SMALL, mask_in_obs=False)
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        trace = [info["instance"]]
        for _ in range(30):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            trace.append((r, info["reason"], obs["edge_feats"].tobytes()))
            if term or trunc:
                obs, info = env.reset()
                trace.append(info["instance"])
        return trace

    assert run(3) == run(3)
    assert run(3) != run(4)


def _vector_trace(vec, steps=6):
    obs, _ = vec.reset(seed=11)
    vec.action_space.seed(5)
    out = [obs["edge_feats"].tobytes()]
    for _ in range(steps):
        obs, r, term, _trunc, _ = vec.step(vec.action_space.sample())
        out.append((obs["edge_feats"].tobytes(), r.tobytes(), term.tobytes()))
    vec.close()
    return out


def test_sync_and_async_vector_envs_agree():
    fns = [lambda: make(mask_in_obs=False, task=None, category="dog_face", instance=None)] * 2
    sync = _vector_trace(gym.vector.SyncVectorEnv(fns))
    sync2 = _vector_trace(gym.vector.SyncVectorEnv(fns))
    assert sync == sync2
    asyn = _vector_trace(gym.vector.AsyncVectorEnv(fns, context="forkserver"))
    assert asyn == sync


def test_graph_async_vector_env_without_shared_memory():
    fns = [lambda: make("OrigamiGraph-v0", mask_in_obs=False)] * 2
    vec = gym.vector.AsyncVectorEnv(fns, context="forkserver", shared_memory=False)
    obs, _ = vec.reset(seed=0)
    assert len(obs["graph"]) == 2 and obs["global"].shape == (2, 6)
    vec.close()


def test_get_set_state_round_trip():
    env = make(ops=("valley", "mountain", "stop")).unwrapped
    env.reset(seed=0)
    snap = env.get_state()
    obs0 = env.set_state(snap)
    for act in env.task.expert_actions[:2]:
        env.step(env.encode_action(act))
    assert env.state != snap.state
    obs = env.set_state(snap)
    assert env.state is snap.state
    for k in obs:
        np.testing.assert_array_equal(obs[k], obs0[k])
    # the pure simulator is the same one the env steps with
    res = env.sim.step(env.task.cp, env.state, env.task.expert_actions[0])
    assert res.valid


def test_step_json():
    env = make().unwrapped
    env.reset(seed=0)
    act = env.task.expert_actions[0]
    _, _, _, _, info = env.step_json(act.to_json())
    assert info["valid"] and info["action"] == act.to_json()
    for bad in ("{not json", '{"op": "fly"}', {"op": "valley", "edge": 999, "side": "left"}):
        _, r, term, _, info = env.step_json(bad)
        assert info["reason"] == "bad_token" and r < 0 and not term


def test_task_selection():
    env = OrigamiEnv(task="dog_face", split="test_iid", **SMALL)
    ids = {env.reset(seed=s)[1]["instance"] for s in range(6)}
    assert ids <= set(list_instances(category="dog_face", split="test_iid")) and len(ids) > 1
    _, info = env.reset(options={"instance": DOG})
    assert info["instance"] == DOG
    env = OrigamiEnv(tier="simple", split="test_ood")  # default caps: the whole tier fits
    assert env.reset(seed=0)[1]["instance"] in list_instances(split="test_ood")
    obs, _ = OrigamiEnv(task=DOG, **SMALL).reset(seed=0)
    assert obs["goal_tokens"][0] >= 1 and obs["goal_tokens"][1] == 1
    with pytest.raises(TaskSelectionError, match="unknown category"):
        OrigamiEnv(task="no_such_model")
    with pytest.raises(TaskSelectionError, match="split"):
        OrigamiEnv(category="dog_face", split="validation")
    with pytest.raises(TaskSelectionError):
        OrigamiEnv(task="dog_face/ear=9/identity")
    with pytest.raises(TaskSelectionError, match="not in the suite"):
        OrigamiEnv(category="lily")  # pending: written, its instances do not verify yet


def test_cap_errors_are_typed():
    env = OrigamiEnv(instance=DOG, n_max=24, e_max=10)
    with pytest.raises(CapExceededError, match="e_max=10"):
        env.reset(seed=0)
    with pytest.raises(CapExceededError, match="n_max=5"):
        OrigamiEnv(cp=REF / "crane.fold", n_max=5)


def test_user_cp_file_with_its_own_labels_as_target():
    env = gym.make("Origami-v0", cp=str(REF / "dog.fold"), **SMALL).unwrapped
    obs, info = env.reset(seed=0)
    assert info["instance"] == "user:dog.fold" and info["goal_distance"] == 1.0
    assert obs["goal_tokens"].tolist() == [0, 0, 0]
    cp = env.task.cp
    labels = np.where(cp.edges_is_boundary, "B", cp.edges_assignment)
    np.testing.assert_array_equal(
        np.sign(env.task.target_alpha), np.select([labels == "V", labels == "M"], [1.0, -1.0], 0.0)
    )
    assert env.joint_action_mask().any()


def test_user_cp_with_explicit_targets(tmp_path):
    cp = fold_env.load(REF / "dog.fold")
    angles = np.zeros(cp.n_edges)
    env = OrigamiEnv(cp=cp, target=angles, **SMALL)
    _, info = env.reset(seed=0)
    assert info["goal_distance"] == 0.0  # the flat sheet is the target
    _, r, _, _, info = env.step(env.encode_action(FoldAction.make("stop")))
    assert info["success"] and r == 1.0
    path = tmp_path / "target.fold"
    path.write_text(json.dumps({"edges_assignment": list(cp.edges_assignment)}))
    env = OrigamiEnv(cp=cp, target=str(path), **SMALL)
    assert env.reset(seed=0)[1]["goal_distance"] == 1.0
    with pytest.raises(TaskSelectionError, match="edges"):
        OrigamiEnv(cp=cp, target=[0.0, 1.0])
    with pytest.raises(TaskSelectionError):
        OrigamiEnv(cp=cp, task="dog_face")


def test_goal_conditioned_exposes_target_angles():
    env = make(goal_conditioned=True).unwrapped
    obs, _ = env.reset(seed=0)
    n_e = env.task.cp.n_edges
    assert obs["edge_feats"].shape[1] == 18
    np.testing.assert_allclose(obs["edge_feats"][:n_e, -1], env.task.target_alpha / 180.0)
    assert make().observation_space["edge_feats"].shape[1] == 17


def test_user_cp_snapshot_round_trip():
    env = OrigamiEnv(cp=REF / "dog.fold", **SMALL, mask_in_obs=False)
    env.reset(seed=0)
    snap = env.get_state()
    env.set_state(snap)
    assert env.state is snap.state and env.task.id == "user:dog.fold"
