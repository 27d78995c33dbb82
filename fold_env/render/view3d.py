"""Offscreen 3-D view of a folded state: pyrender over EGL/OSMesa, matplotlib as fallback.

The picture is built in three layers, each reusable on its own:

1. **Pose** (:class:`FacePoses`): where every face of the crease pattern is in 3-D, as a
   rigid map per face (``x3 = R_f · (x, y, 0) + T_f`` for a paper point ``(x, y)``; the
   paper's front normal goes to ``R_f · (0, 0, 1)``). A flat state gives
   :func:`flat_poses`: the state's planar isometries in the view frame, each face lifted to
   ``z = level × δ`` where ``level`` is its depth in the state's layer order
   (:func:`layer_levels`), so stacked layers never z-fight. A 3-D state (partial fold
   angle) poses its open fold's moving stack by the state's own 3-D transforms
   (:func:`state_poses`: the lifted stack turned about the fold line); everything below
   works on any pose.
2. **Mesh** (:func:`build_mesh`): two-sided paper. Each face is triangulated in paper
   coordinates (ear clipping, cached per crease pattern) and emitted twice: the front copy
   with the paper's counter-clockwise winding, offset ``+ε`` along the face normal, in the
   front colour; the back copy with reversed winding, offset ``−ε``, in the back colour.
   With back-face culling the viewer sees exactly the side of the paper that faces them
   (pyrender's ``doubleSided`` material renders unlit black back faces instead). Crease
   lines are segments on both sides of their faces (``±2ε``), so a layer on top hides the
   lines of the layers under it.
3. **Camera and raster** (:func:`frame_camera`, :func:`render_mesh`): an orthographic camera
   that frames the mesh's bounding box, tilted by ``elevation`` degrees about the view's
   x axis. Shading is Lambert from a fixed light in the camera frame, baked into vertex
   colours and drawn with pyrender's ``FLAT`` (unlit) flag, so the GL and matplotlib paths
   give the same colours.

The GL context: ``PYOPENGL_PLATFORM`` must be chosen before ``OpenGL`` is imported, so
this module sets it to ``egl`` on import when it is unset and there is no display (Mesa's
software EGL device works headless; ``PYOPENGL_PLATFORM=osmesa`` selects OSMesa). pyrender
itself is imported lazily, after the numpy-2 shim ``np.infty = np.inf`` (pyrender 0.1.45
still uses it). One :class:`pyrender.OffscreenRenderer` is created per process on first
use, keyed by ``os.getpid()``: a forked or forkserver vector-env worker makes its own
instead of touching its parent's context (a child rendering through a context its parent
created before ``fork`` hangs). :func:`release_renderer` frees it.

When no GL context can be created, rendering falls back to matplotlib (painter's
algorithm over the same mesh, same camera) with one ``warnings.warn`` per process. Set
``L2F_RENDER_BACKEND=mpl`` (or pass ``backend="mpl"``) to force the fallback, ``gl`` to
make a missing context an error.
"""

from __future__ import annotations

import os
import sys
import warnings
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if (
    "PYOPENGL_PLATFORM" not in os.environ
    and "OpenGL" not in sys.modules
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
):
    os.environ["PYOPENGL_PLATFORM"] = "egl"

import numpy as np

from ..cp.pattern import CreasePattern

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.state import FoldState

__all__ = [
    "BACKEND_ENV",
    "BACK_RGB",
    "DEFAULT_ELEVATION",
    "FRONT_RGB",
    "Camera",
    "FacePoses",
    "Mesh",
    "RenderError",
    "active_backend",
    "build_mesh",
    "flat_poses",
    "frame_camera",
    "layer_levels",
    "model_poses",
    "release_renderer",
    "render_mesh",
    "render_state",
    "state_poses",
    "view_rotation",
]

#: Environment variable choosing the raster backend: ``auto`` (default), ``gl``, ``mpl``.
BACKEND_ENV = "L2F_RENDER_BACKEND"

