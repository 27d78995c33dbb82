"""Counterfactual perturbations of an expert step (SPEC §6, the data engine).

For the expert transition (s_k, a_k) of a program, each *kind* below proposes a nearby
wrong action at s_k (or, for ``swap``, at the state after the next expert step). Level-0
labels every one (valid or not, reason, attribution, affected mask); a perturbation that
happens to be valid is kept as a valid counterfactual — the world model learns both.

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
* ``swap``: a_k after a_{k+1} (steps k and k+1 swapped), labelled at s_{k+1}'s
  predecessor-less state, i.e. applied to the result of a_{k+1} at s_k when that is valid.

Kinds that do not apply to an action (no edge, no next step, …) propose nothing.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np

from ..cp.pattern import CreasePattern
from ..sim.actions import ANGLE_BINS, FoldAction, Op, Scope, Side

__all__ = ["KINDS", "perturbations", "rng_for"]

KINDS: tuple[str, ...] = (
    "wrong_edge",
    "near_edge",
    "wrong_side",
    "wrong_scope",
    "wrong_angle",
    "wrong_op",
    "skip",
    "swap",
)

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


def perturbations(
    cp: CreasePattern,
    actions: Sequence[FoldAction],
    k: int,
    *,
    seed: int,
    instance: str,
) -> list[tuple[str, FoldAction, bool]]:
    """``(kind, action, at_next)`` for step ``k``; ``at_next``: apply after a_{k+1} (swap)."""
    a = actions[k]
    nxt = actions[k + 1] if k + 1 < len(actions) else None
    n_edges = cp.n_edges
    creases = np.flatnonzero(~cp.edges_is_boundary)
    out: list[tuple[str, FoldAction, bool]] = []
    for kind in KINDS:
        rng = rng_for(seed, instance, k, kind)
        b: FoldAction | None = None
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
            out.append((kind, a, True))
            continue
        if b is not None:
            out.append((kind, b, False))
    return out
