"""The BrickGPT-style rollback baseline: the temperature schedule, the rejection cap, the
rejected-set memory, the first failing step and the regeneration cap, and replay through
the harness (only Level-0-accepted actions are executed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from agents.evaluation.episode import rollout
from agents.evaluation.harness import benchmark_task
from agents.rollback import RollbackAgent, RollbackConfig, failure_edges
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim, StepResult
from fold_env.sim.reasons import Attribution, Reason
from fold_env.tasks import list_instances


@dataclass(frozen=True)
class P:
    action: FoldAction
    logp: float = -1.0
    n_slots: int = 5
    sample_logp: float = -1.0


def A(text: str) -> FoldAction:
    return FoldAction.from_text(text)


@pytest.fixture(scope="module")
def task():
    return benchmark_task(list_instances(category="dog_face", split="val")[0])


class Scripted:
    """Proposes, at each history (the actions so far), the first action of its script
    that is not banned (``stop`` when the script is used up), and records every call."""

    def __init__(self, script: dict[tuple[str, ...], list[str]], default: str = "stop - - - -"):
        self.script = {k: [A(t) for t in v] for k, v in script.items()}
        self.default = A(default)
        self.calls: list[dict] = []

    def propose(self, prompt, task, state, history, *, k, temperature, banned_actions=(), **kw):
        banned = set(banned_actions)
        key = tuple(a.to_text() for a in history)
        self.calls.append({"history": key, "temperature": temperature, "banned": banned})
        for a in self.script.get(key, []):
            if a not in banned:
                return [P(a)]
        return [P(self.default)] if self.default not in banned else []


class Boundary:
    """Only valleys on the paper's outline (always ``edge_not_crease``), never stop."""

    def __init__(self, task):
        self.edges = [int(e) for e in np.flatnonzero(task.cp.edges_is_boundary)]
        self.calls: list[dict] = []

    def propose(self, prompt, task, state, history, *, k, temperature, banned_actions=(), **kw):
        banned = set(banned_actions)
        self.calls.append({"temperature": temperature, "banned": banned})
        for e in self.edges:
            for side in ("left", "right"):
                a = FoldAction.make("valley", e, side, "all", 180.0)
                if a not in banned:
                    return [P(a)]
        return []


class FakeSim:
    """Level-0 stand-in with chosen verdicts: ``valid`` maps an action text to the edges it
    changes; any other fold is rejected as a tear blamed on ``blame[action text]``."""

    def __init__(self, valid: dict[str, list[int]], blame: dict[str, list[int]]):
        self.valid, self.blame = valid, blame
        self.codes: dict[str, int] = {}

    def step(self, cp, state, action):
        text = action.to_text()
        if action.op is Op.STOP:
            return StepResult(state, True, Reason.OK, np.zeros(cp.n_edges, bool), {"stop": True})
        if text in self.valid:
            mask = np.zeros(cp.n_edges, bool)
            mask[self.valid[text]] = True
            code = self.codes.setdefault(text, len(self.codes) + 1)
            nxt = state.evolve(t=state.t + 1, psi=(state.psi + code) % 8)  # a distinct state
            return StepResult(nxt, True, Reason.OK, mask, {"stop": False})
        att = Attribution(edges=tuple(self.blame.get(text, ())))
        info = {"attribution": att.to_dict(), "stop": False}
        return StepResult(state, False, Reason.TEAR, np.zeros(cp.n_edges, bool), info)


def test_the_temperature_starts_at_0_6_and_rises_by_0_01_per_repeat_up_to_2() -> None:
    c = RollbackConfig()
    assert (c.temperature, c.temperature_increase, c.max_temperature) == (0.6, 0.01, 2.0)
    assert c.temperature_at(0) == pytest.approx(0.6)
    assert c.temperature_at(1) == pytest.approx(0.61)
    assert c.temperature_at(50) == pytest.approx(1.1)
    assert c.temperature_at(140) == pytest.approx(2.0)
    assert c.temperature_at(10_000) == 2.0
    with pytest.raises(ValueError):
        RollbackConfig(rollback_to="middle")


