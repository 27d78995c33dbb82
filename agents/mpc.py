"""The Learn2Fold planner (paper §3.4): propose, filter with Level-0, score with the world
model, re-sample under negative constraints.

For a state s_t with context C_t (prompt, G*, s_t, the actions so far):

1. **Propose** K actions by nucleus sampling from the LM proposer π_θ (one batched call),
   duplicates merged.
2. **Filter** (``use_level0``): each candidate is stepped by Level-0; rejected ones are
   dropped (and remembered for this state: never proposed again) with their reasons.
3. **Score** every remaining candidate with the world model M_φ (one forward pass):

       J = (1/|a|) log π_θ(a | C_t) − λ_goal U_goal(ŝ_{t+1}) + λ_cst log(ε + 1 − ‖ĉ_{t+1}‖∞)

   where ŝ_{t+1} is the world model's residual next state and ĉ_{t+1} its per-edge
   violation likelihood. U_goal is the goal distance after the step, from the source
   ``goal`` names: ``"wm_state"`` — the fraction of creases whose predicted angle misses
   the target's (ŝ against α*); ``"wm_head"`` — the world model's goal-progress head;
   ``"level0"`` — the exact next state's distance, where Level-0 ran (free: the filter
   computed that state). ``horizon = 2`` extends each candidate's imagined trajectory:
   from its next state the proposer proposes again (greedy, ``k_rollout`` actions), the
   world model predicts where those lead, and U_goal becomes the best distance reached
   (one step further is not possible: a world-model step predicts angles, not a
   :class:`FoldState` the proposer could read).
4. **Re-sample** when no candidate is left or the best J is under τ: the M edges the world
   model finds most likely to be violated (ĉ, the maximum over this round's candidates)
   are banned as seed edges, and the proposer samples again under the bans, at most
   ``max_resample`` times. If every round fails, the best candidate seen is taken; with
   none valid (Level-0 mode), ``stop`` (always valid).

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
    epsilon: float = 0.05
    tau: float = -8.0
    top_m: int = 3
    max_resample: int = 3
    horizon: int = 1
    k_rollout: int = 4
    goal: str = "level0"
    use_level0: bool = True
    use_wm: bool = True

    def __post_init__(self) -> None:
        if self.k < 1 or self.max_resample < 0 or self.top_m < 0:
            raise ValueError("k must be ≥ 1, max_resample and top_m ≥ 0")
        if self.horizon not in (1, 2):
            # A world-model step predicts angles, not a FoldState with faces and layers,
            # so an imagined trajectory can extend one step past an exact state, no more.
            raise ValueError("horizon must be 1 or 2")
        if self.goal not in ("wm_state", "wm_head", "level0"):
            raise ValueError("goal must be 'wm_state', 'wm_head' or 'level0'")
        if self.epsilon <= 0:
            raise ValueError("epsilon must be > 0")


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
        self._history: list[FoldAction] = []
        self._seed = 0

    # ------------------------------------------------------------------ Agent
    def reset(self, task: EnvTask, prompt: str, seed: int) -> None:
        self._task, self._prompt, self._seed = task, prompt, int(seed)
        self._history = []

    def act(self, state: FoldState) -> Decision:
        if self._task is None:
            raise RuntimeError("Learn2FoldMPC.act before reset")
        t0 = time.perf_counter()
        if not self.config.use_wm and not self.config.use_level0:
            decision = self._lm_only(state)
        else:
            decision = self._plan(state)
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
            temperature=c.temperature,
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
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J, U_goal, ‖ĉ‖∞) per candidate, and the per-edge violation maxima."""
        c, task = self.config, self._task
        assert task is not None
        lp = np.array([p.logp / max(1, p.n_slots) for p in cands])
        if not c.use_wm:
            u = np.array(
                [
                    goal_distance(r.next_state.alpha, task.target_alpha, task.creases)
                    for r in results
                ]
            )
            return lp - c.lambda_goal * u, u, np.zeros(len(cands))
        pred = self.world_model.predict(task, state, [p.action for p in cands])
        if c.goal == "wm_head":
            u = np.asarray(pred.goal, dtype=float)
        elif c.goal == "level0" and results is not None:
            u = np.array(
                [
                    goal_distance(r.next_state.alpha, task.target_alpha, task.creases)
                    for r in results
                ]
            )
        else:
            u = _predicted_distance(task, pred.next_alpha)
        if c.horizon == 2 and results is not None:
            u = np.minimum(u, self._rollout(cands, results))
        cmax = pred.violation.max(axis=1) if pred.violation.size else np.zeros(len(cands))
        j = lp - c.lambda_goal * u + c.lambda_cst * np.log(c.epsilon + 1.0 - cmax)
        self._last_violation = pred.violation
        return j, u, cmax

    def _rollout(self, cands: list, results: list) -> np.ndarray:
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
                    r = self.sim.step(task.cp, state, p.action)
                    if r.valid:
                        kept.append(p)
                        results.append(r)
                    else:
                        rejected.append({"action": p.action.to_text(), "reason": r.reason.value})
                        banned.add(p.action)
                cands = kept
            row: dict[str, Any] = {"rejected": rejected, "candidates": []}
            trace["attempts"].append(row)
            if not cands:
                if c.use_wm and rejected:
                    self._ban_violations(
                        state, [FoldAction.from_text(x["action"]) for x in rejected], banned_edges
                    )
                row["banned_edges"] = sorted(banned_edges)
                continue
            j, u, cmax = self._scores(state, cands, results)
            for p, jj, uu, cc in zip(cands, j, u, cmax, strict=True):
                row["candidates"].append(
                    {
                        "action": p.action.to_text(),
                        "logp": round(float(p.logp), 4),
                        "n_slots": p.n_slots,
                        "goal": round(float(uu), 4),
                        "max_violation": round(float(cc), 4),
                        "score": round(float(jj), 4),
                    }
                )
            k = int(np.argmax(j))
            if best is None or j[k] > best[0]:
                best = (float(j[k]), cands[k].action)
            if j[k] >= c.tau:
                break
            if c.use_wm:  # best score under τ: constrain the next round
                self._ban_from(self._last_violation, banned_edges)
            row["banned_edges"] = sorted(banned_edges)
        if best is None:
            trace["fallback"] = "stop"
            return Decision(FoldAction.make(Op.STOP), trace)
        trace["chosen"] = best[1].to_text()
        trace["score"] = round(best[0], 4)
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
    proposer: Any = None,
    world_model: Any = None,
    device: str = "cpu",
) -> Learn2FoldMPC:
    """The planner in one of :data:`MODES` on the shipped checkpoints (or the given parts),
    with ``configs/mpc.yaml``'s constants (or ``config``)."""
    from dataclasses import replace

    from learnkit.config import load_config

    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; expected one of {MODES}")
    base = config or load_config(MPCConfig, DEFAULT_CONFIG if DEFAULT_CONFIG.exists() else None)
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
