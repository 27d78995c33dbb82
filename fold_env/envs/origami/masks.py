"""Action masks: the exact joint mask, computed by the simulator, and its factorization.

**Canonical actions.** A token action has slots its op does not use (``stop`` has no edge,
``unfold`` no angle); :meth:`FoldAction.from_vector` ignores them, so many integer vectors
name the same action. The joint mask marks only the *canonical* vector of each distinct
action (unused slots = 0), so a policy sampling from the joint mask gives each distinct
action one index (otherwise ``stop`` would own ``e_max · 32`` indices). The env still
accepts the other vectors (they decode to the same action).

**Exact.** An entry is True iff :meth:`Level0Sim.step` accepts that action in that state;
the mask is computed by running the simulator, never by a separate rule. To make it
affordable:

* only the distinct canonical actions are evaluated (above);
* cheap rejections first, by the meaning of two reason codes: an outline edge is never a
  seed crease (``edge_not_crease``), and an (op, side, scope, angle) the simulator answers
  ``unsupported`` once ("not available in this simulator version": a compound op's
  ``flap`` scope, a partial angle on a CP with non-convex faces) is unavailable for every
  seed;
* actions that are *provably identical* are evaluated once (on flat states; a 3-D state
  runs the simulator for each action, most answer ``not_flat`` at once). A flat
  ``valley`` / ``mountain`` / ``precrease`` at an angle is
  :func:`~fold_env.sim.linefold.fold_along_line` of (fold line, swing direction, moving
  set, angle; a partial angle moves the 180° fold's faces), and its steps 1-3
  (:func:`~fold_env.sim.linefold.select_moving`, cheap) give the moving set: seeds on the
  same folded line whose moving sets agree (``all`` and ``flap`` often do) fold the same,
  and a precrease of a flat seed is valid iff the valley it mirrors (at the same angle)
  is; steps 1-3 that already refuse answer without the layer solver. Lines are compared
  after normalizing their sign, to 1e-11 of the CP's scale (far below the simulator's own
  1e-9 on-line tolerance); ``tests/envs/test_masks.py`` checks every mask against brute force;
* masks are cached per (state without its step counter, op vocabulary) in a process-wide
  LRU, as a short list of valid indices: episodes revisit states (every reset starts from
  the same unfolded sheet), and the step counter does not enter the simulator's decision.

**Factorized** (:func:`factorize`): MaskablePPO's ``MultiDiscrete`` masks are one mask per
dimension, concatenated. Dimension k's mask is the projection of the joint mask over the
ops that *use* slot k (``stop``'s placeholder 0 would otherwise unmask every edge); a
dimension no valid action uses gets index 0 (masks must never be all False). Any vector
drawn from the factorized mask may still be jointly invalid: the env answers it as an
invalid no-op with a penalty.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict
from functools import lru_cache
from typing import Any, ClassVar

import numpy as np

from ...cp.pattern import CreasePattern
from ...sim.actions import ANGLE_BINS, OPS, ROTATE_BINS, FoldAction, Op, Scope, Side, uses_slots
from ...sim.completion import PRECREASED_ONLY_OPS
from ...sim.kernels import kernel
from ...sim.level0 import Level0Sim, line_fold_towards
from ...sim.linefold import (
    LineFoldOutcome,
    line_through,
    lines_clearly_cut,
    select_moving,
    side_of_faces,
)
from ...sim.reasons import Reason
from ...sim.state import FoldState
from .specs import SpaceSpec

__all__ = [
    "ActionTable",
    "CandidateMasker",
    "MaskComputer",
    "action_table",
    "factorize",
    "factorize_rows",
]

#: Line ops whose flat result depends only on the fold line, the swing and the moving set.
_LINE_GROUP_OPS = (Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE)
#: Relative grid of the line keys used to group seeds on one folded line.
_LINE_KEY_RTOL = 1e-11


class ActionTable:
    """Every distinct canonical action of an op vocabulary on ``n_edges`` edge slots.

    ``vectors[k]`` is the k-th action's ``[op, edge, side, scope, angle]`` (op as an index
    into ``ops``); ``flat[k]`` its index in the joint mask of shape ``joint_shape``.
    """

    def __init__(self, ops: tuple[Op, ...], n_edges: int, n_angles: int) -> None:
        rows = []
        for o, op in enumerate(ops):
            ue, us, uc, ua = uses_slots(op)
            n_ang = (len(ROTATE_BINS) if op is Op.ROTATE else len(ANGLE_BINS)) if ua else 1
            for e in range(n_edges if ue else 1):
                for s in range(2 if us else 1):
                    for c in range(2 if uc else 1):
                        for a in range(n_ang):
                            rows.append((o, e, s, c, a))
        self.ops = ops
        self.n_edges = n_edges
        self.vectors = np.array(rows, dtype=np.int64).reshape(-1, 5)
        self.vectors.setflags(write=False)
        self.joint_shape = (len(ops), n_edges, 2, 2, n_angles)
        self.flat = np.ravel_multi_index(self.vectors.T, self.joint_shape)
        self.flat.setflags(write=False)
        self.uses_edge = np.array([uses_slots(ops[o])[0] for o in self.vectors[:, 0]])

    def __len__(self) -> int:
        return len(self.vectors)

    def action(self, k: int) -> FoldAction:
        """The k-th action as a :class:`FoldAction` (edge not checked against a CP)."""
        o, e, s, c, a = (int(x) for x in self.vectors[k])
        return FoldAction.from_vector([OPS.index(self.ops[o]), e, s, c, a])


@lru_cache(maxsize=64)
def action_table(ops: tuple[Op, ...], n_edges: int, n_angles: int = len(ANGLE_BINS)) -> ActionTable:
    """The (cached) :class:`ActionTable` of a vocabulary and edge count."""
    return ActionTable(ops, n_edges, n_angles)


#: Per CP: the FoldAction of every row of its action table (parsing costs more than a
#: cheap rejection, so it is done once per CP and vocabulary).
_ACTIONS: weakref.WeakKeyDictionary[CreasePattern, dict] = weakref.WeakKeyDictionary()


def _cp_actions(cp: CreasePattern, table: ActionTable) -> list[FoldAction]:
    per_cp = _ACTIONS.setdefault(cp, {})
    got = per_cp.get(table.ops)
    if got is None:
        got = per_cp[table.ops] = [table.action(k) for k in range(len(table))]
    return got


class MaskComputer:
    """Computes joint masks for one op vocabulary with one simulator (see module doc)."""

    #: Entries of the process-wide cache (each a small array of valid action indices).
    CACHE_SIZE = 50_000
    _cache: ClassVar[OrderedDict[tuple, np.ndarray]] = OrderedDict()

    def __init__(self, spec: SpaceSpec, sim: Level0Sim, *, dedupe: bool = True) -> None:
        self.spec = spec
        self.sim = sim
        self.dedupe = dedupe
        self.stats = {"sim_calls": 0, "deduped": 0, "cache_hits": 0, "computed": 0}

    # ------------------------------------------------------------------ public
    def valid_rows(self, cp: CreasePattern, state: FoldState) -> np.ndarray:
        """Indices into ``action_table(ops, cp.n_edges)`` of the valid actions."""
        key = (_state_key(state), self.spec.ops, self.dedupe, self.sim.verify)
        got = self._cache.get(key)
        if got is not None:
            self._cache.move_to_end(key)
            self.stats["cache_hits"] += 1
            return got
        got = self._compute(cp, state)
        got.setflags(write=False)
        self._cache[key] = got
        if len(self._cache) > self.CACHE_SIZE:
            self._cache.popitem(last=False)
        return got

    def joint(self, cp: CreasePattern, state: FoldState) -> np.ndarray:
        """The exact joint mask, shape ``spec.joint_shape`` (bool, a fresh array)."""
        table = action_table(self.spec.ops, cp.n_edges, self.spec.n_angles)
        out = np.zeros(self.spec.joint_shape, dtype=bool)
        v = table.vectors[self.valid_rows(cp, state)]
        out[v[:, 0], v[:, 1], v[:, 2], v[:, 3], v[:, 4]] = True
        return out

    # ------------------------------------------------------------------ work
    def _compute(self, cp: CreasePattern, state: FoldState) -> np.ndarray:
        self.stats["computed"] += 1
        table = action_table(self.spec.ops, cp.n_edges, self.spec.n_angles)
        actions = _cp_actions(cp, table)
        creases = ~(np.asarray(cp.edges_is_boundary) | (cp.edges_assignment == "B"))
        groups: dict[tuple, bool] = {}
        lines: dict[int, tuple] = {}
        sides: dict[tuple, Any] = {}  # per line: face sides; per selection: moving set
        unsupported: dict[tuple, bool] = {}
        valid = np.zeros(len(table), dtype=bool)
        for k, act in enumerate(actions):
            gkey = None
            if self.dedupe:
                uses_edge = act.edge is not None
                if uses_edge and not creases[act.edge]:
                    # The paper's outline is never a seed crease (edge_not_crease).
                    continue
                if unsupported.get((act.op, act.side, act.scope, act.angle)):
                    # The simulator does not offer this op (at this angle) at all.
                    continue
                if act.op in _LINE_GROUP_OPS and state.is_flat:
                    if act.op is Op.PRECREASE and state.alpha[act.edge] != 0.0:
                        gkey = None  # the simulator's own precondition answers (cheaply)
                    else:
                        gkey = self._group_key(cp, state, act, lines, sides)
                        if gkey[0] == "rejected":
                            self.stats["deduped"] += 1
                            continue
                        hit = groups.get(gkey)
                        if hit is not None:
                            valid[k] = hit
                            self.stats["deduped"] += 1
                            continue
            res = self.sim.step(cp, state, act)
            self.stats["sim_calls"] += 1
            valid[k] = res.valid
            if gkey is not None:
                groups[gkey] = res.valid
            if self.dedupe and res.reason is Reason.UNSUPPORTED:
                unsupported[(act.op, act.side, act.scope, act.angle)] = True
        return np.flatnonzero(valid).astype(np.int32)

    def _group_key(
        self,
        cp: CreasePattern,
        state: FoldState,
        act: FoldAction,
        lines: dict[int, tuple],
        sides: dict[tuple, Any],
    ) -> tuple:
        """The fold a flat-state valley / mountain / precrease performs: (towards, line,
        moving faces, angle), or ``("rejected",)`` when steps 1-3 already refuse it (a
        partial angle moves the 180° fold's faces and is valid only if it is)."""
        e = int(act.edge)  # type: ignore[arg-type]
        line = lines.get(e)
        if line is None:
            u, v = cp.edges_vertices[e]
            vf = state.vertices_folded
            n, d = line_through(vf[u], vf[v])
            if n[0] < -1e-12 or (abs(n[0]) <= 1e-12 and n[1] < 0):
                n, d = -n, -d
            q = _LINE_KEY_RTOL * cp.scale
            lkey = (round(n[0] / _LINE_KEY_RTOL), round(n[1] / _LINE_KEY_RTOL), round(d / q))
            line = lines[e] = (lkey, n, d)
        lkey, n, d = line
        side_now = sides.get(lkey)
        if side_now is None:
            side_now = sides[lkey] = side_of_faces(state, n, d)[0]
        seed = int(cp.edges_faces[e, 0 if act.side is Side.LEFT else 1])
        towards = line_fold_towards(state, act.op)
        scope = "flap" if act.scope is Scope.FLAP else "all"
        moving_side = int(side_now[seed])
        # scope=all takes every face on the moving side: no seed, no swing direction
        mkey = (lkey, moving_side, scope) + ((seed, towards) if scope == "flap" else ())
        selected = sides.get(mkey)
        if selected is None:
            selected = sides[mkey] = select_moving(
                state,
                n,
                d,
                moving_side=moving_side,
                scope=scope,
                seed_face=seed,
                towards=towards,
            )
        if isinstance(selected, LineFoldOutcome):
            return ("rejected",)
        moving, _hinges = selected
        return ("fold", towards, lkey, np.packbits(moving).tobytes(), act.angle)


def _state_key(state: FoldState) -> bytes:
    """The state's canonical key without its step counter (the simulator ignores t)."""
    return state.key if state.t == 0 else state.evolve(t=0).key


def factorize_rows(table: ActionTable, rows: np.ndarray, nvec: np.ndarray) -> np.ndarray:
    """:func:`factorize` of the joint mask whose True entries are ``table``'s ``rows``
    (the same result, without building the joint array): each row sets its op, and the
    values of the slots its op uses; a slot dimension no row uses gets index 0. One
    compiled pass over the rows (the candidate set of a crane-size CP has ~10^4)."""
    nvec = np.asarray(nvec, dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(nvec)])
    users = np.asarray(_slot_users(table), dtype=np.bool_)  # (4, ops)
    return _factorize_pass(
        table.vectors, np.ascontiguousarray(rows, dtype=np.int64), users, offsets
    )