def test_a_step_past_its_cap_ends_with_stop_when_no_regeneration_is_left(task) -> None:
    prop = Boundary(task)
    agent = RollbackAgent(prop, RollbackConfig(max_rejections=5, max_regenerations=0))
    agent.reset(task, "Fold a dog face.", 0)
    d = agent.act(task.start)
    assert d.action.op is Op.STOP
    # the cap: 5 rejections allowed, the 6th exceeds it; each repeat 0.01 hotter, and the
    # rejected-set memory is passed as bans (one more each call)
    assert len(prop.calls) == 6
    temps = [c["temperature"] for c in prop.calls]
    assert temps == pytest.approx([0.6 + 0.01 * i for i in range(6)])
    assert [len(c["banned"]) for c in prop.calls] == list(range(6))
    plan = d.trace["plan"]
    assert plan["ended"] == "regeneration_cap" and plan["regenerations"] == 0
    assert plan["reasons"] == {"edge_not_crease": 6} and plan["rejections"] == 6
    assert d.trace["rejections"] == 6 and len(d.trace["rejected"]) == 5  # examples capped


def test_the_memory_and_the_temperature_carry_over_regenerations(task) -> None:
    prop = Boundary(task)
    agent = RollbackAgent(prop, RollbackConfig(max_rejections=2, max_regenerations=2))
    agent.reset(task, "Fold a dog face.", 0)
    d = agent.act(task.start)
    assert d.action.op is Op.STOP
    # three visits of the start state (the first and two regenerations), 3 samples each
    assert len(prop.calls) == 9
    assert [c["temperature"] for c in prop.calls] == pytest.approx(
        [0.6 + 0.01 * i for i in range(9)]
    )
    plan = d.trace["plan"]
    assert plan["regenerations"] == 2
    assert [r["rolled_back_to"] for r in plan["rollbacks"]] == [0, 0]
    assert all(r["undone"] == [] for r in plan["rollbacks"])  # nothing before the start


def _fold_plan(task, blame: list[int], rollback_to: str = "first"):
    """A valid, B valid; at B's state only X, a tear blamed on ``blame``; after a rollback C
    instead of B (or A' instead of A), then stop."""
    a, b, c, a2 = (
        "valley e1 left all 180",
        "valley e2 left all 180",
        "valley e3 left all 180",
        "valley e4 left all 180",
    )
    x = "mountain e9 left all 180"
    script = {
        (): [a, a2],
        (a,): [b, c],
        (a, b): [x],
        (a, c): ["stop - - - -"],
        (a2,): ["stop - - - -"],
    }
    prop = Scripted(script, default=x)
    sim = FakeSim({a: [1, 10], b: [2, 11], c: [3], a2: [4]}, {x: blame})
    agent = RollbackAgent(prop, RollbackConfig(max_rejections=0, rollback_to=rollback_to), sim=sim)
    agent.reset(task, "Fold a dog face.", 0)
    return agent, agent.plan(task.start), (a, b, c, a2)


def test_a_dead_end_rolls_back_to_the_first_step_its_rejections_blame(task) -> None:
    agent, plan, (a, b, c, a2) = _fold_plan(task, blame=[11])  # B changed edge 11
    assert [s.action.to_text() for s in plan] == [a, c, "stop - - - -"]
    (rb,) = agent._summary["rollbacks"]
    assert rb == {
        "dead_end_at": 2,
        "rolled_back_to": 1,
        "undone": [b],
        "blamed_edges": [11],
        "rejections": 1,
    }
    # the earliest implicated step wins ("first"), the latest with "last"
    agent, plan, _ = _fold_plan(task, blame=[10, 11])
    assert agent._summary["rollbacks"][0]["rolled_back_to"] == 0
    assert [s.action.to_text() for s in plan] == [a2, "stop - - - -"]
    agent, plan, _ = _fold_plan(task, blame=[10, 11], rollback_to="last")
    assert agent._summary["rollbacks"][0]["rolled_back_to"] == 1


def test_a_dead_end_that_blames_nothing_earlier_rolls_back_one_step(task) -> None:
    agent, plan, (a, b, c, _) = _fold_plan(task, blame=[])
    assert agent._summary["rollbacks"][0]["undone"] == [b]
    assert agent._summary["rollbacks"][0]["rolled_back_to"] == 1
    assert [s.action.to_text() for s in plan] == [a, c, "stop - - - -"]


