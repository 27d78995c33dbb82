"""Wrappers: joint Discrete actions with the exact mask, JSON actions, graph <-> padded."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import fold_env  # noqa: F401  (registers the ids)
from fold_env.envs import (
    GraphToPadded,
    JointActionSpaceTooLargeError,
    JointDiscreteActions,
    JsonActions,
    PaddedToGraph,
)
from fold_env.tasks import list_instances

DOG = list_instances(category="dog_face", split="train")[0]
SMALL = {"n_max": 24, "e_max": 32}


def test_joint_discrete_actions_exact_mask_and_steps():
    env = JointDiscreteActions(gym.make("Origami-v0", instance=DOG, **SMALL))
    env.reset(seed=0)
    base = env.unwrapped
    mask = env.action_masks()
    assert mask.shape == (env.action_space.n,) and mask.dtype == bool
    # exactly the env's valid actions, one index each
    valid = {tuple(env.action_vector(k)) for k in np.flatnonzero(mask)}
    expected = {tuple(base.encode_action(a)) for a in base.valid_actions()}
    assert valid == expected
    # the expert's program through joint indices
    for act in base.task.expert_actions:
        k = env.index_of(base.encode_action(act))
        assert env.action_masks()[k]
        _, _, term, _, info = env.step(k)
        assert info["valid"]
    assert term and info["success"]
    env.reset(seed=0)
    _, r, _, _, info = env.step(env.action_space.n + 5)
    assert info["reason"] == "bad_token" and r < 0


def test_joint_discrete_actions_passes_check_env():
    env = JointDiscreteActions(gym.make("Origami-v0", instance=DOG, **SMALL))
    check_env(env, skip_render_check=True)


def test_joint_discrete_refuses_sizes_that_do_not_fit():
    with pytest.raises(JointActionSpaceTooLargeError, match="MiB"):
        JointDiscreteActions(
            gym.make("Origami-v0", instance=DOG, **SMALL), rollout_size=2048, max_mask_bytes=1 << 20
        )


def test_json_actions():
    env = JsonActions(gym.make("Origami-v0", instance=DOG, **SMALL))
    env.reset(seed=0)
    act = env.unwrapped.task.expert_actions[0]
    _, r, _, _, info = env.step(act.to_json())
    assert info["valid"] and r > 0
    _, r, _, _, info = env.step(env.action_space.sample())
    assert info["reason"] == "bad_token"


def test_graph_padded_round_trip():
    padded_env = gym.make("Origami-v0", instance=DOG, **SMALL)
    graph_env = gym.make("OrigamiGraph-v0", instance=DOG, **SMALL)
    p_obs, _ = padded_env.reset(seed=0)
    g_obs, _ = graph_env.reset(seed=0)
    conv = GraphToPadded(gym.make("OrigamiGraph-v0", instance=DOG, **SMALL))
    c_obs, _ = conv.reset(seed=0)
    assert conv.observation_space.contains(c_obs)
    for k in p_obs:
        np.testing.assert_array_equal(c_obs[k], p_obs[k], err_msg=k)
    back = PaddedToGraph(gym.make("Origami-v0", instance=DOG, **SMALL))
    b_obs, _ = back.reset(seed=0)
    assert back.observation_space.contains(b_obs)
    for field in ("nodes", "edges", "edge_links"):
        np.testing.assert_array_equal(
            getattr(b_obs["graph"], field), getattr(g_obs["graph"], field)
        )