#: Paper colours (RGB in [0, 1]): the front (the side the unfolded sheet shows the viewer)
#: and the back. Same hues as the 2-D folded view (:mod:`.folded2d`).
FRONT_RGB = (0xF3 / 255, 0xE9 / 255, 0xD2 / 255)
BACK_RGB = (0x8F / 255, 0xB3 / 255, 0xD9 / 255)
#: Lines: the model's outline (boundary and folded creases) and creased-but-flat lines.
OUTLINE_RGB = (0.22, 0.22, 0.25)
FLAT_CREASE_RGB = (0.60, 0.60, 0.62)

#: Default camera tilt (degrees about the view's x axis): enough to read as 3-D, small
#: enough that a flat model's outline reads as in a diagram.
DEFAULT_ELEVATION = 20.0
#: Layer gap δ and the two-sided offset ε, in units of the crease pattern's scale.
LAYER_GAP = 5e-4
SIDE_OFFSET = LAYER_GAP / 10
#: Lambert light direction in the camera frame (towards the light), and the ambient part.
LIGHT_DIR = np.array([-0.35, 0.45, 1.0]) / np.linalg.norm([-0.35, 0.45, 1.0])
AMBIENT = 0.62


class RenderError(RuntimeError):
    """The requested raster backend cannot run (e.g. ``backend="gl"`` with no GL context)."""


# ============================================================================ poses
@dataclass(frozen=True)
class FacePoses:
    """Per-face rigid maps paper → 3-D: ``x3 = rot[f] @ (x, y, 0) + trans[f]``.

    ``rot[f] @ (0, 0, 1)`` is the direction the paper's front side faces. ``cp`` is the
    crease pattern whose faces these are.
    """

    cp: CreasePattern
    rot: np.ndarray  # (F, 3, 3)
    trans: np.ndarray  # (F, 3)

    @property
    def normals(self) -> np.ndarray:
        """(F, 3) unit front normals."""
        return self.rot[:, :, 2]


def view_rotation(psi: float, flipped: bool) -> np.ndarray:
    """3×3 view transform of the model frame: rotate by ψ·45° about z, then (if turned
    over) turn by 180° about the view's y axis — the 3-D form of
    :func:`fold_env.sim.state.view_matrix` (x → −x, and the model's z → −z)."""
    a = np.pi / 4 * psi
    c, s = np.cos(a), np.sin(a)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rot[np.abs(rot) < 1e-15] = 0.0
    if flipped:
        rot = np.diag([-1.0, 1.0, -1.0]) @ rot
    return rot


_LEVELS: weakref.WeakKeyDictionary[Any, np.ndarray] = weakref.WeakKeyDictionary()


def layer_levels(state: FoldState) -> np.ndarray:
    """Each face's depth in the layer order along the model's +z: 0 for a face with nothing
    under it, else one more than the highest face directly under it (longest path in the
    "lies under" graph of overlapping pairs). Faces that do not overlap may share a level,
    which keeps the stack as thin as the paper's real layer count. A cycle (flat states may
    have them between non-adjacent layers) is broken at its lowest-numbered face. Cached
    per state (a frame loop renders one state many times)."""
    got = _LEVELS.get(state)
    if got is None:
        got = _layer_levels(state)
        got.setflags(write=False)
        _LEVELS[state] = got
    return got