def test_failure_edges_reads_the_attribution(task) -> None:
    cp = task.cp
    sim = Level0Sim()
    f = 0
    r = sim.reject(task.start, Reason.TEAR, Attribution(edges=(2,), faces=(f,), vertices=(0,)))
    got = failure_edges(cp, r)
    assert {2, *map(int, cp.faces_edges[f]), *map(int, cp.vertices_edges[0])} == got
    r = sim.reject(task.start, Reason.EDGE_NOT_CREASE, Attribution(edges=(2,)))
    assert failure_edges(cp, r) == set()  # about the action itself


class Uniform:
    """Random folds on real edges (most rejected by Level-0), stop now and then."""

    def __init__(self, n_edges: int, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.n_edges = n_edges

    def propose(self, prompt, task, state, history, *, k, banned_actions=(), **kw):
        banned = set(banned_actions)
        for _ in range(1000):
            if self.rng.random() < 0.03:
                a = FoldAction.make(Op.STOP)
            else:
                op = ("valley", "mountain")[int(self.rng.integers(2))]
                side = ("left", "right")[int(self.rng.integers(2))]
                e = int(self.rng.integers(self.n_edges))
                a = FoldAction.make(op, e, side, "all", 180.0)
            if a not in banned:
                return [P(a)]
        return []


def test_through_the_harness_only_accepted_actions_are_executed(task) -> None:
    agent = RollbackAgent(Uniform(task.cp.n_edges), RollbackConfig(max_rejections=8))
    ro = rollout(agent, task, "Fold a dog face.", seed=3, max_steps=12)
    assert all(ro.valid)  # Step-Valid is 1 by construction: the plan holds accepted steps
    plan = ro.traces[0]["plan"]
    assert plan["steps"] >= 1 and plan["proposals"] >= len(ro.actions)
    assert sum(t.get("rejections", 0) for t in ro.traces) <= plan["rejections"]
    for t in ro.traces[1:]:
        assert "plan" not in t  # replayed, not re-planned
    # the same seed plans the same episode
    again = rollout(agent, task, "Fold a dog face.", seed=3, max_steps=12)
    assert [a.to_text() for a in again.actions] == [a.to_text() for a in ro.actions]


def test_a_state_off_the_plan_is_planned_again(task) -> None:
    agent = RollbackAgent(Uniform(task.cp.n_edges, 1), RollbackConfig(max_rejections=8))
    agent.reset(task, "Fold a dog face.", 0)
    first = agent.act(task.start)
    assert "plan" in first.trace
    if first.action.op is Op.STOP:
        pytest.skip("the plan stopped at once")
    off = agent.act(task.start)  # the harness shows the start again: not the planned state
    assert "plan" in off.trace
    assert Level0Sim().step(task.cp, task.start, off.action).valid


def test_on_a_tiny_random_proposer(task) -> None:
    """The real proposer's API, untrained (the shipped checkpoint is not needed)."""
    torch = pytest.importorskip("torch")
    try:
        from agents.proposer.config import ModelConfig
        from agents.proposer.model import ProposerLM
        from agents.proposer.proposer import Proposer
        from agents.proposer.tokenizer import WordTokenizer

        tok = WordTokenizer(["fold", "a", "dog", "face"])
        torch.manual_seed(0)
        cfg = ModelConfig(vocab_size=len(tok), d_model=16, n_layer=1, n_head=2, gnn_layers=1)
        proposer = Proposer(ProposerLM(cfg), tok)
    except Exception as exc:  # the proposer package is being reworked
        pytest.skip(f"cannot build a tiny proposer here: {type(exc).__name__}: {exc}")
    cfg = RollbackConfig(max_rejections=4, max_regenerations=2, max_steps=4, max_proposals=40)
    ro = rollout(RollbackAgent(proposer, cfg), task, "fold a dog face", seed=0, max_steps=8)
    assert all(ro.valid)
    plan = ro.traces[0]["plan"]
    assert plan["proposals"] <= 40 and plan["ended"] in (
        "stop",
        "max_steps",
        "regeneration_cap",
        "proposals",
    )
