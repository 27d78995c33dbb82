"""The BrickGPT-style rollback baseline on our LM proposer (SPEC §9).

BrickGPT (Pun et al., ICCV 2025) builds a structure brick by brick with an LM: each
brick is sampled until a cheap check accepts it (rejection sampling with a memory of the
rejected bricks and a temperature that rises on repeats), and when the finished structure
fails the physics check it is cut before the first failing brick and regenerated from
there. Here the LM is :class:`agents.proposer.Proposer` and the check is Level-0:

**Per-step rejection sampling.** At state s the proposer samples one action at
temperature ``T(s) = min(max_temperature, temperature + temperature_increase · |R(s)|)``
(0.6, +0.01, 2.0: BrickGPT's constants), where R(s) is the *rejected-set memory* of s
(every action Level-0 rejected at s, and every action rolled back at s; keyed by the
state, so it survives regenerations). R(s) is passed as ``banned_actions``: the proposer
never repeats a rejected action (it renormalizes over the rest), which is why every
repeat, not only a duplicate as in BrickGPT, raises the temperature. The first action
Level-0 accepts is the step; ``stop`` is always valid and ends the plan.

**Cap and the first failing step.** A step whose rejections exceed ``max_rejections``
(in this visit) is a *dead end* at step t, state s_t. Its *failure chain* is the set C of
CP edges that Level-0 blamed for those rejections (the attribution's edges, the edges of
its faces and the edges at its vertices; rejections that are about the action itself —
``bad_token``, ``edge_not_crease``, ``unsupported`` — blame nothing earlier). The steps
that led to it are the accepted steps j < t whose affected mask m_j meets C. The **first
failing step** is f = min{j < t : m_j ∩ C ≠ ∅} (``rollback_to: first``, BrickGPT's "the
first unstable brick"; ``last`` takes the max, the nearest cause), or f = t − 1 when no
step meets C (the dead end is blamed on the step that led into it), or f = 0 at the
start. **Truncate and regenerate**: the steps f, f+1, … are dropped, a_f joins R(s_f), and
sampling resumes at s_f. At most ``max_regenerations`` times; after that (or when the
episode's ``max_proposals`` are spent) the plan ends with ``stop`` at the dead end.

**Through the harness.** The harness asks for one action per state and steps Level-0
itself, so the agent plans the whole episode internally (its own ``Level0Sim``) at the
first ``act`` and then replays the plan, one action per call (re-planning from the given
state if the harness ever shows a state the plan did not reach). Only what ``act``
returns is executed: the harness's Step-Valid counts the replayed actions, which Level-0
accepted already, so it is 1 by construction; the internal work — rejections by reason,
the temperatures, the regenerations and what each undid — is in the decisions' traces
(``trace["plan"]`` on the first step, per-step counts on every step). Constants:
``configs/rollback.yaml``.
"""

from __future__ import annotations

import hashlib
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim, StepResult
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState

from .base import Decision

__all__ = ["DEFAULT_CONFIG", "RollbackAgent", "RollbackConfig", "failure_edges", "make_rollback"]

DEFAULT_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "rollback.yaml"

#: Rejections that are about the action alone: they blame no earlier step.
_SELF_INFLICTED = frozenset({Reason.BAD_TOKEN, Reason.EDGE_NOT_CREASE, Reason.UNSUPPORTED})
#: Rejected actions kept per step in the trace (the counts are complete).
_TRACE_EXAMPLES = 5


@dataclass(frozen=True)
class RollbackConfig:
    """The baseline's constants (``configs/rollback.yaml``; see the module docstring)."""

    temperature: float = 0.6
    temperature_increase: float = 0.01
    max_temperature: float = 2.0
    top_p: float = 1.0
    max_rejections: int = 64
    max_regenerations: int = 10
    rollback_to: str = "first"
    max_steps: int = 40
    max_proposals: int = 4000

    def __post_init__(self) -> None:
        if self.max_rejections < 0 or self.max_regenerations < 0:
            raise ValueError("max_rejections and max_regenerations must be ≥ 0")
        if self.max_steps < 1 or self.max_proposals < 1:
            raise ValueError("max_steps and max_proposals must be ≥ 1")
        if not 0 < self.temperature <= self.max_temperature:
            raise ValueError("need 0 < temperature ≤ max_temperature")
        if self.temperature_increase < 0 or not 0 < self.top_p <= 1:
            raise ValueError("temperature_increase must be ≥ 0 and top_p in (0, 1]")
        if self.rollback_to not in ("first", "last"):
            raise ValueError("rollback_to must be 'first' or 'last'")

    def temperature_at(self, n_rejected: int) -> float:
        """The sampling temperature at a state whose memory holds ``n_rejected`` actions."""
        return min(self.max_temperature, self.temperature + self.temperature_increase * n_rejected)


