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

Programs (:func:`parse_token_program`, :func:`parse_line_program`) and their replay
(:func:`record_token_episode`, :func:`record_line_episode`) live here too, shared by
``learn2fold fold`` and scripts. Malformed programs and episode files raise
:class:`~fold_env.cp.errors.FormatError` subclasses naming the step or frame.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..cp.errors import CreasePatternError, FormatError
from ..cp.io.fold import fold_frames, parse_fold_text, write_fold
from ..cp.limits import DEFAULT_LIMITS, Limits
from ..cp.pattern import CreasePattern
from .actions import ROTATE_BINS, ActionParseError, FoldAction
from .flat import FlatGeometry
from .level0 import Level0Sim, StepResult
from .program import LineStep, step_line
from .reasons import Attribution, Reason
from .state import FoldState

__all__ = [
    "Episode",
    "LineFoldStep",
    "ProgramError",
    "episode_from_fold",
    "episode_to_fold",
    "line_step_from_dict",
    "load_episode_fold",
    "parse_line_program",
    "parse_token_program",
    "record_line_episode",
    "record_token_episode",
    "refine_state",
    "save_episode_fold",
    "save_episode_gif",
]

#: Distance (relative to the CP's scale) under which a point counts as on an edge.
ON_EDGE_RTOL = 1e-9

Point = tuple[float, float]


class ProgramError(FormatError):
    """A folding program that cannot be read: not JSON, wrong structure, a bad step."""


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
    if coords.shape[1] == 3 and np.abs(coords[:, 2]).max(initial=0.0) > 0:
        raise FormatError("vertices_coords are 3-D: only flat states are supported")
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
    return FoldState.from_fold_frame(cp, dict(frame))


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


# ============================================================================ programs
@dataclass(frozen=True)
class LineFoldStep:
    """A Line-Folder style line-mode step: ``line = [[ux, uy], d]`` in the view frame, the
    paper with u·x > d moves; a flap fold names the flap by a view point (the top layer
    there) or a paper point. Also ``turn_over`` and ``rotate`` (``angle``)."""

    op: str
    line: tuple[Point, float] | None = None
    scope: str = "all"
    flap_point: Point | None = None
    flap_paper_point: Point | None = None
    angle: float | None = None
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"op": self.op}
        if self.line is not None:
            out["line"] = [list(self.line[0]), self.line[1]]
        if self.scope != "all":
            out["scope"] = self.scope
        for key in ("flap_point", "flap_paper_point"):
            value = getattr(self, key)
            if value is not None:
                out[key] = list(value)
        if self.angle is not None:
            out["angle"] = _num(self.angle)
        if self.note:
            out["note"] = self.note
        return out


#: Line-mode ops.
LINE_OPS = (
    "valley",
    "mountain",
    "precrease",
    "inside_reverse",
    "outside_reverse",
    "turn_over",
    "rotate",
)


def _point(value: Any, what: str) -> Point:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or not all(_is_number(x) for x in value)
    ):
        raise ValueError(f"{what} must be a point [x, y] of finite numbers, got {value!r}")
    return (float(value[0]), float(value[1]))


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_keys(data: Mapping[str, Any], allowed: set[str]) -> None:
    unknown = set(data) - allowed
    if unknown:
        raise ValueError(
            f"unknown key(s) {', '.join(sorted(map(str, unknown)))} "
            f"(expected {', '.join(sorted(allowed))})"
        )


