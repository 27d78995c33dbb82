"""Complex-tier OrigamiCode categories, second batch: the traditional frog (frog base +
narrowing) and the stag beetle (bird base: mandibles, hooks, wings down as the body).
The frog is pending (its builds are strict expected failures, the rest runs).

Every setting folds validly in line mode, the frog base reproduces models.md §1b's frog
base crease for crease, the stag beetle's flat shape has its mandibles on either side of
the body, settings give distinct crease patterns, and a sample of symmetries maps valid programs to valid programs
folding the mapped pattern. The frog's base is replayed once per symmetry and each
setting's tail runs from it.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from catalog_helpers import cp_key, final_cp

from fold_env.cp.canonical import apply_symmetry
from fold_env.sim.program import ProgramRun, run_line_program
from fold_env.sim.state import FoldState
from fold_env.tasks.build import TaskBuildError, build_instance, setting_key
from fold_env.tasks.catalog import stag_beetle, traditional_frog
from fold_env.tasks.catalog._bases import FROG_BASE
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program
from fold_env.tasks.types import Category

CATEGORIES: dict[str, Category] = {
    c.CATEGORY.name: c.CATEGORY for c in (traditional_frog, stag_beetle)
}

R, H = np.sqrt(2) / 4, 0.5
# models.md §1b, frog base (Rabbit Ear bases/frog.fold, checked there by a layer solver):
# maximal crease runs, 20 M, 11 V, 1 F.
FROG_REF = (
    ("V", (0, R), (H - R, R)),
    ("V", (0, H), (1, H)),
    ("V", (0, 1 - R), (H - R, 1 - R)),
    ("V", (0, 1), (1, 0)),
    ("V", (R, 0), (R, H - R)),
    ("V", (R, 1), (R, R + H)),
    ("V", (H, 0), (H, 1)),
    ("V", (1 - R, 0), (1 - R, H - R)),
    ("V", (1 - R, 1), (1 - R, R + H)),
    ("V", (1, R), (R + H, R)),
    ("V", (1, 1 - R), (R + H, 1 - R)),
    ("M", (0, 0), (H - R, R)),
    ("M", (0, 0), (R, H - R)),
    ("M", (0, H), (H - R, R)),
    ("M", (0, H), (H - R, 1 - R)),
    ("M", (0, 1), (R, R + H)),
    ("M", (0, 1), (H - R, 1 - R)),
    ("M", (H, 0), (1 - R, H - R)),
    ("M", (H, 0), (R, H - R)),
    ("M", (H, 1), (R, R + H)),
    ("M", (H, 1), (1 - R, R + H)),
    ("M", (1 - R, H - R), (R, R + H)),
    ("M", (1 - R, R + H), (R, H - R)),
    ("M", (R + H, R), (H - R, 1 - R)),
    ("M", (R + H, 1 - R), (H - R, R)),
    ("M", (1, 0), (R + H, R)),
    ("M", (1, 0), (1 - R, H - R)),
    ("M", (1, H), (R + H, 1 - R)),
    ("M", (1, H), (R + H, R)),
    ("M", (1, 1), (1 - R, R + H)),
    ("M", (1, 1), (R + H, 1 - R)),
    ("F", (0, 0), (1, 1)),
)


@cache
def frog_base(symmetry: str) -> ProgramRun:
    return run_line_program(transform_program(list(FROG_BASE), symmetry))


@cache
def replay(name: str, key: str, symmetry: str = "identity") -> ProgramRun:
    cat = CATEGORIES[name]
    setting = next(s for s in cat.settings() if setting_key(s) == key)
    prog = transform_program(cat.program(setting), symmetry)
    if name == "traditional_frog":  # the shared base once, then this setting's tail
        base = frog_base(symmetry)
        assert base.valid
        tail = run_line_program(prog[len(FROG_BASE) :], start=base.final)
        return ProgramRun(
            states=[*base.states, *tail.states[1:]], results=[*base.results, *tail.results]
        )
    return run_line_program(prog)


def all_cases() -> list[tuple[str, str]]:
    return [(n, setting_key(s)) for n, c in CATEGORIES.items() for s in c.settings()]


@pytest.mark.parametrize(("name", "key"), all_cases())
def test_every_setting_folds_validly(name: str, key: str) -> None:
    run = replay(name, key)
    k = run.failed_step
    assert run.valid, (k, run.results[k].reason, run.results[k].info["attribution"])
    setting = next(s for s in CATEGORIES[name].settings() if setting_key(s) == key)
    assert any(step.op == "collapse" for step in CATEGORIES[name].program(setting))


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
    assert 24 <= len(settings) <= 48 and 0.1 <= share <= 0.5
    assert cat.tier == "complex" and cat.source and cat.ood_doc


def symmetry_cases() -> list[object]:
    out = []
    for name, cat in CATEGORIES.items():
        settings = cat.settings()
        for k, g in enumerate(SYMMETRY_NAMES[1:]):
            s = settings[(k * 7 + 3) % len(settings)]
            case = (name, setting_key(s), g)
            out.append(case)
    return out


@pytest.mark.parametrize(("name", "key", "symmetry"), symmetry_cases())
def test_symmetric_programs_fold_the_mapped_crease_pattern(
    name: str, key: str, symmetry: str
) -> None:
    run = replay(name, key, symmetry)
    assert run.valid, (run.failed_step, symmetry)
    mapped = apply_symmetry(final_cp(replay(name, key).final), symmetry)
    assert cp_key(final_cp(run.final)) == cp_key(mapped)


def _on(p: np.ndarray, q: np.ndarray, a: tuple, b: tuple) -> bool:
    a_, b_ = np.asarray(a, float), np.asarray(b, float)
    d = b_ - a_
    length = float(np.hypot(*d))
    u = d / length
    n = np.array([-u[1], u[0]])
    tp, tq = (p - a_) @ u, (q - a_) @ u
    return (
        abs((p - a_) @ n) <= 1e-9
        and abs((q - a_) @ n) <= 1e-9
        and min(tp, tq) >= -1e-9
        and max(tp, tq) <= length + 1e-9
    )


def test_frog_base_reproduces_the_reference_crease_for_crease() -> None:
    run = frog_base("identity")
    assert run.valid
    st = run.final
    cp = st.cp
    covered = np.zeros(len(FROG_REF))
    for e in np.flatnonzero(~cp.edges_is_boundary):
        p, q = cp.vertices_coords[cp.edges_vertices[e]]
        refs = [i for i, (_, a, b) in enumerate(FROG_REF) if _on(p, q, a, b)]
        z = st.z[e]
        if z in ("M", "V"):  # every folded crease is a reference crease of that label
            assert refs and FROG_REF[refs[0]][0] == z, (z, p, q)
        else:  # leftover precreases lie off the reference's folded creases
            assert not refs or FROG_REF[refs[0]][0] == "F", (p, q)
        if refs and FROG_REF[refs[0]][0] == z:
            covered[refs[0]] += float(np.hypot(*(q - p)))
    lengths = [np.hypot(*np.subtract(b, a)) for _, a, b in FROG_REF]
    assert np.allclose(covered, lengths, atol=1e-9)  # and every reference run is there


def _folded_at(state: FoldState, p: tuple[float, float]) -> np.ndarray:
    """Where the paper vertex at ``p`` lies in the flat folded state."""
    d = np.hypot(*(state.cp.vertices_coords - np.asarray(p, float)).T)
    assert d.min() < 1e-9
    return state.vertices_folded[int(np.argmin(d))]


def test_stag_beetle_mandibles_spread_on_either_side_of_the_body() -> None:
    # Seen flat: both wings' tips (paper (0, 0), (1, 1)) meet at the body's end; the
    # mandibles' (hooked) tips, paper (1, 0) and (0, 1), are mirror images across the axis
    # from there through the head (the paper centre), over 0.1 off it, and more than 0.3 of
    # the way from the body's end to the head.
    for s in stag_beetle.CATEGORY.settings():
        st = replay("stag_beetle", setting_key(s)).final
        end, end2, head, m1, m2 = (
            _folded_at(st, p) for p in ((0, 0), (1, 1), (0.5, 0.5), (1, 0), (0, 1))
        )
        assert np.allclose(end, end2, atol=1e-9)
        length = float(np.linalg.norm(head - end))
        axis = (head - end) / length
        normal = np.array([-axis[1], axis[0]])
        (a1, n1), (a2, n2) = (((m - end) @ axis, (m - head) @ normal) for m in (m1, m2))
        assert abs(a1 - a2) < 1e-9 and abs(n1 + n2) < 1e-9
        assert abs(n1) > 0.1 and a1 > 0.3 * length


#: Pending categories (fold_env.tasks.registry.PENDING_MODULES): their builds are strict
#: expected failures, with the step where grounding stops.
_BUILD_PENDING = {
    # docs/design/compound-completion.md, "Limits": on the frog base's final CP the
    # preliminary base is not the minimal-change completion of any seed (its midlines end
    # V, the preliminary base folds them M), and the centre vertex (16 edges) is past the
    # search's per-vertex cap.
    "traditional_frog": "the preliminary-base collapse (step 9) has no token grounding on "
    "the frog base's final CP",
}


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        pytest.param(
            n, marks=pytest.mark.xfail(strict=True, raises=TaskBuildError, reason=_BUILD_PENDING[n])
        )
        if n in _BUILD_PENDING
        else n
        for n in sorted(CATEGORIES)
    ],
)
def test_build_instance_grounds_the_reference_and_an_ood_setting(name: str) -> None:
    cat = CATEGORIES[name]
    ood = next(s for s in cat.settings() if cat.is_ood(s))
    for s in (cat.settings()[0], ood):
        inst = build_instance(cat, s, "identity")
        assert inst.n_steps > 0 and inst.ood is cat.is_ood(s)
