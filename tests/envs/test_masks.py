"""Masks: the fast joint mask equals brute force over the simulator; the factorization."""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.envs import OrigamiEnv
from fold_env.envs.origami.masks import MaskComputer, action_table, factorize, factorize_rows
from fold_env.sim.actions import OPS, FoldAction, Op, uses_slots
from fold_env.sim.level0 import Level0Sim
from fold_env.tasks import get_instance, list_instances

SMALL = {"n_max": 24, "e_max": 32}


def brute_force(env: OrigamiEnv) -> np.ndarray:
    """Every canonical action through the simulator, no shortcuts."""
    spec = env.space_spec
    cp, state = env.task.cp, env.state
    out = np.zeros(spec.joint_shape, dtype=bool)
    sim = Level0Sim()
    for vec in action_table(spec.ops, cp.n_edges, spec.n_angles).vectors:
        o, e, s, c, a = (int(x) for x in vec)
        act = FoldAction.from_vector([OPS.index(spec.ops[o]), e, s, c, a])
        out[o, e, s, c, a] = sim.step(cp, state, act).valid
    return out


def sample_states(env: OrigamiEnv, n_random: int, seed: int) -> list:
    """The expert trajectory's states and a random walk over valid actions."""
    env.reset(seed=seed)
    states = [env.state]
    for act in env.task.expert_actions[:-1]:
        env.step(env.encode_action(act))
        states.append(env.state)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    for _ in range(n_random):
        valid = [a for a in env.valid_actions() if a.op is not Op.STOP]
        env.step(env.encode_action(valid[int(rng.integers(len(valid)))]))
        states.append(env.state)
    return states


@pytest.mark.parametrize("iid", [0, 5])
def test_fast_joint_mask_equals_brute_force(iid):
    inst = list_instances(category="dog_face")[iid]
    env = OrigamiEnv(instance=inst, **SMALL, mask_in_obs=False)
    MaskComputer._cache.clear()
    for state in sample_states(env, n_random=3, seed=iid):
        env.set_state(state)
        fast = env.joint_action_mask()
        slow = brute_force(env)
        np.testing.assert_array_equal(fast, slow)
    stats = env.masker.stats
    assert stats["deduped"] > 0  # the shortcuts were exercised, not bypassed


def test_mask_agrees_with_env_steps():
    env = OrigamiEnv(instance=list_instances(category="dog_face")[2], **SMALL, mask_in_obs=False)
    env.reset(seed=0)
    env.step(env.encode_action(env.task.expert_actions[0]))
    joint = env.joint_action_mask()
    snap = env.get_state()
    rng = np.random.default_rng(1)
    idx = np.argwhere(joint)
    on = idx[rng.choice(len(idx), size=min(15, len(idx)), replace=False)]
    off = np.argwhere(~joint[:, : env.task.cp.n_edges])
    off = off[rng.choice(len(off), size=15, replace=False)]
    for vec, expect in [(v, True) for v in on] + [(v, False) for v in off]:
        env.set_state(snap)
        _, _, _, _, info = env.step(vec)
        op = env.space_spec.ops[vec[0]]
        canonical = all(used or vec[k + 1] == 0 for k, used in enumerate(uses_slots(op)))
        if canonical:
            assert info["valid"] == expect, (vec, info["reason"])


def test_stop_always_valid_and_padding_masked():
    env = OrigamiEnv(instance=list_instances(category="dog_face")[0], **SMALL)
    env.reset(seed=0)
    joint = env.joint_action_mask()
    stop = env.space_spec.ops.index(Op.STOP)
    assert joint[stop, 0, 0, 0, 0] and joint[stop].sum() == 1  # one canonical index
    assert not joint[:, env.task.cp.n_edges :].any()


def test_factorized_mask_is_the_projection_over_slot_users():
    env = OrigamiEnv(instance=list_instances(category="dog_face")[0], **SMALL, mask_mode="exact")
    env.reset(seed=0)
    joint = env.joint_action_mask()
    fac = env.action_masks()
    nvec = env.space_spec.nvec
    assert fac.dtype == bool and fac.shape == (nvec.sum(),)
    parts = np.split(fac, np.cumsum(nvec)[:-1])
    np.testing.assert_array_equal(parts[0], joint.reshape(len(nvec) and nvec[0], -1).any(1))
    edge_users = [o for o, op in enumerate(env.space_spec.ops) if uses_slots(op)[0]]
    np.testing.assert_array_equal(parts[1], joint[edge_users].any(axis=(0, 2, 3, 4)))
    cp = env.task.cp
    assert not parts[1][np.flatnonzero(cp.edges_is_boundary)].any()  # outline never a seed
    assert all(p.any() for p in parts)
    # only stop valid: every dimension still has an entry
    only_stop = np.zeros_like(joint)
    only_stop[env.space_spec.ops.index(Op.STOP), 0, 0, 0, 0] = True
    parts = np.split(factorize(only_stop, env.space_spec.ops), np.cumsum(nvec)[:-1])
    assert all(p.sum() == 1 and p[0] for p in parts[1:])