@kernel
def _factorize_pass(
    vectors: np.ndarray, rows: np.ndarray, users: np.ndarray, offsets: np.ndarray
) -> np.ndarray:
    out = np.zeros(offsets[-1], dtype=np.bool_)
    for r in rows:
        o = vectors[r, 0]
        out[o] = True
        for dim in range(1, 5):
            if users[dim - 1, o]:
                out[offsets[dim] + vectors[r, dim]] = True
    for dim in range(1, 5):
        if not out[offsets[dim] : offsets[dim + 1]].any():
            out[offsets[dim]] = True
    return out


@lru_cache(maxsize=64)
def _slot_users_cached(ops: tuple[Op, ...]) -> tuple[np.ndarray, ...]:
    return tuple(np.array([uses_slots(op)[slot] for op in ops]) for slot in range(4))


def _slot_users(table: ActionTable) -> tuple[np.ndarray, ...]:
    """Per slot (edge, side, scope, angle): per op index, does the op use it."""
    return _slot_users_cached(table.ops)


#: The single-edge rules of :meth:`CandidateMasker.rows`, by row (``family``).
_UNFOLD_ROW, _PRECREASE_ROW, _PRECREASED_ONLY_ROW = 1, 2, 3


@kernel
def _candidate_pass(
    ok: np.ndarray,
    edge: np.ndarray,
    family: np.ndarray,
    open_ok: np.ndarray,
    vm_row: np.ndarray,
    line_rows: np.ndarray,
    line_inv: np.ndarray,
    cut: np.ndarray,
    not_folded: np.ndarray,
    alpha: np.ndarray,
    rho: np.ndarray,
    is_open: bool,
    hinge: np.ndarray,
    on_line: np.ndarray,
    open_vm: int,
) -> np.ndarray:
    """The candidate rows of one state (the rules of :meth:`CandidateMasker.rows`, which
    prepares the per-edge inputs) in one pass over the action table."""
    cand = ok.copy()
    for r in range(len(cand)):
        if not cand[r]:
            continue
        e = edge[r]
        f = family[r]
        if (
            (f == _UNFOLD_ROW and not_folded[e])
            or (f == _PRECREASE_ROW and alpha[e] != 0.0)
            or (f == _PRECREASED_ONLY_ROW and rho[e] <= 0)
            or (is_open and not open_ok[r])
            or (is_open and f == _UNFOLD_ROW and not hinge[e])
            or (is_open and vm_row[r] != 0 and (vm_row[r] != open_vm or not on_line[e]))
        ):
            cand[r] = False
    for k in range(len(line_rows)):
        if cut[line_inv[k]]:
            cand[line_rows[k]] = False
    return cand


