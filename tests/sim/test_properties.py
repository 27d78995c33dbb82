"""Property tests of the Level-0 simulator (SPEC §4 exactness, §13 invariants).

Random token-action sequences (integer vectors through ``FoldAction.from_vector``, over
the ``MultiDiscrete`` ranges and a little beyond) on the reference dog, kabuto and airplane
CPs (canonicalized) and small grids, and random line-mode programs from the blank square
(lines through pairs of points of the current folded outline). Invariants:

* the simulator never raises; an invalid result returns the *same* state object and an
  all-False mask; a valid result's mask is exactly the edges whose α or ρ changed;
* every accepted state passes the from-scratch :func:`verify_state`;
* the layer check inside the step agrees with ``verify_state`` on the unchecked
  candidate (``Level0Sim(verify=False)``): a step accepted with the check is accepted,
  identically, without it; one rejected only by the check (``no_layer_order`` with the
  check, valid without) is rejected by the reference too. This is the one place where
  "the fast path never accepts what the full check rejects, nor rejects what it
  accepts" is observable. Everywhere else (``tear``, ``line_cuts_face``, a reverse
  fold's own layer solve, ...) the step refuses before any candidate state exists, so
  whether the full check would have rejected it cannot be observed directly;
  :func:`test_verify_state_rejects_corrupted_states` checks the reference's own
  sensitivity instead (one pair order flipped, one face moved, one α sign flipped);
* determinism (the same sequence twice gives ``==`` states with equal keys), the FOLD
  frame round trip ``from_fold_frame(to_fold_frame(s)) == s``, the token JSON / text /
  vector round trips, and (line mode) the episode FOLD round trip through
  :func:`refine_state`.

Examples are derandomized so CI is reproducible; ``L2F_FUZZ=20`` runs 20 times as many
with fresh randomness.
"""

from __future__ import annotations

import json
import os
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_linefold import REFERENCE
from test_models import PROGRAMS

from fold_env.cp import CreasePattern, canonicalize, load
from fold_env.cp.io.soup import cp_from_segments
from fold_env.sim.actions import OPS, ActionParseError, FoldAction, Op
from fold_env.sim.episode import episode_from_fold, episode_to_fold, refine_state
from fold_env.sim.level0 import Level0Sim, StepResult
from fold_env.sim.program import run_line_program, unit_square
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state

#: ``L2F_FUZZ=N`` (N > 0): N times as many examples, with fresh randomness.
FUZZ = int(os.environ.get("L2F_FUZZ", "0") or 0)


