"""The Learn2Fold planner (paper §3.4): propose, filter with Level-0, score with the world
model, re-sample under negative constraints.

For a state s_t with context C_t (prompt, G*, s_t, the actions so far):

0. **Plan search** (``search_width`` > 0, with Level-0): a beam search on Level-0's exact
   states for a whole plan that reaches the target — each node's children are the
   proposer's ``k_rollout`` likeliest actions that Level-0 accepts, ranked by their summed
   (1/|a|) log π minus λ_goal times the goal distance, the ``search_width`` best kept per
   depth, within ``search_depth`` steps and ``search_budget`` expanded nodes. A found
   plan is followed (Level-0 is deterministic, so each step lands where the search said);
   without one the steps below decide, and the search waits ``search_cooldown`` steps
   before it tries again. With ``search_line_folds`` the children also include every
   valley and mountain fold (either side, scope all or flap) seeded on a crease whose
   angle misses the target's, scored by the proposer: for a CP unlike any the proposer
   was trained on (``learn2fold solve`` on a user's file), whose right moves are often
   not among its likeliest.
1. **Propose** K actions by nucleus sampling from the LM proposer π_θ (one batched call),
   duplicates merged.
2. **Filter** (``use_level0``): each candidate is stepped by Level-0; rejected ones are
   dropped (and remembered for this state: never proposed again) with their reasons.
   With ``avoid_cycles``, a valid action whose exact next state this episode has
   already been in (turn over twice, rotate and rotate back) is dropped too, with the
   reason ``revisits_state``: Level-0 is deterministic, so a cycle only spends steps.
3. **Score** every remaining candidate with the world model M_φ (one forward pass):

       J = (1/|a|) log π_θ(a | C_t) − λ_goal U_goal(ŝ_{t+1}) + λ_cst log(ε + 1 − ‖ĉ_{t+1}‖∞)

   where ŝ_{t+1} is the world model's residual next state and ĉ_{t+1} its per-edge
   violation likelihood: P(edge e is violated) = P(invalid) · P(e | invalid), the world
   model's validity head times its violation head (trained on invalid transitions only,
   so it is the conditional; on a valid-looking action alone it says which edge would
   break, not whether one does). U_goal is the goal distance after the step, from the source
   ``goal`` names: ``"wm_state"`` — the fraction of creases whose predicted angle misses
   the target's (ŝ against α*); ``"wm_head"`` — the world model's goal-progress head;
   ``"level0"`` — the exact next state's distance, where Level-0 ran (free: the filter
   computed that state). ``stop`` ends the episode, so the distance it leaves is final,
   not a step on the way: a ``stop`` candidate pays ``λ_stop · U_goal`` more (the
   paper's score leaves the terminal action to the proposer's likelihood, and the
   proposer, trained on programs that all end in ``stop``, often proposes it early).
   ``horizon`` > 1 extends each candidate's imagined trajectory past its exact next
   state, the proposer proposing each further step (greedy, ``k_rollout`` actions), in
   one of two ways (``rollout``): ``"wm"`` — the world model predicts where the
   proposals lead, one step (``horizon = 2`` only: a world-model step predicts angles,
   not a :class:`FoldState` the proposer could read); ``"level0"`` — the trajectory runs
   on Level-0's exact states, up to ``horizon − 1`` steps, each the most likely proposal
   Level-0 accepts. U_goal becomes the best distance reached on the way; a trajectory
   that reaches a state with no valid proposal (a dead end: nothing left to fold, short
   of the target) or proposes ``stop`` short of the target is a *predicted failure*
   and counts as distance 1.
4. **Re-sample** when no candidate is left, the best J is under τ, or every candidate is
   a predicted failure: this round's candidates are banned (the proposer draws new
   actions), the M edges the world model finds most likely to be violated (ĉ, the
   maximum over this round's candidates) are banned as seed edges, and the proposer
   samples again under the bans, at most ``max_resample`` times, each round
   ``resample_temperature`` warmer than the last. If every round fails, the best
   candidate seen is taken (one that is not a predicted failure first); with none valid
   (Level-0 mode), ``stop`` (always valid).

The ablations are the same planner with parts switched off (:func:`make_planner`):
``lm`` (the proposer's most likely action; no Level-0, no world model), ``lm_wm`` (world
model scoring, no Level-0 filter), ``full``. Every constant is in ``configs/mpc.yaml``.
The planner is an :class:`~agents.base.Agent`: the harness runs it, and
:func:`agents.base.act_on_env` runs it on a live ``Origami-v0`` env.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fold_env.envs.origami.reward import ANGLE_TOL, goal_distance
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.state import FoldState

from .base import Decision

__all__ = ["DEFAULT_CONFIG", "MODES", "Learn2FoldMPC", "MPCConfig", "make_planner"]

DEFAULT_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "mpc.yaml"
MODES = ("lm", "lm_wm", "full")


@dataclass(frozen=True)
class MPCConfig:
    """The planner's constants (``configs/mpc.yaml``; see the module docstring)."""

    k: int = 8
    temperature: float = 1.0
    top_p: float = 0.95
    lambda_goal: float = 4.0
    lambda_cst: float = 0.5
    lambda_stop: float = 0.0
    epsilon: float = 0.05
    tau: float = -8.0
    top_m: int = 3
    max_resample: int = 3
    resample_temperature: float = 0.0
    horizon: int = 1
    rollout: str = "wm"
    k_rollout: int = 4
    goal: str = "level0"
    avoid_cycles: bool = True
    search_width: int = 0
    search_depth: int = 32
    search_budget: int = 120
    search_cooldown: int = 3
    search_line_folds: bool = False
    use_level0: bool = True
    use_wm: bool = True

    def __post_init__(self) -> None:
        if self.k < 1 or self.max_resample < 0 or self.top_m < 0:
            raise ValueError("k must be ≥ 1, max_resample and top_m ≥ 0")
        if self.rollout not in ("wm", "level0"):
            raise ValueError("rollout must be 'wm' or 'level0'")
        if self.horizon < 1 or (self.rollout == "wm" and self.horizon > 2):
            # A world-model step predicts angles, not a FoldState with faces and layers,
            # so a world-model trajectory extends one step past an exact state, no more.
            raise ValueError("horizon must be ≥ 1, and 1 or 2 with rollout 'wm'")
        if self.k_rollout < 1:
            raise ValueError("k_rollout must be ≥ 1")
        if min(self.search_width, self.search_depth, self.search_budget, self.search_cooldown) < 0:
            raise ValueError("search_width, search_depth, search_budget, search_cooldown ≥ 0")
        if self.goal not in ("wm_state", "wm_head", "level0"):
            raise ValueError("goal must be 'wm_state', 'wm_head' or 'level0'")
        if self.epsilon <= 0:
            raise ValueError("epsilon must be > 0")
        if self.lambda_stop < 0 or self.resample_temperature < 0 or self.temperature <= 0:
            raise ValueError("lambda_stop and resample_temperature must be ≥ 0, temperature > 0")


