"""The compiled overlap arrangement (:mod:`fold_env.sim.arrangement`) and layer-problem
constraints (:func:`fold_env.sim.constraints.build_layer_problem`) against their numpy
references (``reference_arrangement.py``, ``reference_layer_problem.py``): every field,
bit for bit, on every layer problem the simulator builds while it replays expert programs
(each simple fold forced through the full rebuild, compound and reverse folds with their
completion searches, failed candidates included), on the fixture crease patterns, and on
perturbed inputs (near-coincident points and segments, the eps cases)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import FIXTURES
from reference_arrangement import _cells_faces
from reference_arrangement import build_arrangement as numpy_build_arrangement
from reference_layer_problem import build_layer_problem as numpy_build_layer_problem

from fold_env.cp import canonicalize, load
from fold_env.sim import constraints
from fold_env.sim.arrangement import Arrangement, build_arrangement, faces_containing
from fold_env.sim.flat import flat_geometry
from fold_env.sim.level0 import Level0Sim

ROOT = Path(__file__).resolve().parents[2]
FIELDS = [f for f in Arrangement.__dataclass_fields__ if f != "eps"]


def assert_same(got: Arrangement, ref: Arrangement) -> None:
    for name in FIELDS:
        a, b = np.asarray(getattr(got, name)), np.asarray(getattr(ref, name))
        assert a.shape == b.shape, name
        # integer fields may differ in width only; floats must have the very bits
        if b.dtype.kind == "f":
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
        else:
            assert np.array_equal(a, b), name


PROBLEM_FIELDS = [f for f in constraints.LayerProblem.__dataclass_fields__ if f != "timings_ms"]


class Spy:
    """Stands for ``build_layer_problem`` in every module that calls it: compares each
    call's problem (and its arrangement), or its error, with the numpy reference."""

    def __init__(self) -> None:
        self.calls = 0
        self.errors = 0
        self.crossings = 0  # arrangements with more points than distinct folded vertices
        self.families: set[int] = set()

    def __call__(self, cp, geometry, assignment=None, **kw):  # type: ignore[no-untyped-def]
        try:
            ref = numpy_build_layer_problem(cp, geometry, assignment, **kw)
        except ValueError as exc:
            with pytest.raises(ValueError) as got_exc:
                constraints.build_layer_problem(cp, geometry, assignment, **kw)
            assert str(got_exc.value) == str(exc)
            self.errors += 1
            raise
        got = constraints.build_layer_problem(cp, geometry, assignment, **kw)
        for name in PROBLEM_FIELDS:
            a, b = getattr(got, name), getattr(ref, name)
            if name == "arrangement":
                assert_same(a, b)
            elif isinstance(b, np.ndarray):
                assert a.dtype == b.dtype and np.array_equal(a, b), name
            else:
                assert a == b, name
        self.calls += 1
        vf = np.round(geometry.vertices_coords, 9)
        self.crossings += len(got.arrangement.points) > len(np.unique(vf, axis=0))
        self.families |= set(got.kinds.tolist())
        return got


@pytest.fixture
def spy(monkeypatch: pytest.MonkeyPatch) -> Spy:
    import importlib

    out = Spy()
    for name in ("compound", "episode", "layers", "linefold", "reverse", "verify"):
        mod = importlib.import_module(f"fold_env.sim.{name}")
        if hasattr(mod, "build_layer_problem"):
            monkeypatch.setattr(mod, "build_layer_problem", out)
    return out


@pytest.mark.parametrize(
    ("category", "dense_keys"),
    [
        ("crane", None),
        ("crane", 0),  # every key lookup by sorted search instead of direct tables
        ("twist_tessellation", None),
        ("waterbomb", None),
        ("fish", None),
    ],
)
def test_equals_numpy_on_the_simulators_calls(
    category: str, dense_keys: int | None, spy: Spy, monkeypatch: pytest.MonkeyPatch
) -> None:
    if dense_keys is not None:
        monkeypatch.setattr(constraints, "DENSE_KEYS", dense_keys)
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    sim = Level0Sim(incremental=False)
    state = inst.start
    for action in inst.actions:
        r = sim.step(inst.cp, state, action)
        assert r.valid, (action, r.reason)
        state = r.next_state
    assert spy.calls >= len(inst.actions) // 2
    assert spy.families == {0, 1, 2, 3} or category != "crane"


