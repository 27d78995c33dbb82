"""Train a tier policy: ``learn2fold train rl --algo {ppo,maskable_ppo} --tier T``.

Reads top to bottom: config (:func:`~agents.rl.config.resolve_config`: ``configs/rl.yaml``,
its tier section, ``key=value`` overrides) → vector env of the tier's training instances
(:func:`~agents.rl.envs.make_env`) → SB3 ``PPO`` / sb3-contrib ``MaskablePPO`` with the
graph features extractor → ``learn`` with a callback that logs, checkpoints and keeps the
wall-clock limit → a greedy evaluation from the unfolded sheet → the final checkpoint.

Written to ``out`` (default ``runs/rl/<algo>-<tier>``):

* ``log.csv`` (TensorBoard events too where installed): per rollout, timesteps, steps/s,
  the mean episode return and length, the training success rate (the last 100 episodes,
  expert starts included) and SB3's training losses;
* ``last.safetensors`` + ``last.json``: policy, optimizer, RNGs and the timestep counter,
  every ``save_every`` timesteps; ``--resume`` continues from it (the env streams restart,
  so a resumed run is not bit-identical to an uninterrupted one);
* ``model.safetensors`` + ``model.json``: the policy's weights, the resolved config, the
  budget (timesteps, wall seconds, threads, machine) and the evaluation (a copy at
  ``export`` when set, e.g. the shipped ``agents/rl/checkpoints/<algo>-<tier>``).
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from learnkit.checkpoint import load_training_state, save_training_state
from learnkit.config import config_dict
from learnkit.runlog import RunLog
from learnkit.runtime import seed_everything

from .config import RLConfig, resolve_config
from .envs import make_env, spread, tier_instances
from .policy import PolicyWeights, build_model, save_policy

__all__ = ["LOG_COLUMNS", "evaluate_greedy", "train", "train_main"]

#: ``log.csv``'s columns after ``step``: the rollout's statistics (the last 100 episodes)
#: and the previous update's losses (SB3's ``train/*`` values).
LOG_COLUMNS = (
    "wall_s",
    "ep_return",
    "ep_len",
    "success",
    "loss",
    "policy_gradient_loss",
    "value_loss",
    "entropy_loss",
    "approx_kl",
    "clip_fraction",
    "explained_variance",
)


def train_main(config_path: str | None, overrides: list[str], out: str, resume: bool) -> int:
    """The ``learn2fold train rl`` entry point (``algo=`` / ``tier=`` among the overrides):
    0 on a finished run."""
    cfg = resolve_config(config_path, overrides)
    train(cfg, out, resume=resume)
    return 0


def _vec_env(cfg: RLConfig) -> Any:
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    def factory(rank: int):
        return lambda: Monitor(make_env(cfg, rank))

    fns = [factory(i) for i in range(cfg.n_envs)]
    if cfg.vec_env == "subproc":
        return SubprocVecEnv(fns, start_method="forkserver")
    return DummyVecEnv(fns)


class _Callback(BaseCallback):
    """Logging, resumable states and the wall-clock limit."""

    def __init__(self, cfg: RLConfig, out: Path, log: RunLog, t0: float, wall_before: float):
        super().__init__()
        self.cfg, self.out, self.runlog = cfg, out, log
        self.t0, self.wall_before = t0, wall_before
        self.last_save = 0
        self.bar: Any = None
        self.stopped_by_clock = False

    def wall(self) -> float:
        """Training seconds so far (a resumed run adds the earlier runs' seconds)."""
        return self.wall_before + time.perf_counter() - self.t0

    def _on_training_start(self) -> None:
        self.last_save = self.num_timesteps
        if self.cfg.progress:
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.cfg.total_timesteps,
                initial=self.num_timesteps,
                unit="step",
                desc=self.cfg.name,
            )

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.model.n_envs)
        if self.num_timesteps - self.last_save >= self.cfg.save_every:
            self.save_state()
        limit = self.cfg.max_minutes * 60
        if limit and self.wall() >= limit:
            self.stopped_by_clock = True
            return False
        return True

    def _on_rollout_end(self) -> None:
        m = self.model
        row: dict[str, Any] = dict.fromkeys(LOG_COLUMNS)  # a fixed header (RunLog)
        row["wall_s"] = round(self.wall(), 1)
        if m.ep_info_buffer:
            row["ep_return"] = float(np.mean([e["r"] for e in m.ep_info_buffer]))
            row["ep_len"] = float(np.mean([e["l"] for e in m.ep_info_buffer]))
        if m.ep_success_buffer:
            row["success"] = float(np.mean(m.ep_success_buffer))
        for k, v in m.logger.name_to_value.items():  # the previous update's losses
            if k.removeprefix("train/") in row and k.startswith("train/"):
                row[k.removeprefix("train/")] = float(v)
        self.runlog.log(self.num_timesteps, **row)

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def save_state(self) -> None:
        """``last.safetensors``: policy, optimizer, RNGs, timesteps (``--resume``)."""
        self.last_save = self.num_timesteps
        save_training_state(
            self.out / "last.safetensors",
            PolicyWeights(self.model.policy),
            self.model.policy.optimizer,
            None,
            {"timesteps": int(self.num_timesteps), "wall_s": self.wall()},
            {"config": config_dict(self.cfg)},
        )


