"""The action vocabulary Σ as the proposer sees it, and the grammar over its five slots.

An action is decoded as the fixed slot sequence ``[op, edge, side, scope, angle]`` (SPEC §3,
:mod:`fold_env.sim.actions`). Each slot has its own small vocabulary, index 0 of every slot
but ``op`` being ``NONE`` (the slot the op does not use):

========  ===================================================================
slot      token ids
========  ===================================================================
op        0 … 13: :data:`~fold_env.sim.actions.OPS` in order
edge      0 NONE, 1 + e for CP edge e (pointer: scored against the CP's edges)
side      0 NONE, 1 left, 2 right
scope     0 NONE, 1 all, 2 flap
angle     0 NONE, 1 … 11: :data:`ANGLES` (the fold bins ∪ the rotate bins, sorted)
========  ===================================================================

The **grammar** (:func:`slot_mask`) says which tokens a slot admits given the op: the op's
used slots admit only real values of their kind (an edge of *this* CP; the fold-angle bins
for valley / mountain / precrease, the 45° bins for rotate), its unused slots only NONE.
Every token sequence the grammar admits converts to a :class:`FoldAction` with
:meth:`FoldAction.make` (tested), and every action converts back (:func:`action_to_ids`).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

from fold_env.sim.actions import (
    ANGLE_BINS,
    OPS,
    ROTATE_BINS,
    FoldAction,
    Op,
    Scope,
    Side,
    uses_slots,
)

__all__ = [
    "ANGLES",
    "N_ANGLE",
    "N_OP",
    "N_SCOPE",
    "N_SIDE",
    "OP_USES",
    "SLOTS",
    "action_to_ids",
    "ids_to_action",
    "n_slots_used",
    "slot_mask",
]

SLOTS: tuple[str, ...] = ("op", "edge", "side", "scope", "angle")
#: Every angle token value in degrees: the fold-angle bins and the rotate bins, sorted.
ANGLES: tuple[float, ...] = tuple(sorted(set(ANGLE_BINS) | set(ROTATE_BINS)))
N_OP, N_SIDE, N_SCOPE, N_ANGLE = len(OPS), 3, 3, 1 + len(ANGLES)
_SIDES = (None, Side.LEFT, Side.RIGHT)
_SCOPES = (None, Scope.ALL, Scope.FLAP)

#: (n_ops, 4) bool: which of (edge, side, scope, angle) each op uses.
OP_USES = torch.tensor([uses_slots(op) for op in OPS], dtype=torch.bool)
#: (n_ops, N_ANGLE) bool: the angle tokens each op admits (NONE for ops without an angle).
_ANGLE_ALLOWED = torch.zeros(N_OP, N_ANGLE, dtype=torch.bool)
for _i, _op in enumerate(OPS):
    if not uses_slots(_op)[3]:
        _ANGLE_ALLOWED[_i, 0] = True
    else:
        for _b in ROTATE_BINS if _op is Op.ROTATE else ANGLE_BINS:
            _ANGLE_ALLOWED[_i, 1 + ANGLES.index(_b)] = True
#: (n_ops, 3) bool: side / scope tokens each op admits.
_PAIR_ALLOWED = {
    2: torch.tensor([[not u[1], u[1], u[1]] for u in map(uses_slots, OPS)], dtype=torch.bool),
    3: torch.tensor([[not u[2], u[2], u[2]] for u in map(uses_slots, OPS)], dtype=torch.bool),
}


def slot_mask(
    slot: int,
    op: torch.Tensor,
    n_edges: torch.Tensor,
    e_max: int,
    banned_edges: torch.Tensor | None = None,
) -> torch.Tensor:
    """The grammar: the tokens slot ``slot`` (1 … 4) admits, per row, given the row's op.

    ``op`` (R,) op ids; ``n_edges`` (R,) the row's CP edge count; ``e_max`` the width of the
    edge slot's vocabulary minus one (the padded edge count); ``banned_edges`` (R, e_max)
    bool, edges the edge slot must not take (the planner's negative constraint). Returns an
    (R, vocab) bool mask. The op slot's own mask is :func:`op_mask`.
    """
    if slot == 1:
        r = op.shape[0]
        uses = OP_USES.to(op.device)[op, 0]
        edges = torch.arange(e_max, device=op.device).expand(r, e_max) < n_edges[:, None]
        if banned_edges is not None:
            edges = edges & ~banned_edges
        return torch.cat([~uses[:, None], edges & uses[:, None]], dim=1)
    if slot in (2, 3):
        return _PAIR_ALLOWED[slot].to(op.device)[op]
    if slot == 4:
        return _ANGLE_ALLOWED.to(op.device)[op]
    raise ValueError(f"slot {slot} has no op-dependent grammar (0 is the op slot)")


def op_mask(
    n_edges: torch.Tensor, e_max: int, banned_edges: torch.Tensor | None = None
) -> torch.Tensor:
    """(R, n_ops) bool: the ops that have at least one completion the grammar admits (an op
    that needs an edge is refused when the CP has no edge left that is not banned)."""
    r = n_edges.shape[0]
    edges = torch.arange(e_max, device=n_edges.device).expand(r, e_max) < n_edges[:, None]
    if banned_edges is not None:
        edges = edges & ~banned_edges
    any_edge = edges.any(dim=1)
    needs = OP_USES.to(n_edges.device)[:, 0]
    return ~needs[None, :] | any_edge[:, None]


def action_to_ids(action: FoldAction) -> tuple[int, int, int, int, int]:
    """The five slot token ids of an action."""
    return (
        OPS.index(action.op),
        0 if action.edge is None else 1 + action.edge,
        _SIDES.index(action.side),
        _SCOPES.index(action.scope),
        0 if action.angle is None else 1 + ANGLES.index(float(action.angle)),
    )


def ids_to_action(ids: Sequence[int], *, n_edges: int | None = None) -> FoldAction:
    """The action of five slot token ids (``ActionParseError`` on an ill-formed one)."""
    o, e, s, c, a = (int(x) for x in ids)
    return FoldAction.make(
        OPS[o],
        None if e == 0 else e - 1,
        _SIDES[s],
        _SCOPES[c],
        None if a == 0 else ANGLES[a - 1],
        n_edges=n_edges,
    )


def n_slots_used(action: FoldAction) -> int:
    """|a|: the action's non-NONE slots (the op and the slots it uses)."""
    return 1 + sum(uses_slots(action.op))
