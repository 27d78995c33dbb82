"""The RL baselines: config resolution, the tier env's wrappers, safetensors checkpoints
(never a pickle), ``learn2fold train rl``, resuming, the harness agent — and a tiny
MaskablePPO run that learns to fold one dog face from the unfolded sheet."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")
th = pytest.importorskip("torch")

from agents.evaluation.episode import rollout  # noqa: E402
from agents.evaluation.harness import benchmark_task  # noqa: E402
from agents.evaluation.registry import get_method  # noqa: E402
from agents.rl import agent as rl_agent  # noqa: E402
from agents.rl.config import resolve_config  # noqa: E402
from agents.rl.envs import decode, make_env, make_task_env  # noqa: E402
from agents.rl.policy import PolicyWeights, build_policy, load_policy, save_policy  # noqa: E402
from agents.rl.train import train  # noqa: E402
from fold_env.sim.actions import ANGLE_BINS, ROTATE_BINS, Op  # noqa: E402
from fold_env.tasks import get_instance, list_instances  # noqa: E402
from learnkit.checkpoint import CheckpointError  # noqa: E402
from learnkit.config import ConfigError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DOG = list_instances(category="dog_face", split="train")[0]
#: One dog face, the simple tier's flat ops, small caps: learns in seconds (the example's
#: settings, examples/train_maskable_ppo.py, with the factorized mask and α* observed).
TINY = {
    "algo": "maskable_ppo",
    "tier": "simple",
    "instances": [DOG],
    "ops": ["valley", "mountain", "stop"],
    "n_max": 16,
    "e_max": 24,
    "max_episode_steps": 8,
    "n_envs": 1,
    "n_steps": 128,
    "batch_size": 32,
    "per_edge": 8,
    "progress": False,
    "save_every": 1_000_000,
    "eval_episodes": 1,
}


def tiny(**kw):
    return resolve_config(None, {**TINY, **kw})


def test_the_config_file_s_tier_sections_and_overrides() -> None:
    cfg = resolve_config(ROOT / "configs/rl.yaml", ["algo=ppo", "tier=complex"])
    assert (cfg.algo, cfg.tier, cfg.e_max, cfg.per_edge, cfg.max_episode_steps) == (
        "ppo",
        "complex",
        328,
        2,
        32,
    )
    assert cfg.angles == (180.0,) and cfg.ops == () and cfg.goal_conditioned
    cfg = resolve_config(ROOT / "configs/rl.yaml", ["tier=simple", "e_max=120", "seed=3"])
    assert (cfg.e_max, cfg.seed, cfg.n_max) == (120, 3, 104)  # the override wins
    with pytest.raises(ConfigError, match="unknown config keys"):
        resolve_config(ROOT / "configs/rl.yaml", ["tier=simple", "epochs=3"])
    with pytest.raises(ConfigError, match="algo"):
        resolve_config(None, ["algo=dqn"])
    with pytest.raises(ConfigError, match="angles"):
        resolve_config(None, ["angles=[100]"])


def test_the_angle_subset_maps_actions_and_restricts_the_mask() -> None:
    cfg = tiny(ops=["valley", "mountain", "rotate", "stop"], angles=[90, 180])
    env = make_env(cfg)
    assert list(env.action_space.nvec) == [4, 24, 2, 2, 2]
    sub = env.env  # TierResets -> AngleSubset
    assert sub.env_vector([0, 5, 1, 0, 1]).tolist() == [0, 5, 1, 0, ANGLE_BINS.index(180.0)]
    assert sub.env_vector([2, 0, 0, 0, 0]).tolist()[4] == ROTATE_BINS.index(90.0)
    assert sub.env_vector([0, 5, 1, 0, 7]).tolist() == [-1] * 5  # out of range: bad_token
    env.reset(seed=0)
    mask = env.action_masks()
    assert mask.dtype == bool and mask.shape == (4 + 24 + 2 + 2 + 2,)
    for a in env.unwrapped.valid_actions():  # every valid 180° fold is allowed
        if a.op in (Op.VALLEY, Op.MOUNTAIN) and a.angle == 180.0:
            assert mask[a.edge + 4] and mask[4 + 24 + 4 + 1]


def test_resets_pick_the_instances_and_expert_states() -> None:
    env = make_env(tiny(expert_starts=1.0))
    states = {s.key for s in get_instance(DOG).states[:-1]}
    for seed in range(4):
        env.reset(seed=seed)
        assert env.unwrapped.task.id == DOG and env.unwrapped.state.key in states
    env = make_env(tiny(expert_starts=0.0))
    env.reset(seed=0)
    assert env.unwrapped.state.key == get_instance(DOG).start.key


def test_checkpoints_are_safetensors_and_rebuild_the_policy(tmp_path: Path) -> None:
    cfg = tiny(algo="ppo")
    policy = build_policy(cfg)
    path = save_policy(tmp_path / "p.safetensors", policy, cfg, budget={"timesteps": 0})
    meta = json.loads((tmp_path / "p.json").read_text())
    assert meta["kind"] == "learn2fold-rl-policy" and meta["config"]["e_max"] == 24
    again, cfg2, _ = load_policy(path)
    assert cfg2 == cfg
    for k, v in policy.state_dict().items():
        th.testing.assert_close(again.state_dict()[k], v)
    # the shared extractor is stored once, and its aliases are filled back in
    assert not any(k.startswith("pi_features") for k in PolicyWeights(policy).state_dict())
    bad = tmp_path / "evil.safetensors"
    bad.write_bytes(pickle.dumps({"x": 1}))
    (tmp_path / "evil.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError):
        load_policy(bad)
    meta["kind"] = "something-else"
    (tmp_path / "p.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="not an RL policy"):
        load_policy(path)


def test_a_policy_action_off_the_cp_is_no_action() -> None:
    cfg = tiny()
    env = make_task_env(cfg, benchmark_task(DOG))
    n_e = benchmark_task(DOG).cp.n_edges
    action, why = decode(cfg, env, np.array([0, n_e + 1, 0, 0, 0]))
    assert action is None and "out of range" in why
    action, _ = decode(cfg, env, np.array([2, n_e + 1, 0, 0, 0]))  # stop ignores the edge
    assert action is not None and action.op is Op.STOP


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """MaskablePPO on one dog face: 2,560 timesteps (about 30 s on a busy 2-core machine)."""
    root = tmp_path_factory.mktemp("rl")
    train(tiny(total_timesteps=2560), root / "maskable_ppo-simple")
    return root


@pytest.mark.slow
def test_maskable_ppo_learns_a_dog_face_within_a_small_budget(trained: Path) -> None:
    meta = json.loads((trained / "maskable_ppo-simple" / "model.json").read_text())
    assert meta["budget"]["timesteps"] == 2560
    # greedy, from the unfolded sheet: folded and stopped at the target
    assert meta["eval"]["success"] == 1.0 and meta["eval"]["goal_dist"] == 0.0
    log = (trained / "maskable_ppo-simple" / "log.csv").read_text().splitlines()
    assert log[0].startswith("step,wall_s,ep_return") and len(log) == 1 + 20


@pytest.mark.slow
def test_the_harness_agent_folds_what_the_policy_learned(trained: Path) -> None:
    agent = rl_agent.RLAgent("maskable_ppo", checkpoints=trained)
    task = benchmark_task(DOG)
    ro = rollout(agent, task, "Fold a dog face.", seed=0, max_steps=len(task.expert_actions) + 8)
    assert all(ro.valid) and ro.actions[-1].op is Op.STOP
    from fold_env.envs.origami.reward import goal_distance

    assert goal_distance(ro.final.alpha, task.target_alpha, task.creases) == 0.0
    assert ro.traces[0]["policy"] == "maskable_ppo-simple" and "budget" in ro.traces[0]


def test_the_harness_methods_need_every_tier_s_policy(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # no runs/rl here
    monkeypatch.setattr(rl_agent, "SHIPPED_DIR", tmp_path / "shipped")
    cfg = tiny(algo="ppo")
    save_policy(tmp_path / "ppo-simple.safetensors", build_policy(cfg), cfg)
    with pytest.raises(FileNotFoundError, match="--algo ppo --tier intermediate"):
        get_method("ppo").make({"rl_checkpoints": str(tmp_path)})
    for tier in ("intermediate", "complex"):
        c = replace(cfg, tier=tier)
        save_policy(tmp_path / f"ppo-{tier}.safetensors", build_policy(c), c)
    agent = get_method("ppo").make({"rl_checkpoints": str(tmp_path)})
    agent.reset(benchmark_task(DOG), "Fold a dog face.", 0)
    d = agent.act(benchmark_task(DOG).start)  # untrained: any decision, never a crash
    assert d.action is not None or "parse_error" in d.trace


def test_resume_continues_to_the_budget(tmp_path: Path) -> None:
    cfg = tiny(n_steps=32, batch_size=32, n_epochs=1, eval_episodes=0, save_every=32)
    train(replace(cfg, total_timesteps=64), tmp_path)
    assert json.loads((tmp_path / "model.json").read_text())["budget"]["timesteps"] == 64
    train(replace(cfg, total_timesteps=96), tmp_path, resume=True)
    meta = json.loads((tmp_path / "model.json").read_text())
    assert meta["budget"]["timesteps"] == 96
    steps = [int(r.split(",")[0]) for r in (tmp_path / "log.csv").read_text().splitlines()[1:]]
    assert steps == [32, 64, 96]


def test_learn2fold_train_rl(tmp_path: Path) -> None:
    from learn2fold.cli import main

    over = [
        f"instances={json.dumps([DOG])}",  # quoted: the id has commas
        "ops=[valley,mountain,stop]",
        "n_max=16",
        "e_max=24",
        "n_envs=1",
        "n_steps=32",
        "batch_size=32",
        "n_epochs=1",
        "total_timesteps=32",
        "eval_episodes=1",
        "progress=false",
    ]
    out = tmp_path / "run"
    argv = ["train", "rl", "--algo", "ppo", "--tier", "simple", "--out", str(out), *over]
    assert main(argv) == 0
    meta = json.loads((out / "model.json").read_text())
    assert (meta["algo"], meta["tier"], meta["budget"]["timesteps"]) == ("ppo", "simple", 32)
    assert main([*argv, "no_such_key=1"]) == 2
    # parsing `train rl` imports neither torch nor stable-baselines3
    code = (
        "import sys; from learn2fold.cli import main\n"
        "try:\n    main(['train', 'rl', '--help'])\nexcept SystemExit:\n    pass\n"
        "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "--algo {ppo,maskable_ppo}" in proc.stdout


def test_the_results_page_states_each_tier_policy_s_budget(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from agents.evaluation.tables import _rl_budgets

    monkeypatch.chdir(tmp_path)  # no runs/rl here
    monkeypatch.setattr(rl_agent, "SHIPPED_DIR", tmp_path)
    assert _rl_budgets("ppo") == []  # no policy, no line
    for i, tier in enumerate(("simple", "intermediate")):
        c = replace(tiny(algo="ppo"), tier=tier)
        budget = {"timesteps": 1000 * (i + 1), "wall_s": 90.0, "n_envs": 4, "threads": 1}
        evaluation = {"episodes": 10, "instances": "val", "success": 0.5}
        save_policy(
            tmp_path / f"ppo-{tier}.safetensors", build_policy(c), c, budget=budget, eval=evaluation
        )
    lines = _rl_budgets("ppo")
    assert len(lines) == 2
    assert "simple: 1,000 timesteps, 1.5 min wall" in lines[0] and "success 0.50" in lines[0]
    assert "intermediate: 2,000 timesteps" in lines[1]
    assert _rl_budgets("full") == []
