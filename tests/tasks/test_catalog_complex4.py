"""Complex-tier OrigamiCode category, fourth batch: the dove (bird base, a narrowed neck
and head, a broad tail with its tip open-sunk).

Every setting folds validly in line mode (runs share their program prefixes), settings
give distinct crease patterns, a sample of symmetries maps valid programs to valid
programs folding the mapped pattern, the reference setting's final crease pattern is
flat-foldable with its layer orders counted, the sink step flips exactly the creases
inside the ring and is reproduced by the ``sink`` token, and the reference and an OOD
setting build (ground) as task instances.
"""

from __future__ import annotations

import numpy as np
import pytest
from catalog_helpers import SIM, cp_key, final_cp, fold_prefix_cached

from fold_env.cp.canonical import apply_symmetry
from fold_env.cp.checks import local_checks
from fold_env.sim.actions import FoldAction
from fold_env.sim.completion import changes_between
from fold_env.sim.layers import solve_layers
from fold_env.sim.program import run_line_program
from fold_env.sim.state import FoldState
from fold_env.sim.verify import verify_state
from fold_env.tasks.build import build_instance, setting_key
from fold_env.tasks.catalog import dove
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program

CAT = dove.CATEGORY
SETTINGS = {setting_key(s): s for s in CAT.settings()}
REF_KEY = setting_key(CAT.settings()[0])

fold = fold_prefix_cached


def folded(key: str, symmetry: str = "identity") -> FoldState:
    return fold(tuple(transform_program(CAT.program(SETTINGS[key]), symmetry)))


def test_settings_count_ood_share_and_ops() -> None:
    settings = CAT.settings()
    share = sum(CAT.is_ood(s) for s in settings) / len(settings)
    assert len(settings) == 32 and share == pytest.approx(0.5)  # the wings: a held-out part
    assert CAT.tier == "complex" and CAT.final == "flat" and CAT.source and CAT.ood_doc
    for s in settings:
        ops = [st.op for st in CAT.program(s)]
        assert len(ops) == (21 if s["wings"] == "none" else 23)  # + the two wing folds
        assert ops.count("collapse") == 4  # base (3) + the sink
        assert ops.count("inside_reverse") == 3 and ops.count("precrease") == 10


@pytest.mark.parametrize("key", sorted(SETTINGS))
def test_every_setting_folds_validly(key: str) -> None:
    state = folded(key)  # raises naming the first invalid step
    assert state.t == len(CAT.program(SETTINGS[key]))
    assert verify_state(state).valid


def test_settings_give_distinct_crease_patterns() -> None:
    keys = [cp_key(final_cp(folded(k))) for k in SETTINGS]
    assert len(set(keys)) == len(keys)


# Each non-identity symmetry once, on settings spread over the product (OOD ones included).
SYMMETRY_CASES = [
    (sorted(SETTINGS)[(k * 5 + 2) % len(SETTINGS)], g) for k, g in enumerate(SYMMETRY_NAMES[1:])
]


@pytest.mark.parametrize(("key", "symmetry"), SYMMETRY_CASES)
def test_symmetric_programs_fold_the_mapped_crease_pattern(key: str, symmetry: str) -> None:
    mapped = apply_symmetry(final_cp(folded(key)), symmetry)
    assert cp_key(final_cp(folded(key, symmetry))) == cp_key(mapped)


def test_reference_final_cp_is_flat_foldable_with_one_layer_order() -> None:
    cp = final_cp(folded(REF_KEY))
    checks = local_checks(cp)
    assert checks.ok, checks.summary()
    result = solve_layers(cp, count_limit=None)
    # The solver's count for this M/V assignment (a regression value, no external
    # reference); the simulator's own order is that one (its state passes the check).
    assert result.satisfiable and result.count == 1 and not result.limited


def test_the_sink_folds_the_ring_and_flips_every_crease_inside_it() -> None:
    prog = tuple(CAT.program(SETTINGS[REF_KEY]))
    before, after = fold(prog[:-1]), fold(prog)
    change = changes_between(before, after.alpha)
    assert (len(change.folds), len(change.unfolds), len(change.flips)) == (4, 0, 3)
    xy = after.cp.vertices_coords
    tip = np.array([0.0, 1.0])
    s = float(SETTINGS[REF_KEY]["sink"])
    for e in change.flips:  # the kite creases and the spine, from the tip to the ring
        ends = xy[after.cp.edges_vertices[e]]
        assert np.isclose(np.linalg.norm(ends - tip, axis=1).min(), 0.0)
        assert after.z[e] == "V" and before.z[e] == "M"
    ring = set(dove.sink_ring(s))
    for e in change.folds:  # the four ring segments, all M
        ends = {tuple(np.round(p, 9)) for p in xy[after.cp.edges_vertices[e]].tolist()}
        assert ends <= {tuple(np.round(p, 9)) for p in ring} and after.z[e] == "M"


@pytest.mark.slow
def test_build_grounds_the_reference_and_an_ood_setting_and_the_sink_token() -> None:
    ood = next(s for s in CAT.settings() if CAT.is_ood(s))
    for s, g in ((CAT.settings()[0], "identity"), (ood, "rot90")):
        inst = build_instance(CAT, s, g, sim=SIM)
        assert inst.n_steps == len(inst.line_program) and inst.ood is CAT.is_ood(s)
        run = run_line_program(inst.line_program, sim=SIM)
        assert cp_key(inst.cp) == cp_key(final_cp(run.final))
    # The grounder records the sink step as the first op that reproduces it (collapse,
    # the generic op, is tried first); the ``sink`` token with the same seed reproduces it
    # too, so the step is a sink in the completion's sense (precreased, a crease flips).
    inst = build_instance(CAT, CAT.settings()[0], "identity", sim=SIM)
    seed = inst.actions[-1]
    before, target = inst.states[-2], inst.states[-1]
    sink = FoldAction.make("sink", seed.edge, seed.side.value, "all", None, n_edges=inst.cp.n_edges)
    result = SIM.step(inst.cp, before, sink)
    assert result.valid and np.array_equal(result.next_state.alpha, target.alpha)
