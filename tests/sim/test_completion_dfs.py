"""The completion search's compiled branch and bound (:mod:`fold_env.sim.completion_dfs`)
against the pure-Python recursion it replaced (``_Search._dfs``, run with
``completion.COMPILED_SEARCH = False``): every search that the compound steps of expert
replays and compound probes across their states start is run both ways, and both give
the same nodes, refolds, caps, stuck vertices, final frontier, best cost, best
assignment (by its bytes), first failed refold and outcome; with the default caps, small
node, refold and vertex caps, and without the skip past the bound."""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.sim import completion
from fold_env.sim.actions import FoldAction
from fold_env.sim.completion import SearchLimits, _Search, complete
from fold_env.sim.level0 import Level0Sim

COMPOUND = ("collapse", "squash", "petal", "rabbit_ear", "sink")


def outcome(search: _Search) -> tuple:
    out = search.best_out
    fail = search.first_fail
    return (
        search.nodes,
        search.checks,
        search.capped,
        sorted(search.stuck),
        list(search.frontier),
        search.best,
        None if search.best_alpha is None else search.best_alpha.tobytes(),
        None if out is None else (out.state.alpha.tobytes(), out.state.pairs.tobytes()),
        None if fail is None else (fail.reason, fail.attribution),
    )


class Twin:
    """Stands for ``_Search.run``: runs each search compiled and, on a twin, in Python."""

    def __init__(self, skip_ahead: bool = True) -> None:
        self.real = _Search.run
        self.skip_ahead = skip_ahead
        self.searches = self.capped = self.found = self.leaves = 0

    def __call__(self, search: _Search) -> None:
        twin = _Search(
            search.state,
            search.op,
            search.seed,
            search.root,
            search.limits,
            search.verify,
            search.within,
        )
        search.skip_ahead = twin.skip_ahead = self.skip_ahead
        assert completion.supports_compiled(search)
        self.real(search)
        completion.COMPILED_SEARCH = False
        try:
            self.real(twin)
        finally:
            completion.COMPILED_SEARCH = True
        assert outcome(search) == outcome(twin)
        self.searches += 1
        self.capped += search.capped
        self.found += search.best is not None
        self.leaves += search.checks


@pytest.fixture
def twin(monkeypatch: pytest.MonkeyPatch) -> Twin:
    out = Twin()
    monkeypatch.setattr(_Search, "run", lambda self: out(self))
    return out


def probes(category: str, n_states: int, n_seeds: int, seed: int = 0):  # type: ignore[no-untyped-def]
    """The instance's compound steps, then every compound op from a few creased seeds
    (both sides) at a few of its states."""
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    cases = [
        (s, a) for s, a in zip(inst.states, inst.actions, strict=False) if a.op.value in COMPOUND
    ]
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(inst.states), min(n_states, len(inst.states)), replace=False)
    for k in sorted(picks.tolist()):
        state = inst.states[k]
        creased = np.flatnonzero(state.rho > 0)
        if not len(creased) or not state.is_flat:
            continue
        for e in rng.choice(creased, min(n_seeds, len(creased)), replace=False).tolist():
            for op in COMPOUND:
                side = ("left", "right")[int(rng.integers(2))]
                cases.append((state, FoldAction.make(op, edge=e, side=side, scope="all")))
    return cases


def run_cases(cases, limits: SearchLimits | None = None) -> None:  # type: ignore[no-untyped-def]
    for state, action in cases:
        completion.clear_caches()
        complete(state, int(action.edge), action.op, action.side, limits=limits)


@pytest.mark.parametrize(
    "category",
    # the stag beetle's CP has 85 vertices: two words per vertex set in the kernel
    ["crane", "flapping_bird", "twist_tessellation", "miura_ori", "pinwheel", "stag_beetle"],
)
def test_equals_python_on_expert_steps_and_probes(category: str, twin: Twin) -> None:
    run_cases(probes(category, n_states=4, n_seeds=3))
    assert twin.searches >= 10
    assert twin.found > 0 and twin.found < twin.searches


def test_equals_python_under_small_caps(twin: Twin) -> None:
    cases = probes("crane", n_states=5, n_seeds=3, seed=1)
    for limits in (
        SearchLimits(nodes=300),
        SearchLimits(nodes=3_000),
        SearchLimits(checks=1),
        SearchLimits(vertex_options=20),
    ):
        run_cases(cases, limits)
    assert twin.capped > 20  # every kind of cap fell somewhere
    assert twin.found > 0


