"""State cards and episode export (GIF frames and durations, FOLD, the fold animation)."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from render_helpers import crane_run, dog_run, preliminary_run

from fold_env.render import episode_frames, save_episode, state_card
from fold_env.render.card import action_text, state_pattern
from fold_env.render.episode import AnimationError, gif_runs, step_motion, step_poses
from fold_env.render.view3d import flat_poses
from fold_env.sim.episode import load_episode_fold
from fold_env.sim.program import LineStep
from fold_env.sim.reasons import Reason


def _has(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> int:
    return int((np.abs(img.astype(int) - rgb).max(axis=2) < tol).sum())


def test_state_card_layout() -> None:
    step = dog_run().states[-1]
    ok = state_card(step, LineStep("mountain", ((1, 0.75), (0.75, 1)), (1, 1)), Reason.OK)
    assert ok.shape == (320, 640, 3) and ok.dtype == np.uint8
    left, right, text = ok[:260, :310], ok[:260, 330:], ok[270:]
    # The CP: valley blue and mountain red creases on the left; paper on the right.
    assert _has(left, (0x1F, 0x4F, 0xD6)) > 20 and _has(left, (0xD6, 0x27, 0x28)) > 20
    assert (np.abs(right.astype(int) - 255).sum(axis=2) > 30).mean() > 0.1
    assert _has(text, (0x1A, 0x7F, 0x37)) > 5  # "reason: ok" in green
    bad = state_card(step, "valley e3 left all 180", Reason.TEAR, 400, 200)
    assert bad.shape == (200, 400, 3)
    assert _has(bad[170:], (0xC6, 0x28, 0x28)) > 5 and _has(bad[170:], (0x1A, 0x7F, 0x37)) == 0


def test_state_pattern_labels_the_folded_creases() -> None:
    s = dog_run().final
    cp = state_pattern(s)
    folded = s.alpha != 0
    assert (cp.edges_assignment[folded] == s.z[folded]).all()
    assert set(cp.edges_assignment[folded]) == {"M", "V"}


def test_action_text_forms() -> None:
    assert action_text(None) == "start"
    step = LineStep("valley", ((0.123456, 0), (1, 1)), (0, 1))
    assert action_text(step) == (
        '{"op": "valley", "through": [[0.1235, 0], [1, 1]], "moving": [0, 1]}'
    )
    assert action_text({"op": "stop", "edge": None}) == '{"op": "stop"}'


def test_fold_animation_turns_about_the_fold_line() -> None:
    s0, s1 = dog_run().states[0], dog_run().states[1]  # valley: the diagonal, (0, 0) moves
    motion = step_motion(s0, s1)
    assert motion.kind == "fold" and motion.moving.sum() == 1
    assert abs(abs(motion.axis_dir @ np.array([1, -1]) / np.sqrt(2)) - 1) < 1e-12
    mid = step_poses(motion, 0.5)
    f = int(np.flatnonzero(motion.moving)[0])
    corner = mid.rot[f] @ np.array([0.0, 0.0, 0.0]) + mid.trans[f]  # paper (0, 0)
    # A quarter turn: the corner stands above the line's midpoint, towards the viewer.
    assert np.allclose(corner[:2], (0.5, 0.5), atol=1e-9)
    assert np.isclose(corner[2], np.sqrt(2) / 2, atol=1e-3)
    end = step_poses(motion, 1.0)
    ref = flat_poses(s1)
    assert np.allclose(end.rot, ref.rot) and np.allclose(end.trans, ref.trans)
    # The mountain fold (step 4) turns away from the viewer.
    m4 = step_motion(dog_run().states[3], dog_run().states[4])
    assert m4.kind == "fold"
    mid4 = step_poses(m4, 0.5)
    tips = []
    for g in np.flatnonzero(m4.moving):
        cyc = list(m4.end.cp.faces_vertices[g])
        p = m4.end.cp.vertices_coords[cyc]
        tips.append((np.c_[p, np.zeros(len(p))] @ mid4.rot[g].T + mid4.trans[g])[:, 2].min())
    assert min(tips) < -0.05  # below the paper (z = 0 is its lowest layer)


def test_step_kinds() -> None:
    states = preliminary_run().states
    assert step_motion(states[0], states[1]).kind == "hold"  # a precrease moves nothing
    assert step_motion(states[-2], states[-1]).kind == "fade"  # the collapse
    s = dog_run().final
    assert step_motion(s, s.evolve(psi=2)).kind == "view"
    assert step_motion(s, s.evolve(flipped=True)).kind == "view"
    half = step_poses(step_motion(s, s.evolve(flipped=True)), 0.5)
    assert np.allclose(np.abs(half.normals[:, 2]), 0, atol=1e-9)  # edge-on halfway over


def test_episode_gif_frames_and_durations(tmp_path: Path) -> None:
    states = [*dog_run().states, dog_run().final.evolve(psi=5, t=5)]  # + a rotation
    frames = episode_frames(states, 96, 72, frames_per_step=4, hold=2)
    n_steps = len(states) - 1
    assert len(frames) == (1 + 2) + n_steps * (4 + 2)
    assert all(f.shape == (72, 96, 3) for f in frames)
    path = tmp_path / "dog.gif"
    written = save_episode(states, path, fps=10, frames_per_step=4, hold=2, size=(96, 72))
    assert written == len(frames)
    back = iio.imread(path, index=None)
    runs = gif_runs(frames)
    assert back.shape == (len(runs), 72, 96, 3)
    durations = [iio.immeta(path, index=k)["duration"] for k in range(len(runs))]
    assert sum(durations) == pytest.approx(100 * len(frames), abs=len(runs))
    # Each step's frames differ from each other: the folds really move.
    step1 = frames[3 : 3 + 4]
    assert all(np.abs(a.astype(int) - b).mean() > 0.2 for a, b in pairwise(step1))


def test_episode_fold_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "crane.fold"
    assert save_episode(crane_run(), path) == len(crane_run().states)
    cp, states, _ = load_episode_fold(path)
    assert len(states) == len(crane_run().states) and cp.n_faces == crane_run().final.cp.n_faces


def test_bad_outputs(tmp_path: Path) -> None:
    with pytest.raises(AnimationError, match=r"use \.gif, \.mp4 or \.fold"):
        save_episode(dog_run(), tmp_path / "x.avi")
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        with pytest.raises(AnimationError, match="imageio-ffmpeg"):
            save_episode(dog_run(), tmp_path / "x.mp4")
    else:
        n = save_episode(dog_run(), tmp_path / "x.mp4", frames_per_step=2, size=(63, 47))
        assert iio.imread(tmp_path / "x.mp4", index=None).shape[0] == n


def test_crane_program_animates() -> None:
    kinds = [step_motion(a, b).kind for a, b in pairwise(crane_run().states)]
    assert kinds == ["fold"] * 7  # narrowing folds and the three inside reverse folds


def test_precreases_hold_and_the_collapse_fades() -> None:
    frames = episode_frames(preliminary_run(), 48, 36, frames_per_step=3, hold=0)
    assert len(frames) == 1 + 5 * 3
    fade = frames[-3:]  # the collapse cross-fades into the preliminary base
    assert np.abs(fade[0].astype(int) - fade[-1]).mean() > 1
    precrease = frames[1:4]
    assert all(np.array_equal(precrease[0], f) for f in precrease)
