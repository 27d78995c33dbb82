"""Level-0 is equivariant under the 8 symmetries of the square.

A line-mode program and its image under a symmetry g (:func:`fold_env.tasks.symmetry.
transform_program`) must get the same verdicts, and every state of the image run must be
the image of the identity run's state: the same faces (matched by their paper centroids
through g) in the same layer order. g acts in the plane of the paper, so "above" (model
+z) is the same in both runs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from fold_env.cp.canonical import SYMMETRIES
from fold_env.sim.program import LineStep, ProgramRun, run_line_program
from fold_env.sim.state import FoldState
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program

NON_IDENTITY = SYMMETRY_NAMES[1:]


def _centroids(state: FoldState) -> np.ndarray:
    cp = state.cp
    return np.array([cp.vertices_coords[list(f)].mean(axis=0) for f in cp.faces_vertices])


def face_map(base: FoldState, image: FoldState, symmetry: str) -> np.ndarray:
    """Per face of ``base``, the face of ``image`` that is its image under ``symmetry``."""
    g = SYMMETRIES[symmetry].astype(float)
    c0, c1 = _centroids(base), _centroids(image)
    moved = (c0 - 0.5) @ g.T + 0.5
    dist = np.linalg.norm(moved[:, None] - c1[None], axis=2)
    match = dist.argmin(axis=1)
    assert dist.min(axis=1).max() < 1e-7, "the crease patterns are not images of each other"
    assert len(set(match.tolist())) == len(match)
    return match


def order_differences(base: FoldState, image: FoldState, symmetry: str) -> list[tuple]:
    """The pairs of ``base`` whose order differs in ``image`` (or that do not overlap there)."""
    m = face_map(base, image, symmetry)
    got = {
        (int(i), int(j)): int(a)
        for (i, j), a in zip(image.pairs.tolist(), image.above.tolist(), strict=True)
    }
    out = []
    for (i, j), a in zip(base.pairs.tolist(), base.above.tolist(), strict=True):
        p, q = int(m[i]), int(m[j])
        b = got.get((min(p, q), max(p, q)))
        if b is not None and p > q:
            b = -b
        if b != a:
            out.append(((i, j), a, b))
    if len(got) != len(base.pairs):
        out.append(("pair count", len(base.pairs), len(got)))
    return out


def label_differences(base: FoldState, image: FoldState, symmetry: str) -> list[tuple]:
    """Edges (matched by their paper midpoints through g) whose crease label differs."""
    g = SYMMETRIES[symmetry].astype(float)
    mid0 = base.cp.vertices_coords[base.cp.edges_vertices].mean(axis=1)
    mid1 = image.cp.vertices_coords[image.cp.edges_vertices].mean(axis=1)
    dist = np.linalg.norm(((mid0 - 0.5) @ g.T + 0.5)[:, None] - mid1[None], axis=2)
    m = dist.argmin(axis=1)
    assert dist.min(axis=1).max() < 1e-7
    return [(e, base.z[e], image.z[m[e]]) for e in range(len(m)) if base.z[e] != image.z[m[e]]]


def assert_equivariant(steps: Sequence[LineStep], symmetry: str) -> ProgramRun:
    """Run ``steps`` and their image; same verdicts, image states step by step."""
    base = run_line_program(steps)
    image = run_line_program(transform_program(steps, symmetry))
    verdicts = [r.valid for r in base.results]
    assert [r.valid for r in image.results] == verdicts, (
        symmetry,
        base.failed_step,
        image.failed_step,
        image.results[-1].info["attribution"].get("message"),
    )
    for k, (s0, s1) in enumerate(zip(base.states[1:], image.states[1:], strict=True)):
        assert s0.cp.n_faces == s1.cp.n_faces, (symmetry, k)
        diff = order_differences(s0, s1, symmetry)
        assert not diff, (symmetry, k, steps[k].note or steps[k].op, diff[:5])
        assert label_differences(s0, s1, symmetry) == [], (symmetry, k)
    return base


# ----------------------------------------------------------------------------- frog base
def test_frog_base_identity_is_valid() -> None:
    from fold_env.tasks.catalog.lily import FROG_BASE

    run = run_line_program(FROG_BASE)
    assert run.valid, (run.failed_step, run.results[-1].info["attribution"])


@pytest.mark.parametrize("symmetry", NON_IDENTITY)
def test_frog_base_is_equivariant(symmetry: str) -> None:
    """The squashes leave genuine choices (a squashed half slides into a stack next to a
    U-turn whose height the flat state does not record); they are decided by geometry, not
    face numbering, so all 8 images fold the frog base, step by step the same."""
    from fold_env.tasks.catalog.lily import FROG_BASE

    run = assert_equivariant(FROG_BASE, symmetry)
    assert run.valid


# ------------------------------------------------- "internal: stacking of a rigid part changed"
def test_convex_overlap_of_faces_equal_up_to_rounding() -> None:
    """Two folded triangles that coincide up to 1e-16 (from the frog base cut through its
    closed point): GEOS's overlay returned an empty intersection for them, so the line-mode
    split dropped their order and the next fold saw a pair 'appear' inside a rigid part."""
    from fold_env.sim.linefold import convex_overlap

    p = np.array(
        [
            [2.0710678118654735e-01, 0.0],
            [7.0710678118654757e-01, -2.2204460492503131e-16],
            [2.9006212170672308e-01, 8.2955340520175280e-02],
        ]
    )
    q = np.array(
        [
            [7.0710678118654757e-01, -2.2204460492503131e-16],
            [2.0710678118654730e-01, 0.0],
            [2.9006212170672274e-01, 8.2955340520175502e-02],
        ]
    )
    assert convex_overlap(p, q) > 0.05  # the triangle's least width
    assert convex_overlap(p, p + np.array([1.0, 0.0])) < 0  # disjoint
    assert abs(convex_overlap(p, p + np.array([0.5, 0.0]))) < 1e-12  # touching at a corner


@pytest.mark.parametrize("incremental", [True, False])
def test_fold_through_frog_base_closed_point(incremental: bool) -> None:
    """A valley through the frog base's closed point (16 layers meet there) on a new line
    at 33.75°: it splits the faces there and is a valid fold, by either layer path."""
    from fold_env.sim.level0 import Level0Sim
    from fold_env.tasks.catalog.lily import FROG_BASE, C, _ray

    base = run_line_program(FROG_BASE)
    step = LineStep("valley", (C, _ray(33.75, 0.2)), moving=_ray(38.75, 0.2))
    run = run_line_program([step], start=base.final, sim=Level0Sim(incremental=incremental))
    assert run.valid, run.results[-1].info["attribution"]
    assert run.final.cp.n_faces > base.final.cp.n_faces  # the line was new: faces split


@pytest.mark.parametrize("back", [True, False])
@pytest.mark.parametrize("symmetry", ["rot270", "flip_diag"])
def test_waterbomb_low_corner_short_sides(symmetry: str, back: bool) -> None:
    """corner = 0.4 with the short side folds failed under rot270 and flip_diag only (the
    category uses 0.42 to dodge it): the same split-inheritance bug."""
    from fold_env.tasks.catalog.waterbomb import program

    steps = program({"corner": 0.4, "sides": "short", "back": back})
    assert assert_equivariant(steps, symmetry).valid


# ----------------------------------------------------------------------------- fish
def _fish_steps(full: bool) -> list[LineStep]:
    from fold_env.tasks.catalog.fish import FISH_BASE, PRECREASES, program

    if full:
        return program({"tail": 0.3, "fin": 0.08, "mouth": 0.1})
    return [*PRECREASES, FISH_BASE]


@pytest.mark.parametrize("full", [False, True])
def test_fish_base_grounds_as_two_rabbit_ears(full: bool) -> None:
    """The fish base's collapse (two rabbit ears joined only through paper corners, which
    no completion crosses) grounds as two token actions on the final CP, each one ear:
    the ear's bisector is cut by other precreases, so 'the folds share a vertex' follows
    each line back to the ear's centre; the first ear is seeded on the side that leaves
    the rest of the sheet in place; and the rabbit-ear search prunes branches whose folds
    have no common vertex (on the full fish's CP it hit its node cap before)."""
    from fold_env.sim.ground import ground_program

    steps = _fish_steps(full)
    run = run_line_program(steps)
    assert run.valid
    g = ground_program(run)
    from fold_env.tasks.catalog.fish import PRECREASES

    ears = [a for a, k in zip(g.actions, g.steps, strict=True) if k == len(PRECREASES) + 1]
    assert len(ears) == 2
    assert ears[0].op.value == "rabbit_ear"
    assert ears[1].op.value in ("collapse", "rabbit_ear")
    # the grounded actions end on the final CP's labels (each step matched its target)
    assert list(g.states[-1].z) == list(g.cp.edges_assignment)
    # deterministic
    assert ground_program(run).actions == g.actions


@pytest.mark.parametrize("symmetry", ["rot90", "flip_x"])
def test_fish_grounds_under_symmetry(symmetry: str) -> None:
    from fold_env.sim.ground import ground_program

    run = run_line_program(transform_program(_fish_steps(True), symmetry))
    assert run.valid
    g = ground_program(run)
    assert len(g.actions) == len(run.results) + 1  # the collapse is two actions
    assert list(g.states[-1].z) == list(g.cp.edges_assignment)