def _layer_levels(state: FoldState) -> np.ndarray:
    n = state.cp.n_faces
    level = np.zeros(n, dtype=np.int64)
    if len(state.pairs) == 0:
        return level
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    up = state.above > 0
    low = np.where(up, j, i)  # the face under ...
    high = np.where(up, i, j)  # ... this one
    succ: list[list[int]] = [[] for _ in range(n)]
    indeg = np.zeros(n, dtype=np.int64)
    for a, b in zip(low.tolist(), high.tolist(), strict=True):
        succ[a].append(b)
        indeg[b] += 1
    placed = np.zeros(n, dtype=bool)
    ready = [int(f) for f in np.flatnonzero(indeg == 0)]
    done = 0
    while done < n:
        if not ready:  # a cycle: release its lowest-numbered face
            ready = [int(np.flatnonzero(~placed)[0])]
        f = ready.pop()
        if placed[f]:
            continue
        placed[f] = True
        done += 1
        for g in succ[f]:
            if not placed[g]:
                level[g] = max(level[g], level[f] + 1)
                indeg[g] -= 1
                if indeg[g] == 0:
                    ready.append(g)
    return level


def model_poses(
    state: FoldState, levels: np.ndarray | None = None, *, layer_gap: float = LAYER_GAP
) -> tuple[np.ndarray, np.ndarray]:
    """Per face the 3-D pose in the *model* frame, ``(rot (F, 3, 3), trans (F, 3))``: the
    state's :meth:`~fold_env.sim.state.FoldState.faces_transform3d`, each face lifted by
    ``level × δ`` along its base stack's z first (``levels``: default
    :func:`layer_levels`), so that a 3-D state's moving stack keeps its layer gaps as it
    turns about the fold line."""
    cp = state.cp
    if levels is None:
        levels = layer_levels(state)
    rot, trans = state.faces_transform3d()
    rot, trans = rot.copy(), trans.copy()
    lift = np.asarray(levels, dtype=float) * (layer_gap * cp.scale)
    of = state.open_fold
    if of is None:
        trans[:, 2] += lift
    else:
        m = np.asarray(of.moving, dtype=bool)
        trans[~m, 2] += lift[~m]
        trans[m] += lift[m, None] * (of.rotation() @ np.array([0.0, 0.0, 1.0]))[None, :]
    return rot, trans


def state_poses(state: FoldState, *, layer_gap: float = LAYER_GAP) -> FacePoses:
    """The 3-D poses of a state (flat, or with an open fold) in the view frame."""
    rot, trans = model_poses(state, layer_gap=layer_gap)
    view = view_rotation(state.psi, state.flipped)
    return FacePoses(cp=state.cp, rot=view @ rot, trans=trans @ view.T)


def flat_poses(state: FoldState, *, layer_gap: float = LAYER_GAP) -> FacePoses:
    """The 3-D poses of a state in the view frame (see the module docstring); a 3-D
    state's open fold is posed too (:func:`state_poses`, which this is)."""
    return state_poses(state, layer_gap=layer_gap)


# ============================================================================ mesh
_TRIANGLES: weakref.WeakKeyDictionary[CreasePattern, tuple[np.ndarray, np.ndarray]] = (
    weakref.WeakKeyDictionary()
)


