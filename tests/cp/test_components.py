"""The numpy graph primitives that replaced scipy on the load and check paths give scipy's
answers exactly, and the bounded pair search gives the unbounded one's pairs in order."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from fold_env.cp.components import component_labels, near_pairs
from fold_env.cp.errors import SizeLimitError
from fold_env.cp.planarize import candidate_pairs


def _kdtree_pairs(p: np.ndarray, eps: float) -> np.ndarray:
    if len(p) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    ref = cKDTree(p).query_pairs(eps, output_type="ndarray").astype(np.int64)
    return ref[np.lexsort((ref[:, 1], ref[:, 0]))] if len(ref) else ref.reshape(0, 2)


@pytest.mark.parametrize("seed", range(6))
def test_near_pairs_are_the_kd_trees(seed: int) -> None:
    rng = np.random.default_rng(seed)
    cases = [
        (rng.random((300, 2)), 0.05),  # random: the grid path
        (np.round(rng.random((300, 2)) * 10) / 10, 0.1),  # a lattice with repeats, at eps
        (rng.random((200, 2)) * 1e6 + 1e7, 1e3),  # far from the origin
        (np.column_stack([np.zeros(200), rng.random(200)]), 0.01),  # one vertical line
        (np.round(rng.random((200, 2)) * 4) / 4, 1e-9),  # coincident points, tiny radius
        (rng.random((1, 2)), 0.5),
    ]
    for p, eps in cases:
        assert np.array_equal(near_pairs(p, eps), _kdtree_pairs(p, eps))


@settings(max_examples=60, deadline=None)
@given(
    pts=st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=0, max_size=60),
    eps=st.sampled_from([0.0, 0.5, 1.0, 1.5, 2.0, 5.0]),
)
def test_near_pairs_on_integer_lattices(pts: list[tuple[int, int]], eps: float) -> None:
    p = np.asarray(pts, dtype=np.float64).reshape(-1, 2) * 0.25
    assert np.array_equal(near_pairs(p, eps * 0.25), _kdtree_pairs(p, eps * 0.25))


def test_near_pairs_refuses_a_pile_of_coincident_points() -> None:
    with pytest.raises(SizeLimitError, match="max_candidate_pairs"):
        near_pairs(np.zeros((3000, 2)), 1e-6, max_pairs=10_000)


@pytest.mark.parametrize("seed", range(5))
def test_component_labels_are_scipys(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(40):
        n = int(rng.integers(1, 300))
        m = int(rng.integers(0, 2 * n))
        a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        graph = coo_matrix((np.ones(m), (a, b)), shape=(n, n))
        _, want = connected_components(graph, directed=False)
        assert np.array_equal(component_labels(n, a, b), want)
    path = np.arange(1000)[::-1]  # a long path numbered against its order
    assert (component_labels(1000, path[:-1], path[1:]) == 0).all()


@pytest.mark.parametrize("kind", ["random", "lattice", "horizontal"])
def test_bounded_candidate_pairs_are_the_unbounded_ones(kind: str) -> None:
    rng = np.random.default_rng(7)
    n = 3000
    if kind == "random":
        a = rng.random((n, 2))
        b = a + rng.normal(0, 0.02, (n, 2))
    elif kind == "lattice":
        a = np.round(rng.random((n, 2)) * 20) / 20
        b = a + np.round(rng.normal(0, 0.1, (n, 2)) * 20) / 20
    else:
        a = rng.random((n, 2))
        b = a + np.array([0.05, 0.0])
    i0, j0 = candidate_pairs(a, b, 1e-9)
    i1, j1 = candidate_pairs(a, b, 1e-9, max_pairs=10**9)
    assert np.array_equal(i0, i1) and np.array_equal(j0, j1)
    with pytest.raises(SizeLimitError, match="max_candidate_pairs"):
        candidate_pairs(a, b, 1e-9, max_pairs=len(i0) - 1)
