"""Episode export: animated GIF/MP4 with every fold moving, or multi-frame FOLD.

:func:`save_episode` takes the states of an episode (a list of states, an
:class:`~fold_env.sim.program_io.Episode` or a :class:`~fold_env.sim.program.ProgramRun`)
and writes, by the file's extension:

* ``.gif`` / ``.mp4`` — an animation (imageio; MP4 needs the ``imageio-ffmpeg`` plugin,
  the ``video`` extra). Each step is animated from its start state to its end state by
  :func:`step_poses`, all frames through one camera that frames the whole episode;
* ``.fold`` — the multi-frame FOLD episode of :func:`fold_env.sim.episode.save_episode_fold`
  (frame 0 the final crease pattern, ``file_frames[i]`` the state after step i).

**How a step moves** (:func:`step_poses`). Both states are first carried onto the end
state's crease pattern (:func:`~fold_env.sim.episode.refine_state`: a line-mode fold
splits faces), then compared face by face:

* *A fold* — every face whose isometry changed has, relative to its start, a reflection
  across one common line L (simple, and inside/outside reverse folds): the moving faces
  rotate about L from 0 to 180°. Each rigid group of moving faces (joined by creases whose
  angle the step leaves alone) turns towards the side where it ends relative to the fixed
  face it is hinged to (above it: up through the viewer's side; below: away), so a valley
  fold swings towards the viewer and a mountain fold away. Layer heights move linearly
  from the start stack to the end stack. In a reverse fold the two layers of the flap
  turn in opposite senses and pass through each other on the way (the real flap opens
  and closes; Level-0 has no intermediate geometry to show that).
* *A view change* (rotate, turn over) — the whole model turns: about the view's z axis
  by the rotation, and by 180° about its vertical axis for a turn over.
* *Anything else* (collapse, squash, petal: faces reflected across different lines) —
  a cross-fade from the start picture to the end picture.
* *An open fold* (a partial angle, a change of it, its completion at 180° or its unfold):
  the moving stack turns about the fold line from the start's angle to the end's.
* *Nothing moves* (precrease, stop) — the end state is held.

Times follow a smooth ease (``(1 − cos πτ)/2``), and the last frame of each step is the
end state exactly.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from ..sim.state import FoldState
from .view3d import (
    DEFAULT_ELEVATION,
    LAYER_GAP,
    FacePoses,
    build_mesh,
    edge_styles,
    frame_camera,
    layer_levels,
    model_poses,
    render_mesh,
    view_rotation,
)

__all__ = [
    "AnimationError",
    "StepMotion",
    "episode_frames",
    "gif_runs",
    "save_episode",
    "step_motion",
    "step_poses",
]

#: Relative tolerance (of the CP's scale) under which two isometries count as equal.
MOTION_RTOL = 1e-9


class AnimationError(RuntimeError):
    """An episode cannot be written: unknown extension, or a missing video writer."""


# ============================================================================ inputs
def _states_and_actions(episode: Any) -> tuple[list[FoldState], list[Any] | None]:
    if isinstance(episode, FoldState):
        return [episode], None
    states = getattr(episode, "states", None)
    if states is not None:
        return list(states), (list(episode.actions) if hasattr(episode, "actions") else None)
    states = list(episode)
    if not all(isinstance(s, FoldState) for s in states):
        raise TypeError("an episode is a sequence of FoldState, an Episode or a ProgramRun")
    return states, None


# ============================================================================ motion
@dataclass(frozen=True)
class StepMotion:
    """How one step moves (see the module docstring). ``kind`` is ``fold``, ``open``,
    ``view``, ``fade`` or ``hold``; ``start`` is the start state carried onto ``end``'s pattern
    (None when that is impossible, which forces a fade)."""

    kind: str
    start: FoldState | None
    end: FoldState
    moving: np.ndarray  # (F,) bool, faces of end.cp that move
    axis_point: np.ndarray | None = None  # a point of the fold line L (model frame)
    axis_dir: np.ndarray | None = None  # its unit direction
    sense: np.ndarray | None = None  # (F,) +1 turns up through model +z, -1 down
    angles: tuple[float, float] | None = None  # an ``open`` step: start and end angle
    holder: FoldState | None = None  # an ``open`` step: the state holding the open fold


def _model_poses(state: FoldState, levels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return model_poses(state, levels, layer_gap=LAYER_GAP)


def _open_motion(s0: FoldState, s1: FoldState) -> StepMotion:
    """A step into, within or out of an open (partial) fold: the moving stack turns about
    the fold line from the start's angle to the end's (a flat end counts as 0° or 180°
    when its faces sit where the open fold puts them at that angle); else a fade."""
    n = s1.cp.n_faces
    none = np.zeros(n, dtype=bool)
    if s0.cp is not s1.cp or s0.psi % 8 != s1.psi % 8 or s0.flipped != s1.flipped:
        return StepMotion("fade", s0 if s0.cp is s1.cp else None, s1, none)
    holder = s1 if s1.open_fold is not None else s0
    of = holder.open_fold
    assert of is not None
    tol = 1e3 * MOTION_RTOL * s1.cp.scale

    def angle_of(s: FoldState) -> float | None:
        if s is holder:
            return of.angle
        if s.open_fold is not None:
            o = s.open_fold
            same = (
                np.array_equal(o.moving, of.moving)
                and np.allclose(o.axis, of.axis, atol=1e-12)
                and abs(o.offset - of.offset) <= tol
            )
            return o.angle if same else None
        rot, trans = s.faces_transform3d()
        for a in (0.0, 180.0):
            r, t = holder.evolve(open_fold=of.with_angle(a)).faces_transform3d()
            if np.abs(r - rot).max() <= 1e-9 and np.abs(t - trans).max() <= tol:
                return a
        return None

    a0, a1 = angle_of(s0), angle_of(s1)
    if a0 is None or a1 is None:
        return StepMotion("fade", s0, s1, none)
    return StepMotion(
        "open",
        s0,
        s1,
        np.asarray(of.moving, dtype=bool).copy(),
        of.point,
        of.axis[:2],
        None,
        (a0, a1),
        holder,
    )


def step_motion(s0: FoldState, s1: FoldState) -> StepMotion:
    """Classify the step ``s0 → s1`` and find its fold line and turning senses."""
    from ..sim.episode import refine_state

    if not (s0.is_flat and s1.is_flat):
        return _open_motion(s0, s1)
    cp = s1.cp
    n = cp.n_faces
    none = np.zeros(n, dtype=bool)
    try:
        start = refine_state(s0, cp)
    except ValueError:
        return StepMotion("fade", None, s1, none)
    tol = MOTION_RTOL * cp.scale
    da = np.abs(s1.faces_matrix - start.faces_matrix).reshape(n, -1).max(axis=1)
    dt = np.abs(s1.faces_translation - start.faces_translation).max(axis=1)
    moving = (da > 1e-9) | (dt > tol)
    view_changed = (s0.psi % 8 != s1.psi % 8) or (s0.flipped != s1.flipped)
    if not moving.any():
        return StepMotion("view" if view_changed else "hold", start, s1, moving)
    if view_changed:
        return StepMotion("fade", start, s1, moving)
    # Relative isometries G = (A1, t1) ∘ (A0, t0)^-1 of the moving faces.
    m = np.flatnonzero(moving)
    ga = s1.faces_matrix[m] @ np.transpose(start.faces_matrix[m], (0, 2, 1))
    gt = s1.faces_translation[m] - np.einsum("fij,fj->fi", ga, start.faces_translation[m])
    if np.any(np.linalg.det(ga) > 0):
        return StepMotion("fade", start, s1, moving)  # a face turned in the plane: no hinge
    # A reflection [[c, s], [s, -c]] fixes the direction at half its angle.
    half = 0.5 * np.arctan2(ga[:, 1, 0], ga[:, 0, 0])
    u = np.stack([np.cos(half), np.sin(half)], axis=1)
    normal = np.stack([-u[:, 1], u[:, 0]], axis=1)
    offset = np.einsum("fi,fi->f", normal, gt / 2)  # the midpoint of p and G p lies on L
    u0, n0, d0 = u[0], normal[0], offset[0]
    flip = np.where(normal @ n0 < 0, -1.0, 1.0)
    same = (np.abs(np.abs(normal @ n0) - 1) < 1e-9) & (np.abs(offset * flip - d0) < 1e3 * tol)
    glide = np.abs(np.einsum("fi,fi->f", u, gt)) > 1e3 * tol
    if not same.all() or glide.any():
        return StepMotion("fade", start, s1, moving)
    sense = _senses(start, s1, moving)
    return StepMotion("fold", start, s1, moving, d0 * n0, u0, sense)


def _senses(start: FoldState, end: FoldState, moving: np.ndarray) -> np.ndarray:
    """+1 / −1 per face: which way each rigid group of moving faces turns (model frame)."""
    cp = end.cp
    ef = cp.edges_faces
    inner = (ef >= 0).all(axis=1)
    a, b = ef[inner, 0], ef[inner, 1]
    kept = start.alpha[inner] == end.alpha[inner]
    # Union-find over moving faces joined by creases the step does not change.
    parent = np.arange(cp.n_faces)

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = int(parent[x])
        return x

    for x, y, k in zip(a.tolist(), b.tolist(), kept.tolist(), strict=True):
        if k and moving[x] and moving[y]:
            rx, ry = find(x), find(y)
            if rx != ry:
                parent[max(rx, ry)] = min(rx, ry)
    roots = np.array([find(f) for f in range(cp.n_faces)])
    votes: dict[int, int] = {}
    # Hinges: a moving face next to a fixed one; where it ends relative to that face.
    for x, y in zip(a.tolist(), b.tolist(), strict=True):
        if moving[x] != moving[y]:
            mv, fx = (x, y) if moving[x] else (y, x)
            o = end.order_of(mv, fx)
            if o:
                votes[int(roots[mv])] = votes.get(int(roots[mv]), 0) + o
    # Groups without an overlapping hinge: where they end relative to any fixed face.
    fallback: dict[int, int] = {}
    for (i, j), ab in zip(end.pairs.tolist(), end.above.tolist(), strict=True):
        if moving[i] != moving[j]:
            r = int(roots[i] if moving[i] else roots[j])
            fallback[r] = fallback.get(r, 0) + (ab if moving[i] else -ab)
    sense = np.ones(cp.n_faces)
    for f in np.flatnonzero(moving):
        r = int(roots[f])
        v = votes.get(r, 0) or fallback.get(r, 0)
        sense[f] = -1.0 if v < 0 else 1.0
    return sense


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """3×3 rotation by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def _ease(tau: float) -> float:
    return 0.5 - 0.5 * np.cos(np.pi * tau)


