"""The data engine's labels for the world model: the per-edge violation target, the
``noop`` flag, and perturbation kinds that reach every reason Level-0 can give.

One shard of a few instances that build fast, across categories (a line-fold model, a
precrease-heavy one, a 3-D one, one with a compound op, and a box with valid no-ops),
made once per module with :func:`make_shard` and checked row by row.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np
import pytest

from fold_env.dataengine.engine import KIND_NAMES, REASONS, make_shard
from fold_env.dataengine.perturb import KINDS, REACHED_REASONS, UNREACHED_REASONS
from fold_env.sim.actions import FoldAction
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.reasons import Reason
from fold_env.tasks import get_instance, list_instances

#: Train instances of these categories reach every reachable reason between them
#: (``unsupported``: a compound op with scope ``flap``, from house's collapse).
REASON_CATEGORIES = ("dog_face", "heart", "kabuto", "house")


def _ids() -> list[str]:
    ids = [list_instances(split="train", category=c)[0] for c in REASON_CATEGORIES]
    # a masu box that keeps its precreases: perturbations that precrease an edge the paper
    # already has are valid and change nothing (any split: only the labels are checked)
    box = [i for i in list_instances(category="masu_box") if "unfold=no" in i]
    return [*ids, (box or list_instances(category="masu_box"))[0]]


@pytest.fixture(scope="module")
def shard() -> dict[str, Any]:
    data, n, stats = make_shard(_ids(), seed=0)
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    assert len(arrays["kind"]) == n > 0
    return {"a": arrays, "stats": stats}


def _rag(a: dict[str, np.ndarray], key: str, i: int) -> np.ndarray:
    off = a[f"{key}_offsets"]
    return a[key][off[i] : off[i + 1]]


def _rows(shard: dict[str, Any]):  # type: ignore[no-untyped-def]
    """Every row: index, kind, instance, the state it is labelled at, its action and a
    fresh step result."""
    a = shard["a"]
    sim = Level0Sim()
    insts = [get_instance(str(i)) for i in a["instance_ids"]]
    for i in range(len(a["kind"])):
        inst = insts[int(a["instance"][i])]
        cp = inst.cp
        state = inst.states[int(a["step"][i])]
        prefix = a["prefix"][i].tolist()
        if prefix[0] >= 0:
            first = sim.step(cp, state, FoldAction.from_vector(prefix, n_edges=cp.n_edges))
            assert first.valid  # the engine makes no row behind an invalid prefix
            state = first.next_state
        action = FoldAction.from_vector(a["action"][i].tolist(), n_edges=cp.n_edges)
        kind = KIND_NAMES[int(a["kind"][i])]
        yield i, kind, inst, state, action, sim.step(cp, state, action)


@pytest.fixture(scope="module")
def rows(shard: dict[str, Any]) -> list[tuple]:
    return list(_rows(shard))


def _reference_target(cp: Any, att: dict[str, Any]) -> np.ndarray:
    """The violation target written out independently of the engine: attributed edges,
    the edges along each attributed face's vertex cycle, the edges at attributed
    vertices."""
    ev = [tuple(sorted(map(int, e))) for e in cp.edges_vertices]
    index = {e: i for i, e in enumerate(ev)}
    out = np.zeros(cp.n_edges, dtype=bool)
    for e in att["edges"]:
        out[e] = True
    for f in att["faces"]:
        cyc = [int(v) for v in cp.faces_vertices[f]]
        for u, v in zip(cyc, cyc[1:] + cyc[:1], strict=True):
            out[index[tuple(sorted((u, v)))]] = True
    for v in att["vertices"]:
        out |= (np.asarray(cp.edges_vertices) == v).any(axis=1)
    return out


def test_the_reason_lists_cover_the_enum() -> None:
    """Every code is either reached by the kinds or documented as unreachable."""
    assert set(REACHED_REASONS).isdisjoint(UNREACHED_REASONS)
    assert set(REACHED_REASONS) | set(UNREACHED_REASONS) == {r.value for r in Reason}
    assert set(REASONS) == {r.value for r in Reason}
    assert KIND_NAMES == ("expert", *KINDS)


def test_a_small_generation_reaches_every_reachable_reason(shard: dict[str, Any]) -> None:
    a = shard["a"]
    seen = {REASONS[r] for r in a["reason"]}
    assert seen == set(REACHED_REASONS), seen ^ set(REACHED_REASONS)
    kinds = {KIND_NAMES[k] for k in a["kind"]}
    assert kinds == set(KIND_NAMES), set(KIND_NAMES) - kinds


def test_outline_edge_and_after_partial_reach_their_reasons(rows: list[tuple]) -> None:
    n = {"outline_edge": 0, "after_partial": 0}
    for _, kind, inst, state, action, r in rows:
        if kind == "outline_edge":
            n[kind] += 1
            cp = inst.cp
            assert cp.edges_is_boundary[action.edge] or cp.edges_assignment[action.edge] == "B"
            assert r.reason is Reason.EDGE_NOT_CREASE and r.info["attribution"]["edges"]
        elif kind == "after_partial":
            n[kind] += 1
            assert not state.is_flat  # the prefix stopped a_k at a partial angle
            assert r.valid or r.reason is Reason.NOT_FLAT
    assert n["outline_edge"] > 0 and n["after_partial"] > 0


def test_every_row_matches_a_fresh_step(shard: dict[str, Any], rows: list[tuple]) -> None:
    a = shard["a"]
    for i, _, _, state, _, r in rows:
        assert bool(a["valid"][i]) == r.valid
        assert REASONS[int(a["reason"][i])] == r.reason.value
        assert np.array_equal(_rag(a, "alpha", i), state.alpha.astype(np.float32))
        assert np.array_equal(_rag(a, "mask", i), r.mask)
        assert int(a["psi"][i]) == state.psi and int(a["next_psi"][i]) == r.next_state.psi
        assert bool(a["next_flipped"][i]) == r.next_state.flipped
        assert int(a["next_t"][i]) == r.next_state.t


def test_violation_target_localizes_every_invalid_row(
    shard: dict[str, Any], rows: list[tuple]
) -> None:
    """On an invalid row the target is the attribution's edges, its faces' edges and its
    vertices' edges, and it is non-empty (almost) everywhere; the affected mask stays all
    false. On a valid row the target is all false and the mask is the simulator's."""
    a = shard["a"]
    invalid = empty = 0
    for i, _, inst, _, _, r in rows:
        target = _rag(a, "violation", i)
        assert target.dtype == bool and target.shape == (inst.cp.n_edges,)
        if r.valid:
            assert not target.any()
            continue
        invalid += 1
        att = r.info["attribution"]
        assert np.array_equal(target, _reference_target(inst.cp, att))
        assert not _rag(a, "mask", i).any()
        empty += not target.any()
    assert invalid > 0
    assert empty <= 0.01 * invalid
    stats = shard["stats"]
    assert stats["violation:rows"] == invalid
    assert sum(v for k, v in stats.items() if k.startswith("violation:empty:")) == empty


def test_noop_flags_exactly_the_valid_rows_that_change_nothing(
    shard: dict[str, Any], rows: list[tuple]
) -> None:
    a = shard["a"]
    flagged = 0
    for i, _, _, state, _, r in rows:
        same = r.next_state.evolve(t=0).key == state.evolve(t=0).key
        assert bool(a["noop"][i]) == (r.valid and same)
        if a["noop"][i]:
            flagged += 1
            assert not _rag(a, "mask", i).any()
            assert np.array_equal(_rag(a, "next_alpha", i), _rag(a, "alpha", i))
    assert flagged > 0  # the box's re-precreases
    stats = shard["stats"]
    assert sum(v for k, v in stats.items() if k.endswith(":noop")) == flagged


def test_make_shard_is_deterministic() -> None:
    ids = _ids()[:2]
    assert make_shard(ids, seed=0)[0] == make_shard(ids, seed=0)[0]
    assert make_shard(ids, seed=0)[0] != make_shard(ids, seed=1)[0]