def _ear_clip(poly: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles (indices into ``poly``, CCW) of a simple CCW polygon; a fan if convex."""
    k = len(poly)
    d = np.roll(poly, -1, axis=0) - poly
    turn = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    tol = 1e-12 * float(np.abs(poly).max(initial=1.0)) ** 2
    if np.all(turn >= -tol):
        return [(0, a, a + 1) for a in range(1, k - 1)]
    idx = list(range(k))
    out: list[tuple[int, int, int]] = []
    guard = 0
    while len(idx) > 3 and guard < 10 * k * k:
        guard += 1
        m = len(idx)
        for t in range(m):
            a, b, c = idx[t - 1], idx[t], idx[(t + 1) % m]
            pa, pb, pc = poly[a], poly[b], poly[c]
            cross = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0])
            if cross <= tol:
                continue  # reflex or degenerate corner: not an ear
            others = [poly[x] for x in idx if x not in (a, b, c)]
            if others and _any_inside(np.array(others), pa, pb, pc, tol):
                continue
            out.append((a, b, c))
            idx.pop(t)
            break
        else:  # numerically stuck: finish with a fan rather than loop forever
            break
    out.extend((idx[0], idx[q], idx[q + 1]) for q in range(1, len(idx) - 1))
    return out


def _any_inside(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, tol: float) -> bool:
    def side(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (v[0] - u[0]) * (p[:, 1] - u[1]) - (v[1] - u[1]) * (p[:, 0] - u[0])

    return bool(np.any((side(a, b) > tol) & (side(b, c) > tol) & (side(c, a) > tol)))


def face_triangles(cp: CreasePattern) -> tuple[np.ndarray, np.ndarray]:
    """``(tris, face)``: (T, 3) vertex indices of CCW triangles covering each face and the
    face of each triangle. Depends on the crease pattern only, so it is cached."""
    got = _TRIANGLES.get(cp)
    if got is None:
        tris: list[tuple[int, int, int]] = []
        faces: list[int] = []
        for f, cyc in enumerate(cp.faces_vertices):
            cyc = np.asarray(cyc)
            for a, b, c in _ear_clip(cp.vertices_coords[cyc]):
                tris.append((int(cyc[a]), int(cyc[b]), int(cyc[c])))
                faces.append(f)
        got = (np.asarray(tris, dtype=np.int64).reshape(-1, 3), np.asarray(faces, dtype=np.int64))
        _TRIANGLES[cp] = got
    return got


@dataclass(frozen=True)
class Mesh:
    """Two-sided paper ready to raster (see :func:`build_mesh`)."""

    triangles: np.ndarray  # (T, 3, 3) both sides, CCW towards their normal
    normals: np.ndarray  # (T, 3)
    colors: np.ndarray  # (T, 3) unshaded RGB in [0, 1]
    segments: np.ndarray  # (S, 2, 3)
    segment_colors: np.ndarray  # (S, 3)
    scale: float  # the crease pattern's scale (offsets are relative to it)

    @property
    def points(self) -> np.ndarray:
        return np.concatenate([self.triangles.reshape(-1, 3), self.segments.reshape(-1, 3)])


def edge_styles(state: FoldState) -> np.ndarray:
    """Per CP edge: 0 not drawn, 1 outline (the sheet's boundary or a folded crease),
    2 a crease that has been made but lies flat (ρ > 0, α = 0)."""
    cp = state.cp
    style = np.zeros(cp.n_edges, dtype=np.int8)
    style[(state.alpha == 0) & (state.rho > 0)] = 2
    style[(state.alpha != 0) | cp.edges_is_boundary] = 1
    return style


def build_mesh(
    poses: FacePoses,
    styles: np.ndarray | None = None,
    *,
    front: tuple[float, float, float] = FRONT_RGB,
    back: tuple[float, float, float] = BACK_RGB,
) -> Mesh:
    """Two-sided triangles and crease segments of the posed faces.

    ``styles`` (per edge, :func:`edge_styles`) picks the lines; None draws every edge as
    an outline.
    """
    cp = poses.cp
    eps = SIDE_OFFSET * cp.scale
    tris, face = face_triangles(cp)
    p2 = cp.vertices_coords[tris]  # (T, 3, 2)
    rot, trans = poses.rot[face], poses.trans[face]
    p3 = np.einsum("tij,tkj->tki", rot[:, :, :2], p2) + trans[:, None, :]
    n = rot[:, :, 2]
    front_tris = p3 + eps * n[:, None, :]
    back_tris = (p3 - eps * n[:, None, :])[:, ::-1, :]
    triangles = np.concatenate([front_tris, back_tris])
    normals = np.concatenate([n, -n])
    colors = np.concatenate(
        [np.broadcast_to(front, (len(tris), 3)), np.broadcast_to(back, (len(tris), 3))]
    )

    if styles is None:
        styles = np.ones(cp.n_edges, dtype=np.int8)
    ef = cp.edges_faces
    e_idx, side = np.nonzero((ef >= 0) & (styles[:, None] > 0))
    f_idx = ef[e_idx, side]
    ends = cp.vertices_coords[cp.edges_vertices[e_idx]]  # (S, 2, 2)
    r, t = poses.rot[f_idx], poses.trans[f_idx]
    s3 = np.einsum("sij,skj->ski", r[:, :, :2], ends) + t[:, None, :]
    sn = r[:, :, 2][:, None, :]
    segments = np.concatenate([s3 + 2 * eps * sn, s3 - 2 * eps * sn])
    palette = np.array([OUTLINE_RGB, OUTLINE_RGB, FLAT_CREASE_RGB])
    seg_colors = np.tile(palette[styles[e_idx]], (2, 1))
    return Mesh(
        triangles=triangles,
        normals=normals,
        colors=np.ascontiguousarray(colors, dtype=float),
        segments=segments.reshape(-1, 2, 3),
        segment_colors=seg_colors,
        scale=float(cp.scale),
    )


# ============================================================================ camera
@dataclass(frozen=True)
class Camera:
    """An orthographic camera: ``pose`` (4×4 camera → world, looking down its −z) and the
    half-extents ``xmag``/``ymag`` and clip range of pyrender's ``OrthographicCamera``."""

    pose: np.ndarray
    xmag: float
    ymag: float
    znear: float
    zfar: float

    def to_camera(self, points: np.ndarray) -> np.ndarray:
        """World points in the camera frame."""
        r, c = self.pose[:3, :3], self.pose[:3, 3]
        return (points - c) @ r


def frame_camera(
    points: np.ndarray,
    width: int,
    height: int,
    *,
    elevation: float = DEFAULT_ELEVATION,
    margin: float = 0.06,
) -> Camera:
    """A camera that frames ``points`` (their bounding box as the camera sees it) with a
    ``margin`` fraction on each side, keeping square pixels."""
    e = np.radians(elevation)
    c, s = np.cos(e), np.sin(e)
    rot = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # columns: camera axes
    local = points @ rot
    lo, hi = local.min(axis=0), local.max(axis=0)
    span = float(max((hi - lo)[:2].max(), 1e-9))
    half_w = max((hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2 * width / height, 1e-3 * span)
    xmag = half_w * (1 + 2 * margin)
    ymag = xmag * height / width
    depth = float(hi[2] - lo[2])
    gap = 0.5 * span + 1e-6
    centre_local = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2] + gap])
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = rot @ centre_local
    return Camera(pose=pose, xmag=xmag, ymag=ymag, znear=gap / 2, zfar=gap + depth + gap / 2)