def step_poses(motion: StepMotion, tau: float) -> FacePoses:
    """The face poses (view frame) at time ``tau`` ∈ [0, 1] of a ``fold``, ``view`` or
    ``hold`` step (a ``fade`` has no poses in between: see :func:`episode_frames`)."""
    end = motion.end
    start = motion.start if motion.start is not None else end
    if motion.kind in ("hold", "fade") or tau >= 1:
        src = end if tau >= 1 or motion.kind == "hold" else start
        rot, trans = _model_poses(src, layer_levels(src))
        view = view_rotation(src.psi, src.flipped)
        return FacePoses(cp=end.cp, rot=view @ rot, trans=trans @ view.T)
    e = _ease(tau)
    if motion.kind == "open":
        assert motion.angles is not None and motion.holder is not None
        a0, a1 = motion.angles
        of = motion.holder.open_fold
        assert of is not None
        at = motion.holder.evolve(open_fold=of.with_angle(a0 + e * (a1 - a0)))
        levels = layer_levels(motion.holder)
        rot, trans = _model_poses(at, levels)
        _, t_end = _model_poses(end, layer_levels(end))
        _, t_end_here = _model_poses(motion.holder.evolve(open_fold=of.with_angle(a1)), levels)
        trans = trans + e * (t_end - t_end_here)
        view = view_rotation(end.psi, end.flipped)
        return FacePoses(cp=end.cp, rot=view @ rot, trans=trans @ view.T)
    r0, t0 = _model_poses(start, layer_levels(start))
    _, t1 = _model_poses(end, layer_levels(end))
    if motion.kind == "view":
        d = ((end.psi - start.psi + 4) % 8) - 4
        view = view_rotation(start.psi + e * d, start.flipped)
        if start.flipped != end.flipped:
            view = _rotation(np.array([0.0, 1.0, 0.0]), np.pi * e) @ view
        trans = t0 + e * (t1 - t0)
        return FacePoses(cp=end.cp, rot=view @ r0, trans=trans @ view.T)
    # A fold about the line through axis_point along axis_dir.
    assert motion.axis_dir is not None and motion.axis_point is not None
    assert motion.sense is not None
    rot = r0.copy()
    trans = t0 + e * (t1 - t0)
    u3 = np.array([motion.axis_dir[0], motion.axis_dir[1], 0.0])
    p2 = motion.axis_point
    cp = end.cp
    for f in np.flatnonzero(motion.moving):
        # Which side of L the face lies on decides the sign that lifts it for sense +1.
        cyc = list(cp.faces_vertices[f])
        centroid = cp.vertices_coords[cyc].mean(axis=0) @ start.faces_matrix[f].T
        centroid = centroid + start.faces_translation[f]
        w = centroid - p2
        side = np.sign(u3[0] * w[1] - u3[1] * w[0]) or 1.0
        q = _rotation(u3, motion.sense[f] * side * np.pi * e)
        qpi = _rotation(u3, motion.sense[f] * side * np.pi)
        c = np.array([p2[0], p2[1], t0[f, 2]])
        swung = q @ (t0[f] - c) + c
        corr = t1[f] - (qpi @ (t0[f] - c) + c)
        rot[f] = q @ r0[f]
        trans[f] = swung + e * corr
    view = view_rotation(end.psi, end.flipped)
    return FacePoses(cp=cp, rot=view @ rot, trans=trans @ view.T)


