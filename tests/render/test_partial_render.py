"""Rendering 3-D states: a 90° fold is an L, episodes animate open folds."""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.render import render_state
from fold_env.render.episode import episode_frames, step_motion, step_poses
from fold_env.render.folded2d import _view_faces, plot_folded
from fold_env.render.view3d import BACK_RGB, FRONT_RGB, state_poses
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep, run_line_program
from fold_env.sim.state import FoldState

SIM = Level0Sim()


@pytest.fixture(scope="module")
def folds() -> tuple:
    cp = run_line_program([LineStep("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5))]).final.cp
    e = int(np.flatnonzero(~cp.edges_is_boundary)[0])
    s0 = FoldState.initial(cp)

    def fold(state: FoldState, angle: float) -> FoldState:
        a = {"op": "valley", "edge": e, "side": "left", "scope": "all", "angle": angle}
        return SIM.step(cp, state, a).next_state

    s90 = fold(s0, 90)
    return s0, s90, fold(s90, 180)


def test_poses_of_a_90_degree_fold_are_an_l(folds) -> None:  # type: ignore[no-untyped-def]
    s0, s90, _ = folds
    poses = state_poses(s90)
    normals = poses.normals
    moving = np.flatnonzero(s90.open_fold.moving)
    fixed = np.flatnonzero(~s90.open_fold.moving)
    np.testing.assert_allclose(normals[fixed[0]], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(normals[moving[0]], [1, 0, 0], atol=1e-12)  # a wall
    assert np.ptp(s90.vertices_folded3d[:, 2]) == pytest.approx(0.5)
    # flat states pose as before: z = level gaps only
    np.testing.assert_allclose(state_poses(s0).normals, [[0, 0, 1]] * 2)


def _colour_fraction(img: np.ndarray, rgb: tuple[float, float, float]) -> float:
    ref = np.asarray(rgb) * 255
    # shaded colours: same hue, scaled; compare normalized chromaticity
    px = img.reshape(-1, 3).astype(float)
    lit = px.sum(axis=1) > 30
    chroma = px[lit] / px[lit].sum(axis=1, keepdims=True)
    target = ref / ref.sum()
    return float((np.abs(chroma - target).max(axis=1) < 0.02).mean())


def test_render_of_the_l_shows_floor_and_wall(folds) -> None:  # type: ignore[no-untyped-def]
    s0, s90, _ = folds
    turned = SIM.step(s90.cp, s90, {"op": "rotate", "angle": 90}).next_state
    img = render_state(turned, 160, 120, elevation=35, backend="mpl")
    # the floor's front (cream) and the wall's back (blue, the valley's outside) both show
    assert _colour_fraction(img, FRONT_RGB) > 0.05 and _colour_fraction(img, BACK_RGB) > 0.05
    flat = render_state(SIM.step(s0.cp, s0, {"op": "rotate", "angle": 90}).next_state, 160, 120, elevation=35, backend="mpl")  # fmt: skip
    assert _colour_fraction(flat, BACK_RGB) < 0.01  # an unfolded sheet shows only its front


def test_episode_animates_into_and_out_of_the_open_fold(folds) -> None:  # type: ignore[no-untyped-def]
    s0, s90, s180 = folds
    up, done = step_motion(s0, s90), step_motion(s90, s180)
    assert (up.kind, up.angles) == ("open", (0.0, 90.0))
    assert (done.kind, done.angles) == ("open", (90.0, 180.0))
    mid = step_poses(up, 0.5)
    m = int(np.flatnonzero(s90.open_fold.moving)[0])
    # halfway (eased): the moving face is tilted between flat and the wall
    assert 0 < mid.normals[m][2] < 1 and 0 < mid.normals[m][0] < 1
    end = step_poses(done, 1.0)
    np.testing.assert_allclose(end.normals[m], [0, 0, -1], atol=1e-12)
    frames = episode_frames([s0, s90, s180], 80, 60, frames_per_step=3, hold=0, backend="mpl")
    assert len(frames) == 1 + 2 * 3
    assert not np.array_equal(frames[1], frames[3])


def _patch_areas(state) -> dict[int, float]:  # type: ignore[no-untyped-def]
    """Area of each face's polygon as ``plot_folded`` draws it (shoelace, view plane)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.patches import Polygon

    ax = plot_folded(state)
    polys = [p.get_xy()[:-1] for p in ax.patches if isinstance(p, Polygon)]
    order = _view_faces(state)[2]
    out = {}
    for f, xy in zip(order, polys, strict=True):
        x, y = xy[:, 0], xy[:, 1]
        out[f] = 0.5 * abs(float(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))
    return out


def test_2d_view_projects_the_open_fold(folds) -> None:  # type: ignore[no-untyped-def]
    s0, s90, s180 = folds
    m = int(np.flatnonzero(s90.open_fold.moving)[0])
    f = int(np.flatnonzero(~s90.open_fold.moving)[0])
    areas = _patch_areas(s90)
    # seen from above, the wall standing at 90° is a line; the floor keeps its area
    assert areas[m] == pytest.approx(0.0, abs=1e-12) and areas[f] == pytest.approx(0.5)
    assert _view_faces(s90)[2][-1] == m  # a valley's raised face is painted last
    # the flat states are drawn as before: both halves, full area
    assert all(a == pytest.approx(0.5) for a in _patch_areas(s0).values())
    assert all(a == pytest.approx(0.5) for a in _patch_areas(s180).values())