def _shaded(mesh: Mesh, camera: Camera) -> np.ndarray:
    """Lambert-shaded RGB per triangle (light fixed in the camera frame)."""
    nc = mesh.normals @ camera.pose[:3, :3]
    k = AMBIENT + (1 - AMBIENT) * np.clip(nc @ LIGHT_DIR, 0.0, 1.0)
    return np.clip(mesh.colors * k[:, None], 0.0, 1.0)


# ============================================================================ backends
_RENDERERS: dict[int, Any] = {}
_GL_FAILED: dict[int, str] = {}
_WARNED: set[int] = set()


def _pyrender() -> Any:
    if not hasattr(np, "infty"):  # pyrender 0.1.45 uses np.infty, removed in numpy 2
        np.infty = np.inf  # type: ignore[attr-defined]
    import pyrender

    return pyrender


def _renderer(width: int, height: int) -> Any:
    """This process's OffscreenRenderer (created on first use), sized to the request."""
    pid = os.getpid()
    for other in [p for p in _RENDERERS if p != pid]:
        # Inherited through fork: the context is the parent's; never touch it here.
        del _RENDERERS[other]
    r = _RENDERERS.get(pid)
    if r is None:
        pyrender = _pyrender()
        r = pyrender.OffscreenRenderer(width, height)
        _RENDERERS[pid] = r
    r.viewport_width, r.viewport_height = width, height
    return r


