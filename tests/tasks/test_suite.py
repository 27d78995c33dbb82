"""OrigamiCode's suite machinery: ids, splits, symmetries, building, verification."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest

from fold_env.cp.canonical import apply_symmetry, canonicalize
from fold_env.sim.program import LineStep
from fold_env.tasks import (
    SPLITS,
    Category,
    Param,
    TaskBuildError,
    all_categories,
    build_instance,
    get_category,
    get_instance,
    instance_id,
    instance_split,
    list_instances,
    parse_instance_id,
)
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program
from fold_env.tasks.verify import verify_instance


def test_ids_are_unique_and_parse_back() -> None:
    ids = list_instances()
    assert len(ids) == len(set(ids))
    for iid in ids[:: max(1, len(ids) // 50)]:
        cat, setting, g = parse_instance_id(iid)
        assert iid.startswith(cat.name + "/") and iid.endswith("/" + g)
        assert setting in cat.settings()


def test_splits_partition_the_suite_and_hold_out_ood_values() -> None:
    ids = list_instances()
    parts = {s: list_instances(split=s) for s in SPLITS}
    assert sorted(i for p in parts.values() for i in p) == sorted(ids)
    for iid in ids:
        cat, setting, _ = parse_instance_id(iid)
        if cat.is_ood(setting):  # a structural holdout is never trained or tuned on
            assert instance_split(iid) == "test_ood"
    n = len(ids)
    assert 0.05 < len(parts["val"]) / n < 0.15
    assert 0.05 < len(parts["test_iid"]) / n < 0.2


def test_a_setting_s_orientations_share_one_split() -> None:
    for cat in all_categories():
        for setting in cat.settings()[::7]:
            splits = {instance_split(instance_id(cat.name, setting, g)) for g in SYMMETRY_NAMES}
            assert len(splits) == 1, (cat.name, setting, splits)
    with pytest.raises(KeyError, match="release"):
        instance_split("dog_face/no-such-setting/identity")


def test_unknown_names_are_key_errors() -> None:
    with pytest.raises(KeyError, match="known"):
        get_category("unicorn")
    with pytest.raises(KeyError):
        parse_instance_id("dog_face/nonsense/identity")
    with pytest.raises(KeyError):
        parse_instance_id("no-slashes")
    with pytest.raises(ValueError, match="split"):
        list_instances(split="validation")


def test_transform_program_maps_points_and_rotations() -> None:
    prog = [
        LineStep("valley", ((0, 1), (1, 0)), moving=(0, 0)),
        LineStep("rotate", angle=90.0),
    ]
    assert transform_program(prog, "identity") == tuple(prog)
    rot = transform_program(prog, "rot90")  # (x, y) -> (1 - y, x) about the centre
    assert rot[0].through == ((0.0, 0.0), (1.0, 1.0)) and rot[0].moving == (1.0, 0.0)
    assert rot[1].angle == 90.0
    assert transform_program(prog, "flip_x")[1].angle == 270.0  # a mirror reverses turns
    with pytest.raises(ValueError, match="symmetry"):
        transform_program(prog, "shear")


@pytest.mark.parametrize("g", SYMMETRY_NAMES)
def test_a_symmetric_instance_folds_the_symmetric_crease_pattern(g: str) -> None:
    cat = get_category("dog_face")
    setting = cat.settings()[0]
    base = build_instance(cat, setting, "identity")
    inst = build_instance(cat, setting, g)
    expected, _ = canonicalize(apply_symmetry(base.cp, g))
    np.testing.assert_allclose(inst.cp.vertices_coords, expected.vertices_coords, atol=1e-9)
    assert inst.cp.edges_vertices.tolist() == expected.edges_vertices.tolist()
    assert list(inst.cp.edges_assignment) == list(expected.edges_assignment)
    assert inst.n_steps == base.n_steps


def test_instance_states_follow_the_token_program() -> None:
    from fold_env.sim.level0 import Level0Sim

    inst = get_instance(list_instances(category="dog_face")[3])
    sim = Level0Sim()
    state = inst.start
    assert not state.alpha.any()
    for k, a in enumerate(inst.actions):
        r = sim.step(inst.cp, state, a)
        assert r.valid, (k, r.reason)
        state = r.next_state
        assert state.evolve(t=0).key == inst.states[k + 1].evolve(t=0).key
    assert inst.expert_actions[-1].op.value == "stop"
    # the target's crease labels are the CP's labels z₀
    assert list(inst.target.z) == list(inst.cp.edges_assignment)


def _broken_category() -> Category:
    def program(_: object) -> list[LineStep]:
        # the second fold's line cuts through the first fold's layers off any crease
        return [
            LineStep("valley", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
            LineStep("collapse", creases=(((0.25, 0), (0.25, 1), "V"),), hold=(0.1, 0.1)),
        ]

    return Category(
        name="broken",
        tier="simple",
        title="Broken",
        nouns=("thing",),
        source="a program with an invalid step",
        final="flat",
        params=(Param("x", (1,)),),
        program=program,
    )


def test_an_invalid_program_is_an_error_naming_the_step() -> None:
    with pytest.raises(TaskBuildError, match="broken/x=1/identity step 1") as exc:
        build_instance(_broken_category(), {"x": 1})
    assert exc.value.step == 1


def test_verify_instance_replays_and_checks() -> None:
    iid = list_instances(category="dog_face")[0]
    rep = verify_instance(iid)
    assert rep.ok and rep.steps == 4 and rep.ops == ["mountain", "valley"] and rep.key


def test_distinct_settings_give_distinct_crease_patterns() -> None:
    cat = get_category("dog_face")
    keys = Counter()
    for setting in cat.settings():
        cp = build_instance(cat, setting).cp
        keys[np.round(cp.vertices_coords, 9).tobytes() + cp.edges_vertices.tobytes()] += 1
    assert max(keys.values()) == 1


@pytest.mark.parametrize("g", SYMMETRY_NAMES[1:])
def test_transported_instances_equal_direct_grounding(g: str) -> None:
    cat = get_category("dog_face")
    setting = cat.settings()[4]
    a = build_instance(cat, setting, g)
    b = build_instance(cat, setting, g, transport=False)
    assert a.grounding == "transported" and b.grounding == "direct"
    np.testing.assert_allclose(a.cp.vertices_coords, b.cp.vertices_coords, atol=1e-12)
    assert list(a.cp.edges_assignment) == list(b.cp.edges_assignment)
    ta, tb = a.target, b.target
    assert np.array_equal(ta.alpha, tb.alpha) and np.array_equal(ta.rho, tb.rho)
    np.testing.assert_allclose(ta.faces_matrix, tb.faces_matrix, atol=1e-12)
    np.testing.assert_allclose(ta.faces_translation, tb.faces_translation, atol=1e-12)
    assert np.array_equal(ta.pairs, tb.pairs) and np.array_equal(ta.above, tb.above)
    assert (ta.psi, ta.flipped) == (tb.psi, tb.flipped)
    assert a.line_program == b.line_program


def test_a_settings_identity_is_replayed_and_grounded_once(monkeypatch) -> None:
    """The identity and the symmetric instances of a setting share one direct build,
    whichever is asked for first, and the shared identity is the direct one."""
    from fold_env.tasks import build

    cat = get_category("cup")
    setting = cat.settings()[3]
    build._IDENTITY_CACHE.pop((cat.name, build.setting_key(setting)), None)
    calls = []
    real = build._direct
    monkeypatch.setattr(build, "_direct", lambda *a: calls.append(a[2]) or real(*a))
    sym = build_instance(cat, setting, "rot90")
    ident = build_instance(cat, setting, "identity")
    again = build_instance(cat, setting, "flip_x")
    assert calls == ["identity"]
    assert sym.grounding == again.grounding == "transported"
    fresh = build_instance(cat, setting, "identity", transport=False)
    assert calls == ["identity", "identity"]
    assert ident.actions == fresh.actions and ident.target.key == fresh.target.key


def test_a_pending_category_is_listed_only_when_named() -> None:
    from fold_env.tasks.registry import PENDING_MODULES, get_category

    name = "lily"
    assert name in PENDING_MODULES
    ids = list_instances(category=name)
    assert len(ids) == 8 * len(get_category(name).settings())
    assert all(i.startswith(f"{name}/") for i in ids)
    assert not any(i.startswith(f"{name}/") for i in list_instances())


def test_redundant_settings_are_left_out_and_checked() -> None:
    # The swan's unfolded head is folded neither way: one setting, not two.
    cat = get_category("swan")
    heads = Counter((s["head"], s["head_fold"]) for s in cat.settings())
    assert (0.0, "outside") not in heads and heads[(0.0, "inside")] == 6
    assert heads[(0.0625, "outside")] == 6
    with pytest.raises(ValueError, match="redundant"):
        dataclasses.replace(cat, redundant=({"head": 0.3},))
