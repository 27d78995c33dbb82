"""The 3-D view: reference pictures, two-sided paper, layer levels, the per-process
renderer and the matplotlib fallback."""

from __future__ import annotations

import multiprocessing as mp
import os
import warnings

import imageio.v3 as iio
import numpy as np
import pytest
from render_helpers import (
    REFERENCE,
    UPDATE,
    crane_run,
    dog_run,
    dog_state,
    gl_available,
    mean_abs_diff,
)

from fold_env.render import release_renderer, render_state, view3d
from fold_env.sim.program import unit_square
from fold_env.sim.state import FoldState

#: Mean absolute difference (0–255 per channel) allowed against a stored GL reference
#: (different Mesa versions antialias edges a little differently).
GL_TOL = 2.5
#: The matplotlib fallback against the same GL reference (thicker lines, other AA).
MPL_TOL = 8.0


def _reference(name: str, img: np.ndarray) -> np.ndarray:
    path = REFERENCE / f"{name}.png"
    if UPDATE:
        iio.imwrite(path, img)
    return iio.imread(path)


def _paper(img: np.ndarray) -> np.ndarray:
    return np.abs(img.astype(int) - 255).sum(axis=2) > 30


def _state(name: str) -> FoldState:
    return dog_state() if name == "dog" else crane_run().final


@pytest.mark.parametrize("name", ["dog", "crane"])
def test_reference_images(name: str) -> None:
    state = _state(name)
    if not gl_available():  # the fallback then stands in for GL (tested below too)
        img = render_state(state, backend="mpl")
        assert mean_abs_diff(img, iio.imread(REFERENCE / f"{name}.png")) < MPL_TOL
        return
    img = render_state(state, backend="gl")
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    ref = _reference(name, img)
    assert mean_abs_diff(img, ref) < GL_TOL
    # The picture is the model, not an empty frame: paper covers a plausible area.
    assert 0.08 < _paper(img).mean() < 0.6


