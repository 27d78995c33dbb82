"""`OrigamiEnv`: the ``Origami-v0`` / ``OrigamiGraph-v0`` Gymnasium environment."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from ...cp.pattern import CreasePattern
from ...sim.actions import OPS, ActionParseError, FoldAction, Op
from ...sim.level0 import Level0Sim, StepResult
from ...sim.reasons import Attribution, Reason
from ...sim.state import FoldState
from .generator import TaskGenerator
from .masks import CandidateMasker, MaskComputer, action_table, factorize
from .observation import ObservationBuilder
from .reward import RewardConfig, goal_distance, step_reward
from .specs import SpaceSpec, caps_for
from .types import EnvTask

__all__ = ["DEFAULT_HORIZON", "EnvSnapshot", "OrigamiEnv"]

#: The step limit the registered ids use (TimeLimit), and the default t/T normalizer.
DEFAULT_HORIZON = 32
#: Caps of the provisional spec the task selection is resolved with.
_UNCAPPED = 1 << 30


@dataclass(frozen=True)
class EnvSnapshot:
    """What :meth:`OrigamiEnv.get_state` returns and :meth:`OrigamiEnv.set_state` takes."""

    task_id: str
    state: FoldState
    elapsed: int


class OrigamiEnv(gym.Env):
    """Fold a crease pattern into its target, one structured token action at a time.

    ## Description

    An episode folds one crease pattern G* (an OrigamiCode benchmark instance, or your own
    CP file) from the unfolded sheet towards a target folded state with the exact Level-0
    simulator (``fold_env.sim.Level0Sim``). Every action names an op and, for folds, a seed
    crease of G*; the simulator checks that the result is physically realizable (rigid
    closure, local flat-foldability, a consistent layer order) and answers a stable reason
    code with attribution.

    ## Action space

    ``MultiDiscrete([n_ops, e_max, 2, 2, n_angles])`` = ``[op, edge, side, scope, angle]``
    (``fold_env.sim.actions``): op index into ``ops`` (default all 14: valley, mountain,
    inside_reverse, outside_reverse, squash, petal, rabbit_ear, sink, collapse, precrease,
    unfold, turn_over, rotate, stop); the seed edge's index in G*; side left/right of the
    directed seed edge; scope all/flap; angle bin 22.5·(k+1)° (rotate: 45·(k+1)°). Slots an
    op does not use are ignored. ``stop`` is always valid. Also: ``env.step_json(...)``
    (``{"op": "valley", "edge": 17, "side": "left", "scope": "all", "angle": 180}``) and
    the ``JointDiscreteActions`` / ``JsonActions`` wrappers.

    ## Observation space

    ``Origami-v0`` (``obs_mode="dict"``), a flat ``Dict`` padded to the caps:

    =============  ============================  =============================================
    key            space                         content
    =============  ============================  =============================================
    node_feats     Box(n_max, 5) float32         paper x, y; folded x, y (view); outline flag
    edge_feats     Box(e_max, 17 [+1]) float32   α/180, ρ, z one-hot, z₀ one-hot, length,
                                                 paper direction, folded direction [, α*/180]
    edge_index     Box(e_max, 2) int64           the edge's two vertices (0 on padding)
    node_mask      MultiBinary(n_max)            1 on real vertices
    edge_mask      MultiBinary(e_max)            1 on real edges
    global         Box(6) float32                cos ψ, sin ψ, turned over, t/T, V/n_max, E/e_max
    goal_tokens    Box(3) int64                  category, tier, setting (1-based; 0 = none)
    action_mask    MultiBinary(sum(nvec))        the factorized mask (= ``action_masks()``;
                                                 cheap superset by default, ``mask_mode``)
    =============  ============================  =============================================

    ``OrigamiGraph-v0`` (``obs_mode="graph"``): ``{"graph": GraphInstance(nodes, edges,
    edge_links), "global", "goal_tokens", "action_mask"}`` with unpadded node and edge
    features (same columns). ``goal_conditioned=True`` adds α*/180 as the last edge column.

    ## Rewards

    ``progress · (d(s) − d(s'))`` with the goal distance d = fraction of creases whose fold
    angle differs from the target's; ``+ success`` at ``stop`` when d = 0; ``− invalid`` for
    an invalid action (a no-op); ``− step_cost`` per step (``reward=RewardConfig(...)``,
    defaults 1, 1, 0.05, 0). See ``fold_env.envs.origami.reward``.

    ## Starting state

    The unfolded sheet of an instance drawn from the selection with the env's seeded RNG
    (``reset(options={"instance": id})`` picks one).

    ## Episode end

    ``terminated`` at ``stop`` (success or not); ``truncated`` by ``TimeLimit`` after
    ``max_episode_steps`` (registered: 32). Invalid actions never end an episode.

    ## Info

    ``reason``, ``valid``, ``attribution`` (vertices, edges, faces, message),
    ``affected_mask`` (bool per padded edge: the creases whose state changed),
    ``goal_distance``, ``success`` / ``is_success``, ``instance``, ``action`` (JSON text),
    ``action_mask`` (int8 copy of the factorized mask).

    ## Arguments

    ``task`` (an instance id, a category or a tier), ``category``, ``tier``, ``split``
    (train/val/test_iid/test_ood; default train), ``instance``; or ``cp`` (a CP file or
    ``CreasePattern``) with ``target`` (FOLD file, ``FoldState``, assignments, angles, or
    None: the CP's own labels); ``obs_mode`` ("dict"/"graph"); ``goal_conditioned``;
    ``n_max``/``e_max`` caps (left out: sized from the tasks the env can draw, at least
    128/256, so every benchmark task fits; ``CapExceededError`` naming the smallest value
    that fits when a CP exceeds caps given by hand; pass them to give several envs one
    observation space); ``ops`` (the op
    vocabulary, must include stop); ``horizon`` (the t/T normalizer; default 32, the
    registered step limit: pass it too when you change ``max_episode_steps``); ``reward``; ``mask_in_obs``;
    ``mask_mode`` ("cheap", default: the factorized mask from exact necessary conditions, a
    superset of the valid actions; "exact": the projection of the exact joint mask, seconds
    per new state with all ops; see ``docs/design/env-spaces.md``); ``render_mode``
    ("rgb_array", "ansi"); ``verify`` (the simulator's layer checks; keep True).

    ## Version history

    * v0: first release (Level-0 flat ops: valley, mountain, precrease, unfold,
      inside/outside reverse, the compound ops collapse, squash, petal, rabbit_ear and sink
      with scope ``all`` (scope ``flap`` answers ``unsupported``), turn_over, rotate, stop;
      partial angles 22.5 … 157.5° for valley, mountain (3-D states) and precrease, the
      other ops answer ``unsupported`` at a partial angle).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 4}

    def __init__(
        self,
        task: str | None = None,
        *,
        category: str | None = None,
        tier: str | None = None,
        split: str | None = None,
        instance: str | None = None,
        cp: str | os.PathLike[str] | CreasePattern | None = None,
        target: Any = None,
        obs_mode: str = "dict",
        goal_conditioned: bool = False,
        n_max: int | None = None,
        e_max: int | None = None,
        ops: tuple[str | Op, ...] | None = None,
        horizon: int | None = None,
        reward: RewardConfig | dict[str, float] | None = None,
        mask_in_obs: bool = True,
        mask_mode: str = "cheap",
        render_mode: str | None = None,
        verify: bool = True,
    ) -> None:
        if obs_mode not in ("dict", "graph"):
            raise ValueError(f"obs_mode must be 'dict' or 'graph', got {obs_mode!r}")
        if mask_mode not in ("cheap", "exact"):
            raise ValueError(f"mask_mode must be 'cheap' or 'exact', got {mask_mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        op_tuple = OPS if ops is None else tuple(Op(o) for o in ops)
        # The tasks first (without caps), then caps that fit them unless given.
        generator = TaskGenerator(
            SpaceSpec(n_max=_UNCAPPED, e_max=_UNCAPPED, ops=op_tuple),
            task=task,
            category=category,
            tier=tier,
            split=split,
            instance=instance,
            cp=cp,
            target=target,
        )
        auto_n, auto_e = caps_for(generator.size_needed())
        self.space_spec = SpaceSpec(
            n_max=auto_n if n_max is None else n_max,
            e_max=auto_e if e_max is None else e_max,
            ops=op_tuple,
            goal_conditioned=goal_conditioned,
        )
        generator.spec = self.space_spec
        if generator.user_task is not None:
            c = generator.user_task.cp
            self.space_spec.check_fits(
                c.n_vertices, c.n_edges, generator.user_task.id, fits=(c.n_vertices, c.n_edges)
            )
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self.mask_in_obs = mask_in_obs
        self.mask_mode = mask_mode
        self._horizon = horizon
        if isinstance(reward, dict):
            reward = RewardConfig(**reward)
        self.reward_config = reward or RewardConfig()
        self._sim = Level0Sim(verify=verify)
        self.generator = generator
        self.masker = MaskComputer(self.space_spec, self._sim)
        self.candidates = CandidateMasker(self.space_spec, self._sim)
        self._build_obs = ObservationBuilder(self.space_spec, obs_mode)
        # Simulator answers for the current state object (see probe): a deterministic
        # function memoized, so a rejection sampler's accepted probe is not stepped twice.
        self._probed_for: FoldState | None = None
        self._probed: dict[FoldAction, StepResult] = {}
        self.action_space = self.space_spec.action_space()
        self.observation_space = (
            self.space_spec.padded_space() if obs_mode == "dict" else self.space_spec.graph_space()
        )
        self._task: EnvTask | None = None
        self._state: FoldState | None = None
        self._elapsed = 0
        self._distance = 1.0
        self._last: dict[str, Any] = {}
        self._closed = False

    # ------------------------------------------------------------------ properties
    @property
    def sim(self) -> Level0Sim:
        """The (stateless) simulator the env steps with: ``sim.step(cp, state, action)``."""
        return self._sim

    @property
    def task(self) -> EnvTask:
        self._need_reset()
        assert self._task is not None
        return self._task

    @property
    def state(self) -> FoldState:
        self._need_reset()
        assert self._state is not None
        return self._state

    @property
    def horizon(self) -> int:
        """T of the ``t / T`` feature: ``horizon=`` or :data:`DEFAULT_HORIZON`.

        The env cannot see the ``TimeLimit`` that ``gym.make(..., max_episode_steps=N)``
        puts around it, so pass ``horizon=N`` as well when you change the limit.
        """
        return self._horizon if self._horizon is not None else DEFAULT_HORIZON

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        self._task = self.generator.pick(self.np_random, options.get("instance"))
        self._state = self._task.start
        self._elapsed = 0
        self._distance = self._goal_distance(self._state)
        self._last = {"action": None, "reason": "reset"}
        return self._observe(None, None)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        task, state = self.task, self.state
        act, err = self._decode(action)
        if act is None:
            res = self._sim.reject(state, Reason.BAD_TOKEN, Attribution(message=err))
        else:
            res = self._sim_step(task.cp, state, act)
        return self._advance(act, res)

    def step_json(self, action: str | dict[str, Any]) -> tuple[Any, float, bool, bool, dict]:
        """Step with the JSON form of an action (a JSON string or a dict); never raises."""
        task, state = self.task, self.state
        try:
            if isinstance(action, str):
                act = FoldAction.from_json(action, n_edges=task.cp.n_edges)
            else:
                act = FoldAction.from_dict(action, n_edges=task.cp.n_edges)
            if act.op not in self.space_spec.ops:
                raise ActionParseError(f"{act.op} is not in this env's ops", slot="op")
        except ActionParseError as exc:
            res = self._sim.reject(state, Reason.BAD_TOKEN, Attribution(message=str(exc)))
            return self._advance(None, res)
        return self._advance(act, self._sim_step(task.cp, state, act))

    def action_masks(self) -> np.ndarray:
        """The factorized mask for MaskablePPO: per-dimension masks concatenated (bool).

        ``mask_mode="cheap"`` (default): the projection of the candidate set
        (:class:`~fold_env.envs.origami.masks.CandidateMasker`: a superset of the valid
        actions from exact necessary conditions, a few array operations per state; never
        masks out a valid action). ``"exact"``: the projection of :meth:`joint_action_mask`
        (runs the simulator, compound completions included, on every candidate of every
        new state: seconds per state with all ops). A factorized mask cannot be exact
        anyway: a vector drawn from it may still be jointly invalid (a penalized no-op).
        """
        if self.mask_mode == "exact":
            return factorize(self.joint_action_mask(), self.space_spec.ops)
        return self.candidates.factorized(self.task.cp, self.state)

    def candidate_rows(self) -> np.ndarray:
        """Indices into ``action_table(ops, cp.n_edges)`` of the cheap candidate actions
        (a superset of the valid ones; see :meth:`action_masks`)."""
        return self.candidates.rows(self.task.cp, self.state)

    def probe(self, action: FoldAction | Any) -> StepResult:
        """What the simulator answers to ``action`` in the current state, without stepping
        the env (memoized for the current state: a following :meth:`step` with the same
        action reuses it)."""
        if not isinstance(action, FoldAction):
            act, err = self._decode(action)
            if act is None:
                return self._sim.reject(self.state, Reason.BAD_TOKEN, Attribution(message=err))
            action = act
        return self._sim_step(self.task.cp, self.state, action)

    def sample_valid_action(self, rng: np.random.Generator) -> np.ndarray:
        """A uniformly random valid action of the current state (its MultiDiscrete vector).

        Rejection sampling: a candidate (:meth:`candidate_rows`) drawn uniformly, kept if
        the simulator accepts it (:meth:`probe`), else drawn again. The candidates contain
        every valid action once (canonical vectors), so the result is uniform over the
        exact valid set; ``stop`` is always valid, so it ends. The cost is the probes:
        about (#candidates / #valid) simulator calls per draw, each memoized.
        """
        rows = self.candidate_rows()
        table = action_table(self.space_spec.ops, self.task.cp.n_edges, self.space_spec.n_angles)
        while True:
            k = int(rows[int(rng.integers(len(rows)))])
            o, e, si, sc, an = (int(x) for x in table.vectors[k])
            act = FoldAction.from_vector([OPS.index(self.space_spec.ops[o]), e, si, sc, an])
            if self.probe(act).valid:
                return table.vectors[k].copy()

    def joint_action_mask(self) -> np.ndarray:
        """The exact mask over ``(op, edge, side, scope, angle)`` (bool; canonical vectors
        only, see :mod:`fold_env.envs.origami.masks`)."""
        return self.masker.joint(self.task.cp, self.state)

    def valid_actions(self) -> list[FoldAction]:
        """Every distinct valid action in the current state."""
        from .masks import action_table

        table = action_table(self.space_spec.ops, self.task.cp.n_edges, self.space_spec.n_angles)
        return [table.action(int(k)) for k in self.masker.valid_rows(self.task.cp, self.state)]

    def encode_action(self, action: FoldAction | dict[str, Any] | str) -> np.ndarray:
        """The MultiDiscrete vector of a token action (``ValueError`` if not in ``ops``)."""
        if not isinstance(action, FoldAction):
            action = (
                FoldAction.from_json(action)
                if isinstance(action, str)
                else FoldAction.from_dict(action)
            )
        if action.op not in self.space_spec.ops:
            raise ValueError(f"{action.op} is not in this env's ops {self.space_spec.ops}")
        vec = action.to_vector()
        vec[0] = self.space_spec.ops.index(action.op)
        return np.array(vec, dtype=np.int64)

    # ------------------------------------------------------------------ planning hooks
    def get_state(self) -> EnvSnapshot:
        """A snapshot to return to with :meth:`set_state` (immutable; cheap)."""
        return EnvSnapshot(self.task.id, self.state, self._elapsed)

    def set_state(self, snapshot: EnvSnapshot | FoldState) -> Any:
        """Restore a snapshot (or a bare state of the current task); returns the observation."""
        if isinstance(snapshot, FoldState):
            snapshot = EnvSnapshot(self.task.id, snapshot, self._elapsed)
        if not isinstance(snapshot, EnvSnapshot):
            raise TypeError("set_state takes an EnvSnapshot (from get_state) or a FoldState")
        task = (
            self.generator.get(snapshot.task_id)
            if (self._task is None or snapshot.task_id != self._task.id)
            else self._task
        )
        if snapshot.state.cp.n_edges != task.cp.n_edges:
            raise ValueError("the state belongs to another crease pattern")
        self._task, self._state, self._elapsed = task, snapshot.state, snapshot.elapsed
        self._distance = self._goal_distance(self._state)
        return self._observe(None, None)[0]

    def observe(self) -> tuple[Any, dict[str, Any]]:
        """The observation and info of the current state (as after a reset to it)."""
        return self._observe(None, None)

    # ------------------------------------------------------------------ rendering
    def render(self) -> Any:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make")
            return None
        if self.render_mode == "ansi":
            return self._ansi()
        try:
            from ...render.view3d import render_state
        except ImportError:
            return _matplotlib_rgb(self.state)
        return render_state(self.state)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            from ...render.view3d import release_renderer
        except ImportError:
            return
        release_renderer()

    # ------------------------------------------------------------------ internals
    def _need_reset(self) -> None:
        if self._task is None or self._state is None:
            raise gym.error.ResetNeeded("call reset() before using the environment")

    def _goal_distance(self, state: FoldState) -> float:
        task = self.task
        return goal_distance(state.alpha, task.target_alpha, task.creases)

    def _sim_step(self, cp: CreasePattern, state: FoldState, act: FoldAction) -> StepResult:
        if self._probed_for is not state:
            self._probed_for, self._probed = state, {}
        res = self._probed.get(act)
        if res is None:
            res = self._probed[act] = self._sim.step(cp, state, act)
        return res

    def _decode(self, action: Any) -> tuple[FoldAction | None, str]:
        if isinstance(action, np.ndarray) and action.dtype.kind in "iu" and action.size == 5:
            # the common case (a sampled MultiDiscrete vector): integers already, so only
            # the ranges need checking (FoldAction.from_vector checks the slots)
            o, *rest = action.reshape(-1).tolist()
            if not 0 <= o < self.space_spec.n_ops:
                return None, f"op index {o} is out of range"
            try:
                full = [OPS.index(self.space_spec.ops[o]), *rest]
                return FoldAction.from_vector(full, n_edges=self.task.cp.n_edges), ""
            except ActionParseError as exc:
                return None, str(exc)
        return self._decode_slow(action)

    def _decode_slow(self, action: Any) -> tuple[FoldAction | None, str]:
        try:
            vec = np.asarray(action).reshape(-1)
            if vec.shape != (5,) or not np.issubdtype(vec.dtype, np.number):
                raise ActionParseError(f"an action is 5 integers, got {np.asarray(action)!r}")
            if not np.all(np.isfinite(vec)) or not np.all(vec == np.round(vec)):
                raise ActionParseError("an action vector must hold integers")
            o = int(vec[0])
            if not 0 <= o < self.space_spec.n_ops:
                raise ActionParseError(f"op index {o} is out of range", slot="op")
            op = self.space_spec.ops[o]
            full = [OPS.index(op), *(int(x) for x in vec[1:])]
            return FoldAction.from_vector(full, n_edges=self.task.cp.n_edges), ""
        except (ActionParseError, ValueError, TypeError) as exc:
            return None, str(exc)

    def _advance(
        self, act: FoldAction | None, res: StepResult
    ) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        d_before = self._distance
        if res.valid:
            self._state = res.next_state
            self._distance = self._goal_distance(self._state)
        self._elapsed += 1
        stop = bool(res.valid and act is not None and act.op is Op.STOP)
        reward = step_reward(
            self.reward_config,
            valid=res.valid,
            d_before=d_before,
            d_after=self._distance,
            stop=stop,
        )
        self._last = {"action": act, "reason": res.reason.value}
        obs, info = self._observe(act, res)
        info["success"] = info["is_success"] = bool(stop and self._distance == 0.0)
        return obs, reward, stop, False, info

    def _observe(
        self, act: FoldAction | None, res: StepResult | None
    ) -> tuple[Any, dict[str, Any]]:
        """The observation and info of the current state (fresh arrays, one mask)."""
        task, state = self.task, self.state
        n_mask = int(self.space_spec.nvec.sum())
        mask = self.action_masks() if self.mask_in_obs else np.zeros(n_mask, dtype=bool)
        obs = self._build_obs(task, state, mask, self._elapsed, self.horizon)
        affected = np.zeros(self.space_spec.e_max, dtype=bool)
        if res is not None:
            affected[: len(res.mask)] = res.mask
        info: dict[str, Any] = {
            "reason": "reset" if res is None else res.reason.value,
            "valid": True if res is None else bool(res.valid),
            # a copy: a memoized answer (probe) would otherwise share it between steps
            "attribution": Attribution().to_dict()
            if res is None
            else {
                k: list(v) if isinstance(v, list) else v for k, v in res.info["attribution"].items()
            },
            "affected_mask": affected,
            "goal_distance": float(self._distance),
            "success": False,
            "is_success": False,
            "instance": task.id,
            # a JSON string, not a dict: vector envs batch info dicts key by key, and the
            # slots' None / int values would not batch
            "action": "" if act is None else act.to_json(),
        }
        if self.mask_in_obs:
            info["action_mask"] = mask.astype(np.int8)
        return obs, info

    def _ansi(self) -> str:
        task, state = self.task, self.state
        z = state.z
        creases = task.creases
        folded = int(np.count_nonzero(creases & (np.abs(state.alpha) > 0)))
        counts = {c: int(np.count_nonzero(z[creases] == c)) for c in ("V", "M", "F", "U")}
        act = self._last.get("action")
        act = act.to_dict() if isinstance(act, FoldAction) else act
        lines = [
            f"Origami-v0  {task.id}",
            f"step {self._elapsed}  (valid steps t={state.t})  psi={state.psi * 45}°"
            f"  {'turned over' if state.flipped else 'front up'}",
            f"last action: {'-' if act is None else json.dumps(act)}  reason: {self._last.get('reason')}",
            f"goal distance: {self._distance:.3f}  "
            f"({round(self._distance * int(creases.sum()))} of {int(creases.sum())} creases wrong)",
            f"creases: {folded} folded  " + " ".join(f"{k}={v}" for k, v in counts.items()),
            "alpha: " + "".join({"V": "v", "M": "m", "F": "-", "U": ".", "B": ""}[c] for c in z),
        ]
        return "\n".join(lines) + "\n"


def _matplotlib_rgb(state: FoldState, width: int = 320, height: int = 240) -> np.ndarray:
    """A 2-D picture of the folded state (used when the 3-D renderer is not installed)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ...render.folded2d import plot_folded

    fig, ax = plt.subplots(figsize=(width / 100, height / 100), dpi=100)
    try:
        plot_folded(state, ax)
        fig.canvas.draw()
        img = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()
    finally:
        plt.close(fig)
    return img