@pytest.mark.parametrize("dense_keys", [None, 0])
def test_equals_numpy_on_the_fixture_checks(
    dense_keys: int | None, spy: Spy, monkeypatch: pytest.MonkeyPatch
) -> None:
    from fold_env.sim.layers import solve_layers

    if dense_keys is not None:
        monkeypatch.setattr(constraints, "DENSE_KEYS", dense_keys)

    for path in sorted((FIXTURES / "flat-folder").glob("*.fold")):
        cp = canonicalize(load(path))[0]
        try:
            solve_layers(cp, count_limit=1)
        except ValueError:
            pass  # compared, error message included, by the spy
    assert spy.calls >= 10
    assert spy.crossings > 0  # some folded states have crossing edge images
    # every crease of these is folded, so no tortilla-tortilla (two flat creases) arises
    assert spy.families == {0, 1, 3}


def test_equals_numpy_on_perturbed_inputs() -> None:
    """Random segments with points and segments put within, at and just past eps of each
    other: merges, endpoint splits, crossings, collinear overlaps."""
    rng = np.random.default_rng(7)
    eps = 1e-6
    n_cases = 0
    for _ in range(300):
        n = int(rng.integers(3, 12))
        grid = rng.integers(0, 4, size=(n, 2)) / 3.0  # coincident and collinear points
        jitter = rng.choice([0.0, 0.5 * eps, eps, 2 * eps], size=(n, 2))
        pts = grid + jitter * rng.choice([-1.0, 1.0], size=(n, 2))
        m = int(rng.integers(2, 3 * n))
        e = rng.integers(0, n, size=(m, 2))
        e = e[(np.round(grid[e[:, 0]], 9) != np.round(grid[e[:, 1]], 9)).any(axis=1)]
        if len(e) < 2:
            continue
        faces = ((0, 1, 2),)
        orient = np.ones(1, dtype=np.int64)
        ef = np.full((len(e), 2), -1, dtype=np.int64)
        try:
            ref = numpy_build_arrangement(pts, e, faces, orient, ef, eps=eps)
        except ValueError:
            with pytest.raises(ValueError, match="single point"):
                build_arrangement(pts, e, faces, orient, ef, eps=eps)
            continue
        assert_same(build_arrangement(pts, e, faces, orient, ef, eps=eps), ref)
        n_cases += 1
    assert n_cases > 200


def test_faces_containing_equals_numpy() -> None:
    cp = canonicalize(load(ROOT / "fold_env" / "data" / "crane.fold"))[0]
    rng = np.random.default_rng(2)
    pts = rng.uniform(-0.1, 1.1, size=(500, 2))
    got = faces_containing(pts, cp.vertices_coords, cp.faces_vertices)
    ref = _cells_faces(pts, cp.vertices_coords, cp.faces_vertices)
    assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    inside = (pts > 0).all(axis=1) & (pts < 1).all(axis=1)
    # every point on the paper lies in exactly one face (none falls on a crease here)
    assert (np.diff(got[0])[inside] == 1).all() and (np.diff(got[0])[~inside] == 0).all()


def test_same_error_on_inconsistent_geometry() -> None:
    """Creases labelled folded on the unfolded sheet: their faces do not overlap, so the
    unit constraints name faces that are no pair; both builders say which, alike."""
    cp = canonicalize(load(ROOT / "fold_env" / "data" / "crane.fold"))[0]
    geo = flat_geometry(cp, np.zeros(cp.n_edges, dtype=bool))
    with pytest.raises(ValueError, match="do not overlap") as ref:
        numpy_build_layer_problem(cp, geo, cp.edges_assignment)
    with pytest.raises(ValueError) as got:
        constraints.build_layer_problem(cp, geo, cp.edges_assignment)
    assert str(got.value) == str(ref.value)