@pytest.mark.parametrize("name", ["dog", "crane"])
def test_fallback_matches_the_reference(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(view3d.BACKEND_ENV, "mpl")
    assert view3d.active_backend() == "mpl"
    img = render_state(_state(name))
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    assert mean_abs_diff(img, iio.imread(REFERENCE / f"{name}.png")) < MPL_TOL


def test_failing_gl_falls_back_with_one_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_context(*args: object) -> None:
        raise RuntimeError("no EGL device (simulated)")

    monkeypatch.setattr(view3d, "_render_gl", no_context)
    monkeypatch.setattr(view3d, "_GL_FAILED", {})
    monkeypatch.setattr(view3d, "_WARNED", set())
    monkeypatch.delenv(view3d.BACKEND_ENV, raising=False)
    state = FoldState.initial(unit_square())
    with pytest.warns(RuntimeWarning, match="matplotlib fallback"):
        img = render_state(state, 64, 48)
    assert img.shape == (48, 64, 3) and _paper(img).mean() > 0.3
    assert view3d.active_backend() == "mpl"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # warned once per process, not per frame
        render_state(state, 64, 48)
    with pytest.raises(view3d.RenderError, match="no OpenGL context"):
        render_state(state, 64, 48, backend="gl")


def _expected_rgb(rgb: tuple[float, float, float], normal: np.ndarray) -> np.ndarray:
    """The documented shading: ambient + Lambert from the light fixed in the camera frame."""
    e = np.radians(view3d.DEFAULT_ELEVATION)
    cam = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    k = view3d.AMBIENT + (1 - view3d.AMBIENT) * max(float(normal @ cam @ view3d.LIGHT_DIR), 0)
    return np.array(rgb) * k * 255


@pytest.mark.parametrize("backend", ["gl", "mpl"])
def test_two_sided_paper(backend: str) -> None:
    if backend == "gl" and not gl_available():
        pytest.skip("no GL context on this machine (the mpl case covers the fallback)")
    sheet = FoldState.initial(unit_square())
    up = np.array([0.0, 0.0, 1.0])
    # A pixel off the triangles' diagonals (the fallback antialiases their seams).
    front = render_state(sheet, 80, 60, backend=backend)[18, 40]
    back = render_state(sheet.evolve(flipped=True), 80, 60, backend=backend)[18, 40]
    assert np.abs(front - _expected_rgb(view3d.FRONT_RGB, up)).max() <= 3
    assert np.abs(back - _expected_rgb(view3d.BACK_RGB, up)).max() <= 3
    # Folded in half towards the viewer: the moved half shows its back on top.
    half = dog_run().states[1]
    img = render_state(half, 80, 60, backend=backend)
    paper = img[_paper(img)].astype(float)
    to_back = np.linalg.norm(paper - _expected_rgb(view3d.BACK_RGB, up), axis=1)
    to_front = np.linalg.norm(paper - _expected_rgb(view3d.FRONT_RGB, up), axis=1)
    assert (to_back < to_front).mean() > 0.9


def test_layer_levels_follow_the_layer_order() -> None:
    state = crane_run().final
    level = view3d.layer_levels(state)
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    hi = np.where(state.above > 0, i, j)
    lo = np.where(state.above > 0, j, i)
    assert (level[hi] > level[lo]).all()
    assert level.min() == 0 and level.max() < state.cp.n_faces
    # The flat poses put each face at its level, in the view frame.
    poses = view3d.flat_poses(state)
    assert np.allclose(poses.trans[:, 2], level * view3d.LAYER_GAP * state.cp.scale)


def test_poses_follow_the_view() -> None:
    s = dog_run().final
    for psi, flipped in [(0, False), (3, False), (2, True)]:
        v = s.evolve(psi=psi, flipped=flipped)
        poses = view3d.flat_poses(v)
        cp = v.cp
        for f, cyc in enumerate(cp.faces_vertices):
            p = cp.vertices_coords[list(cyc)]
            p3 = np.c_[p, np.zeros(len(p))] @ poses.rot[f].T + poses.trans[f]
            assert np.allclose(p3[:, :2], v.vertices_view[list(cyc)])
        # Seen from behind, the stack is reversed: the front normal flips.
        assert np.allclose(poses.normals[:, 2], v.faces_orientation * (-1 if flipped else 1))


def test_non_convex_faces_are_triangulated_exactly() -> None:
    poly = np.array([(0, 0), (2, 0), (2, 2), (1, 0.5), (0, 2)], dtype=float)  # CCW, reflex
    tris = view3d._ear_clip(poly)

    def cross(a: int, b: int, c: int) -> float:
        (x1, y1), (x2, y2) = poly[b] - poly[a], poly[c] - poly[a]
        return float(x1 * y2 - y1 * x2)

    assert len(tris) == 3 and np.isclose(sum(0.5 * cross(*t) for t in tris), 2.5)
    assert all(cross(*t) > 0 for t in tris)


def test_renderer_is_reused_resized_and_released() -> None:
    if not gl_available():
        pytest.skip("no GL context on this machine")
    sheet = FoldState.initial(unit_square())
    render_state(sheet, 64, 48, backend="gl")
    first = view3d._RENDERERS[os.getpid()]
    img = render_state(sheet, 100, 30, backend="gl")
    assert img.shape == (30, 100, 3)
    assert view3d._RENDERERS[os.getpid()] is first  # one renderer, resized
    release_renderer()
    assert view3d._RENDERERS == {}
    release_renderer()  # releasing twice is harmless
    again = render_state(sheet, 64, 48, backend="gl")
    assert again.shape == (48, 64, 3) and view3d._RENDERERS[os.getpid()] is not first


def _child_render(_: int) -> tuple[int, tuple[int, ...], list[int]]:
    img = render_state(FoldState.initial(unit_square()), 40, 30, backend="gl")
    pid = os.getpid()
    keys = list(view3d._RENDERERS)
    release_renderer()
    return pid, img.shape, keys


def test_each_process_makes_its_own_renderer() -> None:
    """A forkserver worker (as AsyncVectorEnv/SubprocVecEnv use) renders with a renderer
    of its own, keyed by its pid, while the parent holds one."""
    if not gl_available():
        pytest.skip("no GL context on this machine")
    render_state(FoldState.initial(unit_square()), 40, 30, backend="gl")
    ctx = mp.get_context("forkserver")
    with ctx.Pool(1) as pool:
        pid, shape, keys = pool.map(_child_render, [0])[0]
    assert pid != os.getpid() and shape == (30, 40, 3) and keys == [pid]
    assert os.getpid() in view3d._RENDERERS