def failure_edges(cp: Any, result: StepResult) -> set[int]:
    """The CP edges a rejection blames: its attribution's edges, the edges of its faces
    and the edges at its vertices (none for a rejection about the action alone)."""
    if result.valid or result.reason in _SELF_INFLICTED:
        return set()
    att = result.info.get("attribution", {})
    out = {int(e) for e in att.get("edges", ())}
    for f in att.get("faces", ()):
        out.update(int(e) for e in cp.faces_edges[int(f)])
    for v in att.get("vertices", ()):
        out.update(int(e) for e in cp.vertices_edges[int(v)])
    return out


@dataclass
class _Step:
    """One accepted step of the plan: where it starts, what it did, what it took."""

    state: FoldState
    action: FoldAction
    result: StepResult
    temperature: float
    rejections: int
    reasons: dict[str, int]
    rejected: list[dict[str, str]]

    @property
    def changed(self) -> set[int]:
        return {int(e) for e in np.flatnonzero(self.result.mask)}


@dataclass
class _Visit:
    """The outcome of sampling one step: the accepted step, or a dead end."""

    step: _Step | None
    rejections: int
    reasons: Counter = field(default_factory=Counter)
    blamed: set[int] = field(default_factory=set)
    rejected: list[dict[str, str]] = field(default_factory=list)


