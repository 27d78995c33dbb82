"""Full verification of a state from scratch (the guard of the incremental step).

``verify_state`` recomputes everything a step maintained incrementally and checks it:

1. **Rigid closure**: the faces' isometries agree at every shared vertex, and every face is
   moved isometrically (|det A| = 1, A orthogonal);
2. **Creases match the geometry**: an edge whose two faces are mirror images across it is
   folded (|α| = 180), one whose faces coincide in motion is flat (α = 0);
3. **Local flat-foldability** of the state's current assignment at every interior vertex
   (Kawasaki, Maekawa, even degree);
4. **Layers**: the overlapping face pairs are exactly the state's ``pairs``, and its order
   ``above`` satisfies every layer constraint (M/V crease orientation, taco-taco,
   taco-tortilla, tortilla-tortilla, transitivity).

A **3-D state** (an open partial fold) is verified as its flat base (all of the above),
then in 3-D: the faces' 3-D transforms agree at every shared vertex, every crease's |α|
is the angle between its two faces' front normals, and the open fold passes the exact
intersection check of :func:`~fold_env.sim.partial.check_open_fold` (at its angle and
every bin below it).

It is the slow path: the step function never calls it; tests and property tests do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..cp.checks import local_checks
from .flat import FlatGeometry
from .reasons import Attribution, Reason
from .state import FoldState

__all__ = ["VerifyReport", "verify_state"]


@dataclass(frozen=True)
class VerifyReport:
    valid: bool
    reason: Reason
    attribution: Attribution = field(default_factory=Attribution)


def verify_state(state: FoldState, *, tol: float = 1e-7) -> VerifyReport:
    if not state.is_flat:
        return _verify_open(state, tol)
    cp = state.cp
    tol_len = tol * cp.scale
    mats, trans = state.faces_matrix, state.faces_translation
    # 1. isometries and closure
    gram = np.einsum("fji,fjk->fik", mats, mats)
    bad = np.flatnonzero(np.abs(gram - np.eye(2)).max(axis=(1, 2)) > tol)
    if len(bad):
        return VerifyReport(
            False,
            Reason.SELF_INTERSECTION,
            Attribution(faces=tuple(bad.tolist()), message="a face is stretched"),
        )
    pos = np.full((cp.n_vertices, 2), np.nan)
    for f, cyc in enumerate(cp.faces_vertices):
        idx = list(cyc)
        img = cp.vertices_coords[idx] @ mats[f].T + trans[f]
        known = ~np.isnan(pos[idx, 0])
        off = np.hypot(*(img[known] - pos[idx][known]).T) if known.any() else np.zeros(0)
        if (off > tol_len).any():
            v = int(np.asarray(idx)[known][np.argmax(off)])
            return VerifyReport(
                False,
                Reason.KAWASAKI,
                Attribution(
                    vertices=(v,),
                    faces=(f,),
                    message="faces disagree where vertex lands (no rigid closure)",
                ),
            )
        pos[np.asarray(idx)[~known]] = img[~known]
    # 2. crease angles agree with the motion
    ef = cp.edges_faces
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    for e in inner.tolist():
        a, b = int(ef[e, 0]), int(ef[e, 1])
        same = (
            np.abs(mats[a] - mats[b]).max() <= tol and np.abs(trans[a] - trans[b]).max() <= tol_len
        )
        if same != (abs(state.alpha[e]) < 1e-9):
            return VerifyReport(
                False,
                Reason.PRECONDITION,
                Attribution(edges=(e,), message="fold angle disagrees with the faces' motion"),
            )
    # 3. local checks of the current assignment
    assign = np.where(state.alpha > 0, "V", np.where(state.alpha < 0, "M", "F")).astype("<U1")
    assign[cp.edges_is_boundary] = "B"
    report = local_checks(cp, assignment=assign, kawasaki_tol_deg=1e-4)
    if len(report.odd_degree) or len(report.kawasaki_failures):
        v = np.concatenate([report.odd_degree, report.kawasaki_failures])
        return VerifyReport(False, Reason.KAWASAKI, Attribution(vertices=tuple(int(x) for x in v)))
    if len(report.maekawa_failures):
        return VerifyReport(
            False, Reason.MAEKAWA, Attribution(vertices=tuple(report.maekawa_failures.tolist()))
        )
    # 4. layers
    from .layers import build_layer_problem, check_orders

    geometry = FlatGeometry(mats, trans, state.faces_orientation, pos, 0.0, -1)
    try:
        problem = build_layer_problem(cp, geometry, assign)
    except ValueError as exc:
        return VerifyReport(
            False, Reason.PRECONDITION, Attribution(message=f"degenerate geometry: {exc}")
        )
    pairs = np.asarray(problem.pairs).reshape(-1, 2)
    order = (
        np.lexsort((state.pairs[:, 1], state.pairs[:, 0])) if len(state.pairs) else np.zeros(0, int)
    )
    mine = np.asarray(state.pairs)[order]
    if mine.shape != pairs.shape or not np.array_equal(mine, pairs):
        return VerifyReport(
            False,
            Reason.NO_LAYER_ORDER,
            Attribution(message="the state's overlapping pairs are not the geometry's"),
        )
    violations = check_orders(problem, np.asarray(state.above)[order])
    if violations:
        faces = sorted({f for v in violations for f in v.faces})
        return VerifyReport(
            False,
            Reason.NO_LAYER_ORDER,
            Attribution(faces=tuple(faces), message=violations[0].kind),
        )
    return VerifyReport(True, Reason.OK)


def _verify_open(state: FoldState, tol: float) -> VerifyReport:
    from .partial import check_open_fold

    of = state.open_fold
    assert of is not None
    base = state.base_state()
    report = verify_state(base, tol=tol)
    if not report.valid:
        return report
    cp = state.cp
    rot, trans = state.faces_transform3d()
    pos = np.full((cp.n_vertices, 3), np.nan)
    for f, cyc in enumerate(cp.faces_vertices):
        idx = np.asarray(cyc)
        img = cp.vertices_coords[idx] @ rot[f][:, :2].T + trans[f]
        known = ~np.isnan(pos[idx, 0])
        if known.any() and np.abs(img[known] - pos[idx[known]]).max() > tol * cp.scale:
            return VerifyReport(
                False,
                Reason.TEAR,
                Attribution(faces=(f,), message="3-D faces disagree where a vertex lands"),
            )
        pos[idx[~known]] = img[~known]
    ef = cp.edges_faces
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    na, nb = rot[ef[inner, 0], :, 2], rot[ef[inner, 1], :, 2]
    # atan2 of |cross| and dot: well conditioned near 0 and 180 (arccos is not)
    cross = np.linalg.norm(np.cross(na, nb), axis=1)
    dihedral = np.degrees(np.arctan2(cross, np.einsum("ej,ej->e", na, nb)))
    off = np.abs(dihedral - np.abs(state.alpha[inner]))
    if (off > 1e-6).any():
        e = int(inner[np.argmax(off)])
        return VerifyReport(
            False,
            Reason.PRECONDITION,
            Attribution(edges=(e,), message="fold angle disagrees with the faces' 3-D motion"),
        )
    hit = check_open_fold(base, of.moving, of.point, of.axis, of.towards, of.angle)
    if hit is not None:
        return VerifyReport(
            False,
            Reason.SELF_INTERSECTION,
            Attribution(faces=(hit.moving_face, hit.stationary_face), message=hit.message),
        )
    return VerifyReport(True, Reason.OK)
