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
    """Predicts "no change", P(valid) = ``p_valid`` and a violation map (the conditional
    P(e | invalid)) that peaks on a few edges."""

    def __init__(self, hot: list[int], p_valid: float = 0.0) -> None:
        self.hot = hot
        self.p_valid = p_valid

    def predict(self, task, state, actions):
        k, e = len(actions), task.cp.n_edges
        viol = np.full((k, e), 0.1)
        viol[:, self.hot] = 0.9

        @dataclass
        class Pred:
            next_alpha: np.ndarray
            violation: np.ndarray
            valid: np.ndarray
            goal: np.ndarray

        return Pred(np.tile(state.alpha, (k, 1)), viol, np.full(k, self.p_valid), np.zeros(k))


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
    mpc = Learn2FoldMPC(One(), FixedWM([0], p_valid=0.25), cfg)
    mpc.reset(task, "x", 0)
    d = mpc.act(task.start)
    from fold_env.envs.origami.reward import goal_distance

    u = goal_distance(r.next_state.alpha, task.target_alpha, task.creases)
    # ‖ĉ‖∞ = P(invalid) · max_e P(e | invalid) = 0.75 · 0.9
    want = -2.0 / 4 - 3.0 * u + 0.7 * math.log(0.05 + 1 - 0.75 * 0.9)
    assert d.trace["score"] == pytest.approx(want, abs=1e-4)
    assert d.action == a
    with pytest.raises(ValueError, match="horizon"):
        MPCConfig(horizon=3)


def _valid_first_actions(task, n: int) -> list[FoldAction]:
    sim, out = Level0Sim(), []
    for e in range(task.cp.n_edges):
        a = FoldAction.make(Op.VALLEY, e, "left", "all", 180.0, n_edges=task.cp.n_edges)
        if sim.step(task.cp, task.start, a).valid:
            out.append(a)
        if len(out) == n:
            return out
    raise AssertionError("not enough valid first folds")


def test_stop_short_of_the_target_pays_lambda_stop() -> None:
    task = _task()
    (fold,) = _valid_first_actions(task, 1)
    stop = FoldAction.make(Op.STOP)

    class StopFirst:
        def propose(self, *args, **kw):
            return [P(stop, -0.1, 1), P(fold, -2.0, 5)]

    def chosen(lambda_stop: float) -> FoldAction:
        cfg = MPCConfig(k=2, lambda_goal=1.0, lambda_stop=lambda_stop, goal="level0")
        mpc = Learn2FoldMPC(StopFirst(), FixedWM([0], p_valid=1.0), cfg)
        mpc.reset(task, "x", 0)
        return mpc.act(task.start).action

    assert chosen(0.0) == stop  # the proposer's likelihood alone stops at once
    assert chosen(5.0) == fold  # stopping at distance d > 0 costs 5 d more


def test_an_exact_rollout_that_dead_ends_is_a_predicted_failure() -> None:
    task = _task()
    likely, other = _valid_first_actions(task, 2)
    sim = Level0Sim()
    after_other = sim.step(task.cp, task.start, other).next_state
    sink = FoldAction.make(Op.SINK, 0, "left", "all", n_edges=task.cp.n_edges)
    assert not sim.step(task.cp, sim.step(task.cp, task.start, likely).next_state, sink).valid

    class Branches:
        """From the start: ``likely`` (more probable) and ``other``; after ``other`` a
        precrease of the same line (valid), after ``likely`` only an invalid sink."""

        def propose(self, prompt, task_, state, history, **kw):
            if not history:
                return [P(likely, -0.1, 5), P(other, -1.0, 5)]
            if history[-1] == other:
                again = FoldAction.make(
                    Op.UNFOLD, other.edge, "left", "all", n_edges=task.cp.n_edges
                )
                if sim.step(task.cp, after_other, again).valid:
                    return [P(again, -0.5, 4)]
            return [P(sink, -0.5, 4)]

    base = dict(k=2, lambda_goal=0.0, goal="level0", max_resample=0)  # likelihood decides
    one_step = Learn2FoldMPC(Branches(), FixedWM([0], p_valid=1.0), MPCConfig(**base))
    one_step.reset(task, "x", 0)
    assert one_step.act(task.start).action == likely
    ahead = MPCConfig(**base, horizon=2, rollout="level0")
    mpc = Learn2FoldMPC(Branches(), FixedWM([0], p_valid=1.0), ahead)
    mpc.reset(task, "x", 0)
    d = mpc.act(task.start)
    marks = {
        c["action"]: c.get("predicted_failure", False) for c in d.trace["attempts"][0]["candidates"]
    }
    assert marks[likely.to_text()] is True
    assert d.action == other and marks[other.to_text()] is False
    with pytest.raises(ValueError, match="horizon"):
        MPCConfig(horizon=3, rollout="wm")
    MPCConfig(horizon=4, rollout="level0")  # exact trajectories may be longer