def release_renderer() -> None:
    """Free this process's GL renderer (a later render makes a new one). Safe to call
    when none exists; renderers inherited from a parent process are forgotten, not freed."""
    pid = os.getpid()
    r = _RENDERERS.pop(pid, None)
    _RENDERERS.clear()
    if r is not None:
        try:
            r.delete()
        except Exception:  # pragma: no cover - a context torn down at exit
            pass


def active_backend(backend: str | None = None) -> str:
    """The backend a render would use now: ``gl`` or ``mpl`` (resolving ``auto``)."""
    choice = (backend or os.environ.get(BACKEND_ENV, "auto")).lower()
    if choice not in ("auto", "gl", "mpl"):
        raise ValueError(f"unknown render backend {choice!r} (auto, gl or mpl)")
    if choice == "auto":
        return "mpl" if os.getpid() in _GL_FAILED else "gl"
    return choice


def render_mesh(
    mesh: Mesh,
    camera: Camera,
    width: int,
    height: int,
    *,
    background: tuple[int, int, int] = (255, 255, 255),
    backend: str | None = None,
) -> np.ndarray:
    """Raster ``mesh`` seen by ``camera``: an (height, width, 3) uint8 image."""
    choice = (backend or os.environ.get(BACKEND_ENV, "auto")).lower()
    use = active_backend(backend)
    if use == "gl":
        try:
            return _render_gl(mesh, camera, width, height, background)
        except Exception as exc:
            if choice == "gl":
                raise RenderError(f"no OpenGL context for pyrender: {exc}") from exc
            _GL_FAILED[os.getpid()] = f"{type(exc).__name__}: {exc}"
    pid = os.getpid()
    if pid in _GL_FAILED and pid not in _WARNED:
        _WARNED.add(pid)
        warnings.warn(
            "pyrender could not create an OpenGL context "
            f"({_GL_FAILED[pid]}); rendering with the matplotlib fallback "
            "(painter's algorithm, slower). Install Mesa's EGL (libegl1 libegl-mesa0 "
            "libgl1-mesa-dri) or set PYOPENGL_PLATFORM=osmesa.",
            RuntimeWarning,
            stacklevel=3,
        )
    return _render_mpl(mesh, camera, width, height, background)


def _render_gl(
    mesh: Mesh, camera: Camera, width: int, height: int, background: tuple[int, int, int]
) -> np.ndarray:
    pyrender = _pyrender()
    renderer = _renderer(width, height)
    material = pyrender.MetallicRoughnessMaterial(
        baseColorFactor=[1.0, 1.0, 1.0, 1.0], doubleSided=False
    )
    shaded = _shaded(mesh, camera)
    prims = []
    if len(mesh.triangles):
        rgba = np.ones((len(mesh.triangles), 3, 4), dtype=np.float32)
        rgba[:, :, :3] = shaded[:, None, :]
        prims.append(
            pyrender.Primitive(
                positions=mesh.triangles.reshape(-1, 3).astype(np.float32),
                color_0=rgba.reshape(-1, 4),
                mode=pyrender.constants.GLTF.TRIANGLES,
                material=material,
            )
        )
    if len(mesh.segments):
        rgba = np.ones((len(mesh.segments), 2, 4), dtype=np.float32)
        rgba[:, :, :3] = mesh.segment_colors[:, None, :]
        prims.append(
            pyrender.Primitive(
                positions=mesh.segments.reshape(-1, 3).astype(np.float32),
                color_0=rgba.reshape(-1, 4),
                mode=pyrender.constants.GLTF.LINES,
                material=material,
            )
        )
    bg = np.array([*background, 255], dtype=float) / 255.0
    scene = pyrender.Scene(bg_color=bg, ambient_light=np.zeros(3))
    if prims:
        scene.add(pyrender.Mesh(primitives=prims))
    cam = pyrender.OrthographicCamera(
        xmag=camera.xmag, ymag=camera.ymag, znear=camera.znear, zfar=camera.zfar
    )
    scene.add(cam, pose=camera.pose)
    color, _ = renderer.render(scene, flags=pyrender.RenderFlags.FLAT)
    return np.ascontiguousarray(color[:, :, :3], dtype=np.uint8)