@dataclass(frozen=True)
class _Scored:
    """An action the planner made up (not a proposer sample) with its log π and |a|."""

    action: FoldAction
    logp: float
    n_slots: int


def _state_id(state: FoldState) -> bytes:
    """A state's identity up to its step counter (the same sheet, however it got there)."""
    return state.evolve(t=0).key


def _predicted_distance(task: EnvTask, next_alpha: np.ndarray) -> np.ndarray:
    """Per candidate row: the fraction of creases whose predicted angle misses α*."""
    creases = task.creases
    n = int(np.count_nonzero(creases))
    if n == 0:
        return np.zeros(len(next_alpha))
    wrong = np.abs(next_alpha[:, creases] - task.target_alpha[creases][None, :]) > ANGLE_TOL
    return wrong.sum(1) / n


class Learn2FoldMPC:
    """The planner (see the module docstring). ``proposer`` has ``propose`` / ``score``
    (:class:`agents.proposer.Proposer`), ``world_model`` has ``predict``
    (:class:`world_model.WorldModel`; None when ``use_wm`` is off)."""

    def __init__(
        self,
        proposer: Any,
        world_model: Any,
        config: MPCConfig,
        *,
        name: str = "full",
        sim: Level0Sim | None = None,
    ) -> None:
        if config.use_wm and world_model is None:
            raise ValueError("use_wm needs a world model")
        self.proposer, self.world_model, self.config = proposer, world_model, config
        self.name = name
        self.sim = sim or Level0Sim()
        self._task: EnvTask | None = None
        self._prompt = ""
        self._seed = 0
        self._new_episode()

    def _new_episode(self) -> None:
        """Forget everything one episode learnt."""
        self._history: list[FoldAction] = []
        self._visited: set[bytes] = set()
        # per-episode memos (Level-0 and the greedy proposer are deterministic): the
        # rollout of the chosen candidate is where the next decision starts, so its
        # steps and proposals come back
        self._steps: dict[tuple[bytes, FoldAction], Any] = {}
        self._greedy_memo: dict[tuple, list] = {}
        self._route: list[tuple[bytes, FoldAction]] = []  # a found plan: (state, action)
        self._search_after = 0

    # ------------------------------------------------------------------ Agent
    def reset(self, task: EnvTask, prompt: str, seed: int) -> None:
        self._task, self._prompt, self._seed = task, prompt, int(seed)
        self._new_episode()

    def act(self, state: FoldState) -> Decision:
        if self._task is None:
            raise RuntimeError("Learn2FoldMPC.act before reset")
        t0 = time.perf_counter()
        self._visited.add(_state_id(state))
        if not self.config.use_wm and not self.config.use_level0:
            decision = self._lm_only(state)
        else:
            decision = self._follow_route(state) or self._plan(state)
        decision.trace["ms"] = round(1e3 * (time.perf_counter() - t0), 3)
        self._history.append(decision.action)
        return decision

    # ------------------------------------------------------------------ parts
    def _propose(self, state: FoldState, *, banned_edges: set, banned: set, attempt: int) -> list:
        c = self.config
        seed = (self._seed * 1_000_003 + 97 * len(self._history) + attempt) % 2**31
        props = self.proposer.propose(
            self._prompt,
            self._task,
            state,
            self._history,
            k=c.k,
            temperature=c.temperature + attempt * c.resample_temperature,
            top_p=c.top_p,
            banned_edges=sorted(banned_edges),
            banned_actions=sorted(banned, key=lambda a: a.to_text()),
            seed=seed,
        )
        seen, out = set(), []
        for p in props:  # duplicates merged: one candidate per distinct action
            if p.action not in seen:
                seen.add(p.action)
                out.append(p)
        return out

    def _step(self, state: FoldState, action: FoldAction) -> Any:
        """Level-0's answer to ``action`` in ``state`` (memoized for the episode)."""
        key = (state.key, action)
        hit = self._steps.get(key)
        if hit is None:
            hit = self._steps[key] = self.sim.step(self._task.cp, state, action)
        return hit

    def _greedy(self, state: FoldState, history: list[FoldAction]) -> list:
        """The proposer's ``k_rollout`` most likely actions (memoized for the episode: they
        depend on the state and the last action only)."""
        key = (state.key, history[-1] if history else None)
        hit = self._greedy_memo.get(key)
        if hit is None:
            hit = self._greedy_memo[key] = self.proposer.propose(
                self._prompt, self._task, state, history, k=self.config.k_rollout, greedy=True
            )
        return hit

    def _line_folds(self, state: FoldState, history: list[FoldAction], have: list) -> list:
        """Valley and mountain folds (both sides, scope all or flap) seeded on each crease
        whose angle misses the target's, not already in ``have``, with the proposer's
        log-likelihoods, likeliest first (memoized for the episode)."""
        key = (state.key, history[-1] if history else None, "line folds")
        hit = self._greedy_memo.get(key)
        if hit is not None:
            return hit
        task = self._task
        assert task is not None
        off = np.abs(np.asarray(state.alpha) - task.target_alpha) > ANGLE_TOL
        taken = {p.action for p in have}
        actions = [
            a
            for e in np.flatnonzero(task.creases & off)
            for op in (Op.VALLEY, Op.MOUNTAIN)
            for side in ("left", "right")
            for scope in ("all", "flap")
            if (a := FoldAction.make(op, int(e), side, scope, 180.0, n_edges=task.cp.n_edges))
            not in taken
        ]
        out: list = []
        if actions:
            logp = np.asarray(self.proposer.score(self._prompt, task, state, actions, history))
            order = np.argsort(-logp, kind="stable")
            out = [_Scored(actions[i], float(logp[i]), 5) for i in order]  # 5 slots used
        self._greedy_memo[key] = out
        return out

    def _follow_route(self, state: FoldState) -> Decision | None:
        """The next action of a plan that reaches the target from here, searching for one
        first (``search_width`` > 0 with Level-0); None when there is none."""
        c = self.config
        if c.search_width == 0 or not c.use_level0:
            return None
        here = _state_id(state)
        if not (self._route and self._route[0][0] == here):
            self._route = []
            if len(self._history) < self._search_after:
                return None
            found, nodes = self._search(state)
            if found is None:
                self._search_after = len(self._history) + c.search_cooldown
                return None
            self._route = found
            trace = {"search": {"nodes": nodes, "plan": [a.to_text() for _, a in found]}}
        else:
            trace = {"search": {"following": len(self._route)}}
        action = self._route.pop(0)[1]
        trace["chosen"] = action.to_text()
        return Decision(action, trace)

    def _search(self, start: FoldState) -> tuple[list | None, int]:
        """Beam search on Level-0's exact states for a plan that reaches the target: each
        node's children are the proposer's ``k_rollout`` likeliest actions that Level-0
        accepts (states already seen are dropped), ranked by the summed (1/|a|) log π
        minus λ_goal times the goal distance; the ``search_width`` best go on, for at most
        ``search_depth`` steps and ``search_budget`` expanded nodes. Returns the plan as
        (state id, action) pairs ending in ``stop``, or None, and the nodes expanded."""
        c, task = self.config, self._task
        assert task is not None

        def dist(s: FoldState) -> float:
            return goal_distance(s.alpha, task.target_alpha, task.creases)

        stop = FoldAction.make(Op.STOP)
        sid = _state_id(start)
        if dist(start) == 0:
            return [(sid, stop)], 0
        seen = {sid} | self._visited
        beam = [(0.0, start, sid, list(self._history), [])]
        nodes = 0
        for _ in range(c.search_depth):
            children = []
            for logp, state, here, history, path in beam:
                if nodes >= c.search_budget:
                    return None, nodes
                nodes += 1
                options = self._greedy(state, history)
                if c.search_line_folds:
                    options = [*options, *self._line_folds(state, history, options)]
                for p in options:
                    if p.action.op is Op.STOP:
                        continue
                    r = self._step(state, p.action)
                    if not r.valid:
                        continue
                    nid = _state_id(r.next_state)
                    if nid in seen:
                        continue
                    seen.add(nid)
                    route = [*path, (here, p.action)]
                    d = dist(r.next_state)
                    if d == 0:
                        return [*route, (nid, stop)], nodes
                    score = logp + p.logp / max(1, p.n_slots)
                    children.append(
                        (
                            score - c.lambda_goal * d,
                            score,
                            r.next_state,
                            nid,
                            [*history, p.action],
                            route,
                        )
                    )
            if not children:
                return None, nodes
            children.sort(key=lambda x: -x[0])
            beam = [child[1:] for child in children[: c.search_width]]
        return None, nodes

    def _lm_only(self, state: FoldState) -> Decision:
        props = self.proposer.propose(
            self._prompt, self._task, state, self._history, k=1, greedy=True
        )
        if not props:
            return Decision(FoldAction.make(Op.STOP), {"candidates": [], "fallback": "stop"})
        p = props[0]
        return Decision(p.action, {"candidates": [{"action": p.action.to_text(), "logp": p.logp}]})

    def _scores(
        self, state: FoldState, cands: list, results: list | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per candidate: J, U_goal, the constraint ‖ĉ‖∞ and whether the exact rollout
        predicts a failure."""
        c, task = self.config, self._task
        assert task is not None
        lp = np.array([p.logp / max(1, p.n_slots) for p in cands])
        failed = np.zeros(len(cands), dtype=bool)
        exact = None
        if results is not None:
            exact = np.array(
                [
                    goal_distance(r.next_state.alpha, task.target_alpha, task.creases)
                    for r in results
                ]
            )
        if not c.use_wm:
            assert exact is not None
            return lp - c.lambda_goal * exact - self._stop_cost(cands, exact), exact, failed, failed
        pred = self.world_model.predict(task, state, [p.action for p in cands])
        if c.goal == "wm_head":
            u = np.asarray(pred.goal, dtype=float)
        elif c.goal == "level0" and exact is not None:
            u = exact
        else:
            u = _predicted_distance(task, pred.next_alpha)
        if c.horizon > 1 and results is not None:
            if c.rollout == "level0":  # exact trajectories: their best distance, or a failure
                ahead = [
                    self._rollout_level0(p.action, r, float(d))
                    for p, r, d in zip(cands, results, exact, strict=True)
                ]
                failed = np.array([f for _, f in ahead], dtype=bool)
                u = np.where(failed, 1.0, [d for d, _ in ahead])
            else:  # a predicted step can only lower the one-step distance
                u = np.minimum(u, self._rollout_wm(cands, results))
        cmax = np.zeros(len(cands))
        if pred.violation.size:
            cmax = pred.violation.max(axis=1) * (1.0 - np.asarray(pred.valid, dtype=float))
        j = lp - c.lambda_goal * u + c.lambda_cst * np.log(c.epsilon + 1.0 - cmax)
        j = j - self._stop_cost(cands, u)
        self._last_violation = pred.violation
        return j, u, cmax, failed

    def _stop_cost(self, cands: list, u: np.ndarray) -> np.ndarray:
        """λ_stop · U_goal for ``stop`` candidates (their distance is final), 0 for others."""
        is_stop = np.array([p.action.op is Op.STOP for p in cands], dtype=float)
        return self.config.lambda_stop * is_stop * u

    def _rollout_wm(self, cands: list, results: list) -> np.ndarray:
        """Per candidate, the best predicted goal distance one imagined step further: from
        its exact next state (Level-0's) the proposer proposes ``k_rollout`` actions
        (greedy) and the world model predicts where each leads."""
        c, task = self.config, self._task
        best = np.full(len(results), np.inf)
        for i, (cand, r) in enumerate(zip(cands, results, strict=True)):
            props = self.proposer.propose(
                self._prompt,
                task,
                r.next_state,
                [*self._history, cand.action],
                k=c.k_rollout,
                greedy=True,
            )
            if props:
                pred = self.world_model.predict(task, r.next_state, [p.action for p in props])
                best[i] = float(_predicted_distance(task, pred.next_alpha).min())
        return best

    def _rollout_level0(self, action: FoldAction, result: Any, d: float) -> tuple[float, bool]:
        """The exact trajectory after ``action`` (whose next state is at goal distance
        ``d``): up to ``horizon - 1`` more steps, each the most likely of the proposer's
        greedy ``k_rollout`` that Level-0 accepts. Returns the best goal distance on the
        way and whether it ends in a predicted failure (a ``stop`` or a dead end short of
        the target)."""
        c, task = self.config, self._task
        assert task is not None
        state, history = result.next_state, [*self._history, action]
        if action.op is Op.STOP:
            return d, d > 0
        best = d
        for _ in range(c.horizon - 1):
            if best == 0:
                break
            step = None
            for p in self._greedy(state, history):
                if p.action.op is Op.STOP:  # the proposer would stop here, short of the target
                    return best, True
                r = self._step(state, p.action)
                if r.valid:
                    step = (p.action, r.next_state)
                    break
            if step is None:  # no valid proposal: a dead end short of the target
                return best, True
            history.append(step[0])
            state = step[1]
            best = min(best, goal_distance(state.alpha, task.target_alpha, task.creases))
        return best, False

    def _plan(self, state: FoldState) -> Decision:
        c, task = self.config, self._task
        assert task is not None
        banned_edges: set[int] = set()
        banned: set[FoldAction] = set()
        trace: dict[str, Any] = {"attempts": []}
        best: tuple[float, Any] | None = None
        for attempt in range(c.max_resample + 1):
            cands = self._propose(state, banned_edges=banned_edges, banned=banned, attempt=attempt)
            rejected = []
            results = None
            if c.use_level0:
                kept, results = [], []
                for p in cands:
                    r = self._step(state, p.action)
                    reason = None if r.valid else r.reason.value
                    if (
                        reason is None
                        and c.avoid_cycles
                        and p.action.op is not Op.STOP
                        and _state_id(r.next_state) in self._visited
                    ):
                        reason = "revisits_state"
                    if reason is None:
                        kept.append(p)
                        results.append(r)
                    else:
                        rejected.append({"action": p.action.to_text(), "reason": reason})
                        banned.add(p.action)
                cands = kept
            row: dict[str, Any] = {"rejected": rejected, "candidates": []}
            trace["attempts"].append(row)
            if not cands:
                broken = [x["action"] for x in rejected if x["reason"] != "revisits_state"]
                if c.use_wm and broken:
                    self._ban_violations(
                        state, [FoldAction.from_text(x) for x in broken], banned_edges
                    )
                row["banned_edges"] = sorted(banned_edges)
                continue
            j, u, cmax, failed = self._scores(state, cands, results)
            for p, jj, uu, cc, ff in zip(cands, j, u, cmax, failed, strict=True):
                row["candidates"].append(
                    {
                        "action": p.action.to_text(),
                        "logp": round(float(p.logp), 4),
                        "n_slots": p.n_slots,
                        "goal": round(float(uu), 4),
                        "max_violation": round(float(cc), 4),
                        "score": round(float(jj), 4),
                        **({"predicted_failure": True} if ff else {}),
                    }
                )
            # the best candidate: one that is not a predicted failure first, then by J
            k = max(range(len(cands)), key=lambda i: (not failed[i], j[i]))
            key = (not bool(failed[k]), float(j[k]))
            if best is None or key > best[0]:
                best = (key, cands[k].action)
            if j[k] >= c.tau and not failed[k]:
                break
            banned.update(p.action for p in cands)  # the next round draws new actions
            if c.use_wm:  # constrain the next round's seed edges too
                self._ban_from(self._last_violation, banned_edges)
            row["banned_edges"] = sorted(banned_edges)
        if best is None:
            trace["fallback"] = "stop"
            return Decision(FoldAction.make(Op.STOP), trace)
        trace["chosen"] = best[1].to_text()
        trace["score"] = round(best[0][1], 4)
        if not best[0][0]:
            trace["predicted_failure"] = True
        return Decision(best[1], trace)

    def _ban_from(self, violation: np.ndarray, banned_edges: set[int]) -> None:
        if self.config.top_m == 0 or violation.size == 0:
            return
        worst = violation.max(axis=0)
        for e in np.argsort(-worst, kind="stable")[: self.config.top_m]:
            banned_edges.add(int(e))

    def _ban_violations(
        self, state: FoldState, actions: list[FoldAction], banned: set[int]
    ) -> None:
        pred = self.world_model.predict(self._task, state, actions)
        self._ban_from(pred.violation, banned)


def make_planner(
    mode: str = "full",
    *,
    config: MPCConfig | None = None,
    overrides: Any = (),
    proposer: Any = None,
    world_model: Any = None,
    device: str = "cpu",
) -> Learn2FoldMPC:
    """The planner in one of :data:`MODES` on the shipped checkpoints (or the given parts),
    with ``configs/mpc.yaml``'s constants (or ``config``) and ``overrides`` (``key=value``
    strings or a mapping, applied to the YAML's)."""
    from dataclasses import replace

    from learnkit.config import load_config

    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; expected one of {MODES}")
    base = config or load_config(
        MPCConfig, DEFAULT_CONFIG if DEFAULT_CONFIG.exists() else None, overrides
    )
    cfg = replace(base, use_level0=mode == "full", use_wm=mode != "lm")
    if proposer is None:
        from .proposer import load_default as load_proposer

        proposer = load_proposer(device=device)
    if world_model is None and cfg.use_wm:
        from world_model import load_default as load_wm

        world_model = load_wm(device=device)
    return Learn2FoldMPC(proposer, world_model, cfg, name=mode)


def config_summary(config: MPCConfig) -> dict[str, Any]:
    """The constants as a plain dict (for logs and the results page)."""
    return {
        k: (v if not isinstance(v, float) or math.isfinite(v) else str(v))
        for k, v in asdict(config).items()
    }