def test_equals_python_without_the_skip(monkeypatch: pytest.MonkeyPatch) -> None:
    out = Twin(skip_ahead=False)
    monkeypatch.setattr(_Search, "run", lambda self: out(self))
    run_cases(probes("crane", n_states=3, n_seeds=2, seed=2), SearchLimits(nodes=5_000))
    assert out.searches >= 10 and out.capped > 0


def test_level0_steps_equal_with_and_without_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """The whole step (completion, reduction, refold) through Level0Sim, both ways."""
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category="stag_beetle", split="train")[0])
    sim = Level0Sim()
    for state, action in zip(inst.states, inst.actions, strict=False):
        if action.op.value not in COMPOUND:
            continue
        completion.clear_caches()
        a = sim.step(inst.cp, state, action)
        monkeypatch.setattr(completion, "COMPILED_SEARCH", False)
        completion.clear_caches()
        b = sim.step(inst.cp, state, action)
        monkeypatch.setattr(completion, "COMPILED_SEARCH", True)
        assert a.valid and b.valid
        assert a.next_state.alpha.tobytes() == b.next_state.alpha.tobytes()
        assert np.array_equal(a.next_state.pairs, b.next_state.pairs)
        assert np.array_equal(a.next_state.above, b.next_state.above)


def test_every_signature_needs_two_lines() -> None:
    """``completion._change`` stops counting lines at two and gives up below two: exact
    only while no signature accepts a change on fewer lines (and, for the bound to mean
    something, each accepts some change on exactly two)."""
    from fold_env.sim.completion import _MIN_LINES, SIGNATURES, Change

    def shapes(lines: int) -> list[Change]:
        return [
            Change(f, u, x, lines, share)
            for f in ((), (1,), (1, 2, 3))
            for u in ((), (4,))
            for x in ((), (5,))
            for share in (False, True)
        ]

    for op, accepts in SIGNATURES.items():
        assert not any(accepts(c) for c in shapes(_MIN_LINES - 1)), op
        assert any(accepts(c) for c in shapes(_MIN_LINES)), op


def _domains_by_edge(state, precreased_only: bool):  # type: ignore[no-untyped-def]
    """Each edge's domain and costs computed on its own, as ``_Search`` did before edges
    alike shared one computation (the module docstring's steps 1 and 2)."""
    from fold_env.sim.completion import _dist, _zval

    cp = state.cp
    domain, cost = [], []
    for e in range(cp.n_edges):
        a, z0 = float(state.alpha[e]), str(cp.edges_assignment[e])
        zv = _zval(z0)
        if cp.edges_is_boundary[e] or z0 == "B":
            dom: tuple[float, ...] = (a,)
        elif state.rho[e] > 0:
            dom = (-180.0, 0.0, 180.0)
        elif precreased_only or zv is None or zv == 0.0:
            dom = (a,)
        else:
            dom = (a, zv) if a != zv else (a,)
        c = {x: _dist(x, zv) - _dist(a, zv) for x in dom}
        domain.append(tuple(sorted(dom, key=lambda x, c=c, a=a: (c[x], x != a, x))))
        cost.append(c)
    return domain, cost


def test_domains_equal_per_edge_and_are_memoized() -> None:
    """Values, domains and costs of the memoized, shared computation equal the per-edge
    one, signs of zeros included (a -0.0 is carried into the result's alpha), and a
    second search on the same state reuses them."""
    import struct

    from fold_env.sim.completion import _domains
    from fold_env.tasks import get_instance, list_instances

    def bits(domain):  # type: ignore[no-untyped-def]
        return [tuple(struct.pack("d", x) for x in dom) for dom in domain]

    inst = get_instance(list_instances(category="crane", split="train")[0])
    for state in inst.states[::3]:
        for flag in (False, True):
            completion.clear_caches()
            alpha, domain, cost, neg, _ = got = _domains(state, flag)
            ref_domain, ref_cost = _domains_by_edge(state, flag)
            assert bits(domain) == bits(ref_domain) and cost == ref_cost
            assert neg == [min(0, min(c.values())) for c in ref_cost]
            assert struct.pack(f"{len(alpha)}d", *alpha) == state.alpha.tobytes()
            assert _domains(state, flag) is got  # memoized
    assert len(inst.states[::3]) >= 5