# ============================================================================ frames
def episode_frames(
    episode: Any,
    width: int = 320,
    height: int = 240,
    *,
    frames_per_step: int = 12,
    hold: int = 3,
    elevation: float = DEFAULT_ELEVATION,
    background: tuple[int, int, int] = (255, 255, 255),
    backend: str | None = None,
) -> list[np.ndarray]:
    """Every frame of the episode's animation, all through one camera.

    The start state is shown ``1 + hold`` times; each step adds ``frames_per_step``
    frames (the last one its end state) and ``hold`` more of its end state, so there are
    ``(1 + hold) + n_steps × (frames_per_step + hold)`` frames.
    """
    if frames_per_step < 1 or hold < 0:
        raise ValueError("frames_per_step must be >= 1 and hold >= 0")
    states, _ = _states_and_actions(episode)
    if not states:
        raise ValueError("an episode has at least one state")
    # (mesh, or a fade pair) per frame, so that one camera can frame them all first.
    plan: list[tuple[Any, ...]] = []
    first = build_mesh(step_poses(step_motion(states[0], states[0]), 1.0), edge_styles(states[0]))
    plan.extend([("mesh", first)] * (1 + hold))
    prev_mesh = first
    for s0, s1 in pairwise(states):
        motion = step_motion(s0, s1)
        styles = edge_styles(s1)
        end_mesh = build_mesh(step_poses(motion, 1.0), styles)
        for k in range(1, frames_per_step):
            tau = k / frames_per_step
            if motion.kind == "fade":
                plan.append(("fade", prev_mesh, end_mesh, _ease(tau)))
            elif motion.kind == "hold":
                plan.append(("mesh", end_mesh))
            else:
                plan.append(("mesh", build_mesh(step_poses(motion, tau), styles)))
        plan.extend([("mesh", end_mesh)] * (1 + hold))
        prev_mesh = end_mesh
    points = np.concatenate([item[1].points for item in plan if item[0] == "mesh"])
    camera = frame_camera(points, width, height, elevation=elevation)
    cache: dict[int, np.ndarray] = {}

    def draw(mesh: Any) -> np.ndarray:
        key = id(mesh)
        if key not in cache:
            cache[key] = render_mesh(
                mesh, camera, width, height, background=background, backend=backend
            )
        return cache[key]

    frames = []
    for item in plan:
        if item[0] == "mesh":
            frames.append(draw(item[1]))
        else:
            a, b = draw(item[1]).astype(np.float32), draw(item[2]).astype(np.float32)
            frames.append(np.round(a + item[3] * (b - a)).astype(np.uint8))
    return frames


