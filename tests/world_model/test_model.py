"""The world model's forward pass: features, batching, eq. 2, the planner's predict API."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fold_env.envs.origami.observation import node_edge_features
from fold_env.sim.actions import FoldAction
from fold_env.sim.level0 import Level0Sim
from world_model.data import FEATURE_SPEC, predict_inputs, task_for, task_states
from world_model.model import WMConfig, WorldModel


def _model(seed: int = 0, **kw: int) -> WorldModel:
    torch.manual_seed(seed)
    return WorldModel(WMConfig(hidden=kw.get("hidden", 16), layers=kw.get("layers", 2))).eval()


def _row_state(store, r: int):
    """The row's state rebuilt from its instance (as the cache does), for comparisons."""
    a = store.arrays
    iid = store.instance_ids[int(a["row_instance"][r])]
    return task_for(iid), task_states(iid)[int(a["row_step"][r])]


def test_batch_features_are_the_envs_features(tiny_store) -> None:
    """The cached batch rebuilds exactly node_edge_features of each row's state (expert
    rows: the instance's state s_k)."""
    a = tiny_store.arrays
    rows = np.flatnonzero(a["row_kind"] == 0)[:5]
    for r in rows:
        task, state = _row_state(tiny_store, int(r))
        nodes, edges = node_edge_features(task, state, FEATURE_SPEC)
        b = tiny_store.batch([r])
        np.testing.assert_array_equal(b["node_x"].numpy(), nodes)
        np.testing.assert_array_equal(b["edge_x"].numpy(), edges)
        # and the planner's inputs for the same (state, action) are the same batch
        x = predict_inputs(task, state, [FoldAction.from_vector(a["row_action"][r].tolist())])
        for k in ("node_x", "edge_x", "edge_index", "graph_x", "action", "edge_faces"):
            torch.testing.assert_close(x[k], b[k], rtol=0, atol=0)
        for k in ("face_vertex", "face_next", "face_of", "n_faces"):
            torch.testing.assert_close(x[k], b[k], rtol=0, atol=0)


def test_face_orientation_is_the_states_as_the_viewer_sees_it(tiny_store) -> None:
    """The model's per-edge face orientation (from paper and folded positions) equals the
    state's face orientations, mirrored when turned over."""
    a = tiny_store.arrays
    for r in np.flatnonzero(a["row_kind"] == 0)[:12]:
        task, state = _row_state(tiny_store, int(r))
        x = tiny_store.batch([r])
        got = WorldModel._face_orientation(x).numpy()
        faces = np.asarray(task.cp.edges_faces)
        want = np.where(faces >= 0, state.faces_orientation[faces], 0) * (
            -1 if state.flipped else 1
        )
        np.testing.assert_array_equal(got, want)


def test_batching_variable_size_graphs_equals_one_by_one(tiny_store) -> None:
    model = _model()
    sizes = tiny_store.row_ne
    # rows of different sizes, in an order that mixes them
    rows = np.concatenate([np.argsort(sizes)[:4], np.argsort(-sizes)[:4]])
    assert len(set(sizes[rows].tolist())) > 1
    with torch.no_grad():
        out = model(tiny_store.batch(rows))
        e0 = 0
        for j, r in enumerate(rows):
            one = model(tiny_store.batch([r]))
            n_e = int(sizes[r])
            for k in ("delta", "mask_logit", "violation_logit"):
                torch.testing.assert_close(out[k][e0 : e0 + n_e], one[k], atol=1e-5, rtol=1e-4)
            for k in ("valid_logit", "goal", "reason_logits"):
                torch.testing.assert_close(out[k][j], one[k][0], atol=1e-5, rtol=1e-4)
            e0 += n_e


def test_residual_update_formula(tiny_store) -> None:
    """ŝ_{t+1} = s_t + Δŝ_t ⊙ expand(m̂_t) on both channels (α in degrees, ρ)."""
    model = _model()
    b = tiny_store.batch(np.arange(8))
    with torch.no_grad():
        out = model(b)
        alpha, rho = b["alpha_deg"], b["edge_x"][:, 1]
        na, nr = model.next_state(alpha, rho, out)
    m = torch.sigmoid(out["mask_logit"])
    torch.testing.assert_close(na, alpha + 180.0 * out["delta"][:, 0] * m)
    torch.testing.assert_close(nr, rho + out["delta"][:, 1] * m)
    # an edge whose mask is (forced) closed keeps its state exactly
    out["mask_logit"] = torch.full_like(out["mask_logit"], -1e4)
    na, nr = model.next_state(alpha, rho, out)
    torch.testing.assert_close(na, alpha, rtol=0, atol=0)
    torch.testing.assert_close(nr, rho, rtol=0, atol=0)


def test_predict_gives_each_candidate_in_one_pass(tiny_store) -> None:
    model = _model()
    iid = tiny_store.instance_ids[0]
    task, states = task_for(iid), task_states(iid)
    state = states[1]
    sim = Level0Sim()
    creases = np.flatnonzero(task.creases)
    actions = [FoldAction.make("valley", int(e), "left", "all", 180.0) for e in creases[:5]]
    actions += [FoldAction.make("turn_over"), FoldAction.make("stop")]
    pred = model.predict(task, state, actions)
    k, n_e = len(actions), task.cp.n_edges
    assert pred.next_alpha.shape == pred.mask.shape == pred.violation.shape == (k, n_e)
    assert pred.valid.shape == pred.goal.shape == (k,)
    assert pred.reason.shape == (k, len(pred.reasons))
    np.testing.assert_allclose(pred.reason.sum(1), 1.0, rtol=1e-5)
    assert ((pred.mask >= 0) & (pred.mask <= 1)).all() and (
        (pred.goal >= 0) & (pred.goal <= 1)
    ).all()
    for j, a in enumerate(actions):  # one candidate alone: the same numbers
        one = model.predict(task, state, [a])
        np.testing.assert_allclose(one.next_alpha[0], pred.next_alpha[j], atol=1e-4)
        np.testing.assert_allclose(one.valid[0], pred.valid[j], atol=1e-5)
    assert sim.step(task.cp, state, actions[0]) is not None  # the actions are well formed
    snapped = pred.snapped_alpha()
    assert (np.mod(snapped, 22.5) == 0).all() and (np.abs(snapped) <= 180).all()


@pytest.mark.parametrize("op", ["turn_over", "rotate"])
def test_actions_without_a_seed_edge_have_no_line_features(tiny_store, op: str) -> None:
    model = _model()
    iid = tiny_store.instance_ids[0]
    task, state = task_for(iid), task_states(iid)[0]
    action = FoldAction.make(op, angle=90.0) if op == "rotate" else FoldAction.make(op)
    x = predict_inputs(task, state, [action])
    gr = model._graph(x)
    node, edge = model._line_features(x, gr)
    assert float(node.abs().sum()) == 0.0
    assert float(edge[:, :6].abs().sum()) == 0.0