class RollbackAgent:
    """The rollback baseline as an :class:`~agents.base.Agent` (see the module docstring).
    ``proposer`` has :meth:`~agents.proposer.Proposer.propose`."""

    name = "rollback"

    def __init__(
        self, proposer: Any, config: RollbackConfig | None = None, *, sim: Level0Sim | None = None
    ) -> None:
        self.proposer = proposer
        self.config = config or RollbackConfig()
        self.sim = sim or Level0Sim()
        self._task: EnvTask | None = None
        self._prompt = ""
        self._seed = 0
        self._plan: list[_Step] | None = None
        self._summary: dict[str, Any] = {}
        self._k = 0
        self._memory: dict[bytes, set[FoldAction]] = {}  # state key -> rejected set R(s)
        self._proposals = 0

    # ------------------------------------------------------------------ Agent
    def reset(self, task: EnvTask, prompt: str, seed: int) -> None:
        self._task, self._prompt, self._seed = task, prompt, int(seed)
        self._plan, self._summary, self._k = None, {}, 0
        self._memory, self._proposals = {}, 0

    def act(self, state: FoldState) -> Decision:
        if self._task is None:
            raise RuntimeError("RollbackAgent.act before reset")
        k = self._k
        self._k += 1
        plan = self._plan
        trace: dict[str, Any] = {"step": k}
        if plan is None or (k < len(plan) and plan[k].state.key != state.key):
            # the first call, or the harness shows a state the plan did not reach: plan
            # (again) from here, keeping what was executed
            done = [] if plan is None else plan[:k]
            self._plan = plan = done + self.plan(state, [s.action for s in done])
            trace["plan"] = self._summary
        if k >= len(plan):  # the plan ended without stop (max_steps): stop now
            trace["fallback"] = "stop"
            return Decision(FoldAction.make(Op.STOP), trace)
        st = plan[k]
        trace.update(
            temperature=round(st.temperature, 4),
            rejections=st.rejections,
            reasons=st.reasons,
            rejected=st.rejected,
        )
        return Decision(st.action, trace)

    # ------------------------------------------------------------------ planning
    def plan(self, start: FoldState, history: list[FoldAction] | None = None) -> list[_Step]:
        """The episode's plan from ``start``: rejection sampling, dead ends, rollbacks."""
        c, task = self.config, self._task
        assert task is not None
        t0 = time.perf_counter()
        history = list(history or [])
        base = len(history)
        prefix: list[_Step] = []
        rollbacks: list[dict[str, Any]] = []
        totals: Counter = Counter()
        n_rejections = 0
        ended = "max_steps"
        while len(prefix) + base < c.max_steps:
            state = prefix[-1].result.next_state if prefix else start
            visit = self._visit(state, history + [s.action for s in prefix], len(rollbacks))
            n_rejections += visit.rejections
            totals.update(visit.reasons)
            if visit.step is not None:
                prefix.append(visit.step)
                if visit.step.action.op is Op.STOP:
                    ended = "stop"
                    break
                continue
            t = len(prefix)
            if len(rollbacks) >= c.max_regenerations or self._proposals >= c.max_proposals:
                ended = "regeneration_cap" if self._proposals < c.max_proposals else "proposals"
                prefix.append(self._stop(state, visit))
                break
            f = self.first_failing(prefix, visit.blamed)
            undone = prefix[f:]
            if undone:
                self._memory.setdefault(undone[0].state.key, set()).add(undone[0].action)
            rollbacks.append(
                {
                    "dead_end_at": base + t,
                    "rolled_back_to": base + f,
                    "undone": [s.action.to_text() for s in undone],
                    "blamed_edges": sorted(visit.blamed),
                    "rejections": visit.rejections,
                }
            )
            prefix = prefix[:f]
        self._summary = {
            "steps": len(prefix),
            "ended": ended,
            "regenerations": len(rollbacks),
            "rollbacks": rollbacks,
            "proposals": self._proposals,
            "rejections": n_rejections,
            "reasons": dict(totals),
            "ms": round(1e3 * (time.perf_counter() - t0), 1),
        }
        return prefix

    def first_failing(self, prefix: list[_Step], blamed: set[int]) -> int:
        """The step to regenerate from after a dead end whose rejections blamed ``blamed``
        (see the module docstring): the first (or last) accepted step whose affected mask
        meets it, else the last step; 0 with no steps."""
        if not prefix:
            return 0
        hit = [j for j, s in enumerate(prefix) if s.changed & blamed]
        if not hit:
            return len(prefix) - 1
        return hit[0] if self.config.rollback_to == "first" else hit[-1]

    def _visit(self, state: FoldState, history: list[FoldAction], regen: int) -> _Visit:
        """Sample one step at ``state`` until Level-0 accepts or the cap is exceeded."""
        c, task = self.config, self._task
        assert task is not None
        memory = self._memory.setdefault(state.key, set())
        visit = _Visit(None, 0)
        while visit.rejections <= c.max_rejections and self._proposals < c.max_proposals:
            temp = c.temperature_at(len(memory))
            self._proposals += 1
            props = self.proposer.propose(
                self._prompt,
                task,
                state,
                history,
                k=1,
                temperature=temp,
                top_p=c.top_p,
                banned_actions=sorted(memory, key=FoldAction.to_text),
                seed=self._sample_seed(regen, len(history), visit.rejections),
            )
            if not props:  # every action is banned at this state
                break
            action = props[0].action
            r = self.sim.step(task.cp, state, action)
            if r.valid:
                visit.step = _Step(
                    state,
                    action,
                    r,
                    temp,
                    visit.rejections,
                    dict(visit.reasons),
                    visit.rejected,
                )
                return visit
            memory.add(action)
            visit.rejections += 1
            visit.reasons[r.reason.value] += 1
            visit.blamed |= failure_edges(task.cp, r)
            if len(visit.rejected) < _TRACE_EXAMPLES:
                visit.rejected.append({"action": action.to_text(), "reason": r.reason.value})
        return visit

    def _stop(self, state: FoldState, visit: _Visit) -> _Step:
        """``stop`` at a dead end the agent may not roll back any more."""
        task = self._task
        assert task is not None
        action = FoldAction.make(Op.STOP)
        r = self.sim.step(task.cp, state, action)
        temp = self.config.temperature_at(len(self._memory.get(state.key, ())))
        return _Step(state, action, r, temp, visit.rejections, dict(visit.reasons), visit.rejected)

    def _sample_seed(self, regen: int, step: int, attempt: int) -> int:
        text = f"{self._seed}:{regen}:{step}:{attempt}:{self._proposals}"
        return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big") & 0x7FFFFFFF


def make_rollback(
    *, config: RollbackConfig | None = None, proposer: Any = None, device: str = "cpu"
) -> RollbackAgent:
    """The rollback baseline on the shipped proposer (or ``proposer``) with
    ``configs/rollback.yaml``'s constants (or ``config``)."""
    from learnkit.config import load_config

    cfg = config or load_config(RollbackConfig, DEFAULT_CONFIG if DEFAULT_CONFIG.exists() else None)
    if proposer is None:
        try:
            from .proposer import load_default
        except ImportError:  # the package does not re-export it (yet)
            from .proposer.proposer import load_default
        proposer = load_default(device=device)
    return RollbackAgent(proposer, cfg)