def _render_mpl(
    mesh: Mesh, camera: Camera, width: int, height: int, background: tuple[int, int, int]
) -> np.ndarray:
    """Painter's algorithm with matplotlib's Agg canvas: visible triangles (normal towards
    the camera) and their lines are drawn far to near."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    bg = tuple(c / 255 for c in background)
    fig.patch.set_facecolor(bg)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    ax.set_xlim(-camera.xmag, camera.xmag)
    ax.set_ylim(-camera.ymag, camera.ymag)
    shaded = _shaded(mesh, camera)
    tri = camera.to_camera(mesh.triangles.reshape(-1, 3)).reshape(-1, 3, 3)
    facing = (mesh.normals @ camera.pose[:3, :3])[:, 2] > 0
    seg = camera.to_camera(mesh.segments.reshape(-1, 3)).reshape(-1, 2, 3)
    # One depth per item: triangles by their centroid; a line just in front of its face.
    # A flat stack (every normal along the view's z) is ordered by its layer height: seen
    # from a tilted camera, a far part of a top layer may be farther than a near part of
    # a lower one, so the camera depth of centroids would interleave the layers wrongly.
    flat = bool(np.all(np.abs(mesh.normals[:, 2]) > 1 - 1e-9))
    if flat:
        tz, sz = mesh.triangles[:, :, 2], mesh.segments[:, :, 2]
    else:
        tz, sz = tri[:, :, 2], seg[:, :, 2]
    if flat and camera.pose[2, 2] < 0:  # a camera under the model sees the stack upside down
        tz, sz = -tz, -sz
    items_z = np.concatenate([tz[facing].mean(axis=1), sz.mean(axis=1)])
    kind = np.concatenate([np.zeros(int(facing.sum()), int), np.ones(len(seg), int)])
    index = np.concatenate([np.flatnonzero(facing), np.arange(len(seg))])
    order = np.lexsort((kind, items_z))
    # Batch runs of one kind to keep the artist count small while keeping the order (one
    # zorder for all: matplotlib would otherwise draw every line after every polygon).
    start = 0
    while start < len(order):
        stop = start
        while stop < len(order) and kind[order[stop]] == kind[order[start]]:
            stop += 1
        ids = index[order[start:stop]]
        if kind[order[start]] == 0:
            ax.add_collection(
                PolyCollection(
                    tri[ids, :, :2],
                    facecolors=shaded[ids],
                    edgecolors=shaded[ids],
                    linewidths=0.3,
                    zorder=1,
                )
            )
        else:
            ax.add_collection(
                LineCollection(
                    seg[ids, :, :2], colors=mesh.segment_colors[ids], linewidths=0.8, zorder=1
                )
            )
        start = stop
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


# ============================================================================ entry point
def render_state(
    state: FoldState,
    width: int = 320,
    height: int = 240,
    *,
    background: tuple[int, int, int] = (255, 255, 255),
    elevation: float = DEFAULT_ELEVATION,
    backend: str | None = None,
    camera: Camera | None = None,
) -> np.ndarray:
    """The folded state as an (height, width, 3) uint8 image (see the module docstring).

    ``camera`` (default: one framing this state) lets a sequence of frames share one view.
    """
    if width < 1 or height < 1:
        raise ValueError(f"image size must be positive, got {width}x{height}")
    mesh = build_mesh(state_poses(state), edge_styles(state))
    if camera is None:
        camera = frame_camera(mesh.points, width, height, elevation=elevation)
    return render_mesh(mesh, camera, width, height, background=background, backend=backend)
