"""OrigamiCode intermediate tier, third batch: tulip and sailboat.

For each category: metadata and setting counts; every setting at the identity runs valid
in line mode with distinct final crease patterns; a sample of the other symmetries runs
valid too (all of them under ``-m slow``); the reference setting's folded outline is the
model's; the reference instance builds (replay + grounding to token actions).
"""

from __future__ import annotations

from importlib import import_module

import numpy as np
import pytest
from catalog_helpers import SIM, assert_instance_replays, cp_key, final_cp, run_valid
from shapely import Polygon, unary_union
from shapely.affinity import scale, translate

from fold_env.sim.state import FoldState
from fold_env.tasks.build import build_instance
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program
from fold_env.tasks.types import Category

MODULES = ("tulip", "sailboat")


def category(name: str) -> Category:
    return import_module(f"fold_env.tasks.catalog.{name}").CATEGORY


def silhouette(state: FoldState) -> Polygon:
    """The folded model's outline in view coordinates: the union of the folded faces."""
    cp = state.cp
    polys = []
    for f, cyc in enumerate(cp.faces_vertices):
        xy = cp.vertices_coords[list(cyc)]
        folded = (xy @ state.faces_matrix[f].T + state.faces_translation[f]) @ state.view.T
        polys.append(Polygon(folded).buffer(1e-9))
    return unary_union(polys).buffer(-1e-9)


def same_outline(got: Polygon, want: Polygon) -> bool:
    """Equal outlines up to a translation and a mirror (the view after turn-overs)."""
    for cand in (want, scale(want, xfact=-1, origin=(0, 0))):
        b0, b1 = got.bounds, cand.bounds
        moved = translate(cand, b0[0] - b1[0], b0[1] - b1[1])
        if got.symmetric_difference(moved).area < 1e-9:
            return True
    return False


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
    keys: dict = {}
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
    for k in (0, len(settings) // 3, len(settings) // 2, len(settings) - 1):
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
def test_tulip_reference_folds_to_the_overlapped_hexagon() -> None:
    """Corners to the top point make the ½ × ½ diamond; the side folds at x = c, 1 − c
    (c = (½ + overlap + ¼)/2) cut it to a hexagon of width 1 − 2c with the sides' tips
    passing the centre line; done at the back too, every layer lies inside it."""
    cat = category("tulip")
    setting = {"corner": 0.5, "overlap": 0.01, "back": True}
    run = run_valid(cat.program(setting), "tulip")
    c = (0.5 + 0.01 + 0.25) / 2
    hexagon = Polygon([(0.5, 0), (1 - c, 0.5 - c), (1 - c, c), (0.5, 0.5), (c, c), (c, 0.5 - c)])
    assert same_outline(silhouette(run.final), hexagon)
    # Front only: the unfolded back layers still show the whole base triangle.
    front = run_valid(cat.program({**setting, "back": False}), "tulip front").final
    assert same_outline(silhouette(front), Polygon([(0, 0), (1, 0), (0.5, 0.5)]))


def test_sailboat_hull_band_flares_past_the_sail() -> None:
    """Before the last step (the rotation that stands the boat up) the full-sail boat is
    the sail triangle x + y ≥ c (c = 1 + h·√2) with the band — the strip 1 ≤ x + y ≤ c
    reflected across x + y = c — on it, its ends sticking out past the sides x = 1, y = 1."""
    cat = category("sailboat")
    h = 0.09
    run = run_valid(cat.program({"hull": h, "sail": "full", "ends": "flared"}), "sailboat")
    c = 1 + h * np.sqrt(2)
    sail = Polygon([(c - 1, 1), (1, 1), (1, c - 1)])
    band = Polygon([(c - 1, 1), (1, c - 1), (c, c - 1), (c - 1, c)])
    assert same_outline(silhouette(run.states[-2]), unary_union([sail, band]))
    # The last step only turns the view: a quarter turn's half, 45°.
    assert run.final.psi != run.states[-2].psi
    assert np.array_equal(run.final.z, run.states[-2].z)


# ----------------------------------------------------------------------------- build
@pytest.mark.parametrize("name", MODULES)
def test_reference_instance_builds(name: str) -> None:
    cat = category(name)
    setting = cat.settings()[0]
    inst = build_instance(cat, setting, "rot90", sim=SIM)
    assert inst.n_steps == len(inst.line_program) and inst.ood == cat.is_ood(setting)
    assert_instance_replays(inst)