def evaluate_greedy(cfg: RLConfig, policy: Any, ids: list[str], episodes: int) -> dict[str, Any]:
    """Greedy episodes of ``policy`` from the unfolded sheet, one on each of ``episodes``
    of ``ids`` (spread over the list): success rate, mean final goal distance, share of
    valid steps."""
    from dataclasses import replace

    ids = spread(ids, episodes)
    env = make_env(replace(cfg, instances=tuple(ids), expert_starts=0.0), 0)
    masked = cfg.algo == "maskable_ppo"
    wins, dist, steps, valid = 0, [], 0, 0
    for i, iid in enumerate(ids):
        obs, _ = env.reset(seed=10_000 + i, options={"instance": iid})
        while True:
            kw = {"action_masks": env.action_masks()} if masked else {}
            action, _ = policy.predict(obs, deterministic=True, **kw)
            obs, _, term, trunc, info = env.step(action)
            steps += 1
            valid += bool(info["valid"])
            if term or trunc:
                wins += bool(info["success"])
                dist.append(float(info["goal_distance"]))
                break
    env.close()
    n = len(dist)
    return {
        "episodes": n,
        "success": wins / n if n else None,
        "goal_dist": float(np.mean(dist)) if n else None,
        "step_valid": valid / steps if steps else None,
        "instances": "the training instances" if cfg.instances else cfg.eval_split,
    }


def train(cfg: RLConfig, out: str | Path, *, resume: bool = False) -> Path:
    """Run ``cfg`` into ``out``; returns the final checkpoint's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    seed_everything(cfg.seed)
    venv = _vec_env(cfg)
    model = build_model(cfg, venv)
    done_wall = 0.0
    last = out / "last.safetensors"
    if resume and last.exists():
        weights = PolicyWeights(model.policy)
        counters = load_training_state(last, weights, model.policy.optimizer, None)
        model.num_timesteps = int(counters["timesteps"])
        done_wall = float(counters.get("wall_s", 0.0))
    remaining = max(0, cfg.total_timesteps - model.num_timesteps)
    t0 = time.perf_counter()
    with RunLog(out) as log:
        cb = _Callback(cfg, out, log, t0, done_wall)
        if remaining:
            model.learn(total_timesteps=remaining, callback=cb, reset_num_timesteps=not resume)
        cb.save_state()
        train_s = cb.wall()
    venv.close()
    model.policy.set_training_mode(False)
    evaluation = None
    if cfg.eval_episodes:
        ids = tier_instances(cfg) if cfg.instances else tier_instances(cfg, cfg.eval_split)
        evaluation = evaluate_greedy(cfg, model.policy, ids, cfg.eval_episodes)
    budget = {
        "timesteps": int(model.num_timesteps),
        "wall_s": round(train_s, 1),
        "stopped_by_clock": bool(cb.stopped_by_clock),
        "threads": torch.get_num_threads(),
        "n_envs": cfg.n_envs,
        "machine": f"{platform.machine()} {os.cpu_count()} CPUs, {platform.system()}",
        "torch": torch.__version__,
    }
    meta = {"budget": budget, "eval": evaluation, "date": time.strftime("%Y-%m-%d")}
    path = save_policy(out / "model.safetensors", model.policy, cfg, **meta)
    if cfg.export:
        save_policy(cfg.export, model.policy, cfg, **meta)
    return path
