"""Compound folds (collapse, squash, petal) as a simultaneous change of precreased creases.

Geometric definition (paper = CP frame; see ``docs/ops.md``):

1. **Crease changes.** The op is a list of paper segments ``(p, q, label)``, label V, M
   (paper sense, as the front of the sheet sees it), F (unfold) or U (folded, the sense
   found from the stacking: a squash's spine, whose sense the flattening decides). Every CP edge lying on a
   segment gets the label; the others keep their state. A changed edge must already be a
   crease of the paper (ρ > 0: precreased or folded) — a compound op never makes a crease
   where the paper has none (``precondition``, naming the edges), and a segment that holds
   no edge is a ``precondition`` failure too.
2. **Regions and isometries.** The new folded set (|α| = 180) cuts the sheet into regions;
   each face's isometry is the composition of the reflections across the folded creases
   on any path from the *held* face (the face holding the ``hold`` paper point, which
   keeps its isometry): :func:`~fold_env.sim.flat.flat_geometry`. The geometry must close
   — adjacent faces' isometries are equal or differ by the reflection across their shared
   edge, and every vertex lands on one point — else ``kawasaki`` naming the worst vertex.
   A squash (the flap's two halves each reflected across its own new crease so the spine
   lands on the hinge) and a petal fold (the hinge triangle reflected across the hinge H,
   each side region across its kite line and then H) are instances: their regions'
   isometries are exactly these compositions.
3. **Layer order.** The layer problem of the new geometry with the new labels is solved:
   pairs of faces whose isometry did not change keep their old order (``fixed``); pairs of
   faces moved by one common isometry prefer their old order (reversed if that isometry
   flips); the first solution is taken. None → ``no_layer_order`` with the solver's faces.
4. **Creases.** Changed edges get α = ±180 (V / M) or 0 (F); a U crease the sense its
   faces' order gives it (V iff the second face lies on the first face's front side, the
   simple fold's rule); ρ becomes max(ρ, |α|/180) (a collapse's creases are precreased
   already; a token squash or petal may fold a new crease).

The op changes nothing when it fails (typed :class:`~fold_env.sim.reasons.Reason`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..cp.pattern import CreasePattern
from .flat import flat_geometry
from .kernels import kernel
from .linefold import LineFoldOutcome, geometry_of, layer_assignment, old_orders
from .reasons import Attribution, Reason
from .state import FoldState, _mark_layers_checked

__all__ = ["LABELS", "collapse", "edges_on_segment", "refold"]

#: Labels a crease change can take.
LABELS = ("V", "M", "F", "U")

Segment = tuple[Sequence[float], Sequence[float], str]


def edges_on_segment(state: FoldState, p: Sequence[float], q: Sequence[float]) -> np.ndarray:
    """Ids of the CP edges (paper coordinates) lying on the paper segment p–q: both ends
    within 1e-9 (of the pattern's size) of its line and of its extent; outline edges
    excluded."""
    cp = state.cp
    return _edges_on_segment(
        cp.vertices_coords,
        cp.edges_vertices,
        cp.edges_is_boundary,
        float(p[0]),
        float(p[1]),
        float(q[0]),
        float(q[1]),
        1e-9 * cp.scale,
    )


@kernel
def _edges_on_segment(
    coords: np.ndarray,
    ev: np.ndarray,
    boundary: np.ndarray,
    px: float,
    py: float,
    qx: float,
    qy: float,
    tol: float,
) -> np.ndarray:
    vx, vy = qx - px, qy - py
    length = np.hypot(vx, vy)
    out = np.empty(len(ev), dtype=np.int64)
    n = 0
    if length <= tol:
        return out[:0]
    ux, uy = vx / length, vy / length
    for e in range(len(ev)):
        if boundary[e]:
            continue
        on = True
        for k in range(2):
            wx, wy = coords[ev[e, k], 0] - px, coords[ev[e, k], 1] - py
            along = wx * ux + wy * uy
            if abs(wy * ux - wx * uy) > tol or along < -tol or along > length + tol:
                on = False
        if on:
            out[n] = e
            n += 1
    return out[:n].copy()


def collapse(
    state: FoldState,
    creases: Sequence[Segment],
    *,
    hold: Sequence[float],
    verify: bool = True,
) -> LineFoldOutcome:
    """Change the listed precreased creases at once (see the module docstring).

    ``creases``: ``(p, q, label)`` paper segments; ``hold``: a paper point whose face keeps
    its place. Returns a :class:`~fold_env.sim.linefold.LineFoldOutcome` (``hinges``: the
    changed edges; ``moving``: the faces whose isometry changed)."""
    cp = state.cp
    target = state.alpha.copy()
    changed: list[int] = []
    for p, q, label in creases:
        if label not in LABELS:
            return _fail(Reason.BAD_TOKEN, message=f"unknown crease label {label!r}")
        on = edges_on_segment(state, p, q)
        if len(on) == 0:
            return _fail(
                Reason.PRECONDITION,
                message=f"no crease of the pattern lies on the segment {tuple(p)}–{tuple(q)}",
            )
        target[on] = {"V": 180.0, "M": -180.0, "F": 0.0, "U": np.nan}[label]
        changed.extend(int(e) for e in on)
    edges = np.unique(np.asarray(changed, dtype=np.int64))
    raw = edges[state.rho[edges] <= 0]
    if len(raw):
        return _fail(
            Reason.PRECONDITION,
            edges=tuple(int(e) for e in raw),
            message="a compound fold changes only precreased creases: these edges are not creased",
        )
    free = edges[np.isnan(target[edges])]  # folded, sense from the stacking
    edges = edges[np.isnan(target[edges]) | (target[edges] != state.alpha[edges])]
    if len(edges) == 0:
        return _fail(Reason.NOTHING_MOVES, message="every listed crease already has its label")

    held = _faces_at(cp, np.asarray(hold, dtype=float))
    if not held:
        return _fail(
            Reason.PRECONDITION,
            message=f"the hold point {tuple(hold)} is inside no face (off the paper or on a crease)",
        )
    return refold(state, target, root=held[0], hinges=edges, free=free, verify=verify)


def refold(
    state: FoldState,
    target: np.ndarray,
    *,
    root: int,
    hinges: np.ndarray,
    free: np.ndarray | None = None,
    verify: bool = True,
) -> LineFoldOutcome:
    """Steps 2–4 of the module docstring for a whole new crease-angle vector.

    ``target``: the new α per edge (±180 folded, 0 flat, NaN for a U crease whose sense the
    stacking decides); ``root``: the face that keeps its isometry; ``hinges``: the changed
    edges (reported back); ``free``: the U edges. Shared by the line-mode collapse and the
    token compound ops (:mod:`fold_env.sim.completion`), so both verify a crease change
    the same way."""
    from .layers import LayerSolver, build_layer_problem, check_orders

    cp = state.cp
    edges = np.asarray(hinges, dtype=np.int64)
    free = np.zeros(0, dtype=np.int64) if free is None else np.asarray(free, dtype=np.int64)

    # 2. regions and isometries, re-anchored so the held face stays.
    geo = flat_geometry(cp, np.isnan(target) | (np.abs(target) >= 180.0 - 1e-9), root_face=root)
    if geo.closure_error > 1e-7:
        return _fail(
            Reason.KAWASAKI,
            vertices=(int(geo.worst_vertex),),
            message="the new creases do not close: a vertex lands on two points "
            f"(error {geo.closure_error:.2e})",
        )
    # Each folded crease must reflect its faces onto each other, each flat one keep them
    # together (the vertex test alone misses a crease that ends inside the paper).
    ef = cp.edges_faces
    inner = np.flatnonzero((ef >= 0).all(axis=1))
    fa, fb = ef[inner, 0], ef[inner, 1]
    together = (np.abs(geo.faces_matrix[fa] - geo.faces_matrix[fb]).max(axis=(1, 2)) <= 1e-9) & (
        np.abs(geo.faces_translation[fa] - geo.faces_translation[fb]).max(axis=1) <= 1e-9 * cp.scale
    )
    folded_now = np.isnan(target[inner]) | (np.abs(target[inner]) >= 180.0 - 1e-9)
    broken = inner[together == folded_now]
    if len(broken):
        ends = cp.edges_vertices[broken].ravel()
        return _fail(
            Reason.KAWASAKI,
            edges=tuple(int(e) for e in broken),
            vertices=tuple(sorted({int(v) for v in ends if not cp.vertices_is_boundary[v]})),
            message="the new creases do not close: a crease ends inside the paper or its "
            "faces do not fold onto each other",
        )
    a0, t0 = state.faces_matrix[root], state.faces_translation[root]
    mats = np.einsum("ij,fjk->fik", a0, geo.faces_matrix)
    trans = geo.faces_translation @ a0.T + t0
    tol = 1e-9 * cp.scale
    same = (np.abs(mats - state.faces_matrix).max(axis=(1, 2)) <= 1e-9) & (
        np.abs(trans - state.faces_translation).max(axis=1) <= tol
    )
    moving = ~same
    moved = state.evolve(faces_matrix=mats, faces_translation=trans)

    # 3. layer order.
    alpha = np.where(np.isnan(target), 180.0, target)
    assign = layer_assignment(moved.evolve(alpha=alpha.copy()))
    assign[free] = "U"
    try:
        problem = build_layer_problem(cp, geometry_of(moved), assign)
    except ValueError as exc:
        return _fail(Reason.PRECONDITION, message=f"degenerate folded geometry: {exc}")
    pairs = np.asarray(problem.pairs, dtype=np.int64).reshape(-1, 2)
    # The motion of each face: T_f = new ∘ old⁻¹ (orthogonal part's sign is what matters).
    # the sign of det(A_new) det(A_old): orthogonal parts, so the 2x2 formula's sign is exact
    old_m = state.faces_matrix
    det = np.sign(
        (mats[:, 0, 0] * mats[:, 1, 1] - mats[:, 0, 1] * mats[:, 1, 0])
        * (old_m[:, 0, 0] * old_m[:, 1, 1] - old_m[:, 0, 1] * old_m[:, 1, 0])
    )
    motion_a = np.einsum("fij,fkj->fik", mats, state.faces_matrix)  # A_new A_oldᵀ
    motion_t = trans - np.einsum("fij,fj->fi", motion_a, state.faces_translation)
    # Each overlapping pair: new (no old order), both faces unmoved (the old order is
    # fixed), or moved by one rigid motion (the old order, turned over if it flips, is
    # strongly preferred); array-wise over the pairs, in their (sorted) order.
    i, j = pairs[:, 0], pairs[:, 1]
    before = old_orders(state, pairs).astype(np.int64)
    is_new = before == 0
    kept = ~is_new & same[i] & same[j]
    rigid = (
        ~is_new
        & ~kept
        & (np.abs(motion_a[i] - motion_a[j]).max(axis=(1, 2), initial=0.0) <= 1e-9)
        & (np.abs(motion_t[i] - motion_t[j]).max(axis=1, initial=0.0) <= tol)
    )
    fixed = _pair_dict(pairs[kept], before[kept])
    prefer = _pair_dict(pairs[rigid], STRONG * before[rigid] * det[i[rigid]].astype(np.int64))
    prefer.update(_new_pair_preferences(state, moving, pairs[is_new]))
    result = LayerSolver(problem).solve(count_limit=1, fixed=fixed, prefer=prefer)
    if not (result.satisfiable and result.orders is not None):
        return _fail(
            Reason.NO_LAYER_ORDER,
            faces=tuple(int(f) for f in result.faces),
            edges=tuple(int(e) for e in result.edges),
            message=f"the collapsed paper has no layer order ({result.reason})",
            moving=moving,
        )
    above = result.orders.astype(np.int8)
    # Free creases: V iff the second face lies on the first face's front side.
    order = {
        (int(i), int(j)): int(a) for (i, j), a in zip(pairs.tolist(), above.tolist(), strict=True)
    }
    for e in free.tolist():
        p_, q_ = int(ef[e, 0]), int(ef[e, 1])
        key = (min(p_, q_), max(p_, q_))
        if key not in order:  # a folded crease whose faces do not overlap: degenerate
            return _fail(
                Reason.PRECONDITION,
                edges=(int(e),),
                faces=key,
                message="a crease to fold does not fold its faces onto each other",
                moving=moving,
            )
        q_above = -order[key] if p_ < q_ else order[key]
        alpha[e] = 180.0 if q_above * moved.faces_orientation[p_] > 0 else -180.0
    if verify:
        bad = check_orders(problem, above)
        if bad:
            return _fail(
                Reason.NO_LAYER_ORDER,
                faces=tuple(sorted({int(f) for v in bad for f in v.faces})),
                message=f"internal: the solver's order breaks a constraint ({bad[0].kind})",
                moving=moving,
            )
    rho = np.maximum(state.rho, np.abs(alpha) / 180.0)  # a new crease is remembered
    new_state = moved.evolve(alpha=alpha, rho=rho, pairs=pairs, above=above)
    if verify:
        # pairs from the folded geometry, the order checked against every constraint (the
        # free creases' senses follow from it): the next simple fold may build on it
        _mark_layers_checked(new_state)
    return LineFoldOutcome(True, Reason.OK, state=new_state, moving=moving, hinges=edges)


def _faces_at(cp: CreasePattern, point: np.ndarray) -> list[int]:
    """The faces (paper) with ``point`` strictly inside: none when it lies off the paper
    or within a hair (1e-12 of the pattern's size) of a crease or the outline (its face
    would be ambiguous)."""
    from .arrangement import faces_containing

    x, y = float(point[0]), float(point[1])
    if _gap_to_edges(cp.vertices_coords, cp.edges_vertices, x, y) <= 1e-12 * cp.scale:
        return []
    _, faces = faces_containing(np.array([[x, y]]), cp.vertices_coords, cp.faces_vertices)
    return faces.tolist()


@kernel
def _gap_to_edges(coords: np.ndarray, ev: np.ndarray, x: float, y: float) -> float:
    """The distance from (x, y) to the nearest edge (segment) of the pattern."""
    best = np.inf
    for e in range(len(ev)):
        ax, ay = coords[ev[e, 0], 0], coords[ev[e, 0], 1]
        dx, dy = coords[ev[e, 1], 0] - ax, coords[ev[e, 1], 1] - ay
        u = min(max(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0.0), 1.0)
        best = min(best, np.hypot(ax + u * dx - x, ay + u * dy - y))
    return best


#: A preference the layer search branches on before the others (see
#: :meth:`~fold_env.sim.layers.LayerSolver.solve`).
STRONG = 2


def _new_pair_preferences(
    state: FoldState, moving: np.ndarray, new_pairs: np.ndarray
) -> dict[tuple[int, int], int]:
    """Where nothing in the old state decides it, on which side of each other two faces
    that overlap only after the fold should land — a rule of the geometry, never of the
    faces' numbering, so that symmetric programs get symmetric results.

    Such a pair is a genuine choice of the flat state (e.g. a squashed flap's half sliding
    into a stack where two U-turns on one line sit in an order the flat state does not
    record: which of two equally valid orders a squash gives decides whether a later petal
    fold can close). Left to the solver's default, the first order found would follow face
    indices, which a symmetry permutes. The rule, for a moving face m against a fixed face
    f (``old`` is the state before the fold):

    * m had fixed paper only above it (none below): it cannot have swung up through that
      paper, so it lands below f; fixed paper only below: above f (both *strong*: the
      search branches on them first, so they win over the weak ones);
    * otherwise m keeps its relative height: above f iff m lay higher in its old stack than
      f in its own (height = (faces below - faces above) / faces overlapped); on a tie,
      towards the viewer (the folder works on the side facing them).

    Two moving faces with different motions compare by height alone (no preference on a
    tie)."""
    n_f = state.cp.n_faces
    if len(new_pairs) == 0:
        return {}
    old_p = np.asarray(state.pairs, dtype=np.int64).reshape(-1, 2)
    old_a = np.asarray(state.above, dtype=np.int64)
    hi = np.where(old_a > 0, old_p[:, 0], old_p[:, 1])  # the upper face of each old pair
    lo = np.where(old_a > 0, old_p[:, 1], old_p[:, 0])
    n_below = np.bincount(hi, minlength=n_f).astype(float)
    n_above = np.bincount(lo, minlength=n_f).astype(float)
    height = (n_below - n_above) / np.maximum(n_below + n_above, 1.0)
    # fixed paper above / below each moving face
    fixed_above = np.zeros(n_f, dtype=bool)
    fixed_below = np.zeros(n_f, dtype=bool)
    cross = moving[hi] & ~moving[lo]
    fixed_below[hi[cross]] = True
    cross = moving[lo] & ~moving[hi]
    fixed_above[lo[cross]] = True
    viewer = state.viewer
    eps = 1e-12
    i, j = new_pairs[:, 0], new_pairs[:, 1]
    mi, mj = moving[i], moving[j]
    # a moving face m against a fixed face f
    across = mi != mj
    m, f = np.where(mi, i, j), np.where(mi, j, i)
    strong = fixed_above[m] != fixed_below[m]
    hm, hf = height[m], height[f]
    x = np.where(
        strong,
        np.where(fixed_below[m], STRONG, -STRONG),
        np.where(hm > hf + eps, 1, np.where(hm < hf - eps, -1, viewer)),
    )
    x = np.where(m == i, x, -x)
    # two moving faces (different motions): by height alone, none on a tie
    both = ~across & mi & (np.abs(height[i] - height[j]) > eps)
    y = np.where(height[i] > height[j], 1, -1)
    keep = across | both
    return _pair_dict(new_pairs[keep], np.where(across, x, y)[keep])


def _pair_dict(pairs: np.ndarray, values: np.ndarray) -> dict[tuple[int, int], int]:
    keys = zip(pairs[:, 0].tolist(), pairs[:, 1].tolist(), strict=True)
    return dict(zip(keys, values.tolist(), strict=True))


def _fail(
    reason: Reason,
    *,
    message: str,
    vertices: tuple[int, ...] = (),
    edges: tuple[int, ...] = (),
    faces: tuple[int, ...] = (),
    moving: np.ndarray | None = None,
) -> LineFoldOutcome:
    return LineFoldOutcome(
        False,
        reason,
        moving=moving,
        attribution=Attribution(vertices=vertices, edges=edges, faces=faces, message=message),
    )
