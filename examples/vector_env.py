"""``Origami-v0`` in Gymnasium vector envs: sync, async (forkserver) and the graph view.

Seeded vector runs are bit-identical between ``SyncVectorEnv`` and ``AsyncVectorEnv``. On
small machines prefer sync: one Level-0 step costs milliseconds, but each async step also
pays inter-process traffic. The graph view (``OrigamiGraph-v0``) has dynamic shapes, so
``AsyncVectorEnv`` needs ``shared_memory=False``; its batched observations are tuples of
``GraphInstance``.

    python examples/vector_env.py [--n-envs 4] [--steps 20]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fold_env  # noqa: F401  (registers Origami-v0)


def make_fn(env_id: str = "Origami-v0"):
    def thunk():
        # forkserver children re-import this module, so fold_env registers the ids there too
        return gym.make(env_id, task="dog_face", n_max=24, e_max=32, mask_in_obs=False)

    return thunk


def run(vec: gym.vector.VectorEnv, steps: int) -> tuple[list[bytes], float]:
    obs, _ = vec.reset(seed=123)
    vec.action_space.seed(7)
    trace = []
    t = time.perf_counter()
    for _ in range(steps):
        obs, reward, _term, _trunc, _info = vec.step(vec.action_space.sample())
        trace.append(obs["edge_feats"].tobytes() + reward.tobytes())
    dt = time.perf_counter() - t
    vec.close()
    return trace, steps * vec.num_envs / dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n-envs", type=int, default=4)
    ap.add_argument("--steps", type=int, default=20)
    args = ap.parse_args()
    fns = [make_fn()] * args.n_envs
    sync, r_sync = run(gym.vector.SyncVectorEnv(fns), args.steps)
    asyn, r_async = run(gym.vector.AsyncVectorEnv(fns, context="forkserver"), args.steps)
    print(f"sync:  {r_sync:,.0f} env-steps/s   async (forkserver): {r_async:,.0f} env-steps/s")
    print("sync and async traces identical:", sync == asyn)

    graph = gym.vector.AsyncVectorEnv(
        [make_fn("OrigamiGraph-v0")] * 2, context="forkserver", shared_memory=False
    )
    obs, _ = graph.reset(seed=0)
    print("graph view:", [g.nodes.shape for g in obs["graph"]], "global", obs["global"].shape)
    graph.close()
    assert np.isfinite(r_sync)


if __name__ == "__main__":
    main()
