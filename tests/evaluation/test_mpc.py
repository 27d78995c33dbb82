"""The MPC planner's logic with stand-in parts: it never executes what Level-0 rejects, it
re-samples under negative constraints, and its score is the paper's J."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from agents.evaluation.harness import benchmark_task
from agents.mpc import Learn2FoldMPC, MPCConfig
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim
from fold_env.tasks import list_instances


@dataclass(frozen=True)
class P:
    action: FoldAction
    logp: float
    n_slots: int


class RandomProposer:
    """Uniform random token actions (mostly invalid), recording the bans it was given."""

    def __init__(self, n_edges: int, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        self.n_edges = n_edges
        self.calls: list[dict] = []

    def propose(self, prompt, task, state, history, *, k, banned_edges=(), banned_actions=(), **kw):
        self.calls.append({"banned_edges": set(banned_edges), "banned": set(banned_actions)})
        out = []
        ops = [Op.VALLEY, Op.MOUNTAIN, Op.INSIDE_REVERSE, Op.COLLAPSE, Op.PRECREASE]
        while len(out) < k:
            op = ops[int(self.rng.integers(len(ops)))]
            e = int(self.rng.integers(self.n_edges))
            if e in banned_edges:
                continue
            angle = 180.0 if op in (Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE) else None
            a = FoldAction.make(op, e, "left", "all", angle, n_edges=self.n_edges)
            if a in banned_actions:
                continue
            out.append(P(a, -float(self.rng.random() * 5), 5))
        return out


class FixedWM:
    """Predicts "no change" and a violation map that peaks on a few edges."""

    def __init__(self, hot: list[int]) -> None:
        self.hot = hot

    def predict(self, task, state, actions):
        k, e = len(actions), task.cp.n_edges
        viol = np.full((k, e), 0.1)
        viol[:, self.hot] = 0.9

        @dataclass
        class Pred:
            next_alpha: np.ndarray
            violation: np.ndarray
            goal: np.ndarray

        return Pred(np.tile(state.alpha, (k, 1)), viol, np.zeros(k))


def _task():
    return benchmark_task(list_instances(category="dog_face", split="val")[0])


def test_the_planner_never_executes_an_action_level0_rejected() -> None:
    task = _task()
    sim = Level0Sim()
    for seed in range(3):
        prop = RandomProposer(task.cp.n_edges, seed)
        mpc = Learn2FoldMPC(prop, FixedWM([0, 1]), MPCConfig(k=8, max_resample=2))
        mpc.reset(task, "Fold a dog face.", seed)
        state = task.start
        for _ in range(6):
            d = mpc.act(state)
            r = sim.step(task.cp, state, d.action)
            assert r.valid, (d.action.to_text(), r.reason)
            for att in d.trace["attempts"]:
                chosen = d.trace.get("chosen")
                assert chosen not in {x["action"] for x in att["rejected"]}
            if d.action.op is Op.STOP:
                break
            state = r.next_state


def test_rejections_become_negative_constraints_and_stop_is_the_last_resort() -> None:
    task = _task()

    class Hopeless(RandomProposer):  # every proposal is an unfoldable collapse
        def propose(
            self, prompt, task, state, history, *, k, banned_edges=(), banned_actions=(), **kw
        ):
            self.calls.append({"banned_edges": set(banned_edges), "banned": set(banned_actions)})
            e = next(i for i in range(self.n_edges) if i not in banned_edges)
            sink = FoldAction.make(Op.SINK, e, "left", "all", n_edges=self.n_edges)
            return [P(sink, -1.0, 5)]

    prop = Hopeless(task.cp.n_edges)
    mpc = Learn2FoldMPC(prop, FixedWM([2, 3, 4]), MPCConfig(k=4, max_resample=2, top_m=3))
    mpc.reset(task, "Fold a dog face.", 0)
    d = mpc.act(task.start)
    assert d.action.op is Op.STOP and d.trace["fallback"] == "stop"
    assert len(prop.calls) == 3  # the first round and two re-samples
    assert prop.calls[1]["banned_edges"] == {2, 3, 4}  # the world model's top-M edges
    assert prop.calls[1]["banned"]  # and the rejected action itself
    assert all(att["rejected"] for att in d.trace["attempts"])


def test_the_score_is_the_paper_s_objective() -> None:
    task = _task()
    sim = Level0Sim()
    a = task.expert_actions[0]
    r = sim.step(task.cp, task.start, a)
    assert r.valid

    class One:
        def propose(self, *args, **kw):
            return [P(a, -2.0, 4)]

    cfg = MPCConfig(k=1, lambda_goal=3.0, lambda_cst=0.7, epsilon=0.05, goal="level0")
    mpc = Learn2FoldMPC(One(), FixedWM([0]), cfg)
    mpc.reset(task, "x", 0)
    d = mpc.act(task.start)
    from fold_env.envs.origami.reward import goal_distance

    u = goal_distance(r.next_state.alpha, task.target_alpha, task.creases)
    want = -2.0 / 4 - 3.0 * u + 0.7 * math.log(0.05 + 1 - 0.9)
    assert d.trace["score"] == pytest.approx(want, abs=1e-4)
    assert d.action == a
    with pytest.raises(ValueError, match="horizon"):
        MPCConfig(horizon=3)