def prop_settings(n: int) -> settings:
    return settings(
        max_examples=n * max(FUZZ, 1),
        deadline=None,
        derandomize=FUZZ <= 0,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def grid_cp(n: int, diagonals: bool = False) -> CreasePattern:
    """The unit square with an n x n grid of (unassigned) creases, optionally its X."""
    segs = []
    for k in range(n + 1):
        t = k / n
        segs += [((t, 0.0), (t, 1.0)), ((0.0, t), (1.0, t))]
    if diagonals:
        segs += [((0.0, 0.0), (1.0, 1.0)), ((0.0, 1.0), (1.0, 0.0))]
    return cp_from_segments(np.asarray(segs, dtype=float), ["U"] * len(segs))


@cache
def cps() -> dict[str, CreasePattern]:
    out = {name: canonicalize(load(REFERENCE / f"{name}.fold"))[0] for name in ("dog", "kabuto", "airplane")}  # fmt: skip
    out["grid2"] = canonicalize(grid_cp(2))[0]
    out["grid3"] = canonicalize(grid_cp(3))[0]
    out["grid2x"] = canonicalize(grid_cp(2, diagonals=True))[0]
    return out


def _mostly(valid: st.SearchStrategy, anything: st.SearchStrategy) -> st.SearchStrategy:
    """``valid`` four times in five, else ``anything`` (out-of-range values included)."""
    return st.integers(0, 4).flatmap(lambda k: anything if k == 0 else valid)


CORE_OPS = [OPS.index(op) for op in (Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE, Op.UNFOLD)]


def action_vectors(cp: CreasePattern) -> st.SearchStrategy:
    creases = np.flatnonzero(~cp.edges_is_boundary).tolist()
    return st.tuples(
        _mostly(st.sampled_from(CORE_OPS), st.integers(-1, len(OPS))),
        _mostly(st.sampled_from(creases), st.integers(-1, cp.n_edges)),
        _mostly(st.integers(0, 1), st.integers(-1, 2)),
        _mostly(st.integers(0, 1), st.integers(-1, 2)),
        _mostly(st.just(7), st.integers(-1, 8)),  # bin 7 = 180 degrees (rotate: 315)
    ).map(list)


token_programs = st.sampled_from(sorted(cps())).flatmap(
    lambda name: st.tuples(
        st.just(name), st.lists(action_vectors(cps()[name]), min_size=1, max_size=10)
    )
)


def _check_result(
    state: FoldState, r: StepResult, unchecked: StepResult, rebuilt: StepResult | None = None
) -> None:
    """The invariants of one step (``unchecked``: the same step without the layer check;
    ``rebuilt``: the same step with the whole layer problem rebuilt, the reference of the
    incremental layer maintenance: same verdict, same reason, same attribution of a layer
    failure, ``==`` next state)."""
    n_e = state.cp.n_edges
    event(r.reason.value)
    if rebuilt is not None:
        assert (r.valid, r.reason) == (rebuilt.valid, rebuilt.reason), (
            r.info["attribution"],
            rebuilt.info["attribution"],
        )
        if r.reason is Reason.NO_LAYER_ORDER:
            mine, ref = r.info["attribution"], rebuilt.info["attribution"]
            assert (mine["faces"], mine["edges"]) == (ref["faces"], ref["edges"])
        if r.valid:
            assert r.next_state == rebuilt.next_state
            assert np.array_equal(r.next_state.pairs, rebuilt.next_state.pairs)
    if not r.valid:
        assert r.next_state is state
        assert r.mask.shape == (n_e,) and r.mask.dtype == bool and not r.mask.any()
        if r.reason is Reason.NO_LAYER_ORDER and unchecked.valid:
            # Only the step's layer check rejected it: the reference rejects it too.
            assert not verify_state(unchecked.next_state).valid
        return
    nxt = r.next_state
    assert nxt.t == state.t + 1
    report = verify_state(nxt)
    assert report.valid, report
    assert unchecked.valid and unchecked.next_state == nxt
    if nxt.cp is state.cp:
        assert np.array_equal(r.mask, (nxt.alpha != state.alpha) | (nxt.rho != state.rho))
    frame = json.loads(json.dumps(nxt.to_fold_frame()))
    assert FoldState.from_fold_frame(nxt.cp, frame) == nxt


def _replay(cp: CreasePattern, vectors: list[list[int]]) -> list[FoldState]:
    sim = Level0Sim()
    state = FoldState.initial(cp)
    out = [state]
    for vec in vectors:
        state = sim.step(cp, state, vec).next_state
        out.append(state)
    return out


@prop_settings(150)
@given(token_programs)
def test_random_token_sequences(program: tuple[str, list[list[int]]]) -> None:
    name, vectors = program
    cp = cps()[name]
    sim, fast, full = Level0Sim(), Level0Sim(verify=False), Level0Sim(incremental=False)
    state = FoldState.initial(cp)
    states = [state]
    for vec in vectors:
        try:
            act: FoldAction | None = FoldAction.from_vector(vec, n_edges=cp.n_edges)
        except ActionParseError:
            act = None
        r = sim.step(cp, state, vec)
        _check_result(state, r, fast.step(cp, state, vec), full.step(cp, state, vec))
        if act is None:
            assert not r.valid and r.reason is Reason.BAD_TOKEN
        else:
            assert FoldAction.from_text(act.to_text(), n_edges=cp.n_edges) == act
            assert FoldAction.from_json(act.to_json(), n_edges=cp.n_edges) == act
            assert FoldAction.from_dict(act.to_dict(), n_edges=cp.n_edges) == act
            assert FoldAction.from_vector(act.to_vector(), n_edges=cp.n_edges) == act
        state = r.next_state
        states.append(state)
    again = _replay(cp, vectors)
    assert again == states
    assert [s.key for s in again] == [s.key for s in states]


# ----------------------------------------------------------------------------- line mode
def _outline_points(state: FoldState) -> tuple[np.ndarray, object]:
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    vv = state.vertices_view
    shape = unary_union([Polygon(vv[list(c)]) for c in state.cp.faces_vertices])
    ring = shape.exterior if shape.geom_type == "Polygon" else shape.boundary
    corners = np.asarray(shape.exterior.coords)[:-1] if shape.geom_type == "Polygon" else vv
    return corners, ring


def _draw_point(data: st.DataObject, corners: np.ndarray, ring: object) -> np.ndarray:
    if data.draw(st.booleans(), label="corner?"):
        return corners[data.draw(st.integers(0, len(corners) - 1), label="corner")]
    t = data.draw(st.integers(0, 63), label="t") / 64
    return np.asarray(ring.interpolate(t, normalized=True).coords)[0]  # type: ignore[attr-defined]


#: Line-mode ops, simple folds weighted double.
LINE_OPS = [
    *("valley", "mountain") * 2,
    *("precrease", "inside_reverse", "outside_reverse", "turn_over", "rotate"),
]


@prop_settings(80)
@given(st.data())
def test_random_line_programs(data: st.DataObject) -> None:
    sim, fast, full = Level0Sim(), Level0Sim(verify=False), Level0Sim(incremental=False)
    state = FoldState.initial(unit_square())
    states, actions = [state], [None]
    for _ in range(data.draw(st.integers(1, 6), label="steps")):
        op = data.draw(st.sampled_from(LINE_OPS), label="op")
        if op in ("turn_over", "rotate"):
            text = "turn_over - - - -" if op == "turn_over" else "rotate - - - 90"
            r = sim.step(state.cp, state, text)
            _check_result(state, r, r)
            action: dict = {"op": op} if op == "turn_over" else {"op": op, "angle": 90}
        else:
            corners, ring = _outline_points(state)
            p, q = _draw_point(data, corners, ring), _draw_point(data, corners, ring)
            if np.hypot(*(q - p)) < 1e-6:
                continue
            v = q - p
            n = np.array([-v[1], v[0]]) / np.hypot(*v)
            d = float(n @ p)
            if data.draw(st.booleans(), label="flip side"):
                n, d = -n, -d
            kw: dict = {"scope": data.draw(st.sampled_from(["all", "flap"]), label="scope")}
            if kw["scope"] == "flap":
                cyc = state.cp.faces_vertices
                moving = [
                    f for f, c in enumerate(cyc) if n @ state.vertices_view[list(c)].mean(0) > d
                ]
                if moving and data.draw(st.booleans(), label="paper point?"):
                    f = data.draw(st.sampled_from(moving), label="flap face")
                    kw["flap_paper_point"] = state.cp.vertices_coords[list(cyc[f])].mean(0).tolist()
                elif moving:
                    f = data.draw(st.sampled_from(moving), label="flap face")
                    kw["flap_point"] = state.vertices_view[list(cyc[f])].mean(0).tolist()
                else:
                    kw["flap_point"] = p.tolist()
            line = [n.tolist(), d]
            r = sim.fold_line(state, line, op=op, **kw)
            _check_result(
                state,
                r,
                fast.fold_line(state, line, op=op, **kw),
                full.fold_line(state, line, op=op, **kw),
            )
            action = {"op": op, "line": line, **kw}
        if r.valid:
            state = r.next_state
            states.append(state)
            actions.append(action)
    # Every state refines onto the final (canonical) CP; the episode FOLD round-trips.
    final = canonicalize(state.cp)[0]
    refined = [refine_state(s, final) for s in states]
    for s in refined:
        assert verify_state(s).valid
    doc = json.dumps(episode_to_fold(states, actions, final_cp=final))
    _, back, acts = episode_from_fold(doc)
    assert back == refined and acts[1:] == json.loads(json.dumps(actions[1:]))


#: Found by test_random_line_programs: folds along lines that nearly coincide with an
#: earlier crease make sliver faces, and building their layer problem raised ValueError
#: out of ``Level0Sim.fold_line`` (fixed in ``linefold``: now a ``precondition`` no-op).
SLIVER_PROGRAMS = [
    [
        {"op": "valley", "line": [[1.0, 0.0], 0.3]},
        {"op": "mountain", "line": [[float(np.cos(0.2)), float(np.sin(0.2))], 0.3]},
        {
            "op": "mountain",
            "line": [[float(np.cos(0.2 + 1e-7)), float(np.sin(0.2 + 1e-7))], 0.3 + 1e-7 / 3],
        },
    ],
    [
        {
            "op": "valley",
            "line": [[0.6808768050123286, -0.7323979631294747], -0.16808248919025753],
            "scope": "flap",
            "flap_point": [0.5, 0.5],
        },
        {
            "op": "precrease",
            "line": [[-0.2400597975848815, -0.9707581025072651], -1.1697213473271735],
            "scope": "flap",
            "flap_point": [0.25702377677644017, 0.7779986683639397],
        },
        {
            "op": "valley",
            "line": [[-0.9884414576183247, -0.15160305030361937], -0.0347923114845738],
        },
        {"op": "mountain", "line": [[0.9294758096018598, 0.368883070043838], 0.3141533156166506]},
        {"op": "mountain", "line": [[0.9292723655937932, 0.369395276829192], 0.3142726180951972]},
    ],
]


@pytest.mark.parametrize("program", SLIVER_PROGRAMS)
def test_nearly_coincident_fold_lines_do_not_raise(program: list[dict]) -> None:
    sim = Level0Sim()
    state = FoldState.initial(unit_square())
    for step in program:
        kw = {k: v for k, v in step.items() if k in ("scope", "flap_point")}
        r = sim.fold_line(state, step["line"], op=step["op"], **kw)  # must not raise
        if r.valid:
            assert verify_state(r.next_state).valid
            state = r.next_state
        else:
            assert r.next_state is state and not r.mask.any()


# ----------------------------------------------------------------------------- the reference
@cache
def _model_states() -> list[FoldState]:
    out = []
    for name in ("dog", "kabuto", "airplane"):
        run = run_line_program(PROGRAMS[name])
        assert run.valid
        out += [s for s in run.states if s.cp.n_faces > 1 and len(s.pairs)]
    return out


def _forced_pairs(state: FoldState) -> list[int]:
    """Pairs joined by a folded crease: their order is fixed by its sense."""
    ef = state.cp.edges_faces
    folded = {
        (min(a, b), max(a, b))
        for a, b in ef[np.abs(state.alpha) == 180.0].tolist()
        if a >= 0 and b >= 0
    }
    return [k for k, (i, j) in enumerate(state.pairs.tolist()) if (i, j) in folded]


@pytest.mark.parametrize("k", range(len(_model_states())))
def test_verify_state_rejects_corrupted_states(k: int) -> None:
    state = _model_states()[k]
    assert verify_state(state).valid
    # one pair order flipped (pairs whose order a crease fixes)
    forced = _forced_pairs(state)
    assert forced
    for p in forced:
        above = state.above.copy()
        above[p] = -above[p]
        report = verify_state(state.evolve(above=above))
        assert not report.valid and report.reason is Reason.NO_LAYER_ORDER
    # one face isometry perturbed (shifted, or turned by a small angle)
    c, s = np.cos(1e-3), np.sin(1e-3)
    turn = np.array([[c, -s], [s, c]])
    for f in range(state.cp.n_faces):
        trans = state.faces_translation.copy()
        trans[f] += 1e-3 * state.cp.scale
        assert not verify_state(state.evolve(faces_translation=trans)).valid
        mats = state.faces_matrix.copy()
        mats[f] = turn @ mats[f]
        assert not verify_state(state.evolve(faces_matrix=mats)).valid
    # one fold angle's sign flipped
    for e in np.flatnonzero(state.alpha != 0).tolist():
        alpha = state.alpha.copy()
        alpha[e] = -alpha[e]
        assert not verify_state(state.evolve(alpha=alpha)).valid
    # and a missing or an extra pair
    report = verify_state(state.evolve(pairs=state.pairs[1:], above=state.above[1:]))
    assert not report.valid and report.reason is Reason.NO_LAYER_ORDER
