"""The vectorized flat-folded geometry equals the face-by-face walk it replaced.

:func:`fold_env.sim.flat.flat_geometry` composes each breadth-first level of faces in one
pass; ``reference_geometry.reference_flat_geometry`` is the plain walk. On the fixtures'
crease patterns (every root face of the small ones), on patterns whose creases do not
close (random subsets of creases folded), and on random foldings, both give the same
transforms (bit for bit), orientations, vertex positions, closure error and worst vertex.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import FIXTURES
from hypothesis import given, settings
from hypothesis import strategies as st
from reference_geometry import reference_flat_geometry
from test_layers import small_foldings

from fold_env.cp import CreasePattern, load
from fold_env.sim.flat import flat_geometry

#: Files drawn with imprecise coordinates (generic floats, not the grid values of the others):
#: on them the batched products and the walk's single 2x2 products differ in the last bit
#: (numpy's matmul loops for a stack and for one matrix do not round alike; Golden Weave:
#: 21 face matrices of 301 from root 0, by at most 1.1e-14). They are compared to 1e-12.
IMPRECISE = (
    "025_lang_Golden_Weave.fold",
    "072_tanakaoripa_Infinity_2.fold",
    "250_juan_Velociraptor.fold",
)
FILES = [
    p
    for p in sorted((FIXTURES / "flat-folder").glob("*.fold"))
    + sorted((FIXTURES / "fold").glob("*.fold"))
    if p.name not in IMPRECISE
]


def _same(cp: CreasePattern, folded: np.ndarray, root: int) -> None:
    got = flat_geometry(cp, folded, root_face=root)
    ref = reference_flat_geometry(cp, folded, root_face=root)
    # bit for bit, the signs of zeros included (later steps read them)
    assert got.faces_matrix.tobytes() == ref.faces_matrix.tobytes()
    assert got.faces_translation.tobytes() == ref.faces_translation.tobytes()
    np.testing.assert_array_equal(got.faces_orientation, ref.faces_orientation)
    np.testing.assert_allclose(
        got.vertices_coords, ref.vertices_coords, rtol=0, atol=1e-12 * cp.scale
    )
    assert got.closure_error == pytest.approx(ref.closure_error, abs=1e-12)
    if ref.closure_error > 1e-9:  # a real disagreement: the same vertex is the worst
        assert got.worst_vertex == ref.worst_vertex


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_fixtures_fold_alike(path) -> None:
    cp = load(path)
    if not cp.is_sheet:
        pytest.skip("no faces")
    roots = range(cp.n_faces) if cp.n_faces <= 24 else (0, cp.n_faces // 2, cp.n_faces - 1)
    for root in roots:
        _same(cp, cp.folded_edges, root)
    # creases that do not close: the closure error is measured the same way
    rng = np.random.default_rng(len(path.stem))
    for _ in range(3):
        folded = cp.folded_edges & (rng.random(cp.n_edges) < 0.6)
        _same(cp, folded, 0)


@pytest.mark.parametrize("name", IMPRECISE)
def test_imprecise_fixtures_fold_alike_to_rounding(name: str) -> None:
    cp = load(FIXTURES / "flat-folder" / name)
    for root in (0, cp.n_faces // 2, cp.n_faces - 1):
        got = flat_geometry(cp, cp.folded_edges, root_face=root)
        ref = reference_flat_geometry(cp, cp.folded_edges, root_face=root)
        np.testing.assert_allclose(got.faces_matrix, ref.faces_matrix, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            got.faces_translation, ref.faces_translation, rtol=0, atol=1e-12 * cp.scale
        )
        np.testing.assert_array_equal(got.faces_orientation, ref.faces_orientation)
        assert got.closure_error == pytest.approx(ref.closure_error, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(small_foldings(), st.integers(0, 10_000))
def test_random_foldings_fold_alike(cp: CreasePattern, k: int) -> None:
    _same(cp, cp.folded_edges, k % cp.n_faces)
