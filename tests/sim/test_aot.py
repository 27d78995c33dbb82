"""The check's ahead-of-time compiled kernels (:mod:`fold_env.sim.aot`): the same bits as
numba's JIT, no numba in a process that only checks, stale modules ignored."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from conftest import FIXTURES

from fold_env.cp import load
from fold_env.sim import aot
from fold_env.sim.check import _check, check, settled_eps
from fold_env.sim.flat import flat_geometry
from fold_env.sim.kernels import ahead_of_time
from fold_env.sim.layers import LayerSolver, build_layer_problem

ROOT = Path(__file__).resolve().parents[2]
CRANE = ROOT / "fold_env" / "data" / "crane.fold"
FF = FIXTURES / "flat-folder"
CPS = [
    CRANE,
    FF / "002_traditional_Kabuto.fold",
    FF / "001_ku_Bad_Twist.fold",
    FF / "009_ku_Unassigned_Triangle_Pleat.fold",
    FF / "043_ku_Quad_Overlap.fold",
    FF / "025_lang_Golden_Weave.fold",
    FF / "250_juan_Velociraptor.fold",
]

needs_module = pytest.mark.skipif(
    not aot.available(), reason=f"no ahead-of-time module ({aot.status()})"
)


def _problem_and_result(path: Path):
    cp = load(path)
    geom = flat_geometry(cp, cp.folded_edges)
    orient = np.asarray(geom.faces_orientation, dtype=np.int64)
    eps, _, _ = settled_eps(geom.vertices_coords, cp.edges_vertices, cp.edges_faces, orient)
    problem = build_layer_problem(cp, geom, eps=eps)
    return problem, LayerSolver(problem).solve(count_limit=1000)


@needs_module
@pytest.mark.parametrize("path", CPS, ids=[p.name for p in CPS])
def test_copies_give_the_jits_bits(path: Path) -> None:
    jit_problem, jit_result = _problem_and_result(path)
    with ahead_of_time():
        aot_problem, aot_result = _problem_and_result(path)
    for f in fields(jit_problem):
        a, b = getattr(jit_problem, f.name), getattr(aot_problem, f.name)
        if f.name == "timings_ms":
            continue
        if f.name == "arrangement":
            for g in fields(a):
                x, y = getattr(a, g.name), getattr(b, g.name)
                assert np.array_equal(x, y) and np.asarray(x).dtype == np.asarray(y).dtype, g.name
        elif isinstance(a, np.ndarray):
            assert np.array_equal(a, b) and a.dtype == b.dtype, f.name
        else:
            assert a == b, f.name
    for key in ("satisfiable", "count", "limited", "components", "reason", "faces", "edges"):
        assert getattr(jit_result, key) == getattr(aot_result, key), key
    if jit_result.orders is not None:
        assert np.array_equal(jit_result.orders, aot_result.orders)


@needs_module
@pytest.mark.parametrize("path", CPS[:4], ids=[p.name for p in CPS[:4]])
def test_check_reports_agree(path: Path) -> None:
    cp = load(path)
    jit = _check(cp, True, 10_000, None).to_dict()
    copy = check(cp, count_layer_orders=True).to_dict()
    jit.pop("timings_ms"), copy.pop("timings_ms")
    assert jit == copy


@needs_module
def test_a_check_process_never_imports_numba_or_scipy() -> None:
    code = (
        "import sys, fold_env; from fold_env.cp import load; "
        f"r = fold_env.check(load({str(CRANE)!r}), count_layer_orders=True); "
        "print(r.layer_orders, sorted(m for m in ('numba', 'scipy', 'gymnasium', 'torch') "
        "if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.split("\n")[0] == "5 []"


@needs_module
def test_arguments_of_other_types_go_to_the_jit() -> None:
    from fold_env.sim.arrangement import _merge_points

    copy = aot.ahead_of_time_copy(_merge_points)
    assert copy is not None
    v = np.ascontiguousarray(load(CRANE).vertices_coords)
    e = np.ascontiguousarray(load(CRANE).edges_vertices)
    ref = copy(v, e, 1e-9)
    # an int32 edge array matches no copy (passing it would make the copy convert it, or
    # worse): numba's JIT takes it, and agrees
    for x, y in zip(ref, copy(v, e.astype(np.int32), 1e-9), strict=True):
        assert np.array_equal(x, y)


def test_a_stale_module_is_ignored(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / aot.MANIFEST).write_text(
        json.dumps({"file": "x.so", "source_hash": "0" * 64, "versions": {}, "exports": []})
    )
    monkeypatch.setenv("L2F_AOT_DIR", str(tmp_path))
    monkeypatch.delenv("L2F_NO_AOT", raising=False)
    monkeypatch.setattr(aot, "_TABLE", None)
    monkeypatch.setattr(aot, "_COPIES", {})
    monkeypatch.setattr(aot, "_STATUS", "not loaded")
    assert aot.available() is False
    assert aot.status().startswith("stale")


def test_the_copies_can_be_turned_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("L2F_NO_AOT", "1")
    monkeypatch.setattr(aot, "_TABLE", None)
    monkeypatch.setattr(aot, "_COPIES", {})
    assert aot.available() is False and "disabled" in aot.status()
    r = check(load(FF / "002_traditional_Kabuto.fold"), count_layer_orders=True)
    assert r.layer_orders == 9  # numba's JIT, as before
