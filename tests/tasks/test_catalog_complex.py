"""Complex-tier OrigamiCode categories: every setting folds validly in line mode, the
reference settings reproduce the reference crease patterns, settings give distinct crease
patterns, and the symmetries map valid programs to valid programs.

Line-mode runs are shared between tests (one replay per setting and symmetry). Programs
with a ``collapse`` step cannot be grounded as token actions until the token compound ops
land, so only that check is an expected failure.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest
from catalog_helpers import cp_key, final_cp

from fold_env.cp import canonicalize, load
from fold_env.cp.canonical import apply_symmetry
from fold_env.sim.program import ProgramRun, run_line_program
from fold_env.tasks.build import build_instance, setting_key
from fold_env.tasks.catalog import crane, long_tail_bird, twist_tessellation
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program
from fold_env.tasks.types import Category

REFERENCE = Path(__file__).parent.parent / "reference_models"
CATEGORIES: dict[str, Category] = {
    c.CATEGORY.name: c.CATEGORY for c in (crane, twist_tessellation, long_tail_bird)
}


@cache
def replay(name: str, key: str, symmetry: str = "identity") -> ProgramRun:
    cat = CATEGORIES[name]
    setting = next(s for s in cat.settings() if setting_key(s) == key)
    return run_line_program(transform_program(cat.program(setting), symmetry))


def all_cases() -> list[tuple[str, str]]:
    return [(n, setting_key(s)) for n, c in CATEGORIES.items() for s in c.settings()]


@pytest.mark.parametrize(("name", "key"), all_cases())
def test_every_setting_folds_validly(name: str, key: str) -> None:
    run = replay(name, key)
    k = run.failed_step
    assert run.valid, (k, run.results[k].reason, run.results[k].info["attribution"])
    assert any(
        step.op == "collapse"
        for step in CATEGORIES[name].program(
            next(s for s in CATEGORIES[name].settings() if setting_key(s) == key)
        )
    )


@pytest.mark.parametrize("name", sorted(CATEGORIES))
def test_settings_give_distinct_crease_patterns(name: str) -> None:
    keys = [
        cp_key(final_cp(replay(name, setting_key(s)).final)) for s in CATEGORIES[name].settings()
    ]
    assert len(set(keys)) == len(keys)


@pytest.mark.parametrize("name", sorted(CATEGORIES))
def test_settings_count_and_ood_share(name: str) -> None:
    cat = CATEGORIES[name]
    settings = cat.settings()
    share = sum(cat.is_ood(s) for s in settings) / len(settings)
    assert 12 <= len(settings) <= 48 and 0.1 <= share <= 0.5
    assert cat.tier == "complex" and cat.source and cat.ood_doc


# A sample of symmetries: each non-identity symmetry once per category, on settings spread
# over the product (including an OOD one).
def symmetry_cases() -> list[tuple[str, str, str]]:
    out = []
    for name, cat in CATEGORIES.items():
        settings = cat.settings()
        for k, g in enumerate(SYMMETRY_NAMES[1:]):
            s = settings[(k * 7 + 3) % len(settings)]
            out.append((name, setting_key(s), g))
    return out


@pytest.mark.parametrize(("name", "key", "symmetry"), symmetry_cases())
def test_symmetric_programs_fold_the_mapped_crease_pattern(
    name: str, key: str, symmetry: str
) -> None:
    run = replay(name, key, symmetry)
    assert run.valid, (run.failed_step, symmetry)
    # The mapped program's CP is the identity CP mapped by the symmetry (same creases).
    mapped = apply_symmetry(final_cp(replay(name, key).final), symmetry)
    assert cp_key(final_cp(run.final)) == cp_key(mapped)


def test_crane_reference_setting_reproduces_the_reference_crane() -> None:
    ref = {"neck": crane.Q_REF, "tail": crane.Q_REF, "head": crane.HEAD_REF}
    run = replay("crane", setting_key(ref))
    ref_cp = load(REFERENCE / "crane.fold")
    assert run.valid and run.final.cp.n_faces == ref_cp.n_faces == 72
    ca, cb = canonicalize(final_cp(run.final))[0], canonicalize(ref_cp)[0]
    assert ca.n_edges == cb.n_edges
    assert np.allclose(ca.vertices_coords, cb.vertices_coords, atol=1e-9)
    assert np.array_equal(ca.edges_vertices, cb.edges_vertices)
    assert np.array_equal(ca.edges_assignment, cb.edges_assignment)


def test_single_classic_twist_has_the_reference_creases() -> None:
    # models.md I8: diamond V, radial rays V, tangential rays M; 12 folded segments.
    segs = twist_tessellation.twist_segments(1, 1, 0.25)
    want = {
        frozenset(((0.5, 0.25), (0.75, 0.5))): "V",
        frozenset(((0.75, 0.5), (1.0, 0.5))): "V",
        frozenset(((0.75, 0.5), (0.75, 1.0))): "M",
        frozenset(((0.5, 0.75), (0.0, 0.75))): "M",
        frozenset(((0.25, 0.5), (0.25, 0.0))): "M",
        frozenset(((0.5, 0.25), (1.0, 0.25))): "M",
    }
    got = {frozenset((p, q)): z for p, q, z in segs}
    assert len(segs) == 12 and all(got[k] == z for k, z in want.items())
    # The tessellation has no single-twist layout (that sheet is square_twist's); two
    # twists side by side fold with both senses.
    s = replay("twist_tessellation", "layout=2x1,r=0.25").final
    folded = s.z[~s.cp.edges_is_boundary]
    assert sorted(set(folded.tolist()) - {"F"}) == ["M", "V"]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CATEGORIES))
def test_build_instance_grounds_the_reference_setting(name: str) -> None:
    cat = CATEGORIES[name]
    inst = build_instance(cat, cat.settings()[0], "identity")
    assert inst.n_steps > 0 and inst.ood is cat.is_ood(cat.settings()[0])
