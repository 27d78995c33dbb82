"""OrigamiCode intermediate tier, second batch: the lily verifies under Level-0.

Its metadata and setting counts; the frog base it starts from folds models.md §1b's
verified crease pattern (every M and V crease); every setting at the identity runs valid
in line mode with distinct final crease patterns (the frog base and narrowing, shared by
the settings with the same ``narrow``, is run once and the rest replayed from its state); a
sample of the other symmetries runs valid (all of them under ``-m slow``); the reference
setting's build (line replay + grounding) is a strict expected failure: lily is pending.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from catalog_helpers import SIM, cp_key, creases, final_cp, run_valid, same_lines
from shapely import MultiLineString

from fold_env.sim.state import FoldState
from fold_env.tasks.build import TaskBuildError, build_instance
from fold_env.tasks.catalog._bases import FROG_BASE
from fold_env.tasks.catalog.lily import CATEGORY as LILY
from fold_env.tasks.catalog.lily import H, stem_program
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program

R4 = float(np.sqrt(2)) / 4


@cache
def stem_state(narrow: int, symmetry: str) -> tuple[int, FoldState]:
    """The frog base and narrowing for ``narrow``, run once: (its length, its final state)."""
    steps = transform_program(stem_program(narrow), symmetry)
    return len(steps), run_valid(steps, f"lily stem narrow={narrow} {symmetry}").final


def run_setting(setting: dict, symmetry: str) -> FoldState:  # type: ignore[type-arg]
    prog = transform_program(LILY.program(setting), symmetry)
    k, start = stem_state(int(setting["narrow"]), symmetry)
    # the setting's program starts with the stem program: replay only what follows it
    assert prog[:k] == transform_program(stem_program(int(setting["narrow"])), symmetry)
    return run_valid(list(prog[k:]), f"lily {setting} {symmetry}", start=start).final


def test_lily_metadata() -> None:
    assert LILY.name == "lily" and LILY.tier == "intermediate" and LILY.final == "flat"
    assert LILY.source.strip() and LILY.ood_doc.strip()
    settings = LILY.settings()
    assert 24 <= len(settings) <= 36, len(settings)
    share = sum(LILY.is_ood(s) for s in settings) / len(settings)
    assert 0.15 <= share <= 0.25, share
    for p in LILY.params:
        assert set(p.words) <= set(p.all_values), p.name
    assert LILY.params[0].values[0] == H


def test_frog_base_is_the_models_md_base() -> None:
    """models.md §1b's frog base: 11 V and 20 M maximal creases (F: the diagonal and the
    precreases' unfolded remainders)."""
    s = run_valid(list(FROG_BASE), "frog base").final
    a, b = 0.5 - R4, 0.5 + R4  # ½ − √2/4, ½ + √2/4
    v = [
        ((0, R4), (a, R4)),
        ((0, 0.5), (1, 0.5)),
        ((0, 1 - R4), (a, 1 - R4)),
        ((0, 1), (1, 0)),
        ((R4, 0), (R4, a)),
        ((R4, 1), (R4, b)),
        ((0.5, 0), (0.5, 1)),
        ((1 - R4, 0), (1 - R4, a)),
        ((1 - R4, 1), (1 - R4, b)),
        ((1, R4), (b, R4)),
        ((1, 1 - R4), (b, 1 - R4)),
    ]
    m = [
        ((0, 0), (a, R4)),
        ((0, 0), (R4, a)),
        ((0, 0.5), (a, R4)),
        ((0, 0.5), (a, 1 - R4)),
        ((0, 1), (R4, b)),
        ((0, 1), (a, 1 - R4)),
        ((0.5, 0), (1 - R4, a)),
        ((0.5, 0), (R4, a)),
        ((0.5, 1), (R4, b)),
        ((0.5, 1), (1 - R4, b)),
        ((1 - R4, a), (R4, b)),
        ((1 - R4, b), (R4, a)),
        ((b, R4), (a, 1 - R4)),
        ((b, 1 - R4), (a, R4)),
        ((1, 0), (b, R4)),
        ((1, 0), (1 - R4, a)),
        ((1, 0.5), (b, 1 - R4)),
        ((1, 0.5), (b, R4)),
        ((1, 1), (1 - R4, b)),
        ((1, 1), (b, 1 - R4)),
    ]
    assert same_lines(creases(s, "V"), v)
    assert same_lines(creases(s, "M"), m)
    assert creases(s, "F").contains(MultiLineString([[(0, 0), (1, 1)]]))


def test_every_setting_folds_to_a_distinct_crease_pattern() -> None:
    keys: dict = {}  # type: ignore[type-arg]
    for s in LILY.settings():
        keys.setdefault(cp_key(final_cp(run_setting(s, "identity"))), []).append(s)
    dupes = [v for v in keys.values() if len(v) > 1]
    assert not dupes, dupes


def test_lily_is_narrowed_and_its_petals_are_down() -> None:
    """The reference lily's outline: the stem tip (paper centre) and all four petal tips
    lie on the axis, the petals folded down to 2H from the hinge side; the narrowed model
    is at most tan 11.25°·(distance) wide, i.e. much narrower than the frog base."""
    ref = {"petal": H, "narrow": 4, "petals": 4}
    st = run_setting(ref, "identity")
    from fold_env.sim.program import folded_image

    c = folded_image(st, (0.5, 0.5))
    tips = [folded_image(st, p) for p in ((0, 0), (1, 0), (1, 1), (0, 1))]
    for t in tips:
        assert np.allclose(t, tips[0], atol=1e-9)  # all four petals land together
    span = st.vertices_view.max(0) - st.vertices_view.min(0)
    axis = (tips[0] - c) / np.linalg.norm(tips[0] - c)
    width = float(np.ptp(st.vertices_view @ np.array([-axis[1], axis[0]])))
    base_len = np.sqrt(2) / 2
    assert np.linalg.norm(tips[0] - c) == pytest.approx(base_len - 2 * H, abs=1e-9)
    # the frog base is 2·tan 22.5°·(√2/4) ≈ 0.29 wide; narrowed, the widest point is 2H·tan 22.5°
    assert width == pytest.approx(2 * H * np.tan(np.pi / 8), abs=1e-9) and span.min() < 0.2


@pytest.mark.parametrize(("k", "g"), [(0, "rot90"), (13, "flip_diag"), (23, "flip_y")])
def test_sampled_symmetries_fold(k: int, g: str) -> None:
    run_setting(LILY.settings()[k], g)


@pytest.mark.slow
@pytest.mark.parametrize("g", SYMMETRY_NAMES[1:])
def test_every_setting_and_symmetry_folds(g: str) -> None:
    for s in LILY.settings():
        run_setting(s, g)


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    raises=TaskBuildError,
    reason="pending: grounding fails at step 17 (the preliminary-base collapse): on the final "
    "CP it is not the least-cost completion of any seed (the frog base's midlines end V, "
    "tests/sim/test_grounding_cases.py), and the centre vertex (32 edges) is past the "
    "completion search's per-vertex cap",
)
def test_build_reference_instance() -> None:
    ref = {"petal": H, "narrow": 4, "petals": 4}
    inst = build_instance(LILY, ref, "identity", sim=SIM)
    assert inst.n_steps == len(inst.line_program) and not inst.ood
    assert cp_key(inst.cp) == cp_key(final_cp(run_setting(ref, "identity")))
