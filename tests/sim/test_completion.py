"""Token compound ops by minimal-change completion (``fold_env/sim/completion.py``).

Canonical cases on the final canonical CP of a line-mode program (so the CP's labels z₀
are the program's last state): the precreased square collapsed to the preliminary base
and to the waterbomb base, the house squash (with and without precreasing its new
creases), the bird base's petal folds; the grounding round trips of the bird base, the
whole crane and the house; and the invalid cases.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_compound import BIRD_BASE, PRECREASES, PRELIMINARY
from test_linefold import REFERENCE, final_cp
from test_reverse import crane_steps, edge_between

from fold_env.cp import CreasePattern, load
from fold_env.sim.actions import FoldAction, Op, Side
from fold_env.sim.completion import SearchLimits, changes_between, complete
from fold_env.sim.compound import refold
from fold_env.sim.ground import GroundedProgram, ground_program, target_states
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep as S
from fold_env.sim.program import run_line_program
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state

C = (0.5, 0.5)
WATERBOMB = S(
    "collapse",
    creases=(((0, 0), (1, 1), "M"), ((0, 1), (1, 0), "M"), ((0, 0.5), (1, 0.5), "V")),
    hold=(0.3, 0.1),
)


def house_program(precrease_squash: bool = True) -> list[S]:
    """models.md S8: fold in half, precrease the centre, cupboard folds, squash each flap
    (its two new creases precreased through the flap's layers, then one collapse)."""
    steps = [
        S("valley", ((0, 0.5), (1, 0.5)), moving=(0.5, 0.9)),
        S("precrease", ((0.5, 0), (0.5, 0.5)), moving=(0.9, 0.2)),
        S("valley", ((0.25, 0), (0.25, 0.5)), moving=(0.1, 0.2)),
        S("valley", ((0.75, 0), (0.75, 0.5)), moving=(0.9, 0.2)),
    ]
    for x, sx in ((0.25, -1), (0.75, 1)):
        edge = 0.0 if sx < 0 else 1.0
        pt = (edge - 0.05 * sx, 0.45)
        if precrease_squash:
            steps.append(S("precrease", ((x, 0.5), (edge, 0.25)), moving=pt, scope="flap", flap=pt))
        steps.append(
            S(
                "collapse",
                creases=(
                    ((edge, 0.25), (x, 0.5), "V"),
                    ((edge, 0.75), (x, 0.5), "V"),
                    ((x, 0), (x, 0.5), "F"),
                    ((edge, 0.5), (x, 0.5), "F"),
                ),
                hold=(0.6, 0.2),
            )
        )
    return steps


def replay(g: GroundedProgram) -> FoldState:
    """Replay the grounded tokens from the flat sheet: every state as grounded, verified."""
    sim = Level0Sim()
    state = g.states[0]
    for action, expected in zip(g.actions, g.states[1:], strict=True):
        result = sim.step(g.cp, state, action.to_text())
        assert result.valid, (str(action), result.info["attribution"])
        state = result.next_state
        assert state == expected
        assert verify_state(state).valid
    return state


@pytest.fixture(scope="module")
def preliminary() -> GroundedProgram:
    return ground_program(run_line_program([*PRECREASES, PRELIMINARY]))


@pytest.fixture(scope="module")
def bird() -> GroundedProgram:
    return ground_program(run_line_program(BIRD_BASE))


# ----------------------------------------------------------------------------- collapse
def test_collapse_from_a_diagonal_is_the_preliminary_base(preliminary: GroundedProgram) -> None:
    g = preliminary
    cp, before, target = g.cp, g.states[4], g.states[5]
    seed = edge_between(cp, (0, 1), C)
    out = complete(before, seed, Op.COLLAPSE, Side.LEFT)
    assert out.valid and out.state is not None
    s = out.state
    assert np.array_equal(s.alpha, target.alpha)
    changed = np.flatnonzero(s.alpha != before.alpha)
    assert len(changed) == 6  # the six half-lines at the centre
    assert sorted(s.z[changed].tolist()) == ["M"] * 4 + ["V"] * 2
    assert verify_state(s).valid
    # "Fold in half twice" (both diagonals) is valid too and changes fewer edges: the
    # preference for the CP's labels is what picks the preliminary base.
    twice = before.alpha.copy()
    twice[[edge_between(cp, (0, 1), C), edge_between(cp, C, (1, 0))]] = 180.0
    twice[edge_between(cp, (0, 0), C)], twice[edge_between(cp, C, (1, 1))] = 180.0, -180.0
    alt = refold(before, twice, root=int(cp.edges_faces[seed, 1]), hinges=np.arange(0))
    assert alt.valid and np.count_nonzero(twice != before.alpha) == 4


def test_collapse_to_the_waterbomb_base() -> None:
    g = ground_program(run_line_program([*PRECREASES, WATERBOMB]))
    assert g.actions[-1].op is Op.COLLAPSE
    s = replay(g)
    cp = s.cp
    for end in [(0, 0), (1, 0), (1, 1), (0, 1)]:
        assert s.z[edge_between(cp, C, end)] == "M"
    assert s.z[edge_between(cp, (0, 0.5), C)] == "V" and s.z[edge_between(cp, C, (1, 0.5))] == "V"
    assert s.z[edge_between(cp, (0.5, 0), C)] == "F"


def test_collapse_needs_a_precreased_seed(preliminary: GroundedProgram) -> None:
    cp = preliminary.cp
    blank = FoldState.initial(cp)
    seed = edge_between(cp, (0, 1), C)
    r = Level0Sim().step(cp, blank, FoldAction.make("collapse", seed, "left", "all"))
    assert not r.valid and r.reason is Reason.PRECONDITION and r.next_state is blank
    assert r.info["attribution"]["edges"] == [seed] and not r.mask.any()


def test_no_completion_when_only_one_line_is_creased(preliminary: GroundedProgram) -> None:
    # Only the diagonal (0,1)–(1,0) precreased: its only flat completion is the simple fold,
    # which is not a collapse.
    g = preliminary
    s1 = FoldState.initial(g.cp, rho=np.isin(np.arange(g.cp.n_edges), _diagonal(g)).astype(float))
    r = Level0Sim().step(g.cp, s1, FoldAction.make("collapse", _diagonal(g)[0], "left", "all"))
    assert not r.valid and r.reason is Reason.PRECONDITION and r.next_state is s1
    assert "no completion" in r.info["attribution"]["message"]
    assert r.info["attribution"]["vertices"] or r.info["attribution"]["edges"]


def _diagonal(g: GroundedProgram) -> list[int]:
    return [edge_between(g.cp, (0, 1), C), edge_between(g.cp, C, (1, 0))]


def test_search_cap_fails_with_the_vertices(preliminary: GroundedProgram) -> None:
    before = preliminary.states[4]
    seed = edge_between(before.cp, (0, 1), C)
    out = complete(before, seed, Op.COLLAPSE, Side.LEFT, limits=SearchLimits(nodes=3))
    assert not out.valid and out.reason is Reason.PRECONDITION
    assert "cap" in out.attribution.message and out.attribution.vertices


def test_deterministic_and_side_effect_free(preliminary: GroundedProgram) -> None:
    before = preliminary.states[4]
    alpha, pairs = before.alpha.copy(), before.pairs.copy()
    seed = edge_between(before.cp, (0, 1), C)
    a = Level0Sim().step(before.cp, before, FoldAction.make("collapse", seed, "right", "all"))
    b = Level0Sim().step(before.cp, before, FoldAction.make("collapse", seed, "right", "all"))
    assert a.valid and a.next_state == b.next_state and np.array_equal(a.mask, b.mask)
    assert np.array_equal(before.alpha, alpha) and np.array_equal(before.pairs, pairs)


def test_bad_compound_tokens(preliminary: GroundedProgram) -> None:
    before = preliminary.states[4]
    cp = before.cp
    outline = int(np.flatnonzero(cp.edges_is_boundary)[0])
    sim = Level0Sim()
    r = sim.step(cp, before, FoldAction.make("collapse", outline, "left", "all"))
    assert r.reason is Reason.EDGE_NOT_CREASE and r.next_state is before
    seed = edge_between(cp, (0, 1), C)
    r = sim.step(cp, before, FoldAction.make("collapse", seed, "left", "flap"))
    assert r.reason is Reason.UNSUPPORTED and r.next_state is before
    # Nothing is folded yet: no crease can flip, so no sink.
    r = sim.step(cp, before, FoldAction.make("sink", seed, "left", "all"))
    assert not r.valid and r.reason is Reason.PRECONDITION and r.next_state is before


# ----------------------------------------------------------------------------- petal
def test_token_petal_fold_of_the_bird_base(bird: GroundedProgram) -> None:
    # Grounded as the petal token (the step's change is a petal fold); the generic
    # collapse from the same seed reaches the same state, the name is the only difference.
    g = bird
    k = next(i for i, a in enumerate(g.actions) if a.op is Op.PETAL)
    before, target = g.states[k], g.states[k + 1]
    action = g.actions[k]
    r = Level0Sim().step(g.cp, before, FoldAction.make("collapse", action.edge, action.side, "all"))
    assert r.valid and r.next_state == target.evolve(t=before.t + 1)
    change = changes_between(before, target.alpha)
    assert len(change.folds) == 6 and len(change.unfolds) == 2 and not change.flips


# ----------------------------------------------------------------------------- rabbit ear
SIDES = ("left", "right")


def _one_step_on_the_final_cp(steps: list[S]) -> tuple[CreasePattern, FoldState, FoldState]:
    """The final canonical CP of a line program and its last step's start and end states
    refined onto it (z₀ = the program's last labels)."""
    run = run_line_program(steps)
    assert run.valid, run.results[-1].info
    cp, targets = target_states(run)
    return cp, targets[-2], targets[-1]


def _paper_edge(cp: CreasePattern, p: tuple[float, float], q: tuple[float, float]) -> int:
    from fold_env.sim.compound import edges_on_segment

    (e,) = edges_on_segment(FoldState.initial(cp), p, q).tolist()
    return e


def test_token_rabbit_ear_of_a_kite() -> None:
    # The canonical case of docs/ops.md: the triangle's three bisectors fold M and the
    # spine V at the incentre, nothing else changes, and the token reproduces the
    # line-mode collapse exactly (every face's isometry, the layer order).
    from fold_env.tasks.catalog._bases import R2, kite_rabbit_ear

    cp, before, target = _one_step_on_the_final_cp(kite_rabbit_ear())
    a = 1 - R2 / 2
    seed = _paper_edge(cp, (0, 1), (a, a))  # the kite line from (0,1) to the incentre
    results = [Level0Sim().step(cp, before, f"rabbit_ear e{seed} {side} all -") for side in SIDES]
    hits = [r for r in results if r.valid and r.next_state == target.evolve(t=before.t + 1)]
    assert len(hits) == 1
    r = hits[0]
    ear = {
        _paper_edge(cp, p, (a, a)): v for p, v in (((0, 0), -180), ((1, 0), -180), ((0, 1), -180))
    }
    ear[_paper_edge(cp, (a, 0), (a, a))] = 180
    assert sorted(np.flatnonzero(r.mask).tolist()) == sorted(ear)
    assert {e: float(r.next_state.alpha[e]) for e in ear} == ear
    change = changes_between(before, r.next_state.alpha)
    assert len(change.folds) == 4 and change.folds_share_vertex and not change.unfolds
    assert verify_state(r.next_state).valid
    # The same ear with its creases never precreased: rabbit_ear may fold new creases
    # to the pattern's sense (collapse may not), and ends on the same crease angles.
    blank = FoldState.initial(cp)
    side = SIDES[results.index(r)]
    fresh = Level0Sim().step(cp, blank, f"rabbit_ear e{seed} {side} all -")
    assert fresh.valid and np.array_equal(fresh.next_state.alpha, target.alpha)
    refused = Level0Sim().step(cp, blank, f"collapse e{seed} left all -")
    assert not refused.valid and refused.reason is Reason.PRECONDITION


# ----------------------------------------------------------------------------- sink
def test_token_open_sink_of_the_preliminary_base_point() -> None:
    # The canonical case of docs/ops.md: seeded on a piece of the precreased ring, the
    # sink folds the ring's 8 pieces M and flips the 6 folded creases inside it; the flat
    # diagonal stays flat. (Grounding the whole program stops earlier: with the midlines'
    # inner pieces V on the final CP the preliminary base is not the cheapest completion.)
    from fold_env.tasks.catalog._bases import R2, preliminary_sink

    depth = 0.15
    cp, before, target = _one_step_on_the_final_cp(preliminary_sink(depth))
    c = np.array([0.5, 0.5])
    mids = [tuple(c + depth * R2 * np.array(d)) for d in ((1, 0), (0, 1), (-1, 0), (0, -1))]
    diags = [tuple(c + depth / R2 * np.array(d)) for d in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    ring = {_paper_edge(cp, mids[k], diags[k]) for k in range(4)}
    ring |= {_paper_edge(cp, diags[k], mids[(k + 1) % 4]) for k in range(4)}
    seed = _paper_edge(cp, mids[0], diags[0])
    results = [Level0Sim().step(cp, before, f"sink e{seed} {side} all -") for side in SIDES]
    hits = [r for r in results if r.valid and r.next_state == target.evolve(t=before.t + 1)]
    assert len(hits) == 1
    r = hits[0]
    change = changes_between(before, r.next_state.alpha)
    assert set(change.folds) == ring and not change.unfolds
    assert all(r.next_state.alpha[e] == -180.0 for e in ring)
    # the flips: the four midline pieces and the V diagonal's two inside the ring; the
    # flat diagonal's pieces inside it stay flat
    inner = {_paper_edge(cp, (0.5, 0.5), m) for m in mids}
    inner |= {_paper_edge(cp, (0.5, 0.5), diags[k]) for k in (1, 3)}
    assert set(change.flips) == inner
    assert [r.next_state.alpha[_paper_edge(cp, (0.5, 0.5), diags[k])] for k in (0, 2)] == [0, 0]
    assert verify_state(r.next_state).valid


# ----------------------------------------------------------------------------- squash
def test_house_squash_makes_its_new_creases() -> None:
    # The line program precreases the squash creases; the token squash from the state
    # before that precrease (its new creases uncreased, ρ = 0) reaches the same state.
    g = ground_program(run_line_program(house_program()))
    before, target = g.states[4], g.states[6]
    new = np.flatnonzero((target.alpha != 0) & (before.rho == 0))
    assert len(new) == 2 and (g.cp.edges_assignment[new] == "V").all()
    sim = Level0Sim()
    hits = []
    for e in new.tolist():
        for side in ("left", "right"):
            r = sim.step(g.cp, before, FoldAction.make("squash", e, side, "all"))
            assert r.valid or r.next_state is before
            if r.valid and r.next_state.evolve(t=0) == target.evolve(t=0):
                hits.append((e, side))
            # A collapse uses precreases only: it cannot fold the new creases.
            c = sim.step(g.cp, before, FoldAction.make("collapse", e, side, "all"))
            assert c.reason is Reason.PRECONDITION
    assert hits
    change = changes_between(before, target.alpha)
    assert change.folds_share_vertex and len(change.unfolds) == 2 and not change.flips
    # The spine point (1/4, 1/2) is V, V, V, M.
    v = int(np.argmin(np.hypot(*(g.cp.vertices_coords - (0.25, 0.5)).T)))
    labels = sorted(target.z[g.cp.vertices_edges[v]].tolist())
    assert labels == ["F", "F", "M", "V", "V", "V"]


def test_house_grounds_and_matches_the_reference_creases() -> None:
    g = ground_program(run_line_program(house_program()))
    s = replay(g)
    ref = load(REFERENCE / "house.fold")
    ours = final_cp(s)
    # The reference keeps only the crease lines of the final model; ours also keeps the
    # unfolded squash hinges as F. Every folded crease of each lies on one of the other's.
    for a, b in ((ref, ours), (ours, ref)):
        for e in np.flatnonzero(np.isin(a.edges_assignment, ("M", "V"))).tolist():
            mid = a.vertices_coords[a.edges_vertices[e]].mean(axis=0)
            hit = [
                f
                for f in range(b.n_edges)
                if _on_segment(mid, *b.vertices_coords[b.edges_vertices[f]])
            ]
            assert len(hit) == 1 and b.edges_assignment[hit[0]] == a.edges_assignment[e]


def _on_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    d = b - a
    t = float((p - a) @ d / (d @ d))
    return 0 <= t <= 1 and float(np.hypot(*(a + t * d - p))) <= 1e-9


# ----------------------------------------------------------------------------- grounding
def test_bird_base_grounds_with_token_compound_ops(bird: GroundedProgram) -> None:
    compound = [a.op for a in bird.actions if a.op in (Op.COLLAPSE, Op.PETAL)]
    assert compound == [Op.COLLAPSE, Op.PETAL, Op.PETAL]  # the preliminary base, 2 petals
    s = replay(bird)
    assert s == bird.states[-1]


@pytest.mark.slow
def test_whole_crane_grounds_with_token_compound_ops() -> None:
    run = run_line_program([*BIRD_BASE, S("turn_over"), *crane_steps()])
    g = ground_program(run)
    assert g.cp.n_faces == 72 and len(g.actions) == len(run.states) - 1
    s = replay(g)
    assert s == g.states[-1]
    # A fresh simulator takes the first token collapse on the crane-size CP. How long
    # collapses take is for benchmarks, not tests: benchmarks/level0.py (a small collapse)
    # and benchmarks/env_step_breakdown.py (compound ops on crane states).
    k = next(i for i, a in enumerate(g.actions) if a.op is Op.COLLAPSE)
    r = Level0Sim().step(g.cp, g.states[k], g.actions[k])
    assert r.valid and r.next_state == g.states[k + 1]


def test_flat_fold_tables_hold_exactly_the_local_assignments_that_fold_flat(
    bird: GroundedProgram,
) -> None:
    # The per-vertex table (subsets pre-filtered by parity, Kawasaki and Maekawa) against
    # the direct test of every value tuple.
    import itertools

    from fold_env.sim.completion import _flat_table, _Search, _tables

    cp = bird.cp
    search = _Search(bird.states[0], Op.COLLAPSE, 0, 0, SearchLimits(), True)
    tab = _tables(cp)
    checked = 0
    for v in range(cp.n_vertices):
        deg = len(tab.inc[v])
        if cp.vertices_is_boundary[v] or deg > 8:
            continue
        direct = {
            t for t in itertools.product((-180.0, 0.0, 180.0), repeat=deg) if search._flat_ok(v, t)
        }
        assert set(_flat_table(tab, v)) == direct
        assert len(direct) > 1
        checked += 1
    assert checked >= 5


def test_skipping_past_the_bound_changes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """The option loop stops at the first option past the bound (``_Search.skip_ahead``):
    the same outcome, and the same node and refold counts, as trying every option. On the
    crane's compound steps and on every compound op seeded at a sample of creases of its
    states (valid, failing, and capped searches: a small node cap makes some hit it)."""
    from fold_env.sim import completion
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category="crane", split="train")[0])
    rng = np.random.default_rng(0)
    creases = np.flatnonzero(rho_any(inst))
    cases = [
        (s, a) for s, a in zip(inst.states, inst.actions, strict=False) if a.op.value in COMPOUND
    ]
    for k in (4, 8, 12):
        for e in rng.choice(creases, 4, replace=False).tolist():
            for op in ("collapse", "squash", "petal"):
                cases.append(
                    (inst.states[k], FoldAction.make(op, edge=e, side="left", scope="all"))
                )

    def run_all(skip: bool, nodes: int) -> list:
        runs: list = []
        orig_post = completion._Search.__post_init__
        orig_run = completion._Search.run

        def post(self):  # type: ignore[no-untyped-def]
            orig_post(self)
            self.skip_ahead = skip

        def run(self):  # type: ignore[no-untyped-def]
            orig_run(self)
            runs.append((self.nodes, self.checks, self.capped, sorted(self.stuck), self.best))

        monkeypatch.setattr(completion._Search, "__post_init__", post)
        monkeypatch.setattr(completion._Search, "run", run)
        out = []
        for state, action in cases:
            completion.clear_caches()
            r = complete(
                state, int(action.edge), action.op, action.side, limits=SearchLimits(nodes=nodes)
            )
            out.append((r.valid, r.reason, r.attribution, r.state))
        monkeypatch.undo()
        return out, runs

    for nodes in (SearchLimits().nodes, 2_000):
        fast, fast_runs = run_all(True, nodes)
        slow, slow_runs = run_all(False, nodes)
        assert fast_runs == slow_runs
        for (va, ra, aa, sa), (vb, rb, ab, sb) in zip(fast, slow, strict=True):
            assert (va, ra, aa) == (vb, rb, ab) and sa == sb
    assert any(r[2] for r in fast_runs)  # the small cap was hit
    assert any(v for v, *_ in fast) and not all(v for v, *_ in fast)


COMPOUND = {"collapse", "squash", "petal", "rabbit_ear", "sink"}


def rho_any(inst) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Edges creased in some state of the instance (seeds a compound op accepts)."""
    return np.any([s.rho > 0 for s in inst.states], axis=0)
