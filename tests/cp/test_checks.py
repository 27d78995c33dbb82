"""Local checks: Kawasaki error in degrees, Maekawa, odd degree, on hand-made vertices."""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.cp import CreasePattern, local_checks
from fold_env.cp.io.soup import cp_from_segments

SQUARE = [((0, 0), (1, 0)), ((1, 0), (1, 1)), ((1, 1), (0, 1)), ((0, 1), (0, 0))]


def single_vertex(angles_deg: list[float], assign: list[str], centre=(0.5, 0.5)) -> CreasePattern:
    """Creases from the centre of the unit square outwards at the given angles."""
    lines = []
    for a in np.radians(angles_deg):
        d = np.array([np.cos(a), np.sin(a)])
        # Run to the square's edge.
        t = min(
            (1 - centre[0]) / d[0]
            if d[0] > 1e-12
            else np.inf
            if d[0] >= -1e-12
            else -centre[0] / d[0],
            (1 - centre[1]) / d[1]
            if d[1] > 1e-12
            else np.inf
            if d[1] >= -1e-12
            else -centre[1] / d[1],
        )
        lines.append((centre, tuple(np.asarray(centre) + t * d)))
    return cp_from_segments(np.asarray([*SQUARE, *lines], float), ["B"] * 4 + assign)


def centre_vertex(cp: CreasePattern) -> int:
    return int(np.flatnonzero(np.all(np.isclose(cp.vertices_coords, 0.5), axis=1))[0])


def test_flat_foldable_degree_4_vertex_passes() -> None:
    cp = single_vertex([0, 90, 180, 270], ["M", "M", "M", "V"])
    r = local_checks(cp)
    assert r.ok and r.kawasaki_max_error_deg < 1e-9


def test_kawasaki_error_is_half_the_alternating_sum() -> None:
    # Sectors 100, 80, 90, 90: alternating sum 100 - 80 + 90 - 90 = 20 -> error 10 deg.
    cp = single_vertex([0, 100, 180, 270], ["M", "M", "M", "V"])
    r = local_checks(cp)
    v = centre_vertex(cp)
    assert np.isclose(r.kawasaki_error_deg[v], 10.0)
    assert r.kawasaki_failures.tolist() == [v]
    assert not r.ok


def test_maekawa_counts_mountains_and_valleys() -> None:
    cp = single_vertex([0, 90, 180, 270], ["M", "M", "V", "V"])
    r = local_checks(cp)
    assert r.maekawa_failures.tolist() == [centre_vertex(cp)]


def test_unassigned_vertices_are_not_judged_by_maekawa() -> None:
    cp = single_vertex([0, 90, 180, 270], ["U", "U", "U", "U"])
    assert local_checks(cp).ok


def test_odd_degree_vertex_is_reported() -> None:
    cp = single_vertex([0, 120, 240], ["M", "M", "V"])
    r = local_checks(cp)
    assert r.odd_degree.tolist() == [centre_vertex(cp)]
    assert np.isnan(r.kawasaki_error_deg[centre_vertex(cp)])


def test_flat_creases_do_not_count() -> None:
    # A degree-4 vertex whose fourth crease is F is effectively degree 3: odd.
    cp = single_vertex([0, 90, 180, 270], ["M", "M", "V", "F"])
    r = local_checks(cp)
    assert r.degree[centre_vertex(cp)] == 3
    assert not r.ok


def test_straight_degree_2_vertex_passes_and_bent_one_fails() -> None:
    straight = single_vertex([0, 180], ["V", "V"])
    assert local_checks(straight).ok
    bent = single_vertex([0, 170], ["V", "V"])
    assert np.isclose(local_checks(bent).kawasaki_max_error_deg, 10.0)  # |170 - 180|


def test_alternative_assignment_argument() -> None:
    cp = single_vertex([0, 90, 180, 270], ["M", "M", "M", "V"])
    flipped = np.where(cp.edges_assignment == "V", "M", cp.edges_assignment)
    assert local_checks(cp, assignment=flipped).maekawa_failures.tolist() == [centre_vertex(cp)]


@pytest.mark.parametrize("tol", [1e-3, 1.0])
def test_tolerance_changes_the_verdict_not_the_error(tol: float) -> None:
    cp = single_vertex([0, 90.5, 180, 270], ["M", "M", "M", "V"])
    r = local_checks(cp, kawasaki_tol_deg=tol)
    assert np.isclose(r.kawasaki_max_error_deg, 0.5)  # sectors 90.5, 89.5, 90, 90
    assert r.ok == (tol > 0.5)
