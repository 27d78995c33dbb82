"""The small-input fast paths of the layer problem agree with the library calls they replace."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fold_env.cp import canonicalize, load
from fold_env.cp.planarize import candidate_pairs
from fold_env.sim import constraints as cons
from fold_env.sim.state import FoldState


@pytest.mark.parametrize("seed", range(20))
def test_components_match_csgraph(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    m = int(rng.integers(0, 2 * n))
    a, b = rng.integers(0, n, m), rng.integers(0, n, m)
    lab = cons._components(n, a, b)
    g = coo_matrix((np.ones(m), (a, b)), shape=(n, n))
    _, ref = connected_components(g, directed=False)
    # same partition, each node labelled by the smallest node of its component
    for c in np.unique(ref):
        members = np.flatnonzero(ref == c)
        assert (lab[members] == members.min()).all()


@pytest.mark.parametrize("seed", range(10))
def test_unique_matches_numpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.integers(0, 15, int(rng.integers(0, 40)))
    u, first, inv = cons._unique(x)
    ru, rfirst, rinv = np.unique(x, return_index=True, return_inverse=True)
    assert np.array_equal(u, ru)
    assert np.array_equal(first, rfirst)
    assert np.array_equal(inv, rinv.ravel())


@pytest.mark.parametrize("seed", range(10))
def test_candidate_pairs_match_brute_force(seed: int) -> None:
    # Both paths (cached all-pairs index for n <= 256, STRtree above) against a direct
    # bounding-box overlap test of every pair.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 80)) if seed < 7 else int(rng.integers(250, 400))
    a, b = rng.random((n, 2)), rng.random((n, 2))
    b = a + 0.05 * (b - a)
    i, j = candidate_pairs(a, b, 1e-9)
    lo, hi = np.minimum(a, b) - 1e-9, np.maximum(a, b) + 1e-9
    expected = {
        (x, y)
        for x in range(n)
        for y in range(x + 1, n)
        if (lo[x] <= hi[y]).all() and (lo[y] <= hi[x]).all()
    }
    assert set(zip(i.tolist(), j.tolist(), strict=True)) == expected


def test_cluster_lowest_index_wins() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1e-12, 0.0], [1.0, 1e-12], [2.0, 2.0]])
    lab, reps = cons._cluster(pts, 1e-9)
    assert lab.tolist() == [0, 1, 0, 1, 2]
    assert np.array_equal(reps, pts[[0, 1, 4]])


def test_cached_cp_data_per_pattern() -> None:
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    cp = canonicalize(load(root / "reference_models" / "dog.fold"))[0]
    s = FoldState.initial(cp)
    # vertices_folded goes through the per-CP cache; the identity state is the CP itself
    assert np.array_equal(s.vertices_folded, cp.vertices_coords)
    assert np.array_equal(FoldState.initial(cp).vertices_folded, cp.vertices_coords)


def test_shared_vertices_folded_equal_fresh() -> None:
    """A fold recomputes only the moving faces' vertices; the rest are reused. The result
    is bit for bit what a fresh state computes."""
    from pathlib import Path

    from fold_env.sim.level0 import Level0Sim

    root = Path(__file__).resolve().parents[2]
    cp = canonicalize(load(root / "fold_env" / "data" / "crane.fold"))[0]
    sim = Level0Sim()
    state = FoldState.initial(cp)
    n_checked = 0
    for e in range(cp.n_edges):
        if cp.edges_is_boundary[e]:
            continue
        for action in (f"valley e{e} left all 180", f"mountain e{e} right all 180"):
            r = sim.step(cp, state, action)
            if not r.valid:
                continue
            nxt = r.next_state
            fresh = FoldState(  # same fields, nothing cached
                **{f.name: getattr(nxt, f.name) for f in dataclasses.fields(FoldState)}
            )
            assert "vertices_folded" not in fresh.__dict__
            assert r.next_state.vertices_folded.tobytes() == fresh.vertices_folded.tobytes()
            n_checked += 1
            if n_checked % 5 == 0:
                state = r.next_state
        if n_checked > 40:
            break
    assert n_checked > 10
