"""Episodes: run a folding program, record it, and store it as multi-frame FOLD (SPEC §2).

An *episode* is the list of states ``s_0 … s_n`` of one run and the action that led to
each (``None`` for the start state). As a FOLD document (:func:`episode_to_fold`):

* the top level (frame 0) is the episode's final crease pattern, ``frame_classes:
  ["creasePattern"]``, in paper coordinates: every crease the episode made carries its
  final assignment and fold angle (an edge that was never creased keeps the CP's own
  label and angle);
* ``file_frames[i]`` is state ``s_i`` (``file_frames[0]`` the start, ``file_frames[i]``
  the state after the i-th action): ``frame_classes: ["foldedForm"]``, ``frame_parent: 0``,
  ``frame_inherit: true``, its own folded ``vertices_coords`` (view frame),
  ``edges_assignment`` / ``edges_foldAngle`` of that state, ``faceOrders``, the step's
  action under ``"l2f:action"`` and the rest of the state under ``"l2f:*"`` keys
  (:meth:`FoldState.to_fold_frame`).

All frames share the final CP's vertex, edge and face indices. States of a line-mode run
live on growing crease patterns (each fold may split faces), so every state is first
mapped onto the final CP by :func:`refine_state`.

**Refinement rule.** The final CP refines every earlier one: each of its faces lies
inside exactly one earlier face (found by an interior point, in paper coordinates) and
inherits that face's isometry; each of its edges lies on an earlier edge (inheriting α
and ρ) or inside an earlier face (α = 0, ρ = 0). Layer pairs follow the faces: the
overlapping pairs are recomputed on the final CP and each takes the order of its parent
faces (two children of one face cannot overlap).

Malformed episode files raise :class:`~fold_env.cp.errors.FormatError` naming the frame.
Programs and their replay are in :mod:`fold_env.sim.program_io`; the GIF writer is
:func:`fold_env.render.episode_gif.save_episode_gif`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..cp.errors import CreasePatternError, FormatError
from ..cp.io.fold import fold_frames, parse_fold_text, write_fold
from ..cp.limits import DEFAULT_LIMITS, Limits
from ..cp.pattern import CreasePattern
from .actions import FoldAction
from .flat import FlatGeometry
from .program import LineStep
from .program_io import LineFoldStep
from .state import FoldState, NotFlatFrameError

__all__ = [
    "episode_from_fold",
    "episode_to_fold",
    "load_episode_fold",
    "refine_state",
    "save_episode_fold",
]

#: Distance (relative to the CP's scale) under which a point counts as on an edge.
ON_EDGE_RTOL = 1e-9

Point = tuple[float, float]


# ============================================================================ refinement
def refine_state(state: FoldState, final_cp: CreasePattern) -> FoldState:
    """``state`` carried onto ``final_cp``, a crease pattern that refines ``state.cp``.

    See the module docstring for the rule. Raises ValueError if ``final_cp`` does not
    refine the state's pattern (a face off the paper, an earlier edge not covered) or if
    the carried layer order is incomplete (which a valid state never produces).
    """
    cp = state.cp
    if final_cp is cp:
        return state
    if not state.is_flat:
        raise ValueError(
            "a 3-D state (open partial fold) cannot be carried onto another crease pattern"
        )
    tol = ON_EDGE_RTOL * cp.scale
    parent_face = _parent_faces(cp, final_cp)
    parent_edge = _parent_edges(cp, final_cp, tol)
    covered = np.bincount(
        parent_edge[parent_edge >= 0],
        weights=final_cp.edges_length[parent_edge >= 0],
        minlength=cp.n_edges,
    )
    short = np.flatnonzero(np.abs(covered - cp.edges_length) > 1e3 * tol)
    if len(short):
        raise ValueError(
            f"the final pattern does not refine the state's: edge {int(short[0])} of the "
            "state's pattern is not covered by edges of the final one"
        )
    ef = final_cp.edges_faces
    inner = (ef >= 0).all(axis=1) & (parent_edge < 0)
    split = np.flatnonzero(inner & (parent_face[ef[:, 0]] != parent_face[ef[:, 1]]))
    if len(split):
        raise ValueError(
            f"the final pattern does not refine the state's: final edge {int(split[0])} "
            "runs inside a face but separates two faces of the state's pattern"
        )
    known = parent_edge >= 0
    pe = np.maximum(parent_edge, 0)
    base = FoldState(
        cp=final_cp,
        alpha=_ro(np.where(known, state.alpha[pe], 0.0)),
        rho=_ro(np.where(known, state.rho[pe], 0.0)),
        faces_matrix=_ro(state.faces_matrix[parent_face]),
        faces_translation=_ro(state.faces_translation[parent_face]),
        pairs=_ro(np.zeros((0, 2), dtype=np.int64)),
        above=_ro(np.zeros(0, dtype=np.int8)),
        psi=state.psi,
        flipped=state.flipped,
        t=state.t,
    )
    rigid = (
        np.abs(state.faces_matrix - state.faces_matrix[0]).max(initial=0.0) <= 1e-12
        and np.abs(state.faces_translation - state.faces_translation[0]).max(initial=0.0) <= tol
    )
    if rigid and len(state.pairs) == 0:
        return base  # one rigid, unfolded sheet (a start state): nothing overlaps
    pairs, above = _refined_orders(state, base, parent_face)
    return base.evolve(pairs=pairs, above=above)


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _parent_faces(cp: CreasePattern, final_cp: CreasePattern) -> np.ndarray:
    """Per final face, the face of ``cp`` holding an interior point of it."""
    from shapely import contains_xy
    from shapely.geometry import Polygon

    inner = np.array(
        [
            np.asarray(Polygon(final_cp.vertices_coords[list(c)]).representative_point().coords)[0]
            for c in final_cp.faces_vertices
        ]
    ).reshape(-1, 2)
    parent = np.full(final_cp.n_faces, -1, dtype=np.int64)
    for f, cyc in enumerate(cp.faces_vertices):
        todo = np.flatnonzero(parent < 0)
        if len(todo) == 0:
            break
        hit = contains_xy(Polygon(cp.vertices_coords[list(cyc)]), inner[todo, 0], inner[todo, 1])
        parent[todo[hit]] = f
    if (parent < 0).any():
        g = int(np.flatnonzero(parent < 0)[0])
        raise ValueError(
            f"the final pattern does not refine the state's: final face {g} is not inside "
            "one face of the state's pattern"
        )
    return parent


def _parent_edges(cp: CreasePattern, final_cp: CreasePattern, tol: float) -> np.ndarray:
    """Per final edge, the edge of ``cp`` it lies on (−1: it runs inside a face)."""
    ends = final_cp.vertices_coords[final_cp.edges_vertices]  # (E', 2, 2)
    a = cp.vertices_coords[cp.edges_vertices[:, 0]]
    ab = cp.vertices_coords[cp.edges_vertices[:, 1]] - a
    ll = np.einsum("ij,ij->i", ab, ab)
    parent = np.full(final_cp.n_edges, -1, dtype=np.int64)
    ok = np.ones((final_cp.n_edges, cp.n_edges), dtype=bool)
    tpar_mid = None
    for k in (0, 1):
        p = ends[:, k, :]
        tpar = np.einsum("kij,ij->ki", p[:, None, :] - a[None], ab) / ll
        proj = a[None] + tpar[..., None] * ab[None]
        dist = np.hypot(*(p[:, None, :] - proj).transpose(2, 0, 1))
        slack = tol / np.sqrt(ll)
        ok &= (dist <= tol) & (tpar >= -slack) & (tpar <= 1 + slack)
        tpar_mid = tpar if tpar_mid is None else (tpar_mid + tpar) / 2
    assert tpar_mid is not None
    ok &= (tpar_mid > 0) & (tpar_mid < 1)
    hit = ok.any(axis=1)
    parent[hit] = ok[hit].argmax(axis=1)
    return parent


def _refined_orders(
    state: FoldState, base: FoldState, parent_face: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    from .layers import build_layer_problem

    cp = base.cp
    assign = np.where(base.alpha > 0, "V", np.where(base.alpha < 0, "M", "F")).astype("<U1")
    assign[cp.edges_is_boundary] = "B"
    geometry = FlatGeometry(
        base.faces_matrix,
        base.faces_translation,
        base.faces_orientation,
        base.vertices_folded,
        0.0,
        -1,
    )
    problem = build_layer_problem(cp, geometry, assign)
    pairs = np.asarray(problem.pairs, dtype=np.int64).reshape(-1, 2)
    pi, pj = parent_face[pairs[:, 0]], parent_face[pairs[:, 1]]
    same = np.flatnonzero(pi == pj)
    if len(same):
        i, j = pairs[same[0]].tolist()
        raise ValueError(f"final faces {i} and {j} overlap but come from one face")
    # Look the parents' order up in the state's (sorted, i < j) pairs.
    lo, hi = np.minimum(pi, pj), np.maximum(pi, pj)
    n_old = state.cp.n_faces
    old_keys = state.pairs[:, 0] * n_old + state.pairs[:, 1]
    order = np.argsort(old_keys)
    sorted_keys = old_keys[order]
    q = lo * n_old + hi
    k = np.minimum(np.searchsorted(sorted_keys, q), max(len(sorted_keys) - 1, 0))
    found = (sorted_keys[k] == q) if len(sorted_keys) else np.zeros(len(q), dtype=bool)
    if not found.all():
        m = int(np.flatnonzero(~found)[0])
        raise ValueError(
            f"final faces {pairs[m].tolist()} overlap but their parents "
            f"{[int(pi[m]), int(pj[m])]} do not (inconsistent state)"
        )
    above = state.above[order[k]].astype(np.int8) if len(q) else np.zeros(0, dtype=np.int8)
    above = np.where(pi < pj, above, -above).astype(np.int8)
    return pairs, above


# ============================================================================ FOLD episodes
def _action_dict(action: Any) -> dict[str, Any] | None:
    if action is None:
        return None
    if isinstance(action, (FoldAction, LineStep, LineFoldStep)):
        return action.to_dict()
    if isinstance(action, Mapping):
        return dict(action)
    if isinstance(action, str):
        return {"text": action}
    raise TypeError(f"an action must be a dict, FoldAction, LineStep or None, not {action!r}")


def episode_to_fold(
    states: Sequence[FoldState],
    actions: Sequence[Any],
    *,
    title: str | None = None,
    final_cp: CreasePattern | None = None,
) -> dict[str, Any]:
    """The multi-frame FOLD document of an episode (see the module docstring).

    ``actions`` is aligned with ``states`` (``actions[0]`` is usually None, the start
    state has no action) or has one entry fewer (then the start gets None). Actions are
    JSON objects (dicts), :class:`FoldAction`, :class:`LineStep` or :class:`LineFoldStep`.
    ``final_cp`` (default: the last state's pattern) must refine every state's pattern;
    passing its canonical form gives canonical indices.
    """
    if not states:
        raise ValueError("an episode has at least one state")
    acts = list(actions)
    if len(acts) == len(states) - 1:
        acts = [None, *acts]
    if len(acts) != len(states):
        raise ValueError(f"{len(states)} states but {len(acts)} actions")
    final_cp = states[-1].cp if final_cp is None else final_cp
    refined = [refine_state(s, final_cp) for s in states]
    last = refined[-1]
    creased = (last.rho > 0) | (last.alpha != 0) | final_cp.edges_is_boundary
    assign = np.where(creased, last.z, final_cp.edges_assignment)
    angles = np.where(creased, last.alpha, final_cp.edges_foldAngle)
    doc: dict[str, Any] = {
        "file_spec": 1.2,
        "file_creator": "learn2fold",
        "file_classes": ["singleModel", "diagrams"],
    }
    if title:
        doc["file_title"] = title
    doc.update(
        {
            "frame_classes": ["creasePattern"],
            "frame_attributes": ["2D"],
            "vertices_coords": final_cp.vertices_coords.tolist(),
            "edges_vertices": final_cp.edges_vertices.tolist(),
            "edges_assignment": assign.tolist(),
            "edges_foldAngle": [_num(a) for a in angles.tolist()],
            "faces_vertices": [list(f) for f in final_cp.faces_vertices],
        }
    )
    frames = []
    for k, (state, act) in enumerate(zip(refined, acts, strict=True)):
        frame = {
            "frame_parent": 0,
            "frame_inherit": True,
            "frame_title": "start" if k == 0 else f"step {k}",
            **state.to_fold_frame(_action_dict(act)),
        }
        frames.append(frame)
    doc["file_frames"] = frames
    return doc


def _num(x: float) -> float | int:
    return int(x) if float(x).is_integer() else x


def save_episode_fold(
    path: str | os.PathLike[str],
    states: Sequence[FoldState],
    actions: Sequence[Any],
    *,
    title: str | None = None,
    final_cp: CreasePattern | None = None,
    indent: int | None = None,
) -> dict[str, Any]:
    """Write :func:`episode_to_fold` atomically (temp file + rename); returns the document."""
    doc = episode_to_fold(states, actions, title=title, final_cp=final_cp)
    write_fold(doc, os.fspath(path), indent=indent)
    return doc


def episode_from_fold(
    doc: Mapping[str, Any] | str | bytes, *, source: str | None = None
) -> tuple[CreasePattern, list[FoldState], list[dict[str, Any] | None]]:
    """Read an episode document back: the final CP, the states on it, the actions.

    ``doc`` is a parsed FOLD dict or its JSON text. Raises :class:`FormatError` (naming
    the frame) when the document is not an episode: no frames, frame 0 not a crease
    pattern with faces, a state frame with wrong array sizes, bad ``faceOrders``; a
    broken crease pattern in frame 0 raises the CP's own typed error
    (:class:`~fold_env.cp.errors.CreasePatternError` subclasses).
    """
    try:
        if isinstance(doc, (str, bytes)):
            doc = parse_fold_text(doc, source=source)
        if not isinstance(doc, Mapping):
            raise FormatError("an episode must be a FOLD JSON object")
        return _episode_from_fold(doc)
    except CreasePatternError as exc:
        if source:
            exc.with_source(source)
        raise


def _episode_from_fold(
    doc: Mapping[str, Any],
) -> tuple[CreasePattern, list[FoldState], list[dict[str, Any] | None]]:
    raw = doc.get("file_frames")
    if not isinstance(raw, list) or not raw:
        raise FormatError("an episode needs file_frames with at least one state")
    frames = fold_frames(doc)
    top = frames[0]
    classes = top.get("frame_classes", [])
    if not isinstance(classes, list) or "creasePattern" not in classes:
        raise FormatError("frame 0 of an episode must have frame_classes ['creasePattern']")
    for key in ("vertices_coords", "edges_vertices", "faces_vertices"):
        if key not in top:
            raise FormatError(f"frame 0 of an episode needs {key!r}")
    meta = {k: v for k, v in top.items() if k.startswith("file_") and k != "file_frames"}
    cp = CreasePattern.from_arrays(
        top["vertices_coords"],
        top["edges_vertices"],
        top.get("edges_assignment"),
        top.get("edges_foldAngle"),
        top["faces_vertices"],
        metadata=meta,
        reorient_faces=False,
    )
    states, actions = [], []
    for k, frame in enumerate(frames[1:], start=1):
        try:
            states.append(_state_from_frame(cp, frame, top))
        except CreasePatternError as exc:
            raise FormatError(f"frame {k}: {exc.problem}") from None
        except (ValueError, TypeError, KeyError, IndexError, np.linalg.LinAlgError) as exc:
            raise FormatError(f"frame {k}: not a valid state ({exc})") from None
        act = frame.get("l2f:action")
        if act is not None and not isinstance(act, dict):
            raise FormatError(f"frame {k}: l2f:action must be a JSON object or absent")
        actions.append(act)
    return cp, states, actions


def _state_from_frame(
    cp: CreasePattern, frame: Mapping[str, Any], top: Mapping[str, Any]
) -> FoldState:
    for key in ("edges_vertices", "faces_vertices"):
        if frame.get(key) != top.get(key):
            raise FormatError(f"{key} differs from frame 0 (frames share the final CP's indices)")
    coords = _finite_array(frame.get("vertices_coords"), "vertices_coords")
    if coords.ndim != 2 or coords.shape[0] != cp.n_vertices or coords.shape[1] not in (2, 3):
        raise FormatError(f"vertices_coords must hold {cp.n_vertices} points")
    if (
        coords.shape[1] == 3
        and np.abs(coords[:, 2]).max(initial=0.0) > 0
        and "l2f:open_fold" not in frame
    ):
        raise FormatError(
            "vertices_coords are 3-D: only flat states and this library's own 3-D states "
            "(with l2f:open_fold) are supported"
        )
    angles = _finite_array(frame.get("edges_foldAngle"), "edges_foldAngle")
    if angles.shape != (cp.n_edges,) or np.abs(angles).max(initial=0.0) > 180:
        raise FormatError(f"edges_foldAngle must hold {cp.n_edges} angles in [-180, 180]")
    if "l2f:rho" in frame:
        rho = _finite_array(frame["l2f:rho"], "l2f:rho")
        if rho.shape != (cp.n_edges,) or (rho < 0).any() or (rho > 1).any():
            raise FormatError(f"l2f:rho must hold {cp.n_edges} values in [0, 1]")
    orders = frame.get("faceOrders", [])
    if not isinstance(orders, list):
        raise FormatError("faceOrders must be a list")
    for n, entry in enumerate(orders):
        ok = (
            isinstance(entry, list)
            and len(entry) == 3
            and all(isinstance(x, int) and not isinstance(x, bool) for x in entry)
            and 0 <= entry[0] < cp.n_faces
            and 0 <= entry[1] < cp.n_faces
            and entry[0] != entry[1]
            and entry[2] in (-1, 1)
        )
        if not ok:
            raise FormatError(f"faceOrders[{n}] is not [f, g, ±1] with two distinct faces")
    for key, kind in (("l2f:psi", int), ("l2f:t", int), ("l2f:flipped", bool)):
        value = frame.get(key)
        if value is not None and (
            not isinstance(value, kind) or (kind is int and isinstance(value, bool))
        ):
            raise FormatError(f"{key} must be {'a boolean' if kind is bool else 'an integer'}")
    try:
        return FoldState.from_fold_frame(cp, dict(frame))
    except NotFlatFrameError as exc:
        raise FormatError(str(exc)) from None


def _finite_array(data: Any, key: str) -> np.ndarray:
    if data is None:
        raise FormatError(f"missing {key!r}")
    try:
        arr = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        raise FormatError(f"{key} must be numbers") from None
    if not np.isfinite(arr).all():
        raise FormatError(f"{key} must be finite numbers")
    return arr


def load_episode_fold(
    path: str | os.PathLike[str], *, limits: Limits = DEFAULT_LIMITS
) -> tuple[CreasePattern, list[FoldState], list[dict[str, Any] | None]]:
    """Read an episode ``.fold`` file (:func:`episode_from_fold`)."""
    p = os.fspath(path)
    with open(p, "rb") as fh:
        data = fh.read(limits.max_bytes + 1)
    return episode_from_fold(parse_fold_text(data, source=p, limits=limits), source=p)