def _on_open_line(cp: CreasePattern, state: FoldState) -> np.ndarray:
    """Per edge: both ends on the open fold's line in the flat base's frame, with a
    tolerance far above the simulator's, so that this never drops a valid fold."""
    of = state.open_fold
    assert of is not None
    vf = state.base_state().vertices_folded
    dist = np.abs(vf @ np.asarray(of.normal, dtype=float) - of.offset)
    near = dist <= 1e-6 * cp.scale
    return near.take(cp.edges_vertices[:, 0]) & near.take(cp.edges_vertices[:, 1])


class CandidateMasker:
    """The cheap action mask: a superset of the valid actions from exact necessary
    conditions, in a few array operations per state (no simulator call per candidate).

    A canonical action is a *candidate* unless one of these proves the simulator refuses it:

    * its seed edge is the paper's outline (``edge_not_crease``);
    * its (op, side, scope, angle) is one the simulator answers ``unsupported`` (probed once
      per CP and vocabulary on the unfolded sheet; that answer depends on the op, scope
      and angle alone);
    * ``unfold`` of an edge that is not folded, ``precrease`` of one that is, a compound op
      that folds only precreased creases on an uncreased seed (``precondition``);
    * a scope-``all`` valley / mountain / precrease whose fold line clearly crosses a face
      (``line_cuts_face``; :func:`~fold_env.sim.linefold.lines_clearly_cut`);
    * on a 3-D state, anything but stop, turn_over, rotate, ``unfold`` of the open fold's
      hinges and a valley / mountain seeded on the open fold's line that swings paper the
      open fold's way, valley towards the viewer and mountain away (``not_flat``; the
      line test here is looser than the simulator's, so it only drops actions the
      simulator refuses).

    Every valid action is a candidate (the tests check this against the exact mask); a
    candidate may still be refused (layers, tears, compound completions). The rows are
    kept for the last state object asked (an invalid step keeps the state object).
    """

    def __init__(self, spec: SpaceSpec, sim: Level0Sim) -> None:
        self.spec = spec
        self.sim = sim
        self._static: weakref.WeakKeyDictionary[CreasePattern, dict] = weakref.WeakKeyDictionary()
        self._last: tuple[FoldState | None, np.ndarray | None] = (None, None)

    def rows(self, cp: CreasePattern, state: FoldState) -> np.ndarray:
        """Indices into ``action_table(ops, cp.n_edges)`` of the candidate actions."""
        last_state, last_rows = self._last
        if last_state is state and last_rows is not None:
            return last_rows
        st = self._static_of(cp)
        alpha, rho = state.alpha, state.rho
        not_folded = np.abs(alpha) < 180.0 - 1e-9
        of = state.open_fold
        if of is None:
            hinge = on_line = not_folded  # unread: the kernel's 3-D rules are off
            open_vm = 0
        else:
            not_folded = not_folded.copy()
            not_folded[of.hinges] = False  # unfolding the open fold's hinges is allowed
            hinge = np.zeros(cp.n_edges, dtype=bool)
            hinge[of.hinges] = True
            on_line = _on_open_line(cp, state)
            # the one of valley / mountain that swings paper the open fold's way (the
            # simulator's own rule, so exact)
            open_vm = 1 if line_fold_towards(state, Op.VALLEY) == of.towards else -1
        # every seed of the line rows tested at once, candidates or not
        cut = lines_clearly_cut(state, st["line_seeds"]) if len(st["line_all"]) else not_folded
        cand = _candidate_pass(
            st["ok"], st["edge"], st["family"], st["open_ok"], st["valley_mountain_row"],
            st["line_all"], st["line_inv"], cut, not_folded, alpha, rho,
            of is not None, hinge, on_line, open_vm,
        )  # fmt: skip
        out = cand.nonzero()[0]
        out.setflags(write=False)
        self._last = (state, out)
        return out

    def factorized(self, cp: CreasePattern, state: FoldState) -> np.ndarray:
        """MaskablePPO's per-dimension mask of the candidates (bool)."""
        table = action_table(self.spec.ops, cp.n_edges, self.spec.n_angles)
        return factorize_rows(table, self.rows(cp, state), self.spec.nvec)

    def _static_of(self, cp: CreasePattern) -> dict:
        got = self._static.get(cp)
        if got is not None:
            return got
        table = action_table(self.spec.ops, cp.n_edges, self.spec.n_angles)
        vec = table.vectors
        ops = self.spec.ops
        op_of = np.array([OPS.index(o) for o in ops], dtype=np.int64).take(vec[:, 0])
        edge = vec[:, 1]
        creases = ~(np.asarray(cp.edges_is_boundary) | (cp.edges_assignment == "B"))
        ok = ~table.uses_edge | creases.take(edge)
        # unsupported (op, side, scope, angle): probe each once with one crease
        probe_edge = int(np.flatnonzero(creases)[0]) if creases.any() else 0
        start = FoldState.initial(cp)
        combos, inv = np.unique(vec[:, [0, 2, 3, 4]], axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        unsupported = np.zeros(len(combos), dtype=bool)
        for c, (o, si, sc, an) in enumerate(combos.tolist()):
            act = table_action(ops, o, probe_edge, si, sc, an)
            res = self.sim.step(cp, start, act)
            unsupported[c] = res.reason is Reason.UNSUPPORTED
        ok &= ~unsupported.take(inv)

        def rows_of(*wanted: Op, scope_all: bool = False) -> np.ndarray:
            codes = [OPS.index(o) for o in wanted]
            sel = np.isin(op_of, codes) & ok
            if scope_all:
                sel &= vec[:, 3] == 0
            return np.flatnonzero(sel)

        precreased = tuple(PRECREASED_ONLY_OPS)  # the simulator's own precondition set
        got = {
            "ok": ok,
            "edge": edge,
            "unfold": rows_of(Op.UNFOLD),
            "precrease": rows_of(Op.PRECREASE),
            "precreased_only": rows_of(*precreased),
            "line_all": rows_of(Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE, scope_all=True),
        }
        # per row: which of the three single-edge rules of rows() applies to it (the
        # op sets are disjoint), and whether it is a valley or mountain
        family = np.zeros(len(ok), dtype=np.int8)
        family[got["unfold"]] = _UNFOLD_ROW
        family[got["precrease"]] = _PRECREASE_ROW
        family[got["precreased_only"]] = _PRECREASED_ONLY_ROW
        got["family"] = family
        # +1 valley, -1 mountain, 0 any other op
        vm_row = np.zeros(len(ok), dtype=np.int8)
        vm_row[rows_of(Op.VALLEY)] = 1
        vm_row[rows_of(Op.MOUNTAIN)] = -1
        got["valley_mountain_row"] = vm_row
        seeds, inv = np.unique(edge.take(got["line_all"]), return_inverse=True)
        got["line_seeds"], got["line_inv"] = seeds, inv.reshape(-1)
        # what a 3-D state may still accept at all (the finer rules: rows())
        open_ok = np.zeros(len(ok), dtype=bool)
        open_ok[rows_of(Op.STOP, Op.TURN_OVER, Op.ROTATE, Op.UNFOLD, Op.VALLEY, Op.MOUNTAIN)] = True
        got["open_ok"] = open_ok
        self._static[cp] = got
        return got


def table_action(ops: tuple[Op, ...], o: int, e: int, si: int, sc: int, an: int) -> FoldAction:
    """The action ``[o, e, si, sc, an]`` of an op vocabulary (op index into ``ops``)."""
    return FoldAction.from_vector([OPS.index(ops[o]), e, si, sc, an])


def factorize(joint: np.ndarray, ops: tuple[Op, ...]) -> np.ndarray:
    """MaskablePPO's concatenated per-dimension mask from a canonical joint mask."""
    n_ops = joint.shape[0]
    parts = [joint.reshape(n_ops, -1).any(axis=1)]
    for slot in range(4):
        users = [o for o, op in enumerate(ops) if uses_slots(op)[slot]]
        axes = tuple(i for i in range(1, 5) if i != slot + 1)
        if users:
            m = joint[users].any(axis=0).any(axis=tuple(a - 1 for a in axes))
        else:
            m = np.zeros(joint.shape[slot + 1], dtype=bool)
        if not m.any():
            m = m.copy()
            m[0] = True
        parts.append(m)
    return np.concatenate(parts)
