"""SB3 integration: MaskablePPO with the factorized and the joint masks, the GNN extractor."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import fold_env  # noqa: F401
from fold_env.envs import JointDiscreteActions
from fold_env.tasks import list_instances

pytest.importorskip("sb3_contrib")
th = pytest.importorskip("torch")

from sb3_contrib import MaskablePPO  # noqa: E402
from sb3_contrib.common.maskable.utils import get_action_masks  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from agents.sb3_graph import OrigamiGraphExtractor  # noqa: E402

DOG = list_instances(category="dog_face", split="train")[0]
KW = {"instance": DOG, "n_max": 16, "e_max": 24, "ops": ("valley", "mountain", "stop")}


def make(joint: bool):
    env = gym.make("Origami-v0", max_episode_steps=6, **KW)
    return JointDiscreteActions(env, rollout_size=16) if joint else env


@pytest.mark.parametrize("joint", [False, True])
def test_maskable_ppo_runs_with_graph_extractor(joint):
    th.set_num_threads(1)
    venv = DummyVecEnv([lambda: make(joint)])
    model = MaskablePPO(
        "MultiInputPolicy",
        venv,
        n_steps=16,
        batch_size=8,
        n_epochs=1,
        policy_kwargs={
            "features_extractor_class": OrigamiGraphExtractor,
            "features_extractor_kwargs": {"hidden": 16, "layers": 1, "per_edge": 2},
        },
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=16)
    obs = venv.reset()
    masks = get_action_masks(venv)
    for _ in range(5):
        action, _ = model.predict(obs, action_masks=masks)
        obs, _, _, infos = venv.step(action)
        if joint:  # exact masks: a masked policy never picks an invalid action
            assert infos[0]["valid"], infos[0]["reason"]
        masks = get_action_masks(venv)


def test_extractor_ignores_padding():
    env = gym.make("Origami-v0", **KW)
    obs, _ = env.reset(seed=0)
    ext = OrigamiGraphExtractor(env.observation_space, hidden=8, layers=2, per_edge=1)
    batch = {k: th.as_tensor(np.asarray(v)[None]).float() for k, v in obs.items()}
    out = ext(batch)
    junk = {k: v.clone() for k, v in batch.items()}
    pad_e = junk["edge_mask"][0] == 0
    junk["edge_feats"][0, pad_e] = 1.0
    junk["edge_index"][0, pad_e] = 3.0
    th.testing.assert_close(ext(junk), out)
