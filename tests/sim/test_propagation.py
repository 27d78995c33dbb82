"""The layer solver's compiled propagation (:func:`fold_env.sim.layers._propagate`)
against its numpy reference (``reference_propagation.py``): after every random decision
on the fixtures' layer problems, the same assigned variables in the same order, the same
values, codes and reasons, and the same conflicts; and the same solver results (orders,
counts, failure reasons and attribution) on the fixtures and the crane's expert states."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import FIXTURES
from reference_propagation import NumpyPropagationSolver

from fold_env.cp import canonicalize, load
from fold_env.sim.constraints import FOLDED, build_layer_problem
from fold_env.sim.flat import flat_geometry
from fold_env.sim.layers import LayerSolver, _ConflictError
from fold_env.sim.linefold import geometry_of, layer_assignment


def fixture_problems():  # type: ignore[no-untyped-def]
    out = []
    for path in sorted((FIXTURES / "flat-folder").glob("*.fold")):
        cp = canonicalize(load(path))[0]
        assign = cp.edges_assignment
        try:
            out.append(build_layer_problem(cp, flat_geometry(cp, np.isin(assign, FOLDED)), assign))
        except ValueError:
            continue
    return out


def _run(solver: LayerSolver, var: np.ndarray, value: np.ndarray):  # type: ignore[no-untyped-def]
    try:
        got = solver.propagate(solver._set(var, value))
        return ("ok", got.tolist())
    except _ConflictError as exc:
        return ("conflict", exc.constraints, exc.var)


def test_propagation_equals_numpy_after_random_decisions() -> None:
    rng = np.random.default_rng(11)
    outcomes = {"ok": 0, "conflict": 0}
    for problem in fixture_problems():
        for _ in range(20):
            fast, ref = LayerSolver(problem), NumpyPropagationSolver(problem)
            for _ in range(int(rng.integers(1, 6))):
                free = np.flatnonzero(ref.vals[: ref.n_vars] == 0)
                if len(free) == 0:
                    break
                var = rng.choice(free, size=min(len(free), int(rng.integers(1, 4))), replace=False)
                var = np.sort(var).astype(np.int64)
                value = rng.choice(np.array([-1, 1], dtype=np.int8), size=len(var))
                a, b = _run(fast, var, value), _run(ref, var, value)
                assert a == b
                for name in ("vals", "code", "reason"):
                    assert np.array_equal(getattr(fast, name), getattr(ref, name)), name
                outcomes[a[0]] += 1
                if a[0] == "conflict":
                    break
    assert outcomes["ok"] > 100 and outcomes["conflict"] > 20  # both kinds exercised


def _same_result(problem, **kw) -> None:  # type: ignore[no-untyped-def]
    a = LayerSolver(problem).solve(**kw)
    b = NumpyPropagationSolver(problem).solve(**kw)
    assert (a.satisfiable, a.count, a.limited, a.components, a.reason) == (
        b.satisfiable,
        b.count,
        b.limited,
        b.components,
        b.reason,
    )
    assert (a.faces, a.edges, a.conflict) == (b.faces, b.edges, b.conflict)
    assert (a.orders is None and b.orders is None) or np.array_equal(a.orders, b.orders)


def test_solver_results_equal_numpy_on_the_fixtures() -> None:
    for problem in fixture_problems():
        _same_result(problem, count_limit=200)


@pytest.mark.parametrize("category", ["crane", "waterbomb"])
def test_solver_results_equal_numpy_on_expert_states(category: str) -> None:
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    for state in inst.states:
        if state.open_fold is not None or not len(state.pairs):
            continue
        problem = build_layer_problem(state.cp, geometry_of(state), layer_assignment(state))
        fixed = {
            (int(i), int(j)): int(a) for (i, j), a in zip(state.pairs, state.above, strict=True)
        }
        _same_result(problem, count_limit=1)
        _same_result(problem, count_limit=1, fixed=fixed)