def test_op_vocabulary_restricts_actions():
    ops = ("valley", "mountain", "stop")
    env = OrigamiEnv(instance=list_instances(category="dog_face")[0], ops=ops, **SMALL)
    env.reset(seed=0)
    assert env.action_space.nvec.tolist() == [3, 32, 2, 2, 8]
    assert {a.op.value for a in env.valid_actions()} <= set(ops)
    _, _, _, _, info = env.step_json('{"op": "turn_over"}')
    assert info["reason"] == "bad_token"


def test_cache_reuses_masks_across_step_counts():
    inst = get_instance(list_instances(category="dog_face")[0])
    env = OrigamiEnv(instance=inst.id, **SMALL)
    env.reset(seed=0)
    env.joint_action_mask()
    hits = env.masker.stats["cache_hits"]
    env.set_state(inst.start.evolve(t=7))  # same configuration, later step
    env.joint_action_mask()
    assert env.masker.stats["cache_hits"] > hits


LINE_OPS = ("valley", "mountain", "precrease", "unfold", "turn_over", "rotate", "stop")


@pytest.mark.parametrize(
    "category,iid,ops", [("dog_face", 0, None), ("dog_face", 5, None), ("crane", 0, LINE_OPS)]
)
def test_cheap_candidates_contain_every_valid_action(category, iid, ops):
    """The default (cheap) mask never masks out a valid action: on expert and random-walk
    states, the candidate set contains the exact valid set, and the factorized mask
    contains the exact mask's projection. (The crane runs the line ops only, on the first
    expert states: its exact all-op masks take seconds per state.)"""
    inst = list_instances(category=category)[iid]
    kw = SMALL if category == "dog_face" else {}
    env = OrigamiEnv(instance=inst, **kw, ops=ops, mask_in_obs=False)
    if category == "crane":
        env.reset(seed=iid)
        states = list(get_instance(inst).states)[:6]
    else:
        states = sample_states(env, n_random=3, seed=iid)
    table = action_table(env.space_spec.ops, env.task.cp.n_edges, env.space_spec.n_angles)
    pruned = 0
    for state in states:
        env.set_state(state)
        valid = set(env.masker.valid_rows(env.task.cp, state).tolist())
        cand = set(env.candidate_rows().tolist())
        assert valid <= cand, sorted(valid - cand)[:5]
        pruned += len(table) - len(cand)
        exact = factorize(env.joint_action_mask(), env.space_spec.ops)
        cheap = env.action_masks()
        assert not (exact & ~cheap).any()
        np.testing.assert_array_equal(
            cheap, factorize_rows(table, env.candidate_rows(), env.space_spec.nvec)
        )
    assert pruned > 0  # the cheap conditions do reject something


def test_factorize_rows_equals_factorize():
    env = OrigamiEnv(instance=list_instances(category="dog_face")[1], **SMALL, mask_in_obs=False)
    env.reset(seed=0)
    table = action_table(env.space_spec.ops, env.task.cp.n_edges, env.space_spec.n_angles)
    rng = np.random.default_rng(0)
    for rows in (env.masker.valid_rows(env.task.cp, env.state), rng.choice(len(table), 40), []):
        joint = np.zeros(env.space_spec.joint_shape, dtype=bool)
        v = table.vectors[np.asarray(rows, dtype=np.int64)]
        joint[v[:, 0], v[:, 1], v[:, 2], v[:, 3], v[:, 4]] = True
        np.testing.assert_array_equal(
            factorize_rows(table, rows, env.space_spec.nvec), factorize(joint, env.space_spec.ops)
        )


def test_sample_valid_action_is_valid_and_covers_the_valid_set():
    env = OrigamiEnv(instance=list_instances(category="dog_face")[0], **SMALL, mask_in_obs=False)
    env.reset(seed=0)
    env.step(env.encode_action(env.task.expert_actions[0]))
    valid = {tuple(env.encode_action(a)) for a in env.valid_actions()}
    rng = np.random.default_rng(0)
    seen = {tuple(env.sample_valid_action(rng)) for _ in range(40 * len(valid))}
    assert seen == valid  # every draw valid, and (with 40 draws per action) all of them
    snap = env.get_state()
    vec = env.sample_valid_action(rng)
    _, _, _, _, info = env.step(vec)  # the probe's memo answers the step
    assert info["valid"] and env.state is not snap.state
