"""The flap region's compiled "paper in the way" closure against its reference
(``reference_flap_region.py``, the per-pair numpy code it replaced): every flap the
simulator asks for while it replays expert programs and plays random flap folds deep
into a model, and every seed, side and swing direction on some of the states reached,
give the same faces."""

from __future__ import annotations

import numpy as np
import pytest
from reference_flap_region import flap_region as reference_flap_region

from fold_env.sim import linefold
from fold_env.sim.actions import FoldAction, Op, Scope, Side
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.linefold import line_through, side_of_faces


class Spy:
    """Stands for ``linefold._flap_region``: compares each call with the reference."""

    def __init__(self) -> None:
        self.real = linefold._flap_region
        self.calls = 0
        self.grown = 0  # flaps the closure made larger than their seed's component

    def __call__(self, state, n, d, seed, **kw):  # type: ignore[no-untyped-def]
        got = self.real(state, n, d, seed, **kw)
        ref = reference_flap_region(state, n, d, seed, **kw)
        assert got.dtype == ref.dtype and np.array_equal(got, ref)
        self.calls += 1
        if kw["in_the_way"]:
            alone = self.real(state, n, d, seed, **{**kw, "in_the_way": False})
            self.grown += int(np.count_nonzero(got) > np.count_nonzero(alone))
        return got


@pytest.fixture
def spy(monkeypatch: pytest.MonkeyPatch) -> Spy:
    out = Spy()
    monkeypatch.setattr(linefold, "_flap_region", out)
    return out


def every_flap(state, spy: Spy) -> int:  # type: ignore[no-untyped-def]
    """Compare the flap of every crease's line, seed face and swing on ``state``."""
    cp, n_before = state.cp, spy.calls
    vf = state.vertices_folded
    for e in np.flatnonzero(~cp.edges_is_boundary).tolist():
        u, v = cp.edges_vertices[e]
        n, d = line_through(vf[u].tolist(), vf[v].tolist())
        sides = side_of_faces(state, n, d)
        for seed in cp.edges_faces[e].tolist():
            if seed < 0 or sides[0][seed] == 0:
                continue
            for towards in (1, -1):
                spy(
                    state,
                    np.asarray(n, dtype=float),
                    d,
                    seed,
                    moving_side=int(sides[0][seed]),
                    towards=towards,
                    in_the_way=True,
                    sides=sides,
                )
    return spy.calls - n_before


@pytest.mark.parametrize("category", ["crane", "fish", "twist_tessellation", "stag_beetle"])
def test_equals_reference_on_expert_programs(category: str, spy: Spy) -> None:
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    sim, state = Level0Sim(), inst.start
    for k, action in enumerate(inst.actions):
        r = sim.step(inst.cp, state, action)
        assert r.valid, (action, r.reason)
        state = r.next_state
        if k % 4 == 3 and state.is_flat:
            assert every_flap(state, spy) > 0
    assert spy.calls > 0


def test_equals_reference_in_random_flap_play(spy: Spy) -> None:
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category="crane", split="train")[0])
    cp, sim = inst.cp, Level0Sim()
    creases = np.flatnonzero(~cp.edges_is_boundary)
    rng = np.random.default_rng(7)
    valid = 0
    for _episode in range(6):
        state = inst.start
        for _ in range(40):
            act = FoldAction(
                op=(Op.VALLEY, Op.MOUNTAIN)[int(rng.integers(2))],
                edge=int(rng.choice(creases)),
                side=(Side.LEFT, Side.RIGHT)[int(rng.integers(2))],
                scope=Scope.FLAP,
                angle=180.0,
            )
            r = sim.step(cp, state, act)
            if r.valid:
                state, valid = r.next_state, valid + 1
        every_flap(state, spy)
    assert valid > 30
    # the closure did real work: some flaps grew by paper in the way
    assert spy.grown > 20, spy.grown
