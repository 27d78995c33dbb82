"""`FoldState`: the folding state s_t = (α, ρ, z, ψ, b, t) plus what exact verification needs.

* α — signed fold angle per CP edge in degrees (FOLD's ``edges_foldAngle``: valley > 0).
* ρ — crease memory in [0, 1]: the largest |α|/180 the edge has reached (precreasing sets 1).
* z — current crease type, derived: V (α > 0), M (α < 0), B on the outline, F for a flat
  edge that has been creased (ρ > 0), U for one that has not.
* ψ — view rotation in eighth turns; b — turned over (seen from the back); t — step count.
* Per-face isometries in the *model frame* (the sheet starts at the identity; the part
  that moves in a fold moves) and the layer order of overlapping faces: ``pairs[k] = (i, j)``
  with ``i < j`` and ``above[k] = +1`` when face i lies above face j along the model
  frame's +z (the side the unfolded sheet's front faces).

The view frame is ``view(x) = F_b(R_ψ x)``: rotate by ψ·45°, then mirror x → −x if b. Lines
of line-mode folds are given in the view frame, and "valley" folds towards the viewer.

A state is an immutable value: copy-free sharing, ``==`` / ``hash`` on a canonical key
(rounded numbers), FOLD export as a folded frame with ``faceOrders`` and import back.

**3-D states** (partial fold angles, ``docs/design/partial-angles.md``). A state may carry
one :class:`OpenFold`: a flat *base* (the fields above: isometries, layer order) plus a
set of moving faces rotated about a line of the model plane by an angle strictly between
0 and 180°. Then ``faces_matrix``, ``faces_translation``, ``pairs``, ``above``,
``vertices_folded`` and ``vertices_view`` are the *base's* (the stationary stack's layer
order stays meaningful); α holds the open creases' partial angles; the pose is
:meth:`FoldState.faces_transform3d` and :attr:`FoldState.vertices_folded3d`.
"""

from __future__ import annotations

import hashlib
import weakref
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..cp.pattern import CreasePattern
from .kernels import place_vertices

__all__ = [
    "FoldState",
    "NotFlatFrameError",
    "OpenFold",
    "fold_axis",
    "rotation3d",
    "view_matrix",
    "view_matrix3d",
]

#: Decimals kept by the canonical key (positions are in units of the CP's scale).
KEY_DECIMALS = 9


def view_matrix(psi: int, flipped: bool) -> np.ndarray:
    """2x2 matrix of the view transform F_b R_ψ."""
    a = np.pi / 4 * psi
    c, s = np.cos(a), np.sin(a)
    rot = np.array([[c, -s], [s, c]])
    rot[np.abs(rot) < 1e-15] = 0.0
    if flipped:
        rot = np.array([[-1.0, 0.0], [0.0, 1.0]]) @ rot
    return rot


def view_matrix3d(psi: int, flipped: bool) -> np.ndarray:
    """3x3 view transform of the model frame: :func:`view_matrix` on (x, y), and the
    model's z turned to −z when the model is turned over (a proper rotation)."""
    rot = np.eye(3)
    rot[:2, :2] = view_matrix(psi, 0)
    if flipped:
        rot = np.diag([-1.0, 1.0, -1.0]) @ rot
    return rot


def rotation3d(axis: np.ndarray, angle_deg: float) -> np.ndarray:
    """3x3 rotation by ``angle_deg`` (right-hand rule) about the unit vector ``axis``
    (Rodrigues). Entries within 1e-15 of 0 are set to 0 (cos 90° is 6e-17 in floats)."""
    x, y, z = (float(c) for c in axis)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    a = np.deg2rad(angle_deg)
    r = np.eye(3) + np.sin(a) * k + (1.0 - np.cos(a)) * (k @ k)
    r[np.abs(r) < 1e-15] = 0.0
    return r


def fold_axis(normal: np.ndarray, moving_side: int, towards: int) -> np.ndarray:
    """Unit 3-D axis along the fold line n·x = d such that a right-handed rotation by
    0 < θ < 180 about it lifts the faces on ``moving_side`` towards ``towards`` (model ±z).

    With a = (−n_y, n_x, 0), a × n = −e_z, so R(a, θ)(m n) = m n cos θ − m e_z sin θ; the
    axis is −m·towards·a."""
    s = -int(moving_side) * int(towards)
    return np.array([-float(normal[1]) * s, float(normal[0]) * s, 0.0])