def line_step_from_dict(data: Any) -> LineStep | LineFoldStep:
    """Parse one line-mode step (the inverse of ``LineStep.to_dict`` and
    :meth:`LineFoldStep.to_dict`). Raises ValueError naming the problem.

    * paper points (:class:`LineStep`): ``{"op", "through": [[x, y], [x, y]], "moving":
      [x, y], "scope": "all" | "flap", "flap": [x, y]}``;
    * Line-Folder style (:class:`LineFoldStep`): ``{"op", "line": [[ux, uy], d], "scope",
      "flap_point": [x, y]}`` (view coordinates) or ``"flap_paper_point"``;
    * ``{"op": "turn_over"}``, ``{"op": "rotate", "angle": 90}`` (multiples of 45).
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"a line-mode step must be a JSON object, got {type(data).__name__}")
    op = data.get("op")
    if op not in LINE_OPS:
        raise ValueError(f"op must be one of {', '.join(LINE_OPS)}, got {op!r}")
    note = data.get("note", "")
    if not isinstance(note, str):
        raise ValueError("note must be a string")
    if op == "turn_over":
        _check_keys(data, {"op", "note"})
        return LineStep("turn_over", note=note)
    if op == "rotate":
        _check_keys(data, {"op", "angle", "note"})
        angle = data.get("angle")
        if not _is_number(angle) or float(angle) not in ROTATE_BINS:
            raise ValueError(f"rotate needs an angle in {', '.join(f'{b:g}' for b in ROTATE_BINS)}")
        return LineStep("rotate", angle=float(angle), note=note)
    scope = data.get("scope", "all")
    if scope not in ("all", "flap"):
        raise ValueError(f"scope must be 'all' or 'flap', got {scope!r}")
    if "line" in data:
        _check_keys(data, {"op", "line", "scope", "flap_point", "flap_paper_point", "note"})
        line = data["line"]
        if not isinstance(line, (list, tuple)) or len(line) != 2 or not _is_number(line[1]):
            raise ValueError(f"line must be [[ux, uy], d], got {line!r}")
        u = _point(line[0], "the line's normal")
        if math.hypot(*u) == 0 or not math.isfinite(math.hypot(*u)):
            raise ValueError("the line's normal must be non-zero")
        fp = data.get("flap_point")
        fpp = data.get("flap_paper_point")
        if scope == "flap" and (fp is None) == (fpp is None):
            raise ValueError("a flap fold needs exactly one of flap_point, flap_paper_point")
        if scope == "all" and (fp is not None or fpp is not None):
            raise ValueError("flap_point / flap_paper_point need scope 'flap'")
        return LineFoldStep(
            op,
            line=(u, float(line[1])),
            scope=scope,
            flap_point=None if fp is None else _point(fp, "flap_point"),
            flap_paper_point=None if fpp is None else _point(fpp, "flap_paper_point"),
            note=note,
        )
    if "through" in data:
        _check_keys(data, {"op", "through", "moving", "scope", "flap", "note"})
        through = data["through"]
        if not isinstance(through, (list, tuple)) or len(through) != 2:
            raise ValueError(f"through must be two points [[x, y], [x, y]], got {through!r}")
        if "moving" not in data:
            raise ValueError("a paper-point step needs 'moving' (a paper point on the moving side)")
        flap = data.get("flap")
        if flap is not None and scope != "flap":
            raise ValueError("'flap' needs scope 'flap'")
        return LineStep(
            op,
            through=(_point(through[0], "through[0]"), _point(through[1], "through[1]")),
            moving=_point(data["moving"], "moving"),
            scope=scope,
            flap=None if flap is None else _point(flap, "flap"),
            note=note,
        )
    raise ValueError(
        f"a {op} step needs 'line' ([[ux, uy], d]) or 'through' and 'moving' (paper points)"
    )


def _program_list(data: Any, source: str | None) -> list[Any]:
    if isinstance(data, (str, bytes)):
        try:
            data = json.loads(data)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ProgramError(f"the program is not valid JSON ({exc})", source=source) from None
    if isinstance(data, Mapping) and "steps" in data:
        data = data["steps"]
    if not isinstance(data, list):
        raise ProgramError(
            "a program must be a JSON list of steps (or an object with 'steps')", source=source
        )
    return data


def parse_token_program(
    data: Any, *, n_edges: int | None = None, source: str | None = None
) -> list[FoldAction]:
    """Token actions from a program: a JSON list (or its text) whose entries are action
    objects, text strings (``"valley e17 left all 180"``) or 5-integer vectors."""
    out = []
    for k, entry in enumerate(_program_list(data, source), start=1):
        try:
            out.append(_parse_action(entry, n_edges))
        except ActionParseError as exc:
            raise ProgramError(str(exc), source=source, element=("step", k)) from None
    return out


def _parse_action(entry: Any, n_edges: int | None) -> FoldAction:
    if isinstance(entry, FoldAction):
        return FoldAction.from_dict(entry.to_dict(), n_edges=n_edges)
    if isinstance(entry, Mapping):
        return FoldAction.from_dict(dict(entry), n_edges=n_edges)
    if isinstance(entry, str):
        text = entry.strip()
        if text.startswith("{"):
            return FoldAction.from_json(text, n_edges=n_edges)
        return FoldAction.from_text(text, n_edges=n_edges)
    if isinstance(entry, (list, tuple)):
        return FoldAction.from_vector(entry, n_edges=n_edges)
    raise ActionParseError(
        f"a step must be an action object, text or vector, got {type(entry).__name__}"
    )


def parse_line_program(data: Any, *, source: str | None = None) -> list[LineStep | LineFoldStep]:
    """Line-mode steps from a program (see :func:`line_step_from_dict`)."""
    out = []
    for k, entry in enumerate(_program_list(data, source), start=1):
        try:
            out.append(line_step_from_dict(entry))
        except ValueError as exc:
            raise ProgramError(str(exc), source=source, element=("step", k)) from None
    return out


@dataclass
class Episode:
    """A recorded run: ``states[0]`` the start, ``states[i]`` after ``actions[i]``
    (``actions[0]`` is None). ``results`` has one entry per attempted step; the run stops
    at the first invalid one (kept as the last result) or after ``stop``."""

    states: list[FoldState]
    actions: list[dict[str, Any] | None]
    results: list[StepResult] = field(default_factory=list)
    stopped: bool = False

    @property
    def valid(self) -> bool:
        return all(r.valid for r in self.results)

    @property
    def failed_step(self) -> int | None:
        """1-based index of the invalid step, if any."""
        return next((k for k, r in enumerate(self.results, start=1) if not r.valid), None)

    @property
    def final(self) -> FoldState:
        return self.states[-1]


def record_token_episode(
    cp: CreasePattern,
    actions: Sequence[Any],
    *,
    start: FoldState | None = None,
    sim: Level0Sim | None = None,
) -> Episode:
    """Replay token actions on ``cp`` with :meth:`Level0Sim.step`."""
    sim = sim or Level0Sim()
    state = start if start is not None else FoldState.initial(cp)
    ep = Episode(states=[state], actions=[None])
    for action in actions:
        result = sim.step(cp, state, action)
        ep.results.append(result)
        if not result.valid:
            break
        state = result.next_state
        ep.states.append(state)
        ep.actions.append(_parse_action(action, cp.n_edges).to_dict())
        if result.done:
            ep.stopped = True
            break
    return ep


def _line_result(sim: Level0Sim, state: FoldState, step: LineStep | LineFoldStep) -> StepResult:
    if step.op == "turn_over":
        return sim.step(state.cp, state, "turn_over - - - -")
    if step.op == "rotate":
        return sim.step(state.cp, state, f"rotate - - - {step.angle:g}")
    if isinstance(step, LineFoldStep):
        return sim.fold_line(
            state,
            [list(step.line[0]), step.line[1]] if step.line is not None else None,
            op=step.op,
            scope=step.scope,
            flap_point=step.flap_point,
            flap_paper_point=step.flap_paper_point,
        )
    try:
        line = step_line(state, step)
    except ValueError as exc:
        return sim.reject(state, Reason.PRECONDITION, Attribution(message=str(exc)))
    return sim.fold_line(
        state,
        line,
        op=step.op,
        scope=step.scope,
        flap_paper_point=(step.flap or step.moving) if step.scope == "flap" else None,
    )


def record_line_episode(
    steps: Sequence[LineStep | LineFoldStep],
    *,
    start: FoldState | None = None,
    sim: Level0Sim | None = None,
) -> Episode:
    """Replay line-mode steps (from the blank unit square unless ``start`` is given)."""
    from .program import unit_square

    sim = sim or Level0Sim()
    state = start if start is not None else FoldState.initial(unit_square())
    ep = Episode(states=[state], actions=[None])
    for step in steps:
        result = _line_result(sim, state, step)
        ep.results.append(result)
        if not result.valid:
            break
        state = result.next_state
        ep.states.append(state)
        ep.actions.append(step.to_dict())
    return ep


# ============================================================================ GIF
def save_episode_gif(
    path: str | os.PathLike[str],
    states: Sequence[FoldState],
    *,
    titles: Sequence[str] | None = None,
    frame_ms: int = 800,
    size_px: int = 400,
) -> None:
    """An animated GIF of the states (one :func:`~fold_env.render.folded2d.plot_folded`
    frame each, common axes), written atomically. Needs ``imageio`` (the ``render``
    extra); raises ImportError saying so when it is missing."""
    try:
        import imageio.v3 as iio
    except ImportError:
        raise ImportError(
            "writing a GIF needs imageio: pip install 'learn2fold[render]' (or pip install imageio)"
        ) from None
    import io

    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..cp.io.atomic import atomic_write_bytes
    from ..render.folded2d import plot_folded

    if not states:
        raise ValueError("no states to draw")
    pts = np.concatenate([s.vertices_view for s in states])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(float((hi - lo).max()), 1e-12)
    dpi = 100
    fig, ax = plt.subplots(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
    frames = []
    try:
        for k, state in enumerate(states):
            ax.clear()
            plot_folded(state, ax, title=None if titles is None else titles[k])
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
            fig.canvas.draw()
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    finally:
        plt.close(fig)
    buf = io.BytesIO()
    iio.imwrite(buf, np.stack(frames), extension=".gif", duration=frame_ms, loop=0)
    atomic_write_bytes(path, buf.getvalue())
