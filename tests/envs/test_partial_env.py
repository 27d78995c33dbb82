"""The env on 3-D states (partial fold angles): observations, exact and cheap masks."""

from __future__ import annotations

import numpy as np
from test_masks import SMALL, brute_force

from fold_env.envs import OrigamiEnv
from fold_env.envs.origami.masks import MaskComputer, action_table
from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.reasons import Reason
from fold_env.tasks import list_instances


def _open_state_env() -> OrigamiEnv:
    env = OrigamiEnv(instance=list_instances(category="dog_face")[0], **SMALL, mask_in_obs=False)
    env.reset(seed=0)
    env.step(env.encode_action(env.task.expert_actions[0]))
    partial = [
        a
        for a in env.valid_actions()
        if a.op in (Op.VALLEY, Op.MOUNTAIN) and a.angle is not None and a.angle < 180
    ]
    assert partial, "a flat state offers partial folds"
    obs, _, _, _, info = env.step(env.encode_action(partial[0]))
    assert info["valid"] and not env.state.is_flat
    assert env.observation_space.contains(obs)
    return env


def test_observation_and_step_on_a_3d_state() -> None:
    env = _open_state_env()
    of = env.state.open_fold
    assert of is not None
    # a refused op answers not_flat and keeps the state
    before = env.state
    edge = int(np.flatnonzero(~env.task.cp.edges_is_boundary)[0])
    bad = FoldAction.from_dict(
        {"op": "precrease", "edge": edge, "side": "left", "scope": "all", "angle": 180}
    )
    obs, _, _, _, info = env.step(env.encode_action(bad))
    assert not info["valid"] and str(info["reason"]) == Reason.NOT_FLAT.value
    assert env.state is before and env.observation_space.contains(obs)


def test_masks_on_a_3d_state_are_exact_and_the_cheap_mask_contains_them() -> None:
    env = _open_state_env()
    MaskComputer._cache.clear()
    fast = env.joint_action_mask()
    slow = brute_force(env)
    np.testing.assert_array_equal(fast, slow)
    state = env.state
    valid = set(env.masker.valid_rows(env.task.cp, state).tolist())
    cand = set(env.candidate_rows().tolist())
    assert valid <= cand
    ops = {a.op for a in env.valid_actions()}
    # unfold of the open fold, its other angles, and the view ops are offered; nothing else
    assert Op.UNFOLD in ops and Op.STOP in ops
    assert ops <= {Op.VALLEY, Op.MOUNTAIN, Op.UNFOLD, Op.STOP, Op.TURN_OVER, Op.ROTATE}
    # the cheap candidates of a 3-D state are those ops too, unfold only of the open fold's
    # hinges, valley / mountain only seeded on its line (what else the simulator refuses
    # as not_flat is not probed)
    table = action_table(env.space_spec.ops, env.task.cp.n_edges, env.space_spec.n_angles)
    of, base = state.open_fold, state.base_state()
    for row in sorted(cand):
        act = table.action(row)
        assert act.op in {Op.VALLEY, Op.MOUNTAIN, Op.UNFOLD, Op.STOP, Op.TURN_OVER, Op.ROTATE}
        if act.op is Op.UNFOLD:
            assert act.edge in set(of.hinges.tolist())
        if act.op in (Op.VALLEY, Op.MOUNTAIN):
            assert Level0Sim._on_open_line(env.task.cp, base, act, of), act
    assert any(table.action(r).op is Op.VALLEY for r in cand)


def test_cheap_mask_of_a_3d_state_offers_only_the_op_that_swings_the_open_fold_s_way() -> None:
    """On a 3-D state only the op that folds the open fold's paper its own way can continue
    it (valley towards the viewer, mountain away), so the cheap mask drops the other one;
    turning the model over swaps them. The exact valid set stays inside the candidates."""
    env = _open_state_env()
    opened = env.state.open_fold
    table = action_table(env.space_spec.ops, env.task.cp.n_edges, env.space_spec.n_angles)
    first_op = None
    for turned in (False, True):
        if turned:
            _, _, _, _, info = env.step(env.encode_action({"op": "turn_over"}))
            assert info["valid"] and env.state.open_fold is not None
        state = env.state
        valid = set(env.masker.valid_rows(env.task.cp, state).tolist())
        cand = set(env.candidate_rows().tolist())
        assert valid <= cand
        vm_cand = {table.action(r).op for r in cand} & {Op.VALLEY, Op.MOUNTAIN}
        vm_valid = {table.action(r).op for r in valid} & {Op.VALLEY, Op.MOUNTAIN}
        assert len(vm_cand) == 1 and vm_valid == vm_cand  # the other angles are offered
        if first_op is None:
            first_op = vm_cand.pop()
        else:
            assert vm_cand == {Op.VALLEY, Op.MOUNTAIN} - {first_op}
        assert state.open_fold.towards == opened.towards  # the model frame's swing
