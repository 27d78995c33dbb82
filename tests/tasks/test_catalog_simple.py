"""The simple tier's OrigamiCode categories: reference settings, validity, distinct CPs.

* The reference setting of each category (the models.md program) reproduces the
  reference crease pattern: crease for crease (``same_crease_pattern``) where the FOLD file
  was drawn with the same vertices; as the same maximal straight crease runs where the
  file splits creases at extra collinear vertices (heart); and, for the two squash models
  (house, pinwheel), the same M/V runs with the reference's flat creases a subset of ours
  (the creases the squashes unfold stay creased, F, where the reference drew none).
* Every setting runs valid in line mode at the identity (slow: the full sweep), and a
  sample of settings under a sample of symmetries runs valid (fast).
* Distinct settings give distinct final crease patterns, also up to the 8 symmetries (an
  instance must not repeat another's sequence under a symmetry).
* ``build_instance`` replays and grounds (token compound ops included).
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent.parent / "sim"))
from test_linefold import REFERENCE, final_cp, same_crease_pattern

from fold_env.cp import CreasePattern, canonicalize, load
from fold_env.cp.canonical import apply_symmetry
from fold_env.sim.program import run_line_program
from fold_env.sim.verify import verify_state
from fold_env.tasks.build import build_instance
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program
from fold_env.tasks.types import Category

R2 = float(np.sqrt(2))

#: Module name -> (reference FOLD name, the reference setting, how it must match).
REFERENCE_SETTINGS = {
    "dog_face": ("dog", {"ear": 0.25, "tilt": 0.0, "chin": 0.25}, "exact"),
    "airplane": ("airplane", {"keel": 0.125, "dart": True, "wing": "tapered"}, "exact"),
    "cup": ("cup", {"reach": R2 - 1, "rim": 0.0, "back": True}, "exact"),
    "heart": ("heart", {"top": 0.75, "lobe": 1.0, "dip": 1.0}, "runs"),
    "kabuto": ("kabuto", {"horn": 0.0, "brim": 0.75, "back": "up"}, "exact"),
    "cicada": ("cicada", {"wing": 0.0, "head": 0.625, "band": 0.125}, "exact"),
    "swan": ("swan", {"neck": 0.4375, "head": 0.0625, "head_fold": "inside"}, "exact"),
    "house": ("house", {"door": 0.25, "fold": 0.5, "centre": True}, "squash"),
    "pinwheel": ("pinwheel", {"strip": 0.25, "book": False, "diagonals": False}, "squash"),
    "fortune_teller": ("fortune_teller", {"inset1": 0.0, "inset2": 0.0, "book": True}, "exact"),
}
MODULES = sorted(REFERENCE_SETTINGS)


def category(module: str) -> Category:
    return importlib.import_module(f"fold_env.tasks.catalog.{module}").CATEGORY


def crease_runs(cp: CreasePattern) -> set[tuple]:
    """Maximal straight runs of each label (M, V, F), rounded: the crease pattern as
    models.md lists it, independent of where collinear edges are split."""
    lines: dict[tuple, list[list[float]]] = {}
    xy = cp.vertices_coords
    for (a, b), z in zip(cp.edges_vertices.tolist(), cp.edges_assignment.tolist(), strict=True):
        if z == "B":
            continue
        p, q = xy[a], xy[b]
        d = (q - p) / np.hypot(*(q - p))
        if d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0):
            d = -d
        c = float(np.array([-d[1], d[0]]) @ p)
        key = (z, round(float(d[0]), 7), round(float(d[1]), 7), round(c, 7))
        lines.setdefault(key, []).append(sorted([float(d @ p), float(d @ q)]))
    runs = set()
    for key, spans in lines.items():
        spans.sort()
        lo, hi = spans[0]
        for s, e in spans[1:]:
            if s <= hi + 1e-9:
                hi = max(hi, e)
            else:
                runs.add((*key, round(lo, 7), round(hi, 7)))
                lo, hi = s, e
        runs.add((*key, round(lo, 7), round(hi, 7)))
    return runs


def signature(cp: CreasePattern) -> tuple:
    c = canonicalize(cp)[0]
    return (
        np.round(c.vertices_coords, 8).tobytes(),
        c.edges_vertices.tobytes(),
        tuple(c.edges_assignment.tolist()),
    )


def checked_run(steps):  # type: ignore[no-untyped-def]
    run = run_line_program(steps)
    k = run.failed_step
    assert run.valid, (k, run.results[k].reason, run.results[k].info["attribution"])
    return run


# ----------------------------------------------------------------------------- metadata
@pytest.mark.parametrize("module", MODULES)
def test_category_metadata(module: str) -> None:
    cat = category(module)
    assert cat.tier == "simple" and cat.source.strip() and cat.ood_doc
    settings = cat.settings()
    assert 24 <= len(settings) <= 64, len(settings)
    share = sum(cat.is_ood(s) for s in settings) / len(settings)
    assert 0.1 <= share <= 0.5, share  # a structural holdout, never the majority
    assert REFERENCE_SETTINGS[module][1] in settings
    for p in cat.params:  # every phrase belongs to a value of its parameter
        assert set(p.words) <= set(p.all_values), p.name


# ----------------------------------------------------------------------------- references
@pytest.mark.parametrize("module", MODULES)
def test_reference_setting_reproduces_the_reference_cp(module: str) -> None:
    name, setting, how = REFERENCE_SETTINGS[module]
    run = checked_run(category(module).program(setting))
    for state in run.states:
        report = verify_state(state)
        assert report.valid, report
    ours, ref = final_cp(run.final), load(REFERENCE / f"{name}.fold")
    if how == "exact":
        assert same_crease_pattern(ours, ref)
        return
    a, b = crease_runs(ours), crease_runs(ref)
    if how == "runs":
        assert a == b
        assert not same_crease_pattern(ours, ref)  # only the file's collinear splits differ
        return
    folded = {r for r in a if r[0] in "MV"}
    assert folded == {r for r in b if r[0] in "MV"}
    ref_flat = {r for r in b if r[0] == "F"}
    assert ref_flat <= {r for r in a if r[0] == "F"}
    # The extra flat creases are exactly what the squashes (and precreases) left unfolded.
    assert {r for r in a if r[0] == "F"} - ref_flat


# ----------------------------------------------------------------------------- validity
def _sample(cat: Category, module: str) -> list[tuple[dict, str]]:
    """The reference setting, one OOD setting and two others, each under two symmetries
    chosen by a fixed draw (a rotation and a reflection)."""
    settings = cat.settings()
    rng = np.random.default_rng(sum(map(ord, module)))
    picks = [REFERENCE_SETTINGS[module][1], next(s for s in settings if cat.is_ood(s))]
    picks += [settings[int(i)] for i in rng.choice(len(settings), 2, replace=False)]
    out = []
    for s in picks:
        rot = SYMMETRY_NAMES[1 + int(rng.integers(3))]
        ref = SYMMETRY_NAMES[4 + int(rng.integers(4))]
        out += [(s, rot), (s, ref)]
    return out


@pytest.mark.parametrize("module", MODULES)
def test_sampled_settings_and_symmetries_are_valid(module: str) -> None:
    cat = category(module)
    for setting, sym in _sample(cat, module):
        run = run_line_program(transform_program(cat.program(setting), sym))
        assert run.valid, (setting, sym, run.failed_step)


@pytest.fixture(scope="module")
def identity_finals() -> dict[str, list[CreasePattern]]:
    return {}


@pytest.mark.slow
@pytest.mark.parametrize("module", MODULES)
def test_every_setting_is_valid_and_distinct(
    module: str, identity_finals: dict[str, list[CreasePattern]]
) -> None:
    cat = category(module)
    finals = []
    for setting in cat.settings():
        run = run_line_program(cat.program(setting))
        assert run.valid, (setting, run.failed_step)
        finals.append(final_cp(run.final))
    # Distinct settings, distinct crease patterns — also up to the square's symmetries,
    # so no instance repeats another one's sequence in a mirrored or rotated frame.
    seen: dict[tuple, int] = {}
    for k, cp in enumerate(finals):
        for sym in SYMMETRY_NAMES:
            sig = signature(apply_symmetry(cp, sym))
            other = seen.get(sig)
            assert other is None or other == k, (cat.settings()[other], cat.settings()[k], sym)
            seen[sig] = k


# ----------------------------------------------------------------------------- build
@pytest.mark.parametrize("module", MODULES)
def test_build_instance_grounds_the_reference_setting(module: str) -> None:
    cat = category(module)
    setting = REFERENCE_SETTINGS[module][1]
    sym = "rot90"
    inst = build_instance(cat, setting, sym)
    assert inst.id.startswith(f"{module}/") and inst.id.endswith(f"/{sym}")
    assert inst.symmetry == sym and not inst.ood and inst.n_steps >= 1
    assert len(inst.states) == inst.n_steps + 1
    # The grounded token program ends with the line-mode program's folded creases.
    line_final = final_cp(run_line_program(inst.line_program).final)
    mv = {r for r in crease_runs(line_final) if r[0] in "MV"}
    assert {r for r in crease_runs(final_cp(inst.target)) if r[0] in "MV"} == mv