def save_episode(
    episode: Any,
    path: str | os.PathLike[str],
    *,
    fps: float = 12.0,
    frames_per_step: int = 12,
    hold: int = 3,
    size: tuple[int, int] = (320, 240),
    actions: Sequence[Any] | None = None,
    title: str | None = None,
    backend: str | None = None,
) -> int:
    """Write the episode to ``path`` (``.gif``, ``.mp4`` or ``.fold``; see the module
    docstring). Returns the number of frames of the animation at ``fps`` (a GIF stores a
    run of equal frames as one frame with the run's duration, :func:`gif_runs`), or the
    number of states for FOLD. ``actions`` (for FOLD; default: the episode's own) label
    the frames. Written atomically."""
    from ..cp.io.atomic import atomic_write_bytes

    states, own_actions = _states_and_actions(episode)
    ext = Path(path).suffix.lower()
    if ext == ".fold":
        from ..sim.episode import save_episode_fold

        acts = list(actions) if actions is not None else own_actions
        if acts is None:
            acts = [None] * len(states)
        save_episode_fold(path, states, acts, title=title)
        return len(states)
    if ext not in (".gif", ".mp4"):
        raise AnimationError(
            f"cannot write {ext or 'a file without extension'}: use .gif, .mp4 or .fold"
        )
    if fps <= 0:
        raise ValueError("fps must be positive")
    try:
        import imageio.v3 as iio
    except ImportError:
        raise AnimationError(
            "writing an animation needs imageio: pip install 'learn2fold[render]'"
        ) from None
    if ext == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise AnimationError(
                "writing MP4 needs the imageio-ffmpeg plugin: pip install 'learn2fold[video]' "
                "(or pip install imageio-ffmpeg); GIF needs nothing more"
            ) from None
    width, height = size
    if ext == ".mp4":  # H.264 in yuv420p wants even sizes
        width, height = width + width % 2, height + height % 2
    frames = episode_frames(
        states, width, height, frames_per_step=frames_per_step, hold=hold, backend=backend
    )
    stack = np.stack(frames)
    if ext == ".gif":
        import io

        # GIF frames carry their own durations: a held picture is one frame shown longer
        # (Pillow would merge equal neighbours anyway; doing it here keeps it explicit).
        runs = gif_runs(frames)
        buf = io.BytesIO()
        iio.imwrite(
            buf,
            stack[[start for start, _ in runs]],
            extension=".gif",
            duration=[1000.0 / fps * count for _, count in runs],
            loop=0,
        )
        atomic_write_bytes(path, buf.getvalue())
    else:
        _write_mp4(Path(path), stack, fps)
    return len(frames)


def gif_runs(frames: Sequence[np.ndarray]) -> list[tuple[int, int]]:
    """``(first index, length)`` of each run of equal consecutive frames."""
    runs: list[tuple[int, int]] = []
    for k, frame in enumerate(frames):
        if runs and np.array_equal(frame, frames[runs[-1][0]]):
            runs[-1] = (runs[-1][0], runs[-1][1] + 1)
        else:
            runs.append((k, 1))
    return runs


def _write_mp4(path: Path, frames: np.ndarray, fps: float) -> None:
    import imageio.v2 as iio2

    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    try:
        with iio2.get_writer(
            tmp, format="FFMPEG", fps=fps, codec="libx264", macro_block_size=2
        ) as writer:
            for frame in frames:
                writer.append_data(frame)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