class NotFlatFrameError(ValueError):
    """A FOLD frame holds a 3-D folded form that this library cannot rebuild (3-D
    ``vertices_coords`` without the ``l2f:open_fold`` record it writes itself)."""


@dataclass(frozen=True, eq=False)
class OpenFold:
    """One open (partial) fold of a flat base state (see the module docstring).

    ``moving``: the face mask that rotates (the 180° fold's moving set); the rotation is
    by ``angle`` degrees (0 < angle < 180) about the line through ``point`` along
    ``axis`` (unit, model plane), right-handed, so that the moving faces lift towards
    ``towards`` (+1: model +z). ``normal``/``offset``/``moving_side``: the fold line
    n·x = d and the side M lay on. ``hinges``: the CP edges whose angle the fold changes;
    ``base_alpha`` their (and every edge's) angles in the base; ``alpha_flat`` the hinges'
    angles after the 180° fold. ``base_checked``: the base carried the layer-check mark.
    """

    moving: np.ndarray
    hinges: np.ndarray
    normal: np.ndarray
    offset: float
    moving_side: int
    towards: int
    angle: float
    base_alpha: np.ndarray
    alpha_flat: np.ndarray
    base_checked: bool = False

    @property
    def point(self) -> np.ndarray:
        """The point of the fold line nearest the origin (model frame)."""
        return self.offset * self.normal

    @property
    def axis(self) -> np.ndarray:
        """Unit 3-D rotation axis: rotating by +angle about it lifts M towards ``towards``."""
        return fold_axis(self.normal, self.moving_side, self.towards)

    def rotation(self) -> np.ndarray:
        return rotation3d(self.axis, self.angle)

    def with_angle(self, angle: float) -> OpenFold:
        return replace(self, angle=float(angle))

    def hinge_alpha(self) -> np.ndarray:
        """The hinges' α at this fold's angle θ: the dihedral angle moves linearly from
        the base's to the 180° fold's, α₀ + (α₁₈₀ − α₀)·θ/180."""
        a0 = self.base_alpha[self.hinges]
        return a0 + (self.alpha_flat - a0) * (self.angle / 180.0)

    def key_parts(self, scale: float) -> list[np.ndarray]:
        return [
            np.packbits(np.asarray(self.moving, dtype=bool)).astype(np.float64),
            np.asarray(self.hinges, dtype=np.float64),
            np.round(self.normal, KEY_DECIMALS),
            np.round(np.array([self.offset / scale]), KEY_DECIMALS),
            np.array([self.moving_side, self.towards, self.angle], dtype=np.float64),
            np.round(self.base_alpha, 6),
            np.round(self.alpha_flat, 6),
        ]

    def to_json(self) -> dict[str, Any]:
        return {
            "moving_faces": np.flatnonzero(self.moving).tolist(),
            "hinges": [int(e) for e in self.hinges.tolist()],
            "normal": [float(x) for x in self.normal.tolist()],
            "offset": float(self.offset),
            "moving_side": int(self.moving_side),
            "towards": int(self.towards),
            "angle": _num(self.angle),
            "base_alpha": [_num(a) for a in self.base_alpha.tolist()],
            "alpha_flat": [_num(a) for a in self.alpha_flat.tolist()],
        }

    @classmethod
    def from_json(cls, data: dict[str, Any], n_faces: int, n_edges: int) -> OpenFold:
        try:
            moving = np.zeros(n_faces, dtype=bool)
            moving[np.asarray(data["moving_faces"], dtype=np.int64)] = True
            hinges = np.asarray(data["hinges"], dtype=np.int64).reshape(-1)
            base_alpha = np.asarray(data["base_alpha"], dtype=float).reshape(-1)
            alpha_flat = np.asarray(data["alpha_flat"], dtype=float).reshape(-1)
            normal = np.asarray(data["normal"], dtype=float).reshape(2)
            angle = float(data["angle"])
            out = cls(
                moving=_ro(moving),
                hinges=_ro(hinges),
                normal=_ro(normal),
                offset=float(data["offset"]),
                moving_side=int(data["moving_side"]),
                towards=int(data["towards"]),
                angle=angle,
                base_alpha=_ro(base_alpha),
                alpha_flat=_ro(alpha_flat),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise NotFlatFrameError(f"l2f:open_fold is malformed: {exc}") from None
        if (
            len(base_alpha) != n_edges
            or len(alpha_flat) != len(hinges)
            or not 0.0 < angle < 180.0
            or out.towards not in (-1, 1)
            or out.moving_side not in (-1, 1)
            or ((hinges < 0) | (hinges >= n_edges)).any()
        ):
            raise NotFlatFrameError("l2f:open_fold does not fit this crease pattern")
        return out


#: Per CP: for every vertex, the first face (in face order) that contains it (-1: none)
#: and its paper coordinates; depends on the CP only.
_FIRST_FACES: weakref.WeakKeyDictionary[CreasePattern, tuple[np.ndarray, np.ndarray]] = (
    weakref.WeakKeyDictionary()
)
#: Per CP with vertices on no face: their mask (they are placed at the origin).
_UNPLACED: weakref.WeakKeyDictionary[CreasePattern, np.ndarray] = weakref.WeakKeyDictionary()


def _first_faces(cp: CreasePattern) -> tuple[np.ndarray, np.ndarray]:
    """Per vertex its first face (0 for a vertex on no face, see ``_UNPLACED``) and the
    paper coordinates as ``(2, V)`` rows."""
    got = _FIRST_FACES.get(cp)
    if got is None:
        first = np.full(cp.n_vertices, -1, dtype=np.int64)
        for f in range(cp.n_faces - 1, -1, -1):  # the lowest face wins
            first[np.asarray(cp.faces_vertices[f], dtype=np.int64)] = f
        if (first < 0).any():
            _UNPLACED[cp] = first < 0
        first = np.maximum(first, 0)
        coords = np.ascontiguousarray(cp.vertices_coords.T, dtype=float)
        for arr in (first, coords):
            arr.setflags(write=False)
        got = _FIRST_FACES[cp] = (first, coords)
    return got


def _place_vertices(cp: CreasePattern, mats: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """Folded position of every vertex through its first face, ``A x + t``.

    Written out per coordinate (no BLAS call, whose summation order may differ with the
    array's size or alignment): the same transform always gives the same bits, which lets
    a fold reuse the vertices of the faces it does not move.
    """
    first, xy = _first_faces(cp)
    # one compiled pass (kernels.py): a_k0 x + a_k1 y + t_k per coordinate, in that order
    out = place_vertices(first, xy, mats, trans)
    unplaced = _UNPLACED.get(cp)
    if unplaced is not None:
        out[unplaced] = 0.0
    return out


def _share_vertices_folded(state: FoldState, base: FoldState, changed: np.ndarray | None) -> None:
    """Fill ``state.vertices_folded`` from ``base``'s when no face moved (``changed`` None
    or empty), else compute it (vectorized: one pass over the vertices).

    Every face of ``state`` outside ``changed`` must carry exactly ``base``'s transform, so
    each vertex gets the very value :attr:`FoldState.vertices_folded` would compute.
    """
    if "vertices_folded" in state.__dict__:
        return
    if changed is None or not np.any(changed):
        state.__dict__["vertices_folded"] = base.vertices_folded
        return
    state.__dict__["vertices_folded"] = _ro(
        _place_vertices(state.cp, state.faces_matrix, state.faces_translation)
    )


#: ``FoldState.__dict__`` key of the mark "layers checked": the state's ``pairs`` are
#: exactly its geometry's overlapping face pairs and ``above`` satisfies every layer
#: constraint of its current creases (what :func:`~fold_env.sim.verify.verify_state`'s
#: layer check establishes). The incremental fold builds on marked states only.
_CHECKED = "_layers_checked"

#: Fields whose change keeps the mark: the view, the step count and crease memory do not
#: enter the layer problem.
_KEEPS_CHECK = frozenset({"psi", "flipped", "t", "rho"})


def _mark_layers_checked(state: FoldState) -> FoldState:
    state.__dict__[_CHECKED] = True
    return state


def _layers_checked(state: FoldState) -> bool:
    got = state.__dict__.get(_CHECKED)
    if got is None:
        # The unfolded sheet is checked whatever made it (a loaded or re-indexed start,
        # not only ``FoldState.initial``): the faces of a crease pattern tile the paper,
        # so with every face at its own place and every crease flat nothing overlaps and
        # there is no layer constraint to break.
        got = state.__dict__[_CHECKED] = _is_unfolded_sheet(state)
    return bool(got)


def _is_unfolded_sheet(state: FoldState) -> bool:
    # (a hair of tolerance: a FOLD round trip moves the transforms by rounding; faces
    # that far from their own places overlap by far less than the layer checks' touch)
    tol = 1e-12
    return (
        state.open_fold is None
        and len(state.pairs) == 0
        and not state.alpha.any()
        and float(np.abs(state.faces_translation).max(initial=0.0)) <= tol * state.cp.scale
        and float(np.abs(state.faces_matrix - np.eye(2)).max(initial=0.0)) <= tol
    )


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _orientation(mats: np.ndarray) -> np.ndarray:
    """+1 / −1 per face: the sign of its matrix's determinant (int8)."""
    det = mats[:, 0, 0] * mats[:, 1, 1] - mats[:, 0, 1] * mats[:, 1, 0]
    return np.sign(det).astype(np.int8)


def lifted_poses(
    state: FoldState,
    moving: np.ndarray | None = None,
    point: Any = (0.0, 0.0),
    rotation: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The flat isometries of ``state`` lifted to 3-D, ``X = R @ (x, y, 0) + T`` as
    ``(R (F, 3, 3), T (F, 3))`` (``R[2, 2]`` is the face's orientation, so a flipped face's
    normal points to −z), with the ``moving`` faces then turned by the 3×3 ``rotation``
    about the line through ``point`` (model plane) — an open fold's poses."""
    n_f = state.cp.n_faces
    rot = np.zeros((n_f, 3, 3))
    rot[:, :2, :2] = state.faces_matrix
    rot[:, 2, 2] = state.faces_orientation
    trans = np.zeros((n_f, 3))
    trans[:, :2] = state.faces_translation
    if moving is not None and rotation is not None:
        p = np.array([float(point[0]), float(point[1]), 0.0])
        m = np.asarray(moving, dtype=bool)
        rot[m] = rotation @ rot[m]
        trans[m] = (trans[m] - p) @ rotation.T + p
    return rot, trans


def _raw_state(fields: dict[str, Any]) -> FoldState:
    """``FoldState(**fields)`` without the dataclass ``__init__`` (one field at a time
    through ``object.__setattr__``): the step builds a few states per call. ``fields``
    must name every field, arrays already frozen."""
    new = object.__new__(FoldState)
    new.__dict__.update(fields)
    return new


@dataclass(frozen=True, eq=False)
class FoldState:
    """A folding state of a crease pattern: flat, or a flat base with one open fold
    (see the module docstring)."""

    cp: CreasePattern
    alpha: np.ndarray
    rho: np.ndarray
    faces_matrix: np.ndarray
    faces_translation: np.ndarray
    pairs: np.ndarray
    above: np.ndarray
    psi: int = 0
    flipped: bool = False
    t: int = 0
    open_fold: OpenFold | None = None

    # ------------------------------------------------------------------ building
    @classmethod
    def initial(cls, cp: CreasePattern, *, rho: np.ndarray | None = None) -> FoldState:
        """The unfolded sheet: α = 0, identity transforms, no overlaps."""
        n_e, n_f = cp.n_edges, cp.n_faces
        state = cls(
            cp=cp,
            alpha=_ro(np.zeros(n_e)),
            rho=_ro(np.zeros(n_e) if rho is None else np.asarray(rho, dtype=float).copy()),
            faces_matrix=_ro(np.broadcast_to(np.eye(2), (n_f, 2, 2)).copy()),
            faces_translation=_ro(np.zeros((n_f, 2))),
            pairs=_ro(np.zeros((0, 2), dtype=np.int64)),
            above=_ro(np.zeros(0, dtype=np.int8)),
        )
        # The faces of a crease pattern tile the sheet: none overlap, nothing to order.
        return _mark_layers_checked(state)

    def evolve(self, **changes: Any) -> FoldState:
        """A new state with some fields replaced (arrays are frozen on the way in)."""
        data = {
            "cp": self.cp,
            "alpha": self.alpha,
            "rho": self.rho,
            "faces_matrix": self.faces_matrix,
            "faces_translation": self.faces_translation,
            "pairs": self.pairs,
            "above": self.above,
            "psi": self.psi,
            "flipped": self.flipped,
            "t": self.t,
            "open_fold": self.open_fold,
        }
        for key, value in changes.items():
            if key not in data:
                raise TypeError(f"FoldState has no field {key!r}")
            data[key] = _ro(np.asarray(value)) if isinstance(value, np.ndarray) else value
        new = _raw_state(data)
        if "faces_matrix" not in changes and "faces_translation" not in changes:
            mine = self.__dict__
            for derived in ("faces_orientation", "vertices_folded"):  # same transforms
                if derived in mine:
                    new.__dict__[derived] = mine[derived]
        if _layers_checked(self) and _KEEPS_CHECK.issuperset(changes):
            _mark_layers_checked(new)
        return new

    @property
    def viewer(self) -> int:
        """The model's ±z on the viewer's side: +1, or -1 once turned over."""
        return -1 if self.flipped else 1

    # ------------------------------------------------------------------ 3-D
    @property
    def is_flat(self) -> bool:
        """True unless the state carries an open (partial) fold."""
        return self.open_fold is None

    def base_state(self) -> FoldState:
        """The flat base of a 3-D state (its own isometries and layer order, the base's
        α, this state's crease memory, view and step count); a flat state itself."""
        of = self.open_fold
        if of is None:
            return self
        base = self.evolve(alpha=of.base_alpha, open_fold=None)  # keeps the derived poses
        if of.base_checked:
            _mark_layers_checked(base)
        return base

    def faces_transform3d(self) -> tuple[np.ndarray, np.ndarray]:
        """Per face the rigid map paper → model frame in 3-D, ``X = R @ (x, y, 0) + T``:
        ``(R (F, 3, 3), T (F, 3))``. Flat faces: the isometry lifted (``R[2, 2]`` is the
        orientation, so a flipped face's normal points to −z); the open fold's moving
        faces: that, followed by the rotation about the fold line."""
        got = self.__dict__.get("_transform3d")
        if got is None:
            of = self.open_fold
            if of is None:
                rot, trans = lifted_poses(self)
            else:
                rot, trans = lifted_poses(self, of.moving, of.point, of.rotation())
            got = (_ro(rot), _ro(trans))
            self.__dict__["_transform3d"] = got
        return got

    @cached_property
    def vertices_folded3d(self) -> np.ndarray:
        """Folded vertex positions in 3-D, model frame (through each vertex's first face;
        a flat state's have z = 0)."""
        first, xy = _first_faces(self.cp)
        rot, trans = self.faces_transform3d()
        r = rot.take(first, axis=0)
        out = r[:, :, 0] * xy[0][:, None] + r[:, :, 1] * xy[1][:, None] + trans.take(first, axis=0)
        unplaced = _UNPLACED.get(self.cp)
        if unplaced is not None:
            out[unplaced] = 0.0
        return _ro(out)

    @cached_property
    def vertices_view3d(self) -> np.ndarray:
        """:attr:`vertices_folded3d` as the viewer sees them (:func:`view_matrix3d`)."""
        return _ro(self.vertices_folded3d @ view_matrix3d(self.psi, self.flipped).T)

    # ------------------------------------------------------------------ derived
    @cached_property
    def faces_orientation(self) -> np.ndarray:
        """+1 where a face shows its front towards model +z, −1 where flipped."""
        return _ro(_orientation(self.faces_matrix))

    @cached_property
    def vertices_folded(self) -> np.ndarray:
        """Folded vertex positions in the model frame (through each vertex's first face)."""
        return _ro(_place_vertices(self.cp, self.faces_matrix, self.faces_translation))

    @property
    def view(self) -> np.ndarray:
        return view_matrix(self.psi, self.flipped)

    @cached_property
    def vertices_view(self) -> np.ndarray:
        """Folded vertex positions as the viewer sees them."""
        return _ro(self.vertices_folded @ self.view.T)

    @cached_property
    def z(self) -> np.ndarray:
        """Current crease type per edge (see the module docstring)."""
        z = np.where(self.alpha > 0, "V", np.where(self.alpha < 0, "M", "U")).astype("<U1")
        flat = self.alpha == 0
        z[flat & (self.rho > 0)] = "F"
        z[flat & (self.cp.edges_assignment == "B")] = "B"
        return _ro(z)

    def order_of(self, i: int, j: int) -> int:
        """+1 if face i is above face j (model +z), −1 below, 0 if they do not overlap."""
        if i == j:
            return 0
        a, b, sign = (i, j, 1) if i < j else (j, i, -1)
        hit = ((self.pairs[:, 0] == a) & (self.pairs[:, 1] == b)).nonzero()[0]
        return int(self.above[hit[0]]) * sign if len(hit) else 0

    def face_orders(self) -> list[list[int]]:
        """FOLD ``faceOrders``: ``[f, g, s]``, s = +1 when f is on the side g's normal points to."""
        o = self.faces_orientation
        return [
            [int(i), int(j), int(a) * int(o[j])]
            for (i, j), a in zip(self.pairs.tolist(), self.above.tolist(), strict=True)
        ]

    # ------------------------------------------------------------------ identity
    @cached_property
    def key(self) -> bytes:
        """Canonical byte key: the CP's arrays, and the state rounded to KEY_DECIMALS."""
        h = hashlib.sha256()
        cp = self.cp
        for arr in (cp.vertices_coords, cp.edges_vertices):
            h.update(np.ascontiguousarray(arr).tobytes())
        scale = cp.scale
        parts = [
            np.round(self.alpha, 6),
            np.round(self.rho, 6),
            np.round(self.faces_matrix, KEY_DECIMALS),
            np.round(self.faces_translation / scale, KEY_DECIMALS),
        ]
        for arr in parts:
            h.update((arr + 0.0).tobytes())  # + 0.0 folds -0.0 into 0.0
        order = np.lexsort((self.pairs[:, 1], self.pairs[:, 0])) if len(self.pairs) else []
        h.update(np.asarray(self.pairs)[order].tobytes())
        h.update(np.asarray(self.above)[order].tobytes())
        h.update(np.array([self.psi % 8, int(self.flipped), self.t], dtype=np.int64).tobytes())
        if self.open_fold is not None:
            h.update(b"open-fold")
            for arr in self.open_fold.key_parts(scale):
                h.update((arr + 0.0).tobytes())
        return h.digest()

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FoldState) and self.key == other.key

    # ------------------------------------------------------------------ FOLD
    def to_fold_frame(self, action: dict[str, Any] | None = None) -> dict[str, Any]:
        """This state as a FOLD ``foldedForm`` frame (view-frame coordinates).

        A 3-D state writes its folded 3-D ``vertices_coords`` (``frame_attributes``
        ``3D``), the flat base's 2-D coordinates as ``l2f:base_vertices_coords`` and the
        open fold as ``l2f:open_fold``; ``faceOrders`` is the base's layer order."""
        frame: dict[str, Any] = {
            "frame_classes": ["foldedForm"],
            "frame_attributes": ["2D"],
            "vertices_coords": self.vertices_view.tolist(),
            "edges_assignment": self.z.tolist(),
            "edges_foldAngle": [_num(a) for a in self.alpha.tolist()],
            "faceOrders": self.face_orders(),
            "l2f:psi": int(self.psi),
            "l2f:flipped": bool(self.flipped),
            "l2f:t": int(self.t),
            "l2f:rho": [_num(r) for r in self.rho.tolist()],
        }
        if self.open_fold is not None:
            frame["frame_attributes"] = ["3D"]
            frame["vertices_coords"] = self.vertices_view3d.tolist()
            frame["l2f:base_vertices_coords"] = self.vertices_view.tolist()
            frame["l2f:open_fold"] = self.open_fold.to_json()
        if action is not None:
            frame["l2f:action"] = action
        return frame

    @classmethod
    def from_fold_frame(cls, cp: CreasePattern, frame: dict[str, Any]) -> FoldState:
        """Rebuild a state from :meth:`to_fold_frame` output on the same CP.

        A 3-D frame is rebuilt from its ``l2f:base_vertices_coords`` and ``l2f:open_fold``
        and must reproduce its own 3-D ``vertices_coords`` (to 1e-6 of the CP's scale);
        a 3-D frame without them raises :class:`NotFlatFrameError`."""
        psi = int(frame.get("l2f:psi", 0))
        flipped = bool(frame.get("l2f:flipped", False))
        view = view_matrix(psi, flipped)
        coords = np.asarray(frame["vertices_coords"], dtype=float)
        open_json = frame.get("l2f:open_fold")
        if open_json is not None:
            if "l2f:base_vertices_coords" not in frame:
                raise NotFlatFrameError("l2f:open_fold without l2f:base_vertices_coords")
            base = cls.from_fold_frame(
                cp,
                {
                    k: v
                    for k, v in frame.items()
                    if k not in ("l2f:open_fold", "l2f:base_vertices_coords")
                }
                | {"vertices_coords": frame["l2f:base_vertices_coords"]},
            )
            of = OpenFold.from_json(open_json, cp.n_faces, cp.n_edges)
            state = base.evolve(open_fold=of)
            if coords.shape != (cp.n_vertices, 3) or (
                np.abs(state.vertices_view3d - coords).max(initial=0.0) > 1e-6 * cp.scale
            ):
                raise NotFlatFrameError(
                    "the 3-D vertices_coords do not match l2f:open_fold on the base"
                )
            return state
        if coords.ndim == 2 and coords.shape[1] == 3 and np.abs(coords[:, 2]).max(initial=0) > 0:
            raise NotFlatFrameError(
                "the frame is a 3-D folded form without l2f:open_fold: only flat states and "
                "this library's own 3-D states can be rebuilt"
            )
        folded = coords[:, :2] @ view  # inverse: orthogonal
        mats = np.zeros((cp.n_faces, 2, 2))
        trans = np.zeros((cp.n_faces, 2))
        for f, cyc in enumerate(cp.faces_vertices):
            mats[f], trans[f] = _fit_isometry(cp.vertices_coords[list(cyc)], folded[list(cyc)])
        orient = np.sign(np.linalg.det(mats))
        pairs, above = [], []
        for f, g, s in frame.get("faceOrders", []):
            a = int(s) * int(orient[g])
            if f < g:
                pairs.append((f, g))
                above.append(a)
            else:
                pairs.append((g, f))
                above.append(-a)
        pa = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        ab = np.asarray(above, dtype=np.int8)
        if len(pa):
            pa, first = np.unique(pa, axis=0, return_index=True)
            ab = ab[first]
        rho = frame.get("l2f:rho")
        return cls(
            cp=cp,
            alpha=_ro(np.asarray(frame["edges_foldAngle"], dtype=float)),
            rho=_ro(np.zeros(cp.n_edges) if rho is None else np.asarray(rho, dtype=float)),
            faces_matrix=_ro(mats),
            faces_translation=_ro(trans),
            pairs=_ro(pa),
            above=_ro(ab),
            psi=psi,
            flipped=flipped,
            t=int(frame.get("l2f:t", 0)),
        )


def _fit_isometry(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The isometry (A, t) with A src + t = dst (exact data: least squares over the points)."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    h = (src - cs).T @ (dst - cd)
    u, _, vt = np.linalg.svd(h)
    a = vt.T @ u.T
    # The determinant is free: a flipped face is a reflection. Pick whichever fits.
    refl = vt.T @ np.diag([1.0, -1.0]) @ u.T
    if np.abs((src - cs) @ refl.T - (dst - cd)).max() < np.abs((src - cs) @ a.T - (dst - cd)).max():
        a = refl
    return a, cd - a @ cs


def _num(x: float) -> float | int:
    return int(x) if float(x).is_integer() else x
