"""Which traditional move a compound step is, read off its crease-pattern change.

Diagrams name their compound moves (squash, petal fold, sink, rabbit ear); a token
compound op's *signature* (:data:`fold_env.sim.completion.SIGNATURES`) is looser — it
only says which completions the op's search may return, so on the precreased square the
``rabbit_ear`` token also folds the preliminary base. Grounding therefore asks this
module what a step *is*, by the definitions of ``models.md`` §2 on the step's change
(which creases fold, unfold or flip, and how they meet in the CP and in the folded
model before the step), and names that op only if its token reproduces the step exactly;
every other compound step is a ``collapse``. The tests check each definition on its
canonical case and its near misses (the preliminary and waterbomb base collapses are not
rabbit ears, the pinwheel's double squash is not a petal fold, a Miura-ori refold that
reverses two creases is not a sink).

* **Rabbit ear**: nothing unfolds or flips; the new creases are four straight runs from
  one vertex (the triangle's three bisectors and the ear's spine, meeting at the
  incentre), three of one sense and one of the other.
* **Squash**: nothing flips; the new creases are straight runs from one vertex v (one per
  layer of the opened flap), and a crease ending at v unfolds (the spine, opened flat onto
  the hinge, or the hinge on the layer that swings across).
* **Petal fold**: nothing flips, something unfolds (the outer pieces of the earlier
  folds); the new creases close a cycle in the CP (the two kite creases from the flap's
  corner and the hinge between their ends).
* **Sink** (open): nothing unfolds; the new creases lie on one line of the folded model
  (the sink line, one segment per layer across the point) and bound the sunk part of the
  paper, inside which every crease that was folded flips and outside which none does; the
  flipped creases run from one vertex (the point: a pleated strip refolded across a line,
  as in the Miura-ori, also reverses every crease beyond it, but they are parallel).
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from ..cp.pattern import CreasePattern
from .actions import Op
from .completion import changes_between
from .state import FoldState

__all__ = ["TRADITIONAL_OPS", "traditional_op"]

#: The compound ops named after a diagram's move (their definitions are exclusive: a
#: change is at most one of them; every other compound change is a ``collapse``).
TRADITIONAL_OPS: tuple[Op, ...] = (Op.SQUASH, Op.PETAL, Op.SINK, Op.RABBIT_EAR)


def traditional_op(state: FoldState, alpha: np.ndarray) -> Op:
    """The move that changes ``state``'s crease angles to ``alpha`` (module docstring):
    squash, petal, sink or rabbit_ear where the change is one, else collapse."""
    change = changes_between(state, alpha)
    cp = state.cp
    folds, unfolds, flips = list(change.folds), list(change.unfolds), list(change.flips)
    if change.lines < 2 or not folds:
        return Op.COLLAPSE
    if not flips:
        centre = _common_start(cp, folds)
        if unfolds:
            if centre is not None and any(centre in cp.edges_vertices[e] for e in unfolds):
                return Op.SQUASH
            if _has_cycle(cp, folds):
                return Op.PETAL
        elif centre is not None:
            at = [e for e in folds if centre in cp.edges_vertices[e]]
            senses = np.sign(alpha[at])
            if len(at) == 4 and abs(int(senses.sum())) == 2:
                return Op.RABBIT_EAR
        return Op.COLLAPSE
    if not unfolds and _is_sink(state, folds, flips):
        return Op.SINK
    return Op.COLLAPSE


def _common_start(cp: CreasePattern, folds: list[int]) -> int | None:
    """The vertex every folded crease runs straight from (in the CP), if there is one."""
    xy = cp.vertices_coords
    ev = cp.edges_vertices
    tol = 1e-9 * cp.scale
    ends: defaultdict[int, int] = defaultdict(int)
    for e in folds:
        for v in ev[e].tolist():
            ends[v] += 1
    for v in sorted(ends):
        p = xy[v]
        ok = True
        for e in folds:
            a, b = xy[ev[e, 0]], xy[ev[e, 1]]
            d = b - a
            cross = abs(d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0])) / float(np.hypot(*d))
            if cross > tol:
                ok = False
                break
        if ok and _runs_reach(cp, folds, v):
            return v
    return None


def _runs_reach(cp: CreasePattern, folds: list[int], v: int) -> bool:
    """Every folded edge lies on a run of folded edges that starts at ``v`` (a crease cut
    into pieces by the lines crossing it still counts as one ray)."""
    ev = cp.edges_vertices
    adj: dict[int, list[int]] = defaultdict(list)
    for e in folds:
        a, b = (int(w) for w in ev[e])
        adj[a].append(b)
        adj[b].append(a)
    # Walk outwards from v along each ray; the folds on one line through v are reached
    # through collinear vertices only (checked by _common_start's collinearity).
    seen = _reachable(adj, v)
    return all(int(a) in seen and int(b) in seen for a, b in ev[folds])


def _reachable(adj: dict[int, list[int]], start: int) -> set[int]:
    """The nodes joined to ``start`` in the graph ``adj`` (depth first)."""
    seen = {start}
    stack = [start]
    while stack:
        u = stack.pop()
        for w in adj[u]:
            if w not in seen:
                seen.add(w)
                stack.append(w)
    return seen


def _has_cycle(cp: CreasePattern, folds: list[int]) -> bool:
    """Whether the folded edges contain a cycle of the CP graph (union-find)."""
    parent: dict[int, int] = {}

    def root(x: int) -> int:
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for e in folds:
        a, b = (root(int(w)) for w in cp.edges_vertices[e])
        if a == b:
            return True
        parent[a] = b
    return False


def _is_sink(state: FoldState, folds: list[int], flips: list[int]) -> bool:
    """An open sink (module docstring): the new folds on one line of the folded model,
    bounding the part of the paper where every folded crease flips, which run from the
    point."""
    cp = state.cp
    if _common_start(cp, flips) is None:
        return False
    vf = state.vertices_folded
    ev = cp.edges_vertices
    p, q = vf[ev[folds[0], 0]], vf[ev[folds[0], 1]]
    d = (q - p) / float(np.hypot(*(q - p)))
    n = np.array([-d[1], d[0]])
    tol = 1e-7 * cp.scale
    if np.abs((vf[ev[folds]] - p) @ n).max() > tol:
        return False  # the sink line is one line of the folded model
    # The sunk part: the faces joined to a flipped crease's faces without crossing a new
    # fold. The folds must bound it (one face inside, one outside) ...
    ef = cp.edges_faces
    fold_set = set(folds)
    adj: dict[int, list[int]] = defaultdict(list)
    for e in range(cp.n_edges):
        a, b = int(ef[e, 0]), int(ef[e, 1])
        if a >= 0 and b >= 0 and e not in fold_set:
            adj[a].append(b)
            adj[b].append(a)
    sunk = _reachable(adj, int(ef[flips[0], 0]))
    if any((int(ef[e, 0]) in sunk) == (int(ef[e, 1]) in sunk) for e in folds):
        return False
    # ... and every crease folded before the step flips exactly where it lies inside it.
    flip_set = set(flips)
    alpha = state.alpha
    for e in np.flatnonzero(alpha != 0).tolist():
        a, b = int(ef[e, 0]), int(ef[e, 1])
        if a < 0 or b < 0:
            continue
        inside = a in sunk and b in sunk
        if inside != (e in flip_set):
            return False
    return True
