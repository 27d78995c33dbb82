"""Inside and outside reverse folds: a simple fold's motion with the stacking of a push.

Geometric definition (model frame of the current flat state; see ``docs/ops.md``):

1. **Flap and spine.** A reverse fold acts on a flap that is folded in half along a
   *spine* S: a line of the folded frame along which folded creases join the flap's two
   *halves*. The fold line L = {x : n·x = d} crosses S at the *spine point*.
2. **Moving set** M: the flap's part beyond L, all its layers (the faces joined to a seed
   face without crossing L; scope ``all``: every face on the moving side). Every edge
   between M and the rest must lie on L (``tear``), as for a simple fold.
3. **Halves.** Cutting M along its folded creases on S leaves pieces of paper; the halves
   are the split of those pieces into a lower part H₋ and an upper part H₊ (along model
   +z) such that no face of H₊ lies below an overlapping face of H₋, both parts hang on
   hinges at L, and a crease on S joining the parts ends on L. The creases on S that join
   the two parts are the *spine creases* of M; the others on S stay inside a half (a
   flap's folded edge lying along the spine). Of the lines through the folded creases of
   M that end on L, the one giving the most evenly split halves (paper area) is S.
4. **Motion.** Every face of M is reflected across L: the same positions as a valley fold
   of M through all its layers.
5. **Stacking.** Each half folds on its own side of the flap: inside a half the order
   reverses (as in any fold), while H₋'s moved layers stay below H₊'s, so the spine
   creases of M flip sense (V↔M) and all other creases inside M keep theirs. *Inside*
   reverse: every moved face lies on its hinge face's side towards the other half (the
   tip goes between the halves); *outside* reverse: on the side away from it (the tip wraps
   around). The order is found by the layer solver: hinges are ``U``, the spine creases of
   M take their flipped sense, pairs outside M keep their order, hinge pairs are pinned
   to the inside (outside) placement, and the remaining pairs prefer the placement just
   described (pairs of M: reversed within a half, kept across; a moved face against a
   fixed one: between the halves — or around everything, outside).
6. **Creases.** Hinges and spine creases get the sense the stacking gives them (V iff the
   second face lies on the first face's front side); a hinge that was folded unfolds.

Failures are typed reasons with attribution (never exceptions): no folded crease of M
reaching L, no split into halves (the flap is not folded in half), a fixed face hinged to
both halves (``precondition``), no layer order (``no_layer_order``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linefold import (
    ON_LINE_RTOL,
    LineFoldOutcome,
    geometry_of,
    layer_assignment,
    line_through,
    reflect_moving,
    select_moving,
)
from .reasons import Attribution, Reason
from .state import FoldState

__all__ = ["KINDS", "Spine", "find_spine", "reverse_fold"]

#: The two reverse folds.
KINDS = ("inside", "outside")

#: Largest number of pieces of M (cut along S) whose splits into halves are all tried.
MAX_PIECES = 16


@dataclass(frozen=True)
class Spine:
    """The spine S = {x : normal·x = offset} of a reverse fold and the halves of M.

    ``half[f]``: −1 for faces of the lower half H₋, +1 for the upper half H₊, 0 for faces
    outside M. ``edges``: the spine creases of M (joining the halves).
    """

    normal: np.ndarray
    offset: float
    half: np.ndarray
    edges: np.ndarray


def find_spine(
    state: FoldState, n: np.ndarray, d: float, moving: np.ndarray, hinges: np.ndarray
) -> Spine | LineFoldOutcome:
    """The spine of the flap ``moving`` beyond L and its halves (step 3 of the module
    docstring), or a ``precondition`` outcome naming the moving faces."""
    cp = state.cp
    tol = ON_LINE_RTOL * cp.scale
    vf = state.vertices_folded
    ef, ev = cp.edges_faces, cp.edges_vertices
    inner = (ef >= 0).all(axis=1)
    inner[inner] = moving[ef[inner, 0]] & moving[ef[inner, 1]]
    folded = np.abs(state.alpha) >= 180.0 - 1e-9
    on_l = np.abs(vf @ n - d) <= tol
    reach = inner & folded & (on_l[ev[:, 0]] != on_l[ev[:, 1]])
    faces = tuple(int(f) for f in np.flatnonzero(moving))
    if not reach.any():
        return LineFoldOutcome(
            False,
            Reason.PRECONDITION,
            moving=moving,
            attribution=Attribution(
                faces=faces,
                message="no folded crease of the moving part reaches the fold line: "
                "the flap is not folded in half along a spine crossing it",
            ),
        )
    lines: list[tuple[np.ndarray, float]] = []
    for e in np.flatnonzero(reach).tolist():
        p, q = vf[ev[e, 0]], vf[ev[e, 1]]
        if any(abs(ns @ p - ds) <= tol and abs(ns @ q - ds) <= tol for ns, ds in lines):
            continue
        lines.append(line_through(p, q))
    hinge_faces = np.zeros(cp.n_faces, dtype=bool)
    hinge_faces[ef[hinges].ravel()] = True
    best: tuple[float, Spine] | None = None
    for ns, ds in lines:
        on_s = np.abs(vf @ ns - ds) <= tol
        cut = inner & folded & on_s[ev[:, 0]] & on_s[ev[:, 1]]
        found = _split_halves(state, moving, inner & ~cut, cut, on_l, hinge_faces & moving)
        if found is not None and (best is None or found[0] > best[0] + 1e-12 * cp.scale**2):
            best = (found[0], Spine(ns, float(ds), found[1], found[2]))
    if best is None:
        return LineFoldOutcome(
            False,
            Reason.PRECONDITION,
            moving=moving,
            attribution=Attribution(
                faces=faces,
                message="the flap beyond the fold line is not folded in half: no crease "
                "through it splits its layers into two halves hinged on the line (or it "
                f"has more than {MAX_PIECES} separate pieces)",
            ),
        )
    return best[1]


def _split_halves(
    state: FoldState,
    moving: np.ndarray,
    joins: np.ndarray,
    cut: np.ndarray,
    on_l: np.ndarray,
    hinged: np.ndarray,
) -> tuple[float, np.ndarray, np.ndarray] | None:
    """Best split of M's pieces (M cut along ``cut``) into halves: (smaller half's area,
    per-face half, spine creases), or None when no split qualifies."""
    cp = state.cp
    ef, ev = cp.edges_faces, cp.edges_vertices
    # Pieces: connected components of M through the edges that are not cut.
    parent = np.arange(cp.n_faces)

    def root(f: int) -> int:
        while parent[f] != f:
            parent[f] = parent[parent[f]]
            f = int(parent[f])
        return f

    for e in np.flatnonzero(joins).tolist():
        a, b = root(int(ef[e, 0])), root(int(ef[e, 1]))
        if a != b:
            parent[max(a, b)] = min(a, b)
    members = np.flatnonzero(moving)
    roots = np.array([root(int(f)) for f in members])
    uniq, piece_of_member = np.unique(roots, return_inverse=True)
    k = len(uniq)
    if k < 2 or k > MAX_PIECES:
        return None
    piece = np.full(cp.n_faces, -1, dtype=np.int64)
    piece[members] = piece_of_member
    area = np.bincount(piece_of_member, weights=cp.faces_area[members], minlength=k)
    has_hinge = np.bincount(piece_of_member, weights=hinged[members], minlength=k) > 0
    # "lo below hi" relations between pieces, from the current stacking (each once).
    pi, pj = piece[state.pairs[:, 0]], piece[state.pairs[:, 1]]
    across_pieces = (pi >= 0) & (pj >= 0) & (pi != pj)
    up = state.above[across_pieces] > 0
    pi, pj = pi[across_pieces], pj[across_pieces]
    below = np.unique(np.where(up, pj * k + pi, pi * k + pj))
    cuts = np.flatnonzero(cut)
    cut_pieces = piece[ef[cuts]]
    at_l = on_l[ev[cuts, 0]] | on_l[ev[cuts, 1]]
    masks = np.arange(1, (1 << k) - 1, dtype=np.int64)  # bit set: the piece is in H₋
    bit = (masks[:, None] >> np.arange(k)) & 1
    ok = np.ones(len(masks), dtype=bool)
    for lo, hi in zip((below // k).tolist(), (below % k).tolist(), strict=True):
        ok &= ~((bit[:, hi] == 1) & (bit[:, lo] == 0))
    ok &= (bit[:, has_hinge] == 1).any(axis=1) & (bit[:, has_hinge] == 0).any(axis=1)
    across = bit[:, cut_pieces[:, 0]] != bit[:, cut_pieces[:, 1]]
    ok &= (across & at_l).any(axis=1)
    if not ok.any():
        return None
    lo_area = bit @ area
    score = np.where(ok, np.minimum(lo_area, area.sum() - lo_area), -1.0)
    pick = int(np.argmax(score))
    half = np.zeros(cp.n_faces, dtype=np.int8)
    half[members] = np.where(bit[pick, piece_of_member] == 1, -1, 1)
    return float(score[pick]), half, cuts[across[pick]]


def reverse_fold(
    state: FoldState,
    n: np.ndarray,
    d: float,
    *,
    kind: str,
    moving_side: int,
    scope: str = "flap",
    seed_face: int | None = None,
    flap_mask: np.ndarray | None = None,
    verify: bool = True,
) -> LineFoldOutcome:
    """Inside (``kind="inside"``) or outside reverse fold of the flap beyond L (see the
    module docstring). The faces on ``moving_side`` (+1 / −1 of n·x = d) move: scope
    ``"flap"`` takes ``flap_mask`` (from :func:`~fold_env.sim.linefold.flap_region` with
    ``in_the_way=False``, computed before any line-mode split) or the flap of
    ``seed_face``; ``"all"`` every face there. The CP must have creases along L.

    ``verify=False`` skips the layer check as :func:`~fold_env.sim.linefold.fold_along_line`
    does: when no order with the pinned placement exists, the placement rule's own
    (invalid) stacking is returned instead of ``no_layer_order``."""
    from .layers import LayerSolver, build_layer_problem, check_orders

    if kind not in KINDS:
        raise ValueError(f"unknown reverse fold {kind!r}")
    cp = state.cp
    n = np.asarray(n, dtype=float)
    selected = select_moving(
        state,
        n,
        d,
        moving_side=moving_side,
        scope=scope,
        seed_face=seed_face,
        flap_mask=flap_mask,
        in_the_way=False,
    )
    if isinstance(selected, LineFoldOutcome):
        return selected
    moving, hinges = selected
    spine = find_spine(state, n, d, moving, hinges)
    if isinstance(spine, LineFoldOutcome):
        return spine
    ef = cp.edges_faces
    half = spine.half.astype(np.int64)
    # The fixed face of each hinge belongs to its moving face's half.
    side = half.copy()
    for e in hinges.tolist():
        a, b = int(ef[e, 0]), int(ef[e, 1])
        fixed, mov = (a, b) if not moving[a] else (b, a)
        if side[fixed] not in (0, half[mov]):
            return LineFoldOutcome(
                False,
                Reason.PRECONDITION,
                moving=moving,
                attribution=Attribution(
                    faces=(fixed,),
                    edges=(e,),
                    message="a fixed face is hinged to both halves of the flap",
                ),
            )
        side[fixed] = half[mov]
    _spread_sides(state, moving, side)

    # Motion: reflect M across L.
    moved = reflect_moving(state, moving, n, d)

    was_folded = np.abs(state.alpha[hinges]) >= 180.0 - 1e-9
    assign = layer_assignment(state)
    assign[hinges[~was_folded]] = "U"
    assign[hinges[was_folded]] = "F"
    assign[spine.edges] = np.where(state.alpha[spine.edges] > 0, "M", "V")
    try:
        problem = build_layer_problem(cp, geometry_of(moved), assign)
    except ValueError as exc:  # degenerate (sliver) geometry: a typed answer, not a crash
        return LineFoldOutcome(
            False,
            Reason.PRECONDITION,
            moving=moving,
            attribution=Attribution(
                faces=tuple(int(f) for f in np.flatnonzero(moving)),
                message=f"degenerate folded geometry: {exc}",
            ),
        )

    old = dict(zip(map(tuple, state.pairs.tolist()), state.above.tolist(), strict=True))
    hinge_pairs = {
        (min(int(ef[e, 0]), int(ef[e, 1])), max(int(ef[e, 0]), int(ef[e, 1])))
        for e in hinges[~was_folded].tolist()
    }
    pairs = np.asarray(problem.pairs, dtype=np.int64).reshape(-1, 2)
    fixed_orders: dict[tuple[int, int], int] = {}
    prefer: dict[tuple[int, int], int] = {}
    for i, j in pairs.tolist():
        key = (i, j)
        mi, mj = bool(moving[i]), bool(moving[j])
        if mi == mj:
            before = old.get(key, 0)
            if before == 0:
                # A pair inside one rigid part that did not overlap before cannot now.
                return LineFoldOutcome(
                    False,
                    Reason.PRECONDITION,
                    moving=moving,
                    attribution=Attribution(
                        faces=key, message="internal: stacking of a rigid part changed"
                    ),
                )
            if not mi:
                fixed_orders[key] = before
            else:
                prefer[key] = before if half[i] != half[j] else -before
            continue
        m, c = (i, j) if mi else (j, i)
        if kind == "outside":
            up = int(half[m])  # wraps around: H₊ above everything, H₋ below
        else:
            up = -int(side[c])  # between the halves: above H₋'s side, below H₊'s
        if up == 0:
            continue
        value = up if m == i else -up
        (fixed_orders if key in hinge_pairs else prefer)[key] = value

    result = LayerSolver(problem).solve(count_limit=1, fixed=fixed_orders, prefer=prefer)
    if result.satisfiable and result.orders is not None:
        above = result.orders.astype(np.int8)
        bad = check_orders(problem, above) if verify else []
        if bad:
            return LineFoldOutcome(
                False,
                Reason.NO_LAYER_ORDER,
                moving=moving,
                attribution=Attribution(
                    faces=tuple(sorted({int(f) for v in bad for f in v.faces})),
                    message=f"internal: the solver's order breaks a constraint ({bad[0].kind})",
                ),
            )
    elif verify:
        where = "between" if kind == "inside" else "around"
        return LineFoldOutcome(
            False,
            Reason.NO_LAYER_ORDER,
            moving=moving,
            attribution=Attribution(
                faces=tuple(int(f) for f in result.faces),
                edges=tuple(int(e) for e in result.edges),
                message=f"the tip cannot go {where} the flap's layers ({result.reason})",
            ),
        )
    else:
        # Unchecked: the placement rule's own stacking (it breaks a layer constraint,
        # since no order with the pinned placement exists).
        above = np.array(
            [fixed_orders.get(k, prefer.get(k, 1)) for k in map(tuple, pairs.tolist())],
            dtype=np.int8,
        )

    # Crease angles from the stacking: V iff the second face is on the first's front.
    order = dict(zip(map(tuple, pairs.tolist()), above.tolist(), strict=True))
    orient = moved.faces_orientation
    alpha = state.alpha.copy()
    alpha[hinges[was_folded]] = 0.0
    for e in [*hinges[~was_folded].tolist(), *spine.edges.tolist()]:
        p, q = int(ef[e, 0]), int(ef[e, 1])
        q_above = order[(p, q)] * -1 if p < q else order[(q, p)]
        alpha[e] = 180.0 if q_above * orient[p] > 0 else -180.0
    rho = np.maximum(state.rho, np.abs(alpha) / 180.0)
    new_state = moved.evolve(alpha=alpha, rho=rho, pairs=pairs, above=above)
    changed = np.union1d(hinges, spine.edges).astype(np.int64)
    return LineFoldOutcome(True, Reason.OK, state=new_state, moving=moving, hinges=changed)


def _spread_sides(state: FoldState, moving: np.ndarray, side: np.ndarray) -> None:
    """Give fixed faces without a side one from the stacking: a face below a face of
    H₋'s side is on H₋'s side, one above a face of H₊'s side on H₊'s (in place)."""
    if len(state.pairs) == 0:
        return
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    upper = np.where(state.above > 0, i, j)
    lower = np.where(state.above > 0, j, i)
    blocked = moving.copy()  # M, and faces found between the halves: no side
    while True:
        grow_lo = np.unique(lower[(side[upper] == -1) & (side[lower] == 0) & ~blocked[lower]])
        grow_hi = np.unique(upper[(side[lower] == 1) & (side[upper] == 0) & ~blocked[upper]])
        if len(grow_lo) == 0 and len(grow_hi) == 0:
            return
        both = np.intersect1d(grow_lo, grow_hi)
        blocked[both] = True
        side[np.setdiff1d(grow_lo, both)] = -1
        side[np.setdiff1d(grow_hi, both)] = 1