def test_an_action_back_to_a_visited_state_is_dropped() -> None:
    task = _task()
    turn = FoldAction.make(Op.TURN_OVER)
    (fold,) = _valid_first_actions(task, 1)

    class TurnFirst:
        def propose(self, *args, **kw):
            return [P(turn, -0.1, 1), P(fold, -3.0, 5)]

    sim = Level0Sim()
    for avoid, want in ((True, fold), (False, turn)):
        cfg = MPCConfig(k=2, lambda_goal=0.0, goal="level0", avoid_cycles=avoid)
        mpc = Learn2FoldMPC(TurnFirst(), FixedWM([0], p_valid=1.0), cfg)
        mpc.reset(task, "x", 0)
        first = mpc.act(task.start)
        assert first.action == turn  # a new state: the back of the sheet
        d = mpc.act(sim.step(task.cp, task.start, turn).next_state)
        assert d.action == want  # turning over again returns to the start
        if avoid:
            reasons = {x["action"]: x["reason"] for x in d.trace["attempts"][0]["rejected"]}
            assert reasons == {turn.to_text(): "revisits_state"}


def test_the_shipped_planner_folds_a_val_dog_face() -> None:
    """End to end on the shipped checkpoints and configs/mpc.yaml: every executed step is
    valid and the episode ends on the target."""
    from agents.evaluation.episode import episode_seed, run_episode
    from agents.evaluation.harness import split_prompts
    from agents.mpc import make_planner

    prompt = next(
        p for p in split_prompts("val") if p["id"] == "dog_face/ear=0.28,tilt=5,chin=0.3/flip_y#4"
    )
    task = benchmark_task(prompt["instance"])
    rec = run_episode(
        make_planner("full"),
        task,
        prompt,
        run=0,
        seed=episode_seed(prompt["id"], 0),
        max_steps=len(task.expert_actions) + 8,
        method="full",
    )
    assert all(rec["valid"]) and rec["stopped"]
    assert rec["success"] and rec["goal_dist"] == 0.0


def test_the_search_finds_a_plan_to_the_target_and_follows_it() -> None:
    """A proposer whose likeliest action is always a useless (but valid) turn-over and
    whose second, on the expert's states, is the expert's next step: the beam search on
    exact states finds the expert's program (the only way to the target) and the planner
    then follows it without asking the proposer again."""
    task = _task()
    expert = list(task.expert_actions)
    sim = Level0Sim()
    states = [task.start]
    for a in expert[:-1]:
        states.append(sim.step(task.cp, states[-1], a).next_state)

    class Distracted:
        def __init__(self) -> None:
            self.calls = 0

        def propose(self, prompt, task_, state, history, **kw):
            self.calls += 1
            k = next((i for i, s in enumerate(states) if s.key == state.key), None)
            nxt = [P(expert[k], -1.0, 5)] if k is not None else []
            waste = FoldAction.make(Op.TURN_OVER)
            return [P(waste, -0.1, 1), *nxt]

    cfg = MPCConfig(k=2, lambda_goal=0.0, goal="level0", search_width=2, search_budget=200)
    prop = Distracted()
    mpc = Learn2FoldMPC(prop, FixedWM([0], p_valid=1.0), cfg)
    mpc.reset(task, "x", 0)
    first = mpc.act(task.start)
    plan = first.trace["search"]["plan"]
    assert plan[-1] == "stop - - - -" and first.action == FoldAction.from_text(plan[0])
    state, calls = sim.step(task.cp, task.start, first.action).next_state, prop.calls
    while True:
        d = mpc.act(state)
        assert "following" in d.trace["search"]
        if d.action.op is Op.STOP:
            break
        state = sim.step(task.cp, state, d.action).next_state
    from fold_env.envs.origami.reward import goal_distance

    assert goal_distance(state.alpha, task.target_alpha, task.creases) == 0
    assert prop.calls == calls  # followed, not searched again
    off = Learn2FoldMPC(Distracted(), FixedWM([0], p_valid=1.0), MPCConfig(k=2, lambda_goal=0.0))
    off.reset(task, "x", 0)
    assert "search" not in off.act(task.start).trace


def test_line_folds_let_the_search_reach_what_the_proposer_never_proposes() -> None:
    """A user's CP (one diagonal valley) and a proposer that only ever turns the paper
    over: the plain search finds no plan; with ``search_line_folds`` it folds the
    diagonal (scored by the proposer's ``score``) and stops on the target."""
    from pathlib import Path

    from agents.solve import user_task

    task = user_task(Path(__file__).resolve().parents[1] / "fixtures" / "fold" / "diagonal-cp.fold")

    class TurnsOnly:
        def propose(self, *args, **kw):
            return [P(FoldAction.make(Op.TURN_OVER), -0.1, 1)]

        def score(self, prompt, task_, state, actions, history=None):
            return np.full(len(actions), -2.0)

    def first(line_folds: bool):
        cfg = MPCConfig(k=1, goal="level0", search_width=2, search_line_folds=line_folds)
        mpc = Learn2FoldMPC(TurnsOnly(), FixedWM([0], p_valid=1.0), cfg)
        mpc.reset(task, "x", 0)
        return mpc.act(task.start)

    assert "search" not in first(False).trace  # no plan: the scored decision ran
    d = first(True)
    plan = d.trace["search"]["plan"]
    assert plan[-1] == "stop - - - -" and d.action.op in (Op.VALLEY, Op.MOUNTAIN)
    r = Level0Sim().step(task.cp, task.start, d.action)
    from fold_env.envs.origami.reward import goal_distance

    assert r.valid and goal_distance(r.next_state.alpha, task.target_alpha, task.creases) == 0
