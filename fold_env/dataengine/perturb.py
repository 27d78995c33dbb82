"""Counterfactual perturbations of an expert step (SPEC §6, the data engine).

For the expert transition (s_k, a_k) of a program, each *kind* below proposes a nearby
wrong action at s_k, or at the state a *prefix* action leads to from s_k (``swap``,
``after_partial``). Level-0 labels every one (valid or not, reason, attribution, affected
mask); a perturbation that happens to be valid is kept as a valid counterfactual — the
world model learns both — and so is a valid one that changes nothing (flagged ``noop`` by
the engine: a precrease of a crease the paper already has is a real, valid no-op of the
simulator, and the world model should predict "nothing changes" for it).

Kinds (a fixed order; each draws from a generator seeded per (instance, step, kind), so
the dataset is deterministic):

* ``wrong_edge``: another crease edge of G* (uniform);
* ``near_edge``: an edge sharing a vertex with the seed (the "near-boundary" variation:
  the seed's neighbours are where a diagram's line is most easily misread);
* ``wrong_side``: the other side of the seed edge;
* ``wrong_scope``: ``all`` ↔ ``flap``;
* ``wrong_angle``: another angle bin (a partial fold);
* ``wrong_op``: another op with the same slots (valley ↔ mountain ↔ reverse folds …);
* ``skip``: the next expert action at s_k (step k skipped);
* ``swap``: a_k after a_{k+1} (steps k and k+1 swapped): the prefix a_{k+1} at s_k, then
  a_k, when the prefix is valid;
* ``outline_edge``: the seed moved onto the paper's outline (an outline edge sharing a
  vertex with the seed, else any outline edge): the seed of a fold must be a crease
  (``edge_not_crease``);
* ``after_partial``: a_k (a valley or mountain) stopped at a partial angle (the prefix, a
  3-D state), then a_{k+1}: from a 3-D state only the open fold itself, its unfold,
  ``stop``, ``turn_over`` and ``rotate`` are allowed (else ``not_flat``).

Kinds that do not apply to an action (no edge, no next step, …) propose nothing.

**Reasons reached.** On the training programs the kinds reach ``ok``,
``edge_not_crease`` (``outline_edge``), ``line_cuts_face``, ``no_layer_order``,
``precondition``, ``unsupported`` (a compound op with scope ``flap``) and ``not_flat``
(``after_partial``). The other codes of :class:`~fold_env.sim.reasons.Reason` are never
returned by :meth:`Level0Sim.step` for a well-formed token action on a state it reached
(an exhaustive probe — every edge, side, scope, line and hinge op at 180°, 90° and 45°,
and the compound ops, on every expert state and on the 3-D state of every expert valley
and mountain at 90°, of dog_face, cup, heart, kabuto, airplane, fish and waterbomb —
returned none of them either):

* ``bad_token``: a parse error of a malformed or out-of-range action; the engine builds
  only well-formed :class:`FoldAction` values (a malformed one has no action vector to
  store);
* ``nothing_moves``: a token fold moves the paper on its seed face's side of L, and the
  seed face is always on it (a flap holds its seed); only line mode (a free line with no
  paper on one side) and the line-mode collapse return it;
* ``tear``: with scope ``all`` every face on the moving side moves, and two faces on
  opposite sides of L meet only on L; with ``flap`` the flap is the component of faces
  joined across edges that reach into the moving side, so every edge between it and the
  rest lies on L. Only line mode's given flap masks can tear;
* ``self_intersection``: a partial fold from a flat state turns the moving faces about L
  while every stationary face lies in the base plane, so their planes meet on L only and
  open chords cannot cross; the one way left, a stationary face on the flap's swing side
  (a "departure"), is excluded by the flap's closure under "paper in the way", which
  moves such faces with it;
* ``kawasaki``, ``maekawa``, ``big_little_big``: a token compound op refolds only
  completions that pass the exact single-vertex flat-foldability test (Kawasaki,
  Maekawa, big-little-big) at every vertex a change reaches, which on a sheet (a disk)
  also closes the refold; ``kawasaki`` is returned by the line-mode collapse,
  ``maekawa`` only by the slow ``fold_env.sim.verify.verify_state`` (never by ``step``),
  and ``big_little_big`` by nothing yet (reserved). Their failures in a search surface
  as ``precondition`` with the vertices where it got stuck;
* ``unsupported`` for a partial angle on a CP with non-convex faces: every CP of the suite
  has convex faces.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ..cp.pattern import CreasePattern
from ..sim.actions import ANGLE_BINS, FoldAction, Op, Scope, Side
from ..sim.partial import PARTIAL_BINS

__all__ = [
    "KINDS",
    "REACHED_REASONS",
    "UNREACHED_REASONS",
    "Perturbation",
    "perturbations",
    "rng_for",
]

KINDS: tuple[str, ...] = (
    "wrong_edge",
    "near_edge",
    "wrong_side",
    "wrong_scope",
    "wrong_angle",
    "wrong_op",
    "skip",
    "swap",
    "outline_edge",
    "after_partial",
)

#: The reason codes the kinds reach on the training programs (see the module docstring).
REACHED_REASONS: tuple[str, ...] = (
    "ok",
    "edge_not_crease",
    "line_cuts_face",
    "no_layer_order",
    "precondition",
    "unsupported",
    "not_flat",
)
#: The codes :meth:`Level0Sim.step` never returns for a well-formed token action on a
#: state it reached, and why in short (the module docstring has the argument).
UNREACHED_REASONS: dict[str, str] = {
    "bad_token": "a parse error; the engine builds only well-formed actions",
    "nothing_moves": "a token fold always moves its seed face; line mode only",
    "tear": "a token fold's moving set is closed across edges off L; line mode only",
    "self_intersection": "the flap closure moves any paper a partial fold would cross",
    "kawasaki": "compound completions pass the single-vertex test first; line-mode collapse",
    "maekawa": "only the slow verify_state, which step never calls",
    "big_little_big": "reserved; returned by nothing",
}

_LINE_OPS = (Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE)
_HINGE_OPS = (
    Op.INSIDE_REVERSE,
    Op.OUTSIDE_REVERSE,
    Op.UNFOLD,
    Op.COLLAPSE,
    Op.SQUASH,
    Op.PETAL,
    Op.RABBIT_EAR,
    Op.SINK,
)


class Perturbation(NamedTuple):
    """One counterfactual: its kind, the action, and the ``prefix`` action applied at s_k
    first (None: the action is applied at s_k itself). A row whose prefix is invalid at
    s_k is not made."""

    kind: str
    action: FoldAction
    prefix: FoldAction | None = None


def rng_for(seed: int, *parts: object) -> np.random.Generator:
    """A generator seeded by ``seed`` and the parts (stable across processes and runs)."""
    h = hashlib.sha256(repr((seed, *parts)).encode()).digest()
    return np.random.default_rng(int.from_bytes(h[:8], "little"))


def _with(action: FoldAction, n_edges: int, **changes: object) -> FoldAction:
    slots = {
        "op": action.op,
        "edge": action.edge,
        "side": action.side,
        "scope": action.scope,
        "angle": action.angle,
    }
    slots.update(changes)
    op = Op(slots["op"])
    if op in _HINGE_OPS:
        slots["angle"] = None
    elif op in _LINE_OPS and slots["angle"] is None:
        slots["angle"] = 180.0
    return FoldAction.make(
        op, slots["edge"], slots["side"], slots["scope"], slots["angle"], n_edges=n_edges
    )


def _outline_edges(cp: CreasePattern) -> np.ndarray:
    """The edges Level-0 refuses as a seed: the boundary, and any edge labelled B."""
    return np.flatnonzero(cp.edges_is_boundary | (cp.edges_assignment == "B"))


def perturbations(
    cp: CreasePattern,
    actions: Sequence[FoldAction],
    k: int,
    *,
    seed: int,
    instance: str,
) -> list[Perturbation]:
    """The perturbations of step ``k`` of ``actions``, in :data:`KINDS` order."""
    a = actions[k]
    nxt = actions[k + 1] if k + 1 < len(actions) else None
    n_edges = cp.n_edges
    creases = np.flatnonzero(~cp.edges_is_boundary)
    out: list[Perturbation] = []
    for kind in KINDS:
        rng = rng_for(seed, instance, k, kind)
        b: FoldAction | None = None
        prefix: FoldAction | None = None
        if a.edge is not None and kind == "wrong_edge" and len(creases) > 1:
            others = creases[creases != a.edge]
            b = _with(a, n_edges, edge=int(rng.choice(others)))
        elif a.edge is not None and kind == "near_edge":
            u, v = cp.edges_vertices[a.edge]
            near = np.flatnonzero(
                ((cp.edges_vertices == u) | (cp.edges_vertices == v)).any(axis=1)
                & ~cp.edges_is_boundary
            )
            near = near[near != a.edge]
            if len(near):
                b = _with(a, n_edges, edge=int(rng.choice(near)))
        elif a.side is not None and kind == "wrong_side":
            b = _with(a, n_edges, side=Side.RIGHT if a.side is Side.LEFT else Side.LEFT)
        elif a.scope is not None and kind == "wrong_scope":
            b = _with(a, n_edges, scope=Scope.FLAP if a.scope is Scope.ALL else Scope.ALL)
        elif a.angle is not None and a.op in _LINE_OPS and kind == "wrong_angle":
            bins = [x for x in ANGLE_BINS if x != a.angle]
            b = _with(a, n_edges, angle=float(rng.choice(bins)))
        elif a.edge is not None and kind == "wrong_op":
            pool = [o for o in (*_LINE_OPS, *_HINGE_OPS[:3]) if o is not a.op]
            b = _with(a, n_edges, op=pool[int(rng.integers(len(pool)))])
        elif nxt is not None and kind == "skip":
            b = nxt
        elif nxt is not None and kind == "swap":
            b, prefix = a, nxt
        elif a.edge is not None and kind == "outline_edge":
            outline = _outline_edges(cp)
            u, v = cp.edges_vertices[a.edge]
            ends = cp.edges_vertices[outline]
            near = outline[((ends == u) | (ends == v)).any(axis=1)]
            pool_edges = near if len(near) else outline
            if len(pool_edges):
                b = _with(a, n_edges, edge=int(rng.choice(pool_edges)))
        elif nxt is not None and a.op in (Op.VALLEY, Op.MOUNTAIN) and kind == "after_partial":
            b, prefix = nxt, _with(a, n_edges, angle=float(rng.choice(PARTIAL_BINS)))
        if b is not None:
            out.append(Perturbation(kind, b, prefix))
    return out
