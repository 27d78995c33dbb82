"""Canonicalization Φ: idempotent, invariant to input order; the 8 symmetries and their maps."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import FIXTURES
from hypothesis import given, settings
from hypothesis import strategies as st

from fold_env.cp import (
    SYMMETRIES,
    CreasePattern,
    apply_symmetry,
    canonical_orbit,
    canonicalize,
    load,
    symmetry_map,
)

CP_FILES = [
    "flat-folder/002_traditional_Kabuto.fold",
    "flat-folder/001_traditional_Sailboat.fold",
    "flat-folder/038_traditionaloripa_Yakko.fold",
    "flat-folder/082_traditionaloripa_4_Birdbase.fold",
    "flat-folder/003_brown_3x3_A2.fold",
    "rabbit-ear-mit/crane.fold",
    "rabbit-ear-mit/kite.fold",
    "fold/diagonal-cp.fold",
]


def same_cp(a: CreasePattern, b: CreasePattern) -> bool:
    return (
        np.array_equal(a.vertices_coords, b.vertices_coords)
        and np.array_equal(a.edges_vertices, b.edges_vertices)
        and np.array_equal(a.edges_assignment, b.edges_assignment)
        and np.array_equal(a.edges_foldAngle, b.edges_foldAngle)
        and a.faces_vertices == b.faces_vertices
    )


def permuted(cp: CreasePattern, rng: np.random.Generator) -> CreasePattern:
    """The same pattern with vertices, edges, faces, edge directions and face starts shuffled."""
    pv = rng.permutation(cp.n_vertices)  # new position of old vertex i
    inv = np.argsort(pv)
    coords = cp.vertices_coords[inv]
    pe = rng.permutation(cp.n_edges)
    edges = pv[cp.edges_vertices[pe]]
    flip = rng.random(cp.n_edges) < 0.5
    edges[flip] = edges[flip][:, ::-1]
    faces = []
    for f in rng.permutation(cp.n_faces):
        cyc = [int(pv[v]) for v in cp.faces_vertices[f]]
        k = int(rng.integers(len(cyc)))
        faces.append(cyc[k:] + cyc[:k])
    return CreasePattern.from_arrays(
        coords, edges, cp.edges_assignment[pe].tolist(), cp.edges_foldAngle[pe], faces
    )


@pytest.mark.parametrize("name", CP_FILES)
def test_canonical_is_idempotent(name: str) -> None:
    c1, _ = canonicalize(load(FIXTURES / name))
    c2, m2 = canonicalize(c1)
    assert same_cp(c1, c2)
    assert np.array_equal(m2.vertices, np.arange(c1.n_vertices))
    assert not m2.edges_flipped.any()


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(CP_FILES), st.integers(0, 2**32 - 1))
def test_canonical_is_invariant_to_input_order(name: str, seed: int) -> None:
    cp = load(FIXTURES / name)
    shuffled = permuted(cp, np.random.default_rng(seed))
    assert same_cp(canonicalize(cp)[0], canonicalize(shuffled)[0])


@pytest.mark.parametrize("name", CP_FILES)
def test_index_map_carries_elements(name: str) -> None:
    cp = load(FIXTURES / name)
    canon, m = canonicalize(cp)
    assert np.array_equal(canon.vertices_coords[m.vertices], cp.vertices_coords)
    e = m.vertices[cp.edges_vertices]
    e[m.edges_flipped] = e[m.edges_flipped][:, ::-1]
    assert np.array_equal(canon.edges_vertices[m.edges], e)
    assert np.array_equal(canon.edges_assignment[m.edges], cp.edges_assignment)
    for f, cyc in enumerate(cp.faces_vertices):
        assert sorted(canon.faces_vertices[m.faces[f]]) == sorted(m.vertices[list(cyc)].tolist())
    # Edges run from the lower to the higher vertex id and are sorted.
    assert (canon.edges_vertices[:, 0] < canon.edges_vertices[:, 1]).all()
    keys = canon.edges_vertices[:, 0] * canon.n_vertices + canon.edges_vertices[:, 1]
    assert (np.diff(keys) > 0).all()
    assert (canon.faces_area > 0).all()


@pytest.mark.parametrize("sym", list(SYMMETRIES))
@pytest.mark.parametrize("name", CP_FILES[:4])
def test_symmetry_map_sends_each_element_to_its_image(name: str, sym: str) -> None:
    cp = load(FIXTURES / name)
    canon, _ = canonicalize(cp)
    gcanon, m = symmetry_map(cp, sym)
    moved = apply_symmetry(canon, sym)  # same indices as canon
    assert np.allclose(gcanon.vertices_coords[m.vertices], moved.vertices_coords, atol=1e-12)
    e = m.vertices[canon.edges_vertices]
    e[m.edges_flipped] = e[m.edges_flipped][:, ::-1]
    assert np.array_equal(gcanon.edges_vertices[m.edges], e)
    assert np.array_equal(gcanon.edges_assignment[m.edges], canon.edges_assignment)
    for f, cyc in enumerate(canon.faces_vertices):
        assert sorted(gcanon.faces_vertices[m.faces[f]]) == sorted(m.vertices[list(cyc)].tolist())
    assert (gcanon.faces_area > 0).all()
    # Φ(g(cp)) does not depend on the input order either.
    shuffled = permuted(cp, np.random.default_rng(7))
    assert same_cp(symmetry_map(shuffled, sym)[0], gcanon)


def test_rotations_compose_to_the_identity() -> None:
    cp = canonicalize(load(FIXTURES / "rabbit-ear-mit/crane.fold"))[0]
    g = cp
    for _ in range(4):
        g = apply_symmetry(g, "rot90")
    assert same_cp(canonicalize(g)[0], cp) or np.allclose(
        canonicalize(g)[0].vertices_coords, cp.vertices_coords, atol=1e-12
    )
    assert np.array_equal(canonicalize(g)[0].edges_vertices, cp.edges_vertices)


def test_orbit_size_is_eight_over_the_stabilizer() -> None:
    # |orbit| = 8 / |stabilizer|: the diagonal square is fixed by 4 symmetries, the kabuto
    # by its mirror (2), the sailboat and Rabbit Ear's crane (head and tail differ) by none.
    def distinct(cp: CreasePattern) -> int:
        keys = set()
        for g, _ in canonical_orbit(cp).values():
            keys.add(
                (
                    np.round(g.vertices_coords, 9).tobytes(),
                    g.edges_vertices.tobytes(),
                    "".join(g.edges_assignment.tolist()),
                )
            )
        return len(keys)

    assert distinct(load(FIXTURES / "fold/diagonal-cp.fold")) == 2  # stabilizer of order 4
    assert distinct(load(FIXTURES / "flat-folder/002_traditional_Kabuto.fold")) == 4
    assert distinct(load(FIXTURES / "flat-folder/001_traditional_Sailboat.fold")) == 8
    assert distinct(load(FIXTURES / "rabbit-ear-mit/crane.fold")) == 8


def test_unknown_symmetry_is_a_clear_error() -> None:
    with pytest.raises(KeyError, match="unknown symmetry"):
        apply_symmetry(load(FIXTURES / "fold/diagonal-cp.fold"), "rot45")


def _all_sheet_fixtures() -> list[str]:
    from conftest import fixture_rows

    names = []
    for name in sorted(fixture_rows()):
        cp = load(FIXTURES / name)
        if cp.is_sheet:
            names.append(name)
    return names


ALL_SHEETS = _all_sheet_fixtures()


@pytest.mark.parametrize("name", ALL_SHEETS)
def test_every_fixture_canonical_form_is_order_and_symmetry_consistent(name: str) -> None:
    cp = load(FIXTURES / name)
    canon, _ = canonicalize(cp)
    assert same_cp(canonicalize(canon)[0], canon)
    for seed in range(3):
        assert same_cp(canonicalize(permuted(cp, np.random.default_rng(seed)))[0], canon)
    for sym in SYMMETRIES:
        gcanon, m = symmetry_map(cp, sym)
        moved = apply_symmetry(canon, sym)
        assert np.allclose(
            gcanon.vertices_coords[m.vertices], moved.vertices_coords, atol=1e-9 * cp.scale
        )
        assert np.array_equal(gcanon.edges_assignment[m.edges], canon.edges_assignment)
        assert (gcanon.faces_area > 0).all()
