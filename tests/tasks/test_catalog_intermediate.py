"""OrigamiCode intermediate tier: every category's programs verify under Level-0.

For each category: its metadata and setting counts; every setting at the identity runs
valid in line mode with distinct final crease patterns; a sample of the other symmetries
runs valid too (all of them under ``-m slow``); the reference settings reproduce the
models.md crease patterns (bird base file, waterbomb/fish bases, square twist, Miura-ori
rule); instances build (replay + grounding to token actions, compound steps included);
the fish's two rabbit ears ground as two token actions.
"""

from __future__ import annotations

from importlib import import_module
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from catalog_helpers import SIM, cp_key, creases, final_cp, run_valid, same_lines
from shapely import MultiLineString

from fold_env.cp import canonicalize, load
from fold_env.sim.program import run_line_program
from fold_env.tasks.build import build_instance
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program
from fold_env.tasks.types import Category

REFERENCE = Path(__file__).parent.parent / "reference_models"
MODULES = (
    "waterbomb",
    "flapping_bird",
    "fish",
    "masu_box",
    "square_twist",
    "miura_ori",
    "box_pleat_relief",
)
R2 = float(np.sqrt(2))


def category(name: str) -> Category:
    return import_module(f"fold_env.tasks.catalog.{name}").CATEGORY


# ----------------------------------------------------------------------------- metadata
@pytest.mark.parametrize("name", MODULES)
def test_category_metadata(name: str) -> None:
    cat = category(name)
    assert cat.name == name and cat.tier == "intermediate" and cat.final == "flat"
    assert cat.source.strip() and cat.ood_doc.strip()
    settings = cat.settings()
    assert 24 <= len(settings) <= 48, len(settings)
    share = sum(cat.is_ood(s) for s in settings) / len(settings)
    assert 0.1 <= share <= 0.5, share
    for p in cat.params:  # every phrase belongs to a value of its parameter
        assert set(p.words) <= set(p.all_values), p.name


# ----------------------------------------------------------------------------- validity
@pytest.mark.parametrize("name", MODULES)
def test_every_setting_folds_to_a_distinct_crease_pattern(name: str) -> None:
    cat = category(name)
    keys = {}
    for s in cat.settings():
        run = run_valid(cat.program(s), f"{name} {s}")
        keys.setdefault(cp_key(final_cp(run.final)), []).append(s)
    dupes = [v for v in keys.values() if len(v) > 1]
    assert not dupes, dupes


