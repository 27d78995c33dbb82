"""OrigamiCode intermediate tier, fourth batch: the jumping frog (square folded to a 1:2 card).

Metadata and setting counts; every setting at the identity folds validly in line mode to a
distinct crease pattern; a sample of the other symmetries folds too (all of them under
``-m slow``); the reference setting's outlines (the frog after the side folds, and after
the spring) are the model's, and its final crease pattern is flat-foldable, passing the
local checks with its layer orders counted; the first and last settings build (replay +
grounding to token actions).
"""

from __future__ import annotations

from collections import Counter

import pytest
from catalog_helpers import SIM, assert_instance_replays, cp_key, final_cp, run_valid
from shapely import Polygon, box
from test_catalog_intermediate3 import same_outline, silhouette

from fold_env.cp.checks import local_checks
from fold_env.sim.layers import solve_layers
from fold_env.sim.verify import verify_state
from fold_env.tasks.build import build_instance
from fold_env.tasks.catalog.jumping_frog import CATEGORY as FROG
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program

REFERENCE = {"sides": 0.125, "spring": 0.625, "back_legs": 0.75}


# ----------------------------------------------------------------------------- metadata
def test_category_metadata() -> None:
    cat = FROG
    assert cat.name == "jumping_frog" and cat.tier == "intermediate" and cat.final == "flat"
    assert cat.source.strip() and cat.ood_doc.strip()
    settings = cat.settings()
    assert 16 <= len(settings) <= 32, len(settings)
    assert settings[0] == REFERENCE
    share = sum(cat.is_ood(s) for s in settings) / len(settings)
    assert 0.1 <= share <= 0.5, share
    for p in cat.params:  # every phrase belongs to a value of its parameter
        assert set(p.words) <= set(p.all_values), p.name


def test_ops_are_the_diagrams() -> None:
    """Valley in half, 3 precreases and one collapse (the waterbomb base), then valleys only
    (front legs, sides, optional back legs, the two folds of the spring)."""
    for s in (REFERENCE, {**REFERENCE, "back_legs": "none"}):
        ops = Counter(step.op for step in FROG.program(s))
        legs = 0 if s["back_legs"] == "none" else 2
        assert ops == Counter(precrease=3, collapse=1, valley=1 + 2 + 2 + legs + 2), ops
        scopes = Counter(step.scope for step in FROG.program(s) if step.op == "valley")
        assert scopes["flap"] == 2 + legs + 1  # legs and the spring's fold back: one flap each


# ----------------------------------------------------------------------------- validity
def test_every_setting_folds_to_a_distinct_crease_pattern() -> None:
    keys: dict = {}
    for s in FROG.settings():
        run = run_valid(FROG.program(s), f"jumping_frog {s}")
        keys.setdefault(cp_key(final_cp(run.final)), []).append(s)
    dupes = [v for v in keys.values() if len(v) > 1]
    assert not dupes, dupes


def test_sampled_symmetries_fold() -> None:
    settings = FROG.settings()
    others = SYMMETRY_NAMES[1:]
    # Spread over the settings and the symmetries: setting k gets symmetry k·3 mod 7.
    for k in (0, len(settings) // 3, len(settings) // 2, len(settings) - 1):
        g = others[(3 * k) % len(others)]
        run_valid(transform_program(FROG.program(settings[k]), g), f"frog {settings[k]} {g}")


@pytest.mark.slow
def test_every_setting_and_symmetry_folds() -> None:
    for s in FROG.settings():
        prog = FROG.program(s)
        for g in SYMMETRY_NAMES[1:]:
            run_valid(transform_program(prog, g), f"jumping_frog {s} {g}")


# ----------------------------------------------------------------------------- reference
def _pentagon(s: float, back: float) -> Polygon:
    """The head's point (¼, ¼) and the body between the side folds y = s, ½ − s, to x = back:
    the head triangle (apex (¼, ¼), base on x = ½) cut by the side folds."""
    return Polygon([(0.25, 0.25), (0.25 + s, s), (back, s), (back, 0.5 - s), (0.25 + s, 0.5 - s)])


def test_reference_outline_is_the_frog() -> None:
    """After the legs and sides (step 9) the model is the head's point on the body strip
    of width ½ − 2s (the front legs lie inside the head, on the apex); after the spring it
    ends at x = ¾. The back legs stick out past both sides, symmetric in y = ¼, at the back."""
    s = REFERENCE["sides"]
    run = run_valid(FROG.program(REFERENCE), "jumping_frog")
    assert same_outline(silhouette(run.states[9]), _pentagon(s, 1.0))
    no_legs = run_valid(FROG.program({**REFERENCE, "back_legs": "none"}), "frog").final
    assert same_outline(silhouette(no_legs), _pentagon(s, 0.75))
    # With the back legs (no turn over: the view is the paper frame): the same body, plus
    # the legs, which are hinged inside the body and stick out past both side folds, as
    # far on each side (symmetric in y = ¼), at the back (x > b = ⅝).
    got = silhouette(run.final)
    body = _pentagon(s, 0.75)
    assert body.difference(got).area < 1e-9
    legs = got.difference(body)
    assert legs.area > 0.005
    x0, y0, x1, y1 = legs.bounds
    assert x0 >= REFERENCE["spring"] - 1e-9 and x1 <= 0.75 + 1e-9
    assert y0 < s - 0.01 and y1 > 0.5 - s + 0.01 and abs(y0 - (0.5 - y1)) < 1e-9
    assert got.difference(body.union(box(x0, 0, x1, 0.5))).area < 1e-9


def test_reference_final_cp_is_flat_foldable() -> None:
    run = run_valid(FROG.program(REFERENCE), "jumping_frog")
    cp = final_cp(run.final)
    checks = local_checks(cp)
    assert checks.ok, checks.summary()
    result = solve_layers(cp, count_limit=None)
    assert result.satisfiable
    # The solver's count for this M/V assignment (no external reference: a regression
    # value). The free choices are small flaps that can lie either way round; the order
    # the simulator reached is one of them (its state passes the from-scratch check).
    assert result.count == 6
    assert verify_state(run.final).valid


# ----------------------------------------------------------------------------- build
@pytest.mark.parametrize("which,symmetry", [(0, "rot90"), (-1, "identity")])
def test_first_and_last_settings_build(which: int, symmetry: str) -> None:
    setting = FROG.settings()[which]
    inst = build_instance(FROG, setting, symmetry, sim=SIM)
    assert inst.n_steps == len(inst.line_program) and inst.ood == FROG.is_ood(setting)
    assert_instance_replays(inst)