@pytest.mark.parametrize("name", MODULES)
def test_sampled_symmetries_fold(name: str) -> None:
    cat = category(name)
    settings = cat.settings()
    others = SYMMETRY_NAMES[1:]
    # Spread over the settings and the symmetries: setting k gets symmetry k·3 mod 7.
    for k in (0, len(settings) // 2, len(settings) - 1):
        g = others[(3 * k) % len(others)]
        run_valid(transform_program(cat.program(settings[k]), g), f"{name} {settings[k]} {g}")


@pytest.mark.slow
@pytest.mark.parametrize("name", MODULES)
def test_every_setting_and_symmetry_folds(name: str) -> None:
    cat = category(name)
    for s in cat.settings():
        prog = cat.program(s)
        for g in SYMMETRY_NAMES[1:]:
            run_valid(transform_program(prog, g), f"{name} {s} {g}")


# ----------------------------------------------------------------------------- references
def test_flapping_bird_starts_from_the_reference_bird_base() -> None:
    from fold_env.tasks.catalog.flapping_bird import BIRD_BASE

    run = run_valid(list(BIRD_BASE), "bird base")
    ref = canonicalize(load(REFERENCE / "bird_base.fold"))[0]
    got = canonicalize(final_cp(run.final))[0]
    assert got.n_vertices == ref.n_vertices and got.n_edges == ref.n_edges
    assert np.allclose(got.vertices_coords, ref.vertices_coords, atol=1e-9)
    assert np.array_equal(got.edges_vertices, ref.edges_vertices)
    assert np.array_equal(got.edges_assignment, ref.edges_assignment)


def test_waterbomb_base_is_the_models_md_base() -> None:
    from fold_env.tasks.catalog.waterbomb import BASE, PRECREASES

    s = run_valid([*PRECREASES, BASE], "waterbomb base").final
    assert same_lines(creases(s, "M"), [((0, 0), (1, 1)), ((0, 1), (1, 0))])
    assert same_lines(creases(s, "V"), [((0, 0.5), (1, 0.5))])
    assert same_lines(creases(s, "F"), [((0.5, 0), (0.5, 1))])


def test_fish_base_folded_creases_are_the_models_md_base() -> None:
    from fold_env.tasks.catalog.fish import FISH_BASE, PRECREASES

    s = run_valid([*PRECREASES, FISH_BASE], "fish base").final
    a, b = 1 - R2 / 2, R2 / 2
    assert same_lines(creases(s, "V"), [((a, 0), (a, a)), ((1, b), (b, b))])
    m = [
        ((0, 0), (a, a)),
        ((0, 1), (a, a)),
        ((0, 1), (b, b)),
        ((1, 0), (a, a)),
        ((1, 0), (b, b)),
        ((1, 1), (b, b)),
    ]
    assert same_lines(creases(s, "M"), m)
    # models.md's F axis is there; the rest of F are the precreases' extensions.
    assert creases(s, "F").contains(MultiLineString([[(1, 0), (0, 1)]]))


def test_square_twist_reference_setting_is_hulls_twist() -> None:
    cat = category("square_twist")
    s = run_valid(
        cat.program({"r": 0.25, "centre": "middle", "side": "front", "grid": "twist"}), "twist"
    ).final
    e, n, w, so = (0.75, 0.5), (0.5, 0.75), (0.25, 0.5), (0.5, 0.25)
    v = [
        (so, e),
        (e, n),
        (n, w),
        (w, so),
        (e, (1, 0.5)),
        (n, (0.5, 1)),
        (w, (0, 0.5)),
        (so, (0.5, 0)),
    ]
    m = [(e, (0.75, 1)), (n, (0, 0.75)), (w, (0.25, 0)), (so, (1, 0.25))]
    assert same_lines(creases(s, "V"), v) and same_lines(creases(s, "M"), m)
    back = cat.program({"r": 0.25, "centre": "middle", "side": "back", "grid": "twist"})
    sb = run_valid(back, "twist back").final
    assert same_lines(creases(sb, "M"), v) and same_lines(creases(sb, "V"), m)


@pytest.mark.parametrize(("nx", "ny"), [(3, 3), (4, 4)])
def test_miura_ori_follows_the_models_md_assignment_rule(nx: int, ny: int) -> None:
    cat = category("miura_ori")
    shear = 0.4
    st = run_valid(cat.program({"nx": nx, "ny": ny, "shear": shear}), "miura").final
    s = shear / nx
    want: dict[str, list] = {"M": [], "V": []}
    for i in range(1, nx):  # zig-zag line i through (i/nx + s·(j mod 2), j/ny)
        pts = [(i / nx + s * (j % 2), j / ny) for j in range(ny + 1)]
        want["M" if i % 2 else "V"] += list(pairwise(pts))
    for j in range(1, ny):  # segment k of line j is M iff k + j + 1 is odd
        xs = [0, *(i / nx + s * (j % 2) for i in range(1, nx)), 1]
        for k in range(nx):
            want["M" if (k + j + 1) % 2 else "V"].append(((xs[k], j / ny), (xs[k + 1], j / ny)))
    assert same_lines(creases(st, "M"), want["M"]) and same_lines(creases(st, "V"), want["V"])


def test_masu_blank_keeps_its_walls_flat() -> None:
    cat = category("masu_box")
    s = run_valid(
        cat.program({"wall": 0.25, "diagonals": False, "book": False, "unfold": True}), "masu"
    ).final
    # The two remaining blintz flaps are folded; the walls and the opened flaps are flat.
    assert same_lines(creases(s, "V"), [((0.5, 0), (1, 0.5)), ((0.5, 1), (0, 0.5))])
    assert not creases(s, "M").length
    walls = MultiLineString(
        [
            [(0.25, 0), (1, 0.75)],
            [(0, 0.25), (0.75, 1)],
            [(0, 0.75), (0.75, 0)],
            [(0.25, 1), (1, 0.25)],
        ]
    )
    assert creases(s, "F").buffer(1e-9).contains(walls)


# ----------------------------------------------------------------------------- build
def _build_cases() -> list:  # type: ignore[type-arg]
    # The first and the last setting of each category (the last is the biggest: for
    # miura_ori and box_pleat_relief an OOD one, nx=5,ny=4,shear=0.55 and
    # columns=double,rows=triple,rows_dir=r, which did not ground before the completion's
    # reduction kept away-free completions whole; tests/sim/test_grounding_cases.py).
    return [
        pytest.param(name, k, id=f"{name}-{k}")
        for name in MODULES
        for k in (0, len(category(name).settings()) - 1)
    ]


@pytest.mark.parametrize(("name", "k"), _build_cases())
def test_build_instance(name: str, k: int) -> None:
    cat = category(name)
    setting = cat.settings()[k]
    inst = build_instance(cat, setting, "rot90", sim=SIM)
    assert inst.n_steps >= len(inst.line_program) and inst.ood == cat.is_ood(setting)
    run = run_line_program(inst.line_program, sim=SIM)
    assert cp_key(inst.cp) == cp_key(final_cp(run.final))
