"""Token actions ``[op, edge, side, scope, angle]`` and their JSON and text forms.

One action is a fixed-length tuple of five slots (paper §3.2: Σ = Σ_ops ∪ Σ_graph ∪ Σ_geo):

========  ==================================================  =====================
slot      values                                              unused
========  ==================================================  =====================
op        :class:`Op` (valley, mountain, …, stop)             never
edge      a canonical CP edge index (the seed crease)         ``NONE``
side      ``left`` / ``right`` of the directed seed edge      ``NONE``
scope     ``all`` layers on that side / the ``flap``          ``NONE``
angle     22.5 … 180 in 22.5° bins (rotate: 45 … 315)         ``NONE``
========  ==================================================  =====================

Three interchangeable forms, all round-tripping exactly:

* :class:`FoldAction` — the typed value;
* JSON — ``{"op": "valley", "edge": 17, "side": "left", "scope": "flap", "angle": 180}``
  (all five keys, ``null`` for unused slots);
* text — ``valley e17 left flap 180`` (``-`` for unused slots), the compact form for
  language models; and the integer vector of the env's ``MultiDiscrete`` space.

Parsing never crashes on bad input: it raises :class:`ActionParseError` naming the slot.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from enum import Enum
from typing import Any

__all__ = [
    "ANGLE_BINS",
    "NONE_TOKEN",
    "OPS",
    "ROTATE_BINS",
    "ActionParseError",
    "FoldAction",
    "Op",
    "Scope",
    "Side",
    "uses_slots",
]

NONE_TOKEN = "-"


class Op(str, Enum):
    """Operations. Line folds: valley … sink; compound: squash … collapse; the rest global."""

    VALLEY = "valley"
    MOUNTAIN = "mountain"
    INSIDE_REVERSE = "inside_reverse"
    OUTSIDE_REVERSE = "outside_reverse"
    SQUASH = "squash"
    PETAL = "petal"
    RABBIT_EAR = "rabbit_ear"
    SINK = "sink"
    COLLAPSE = "collapse"
    PRECREASE = "precrease"
    UNFOLD = "unfold"
    TURN_OVER = "turn_over"
    ROTATE = "rotate"
    STOP = "stop"

    def __str__(self) -> str:
        return self.value


class Side(str, Enum):
    LEFT = "left"
    RIGHT = "right"

    def __str__(self) -> str:
        return self.value


class Scope(str, Enum):
    ALL = "all"
    FLAP = "flap"

    def __str__(self) -> str:
        return self.value


OPS: tuple[Op, ...] = tuple(Op)
#: Fold-angle bins in degrees (index 0 … 7).
ANGLE_BINS: tuple[float, ...] = tuple(22.5 * k for k in range(1, 9))
#: Rotation angles in degrees for ``rotate`` (index 0 … 6).
ROTATE_BINS: tuple[float, ...] = tuple(45.0 * k for k in range(1, 8))

# Which slots each op uses (edge, side, scope, angle).
_SLOTS: dict[Op, tuple[bool, bool, bool, bool]] = {
    **{op: (True, True, True, True) for op in (Op.VALLEY, Op.MOUNTAIN, Op.PRECREASE)},
    **{
        op: (True, True, True, False)
        for op in (
            Op.INSIDE_REVERSE,
            Op.OUTSIDE_REVERSE,
            Op.SQUASH,
            Op.PETAL,
            Op.RABBIT_EAR,
            Op.SINK,
            Op.COLLAPSE,
            Op.UNFOLD,
        )
    },
    Op.TURN_OVER: (False, False, False, False),
    Op.ROTATE: (False, False, False, True),
    Op.STOP: (False, False, False, False),
}


class ActionParseError(ValueError):
    """A malformed or out-of-range action. ``slot`` names the offending slot."""

    def __init__(self, message: str, *, slot: str | None = None) -> None:
        self.slot = slot
        super().__init__(f"{slot}: {message}" if slot else message)


@dataclass(frozen=True)
class FoldAction:
    """One structured action. Build with :meth:`make` (validates) or the parsers."""

    op: Op
    edge: int | None = None
    side: Side | None = None
    scope: Scope | None = None
    angle: float | None = None

    # ---------------------------------------------------------------- construction
    @classmethod
    def make(
        cls,
        op: Op | str,
        edge: int | None = None,
        side: Side | str | None = None,
        scope: Scope | str | None = None,
        angle: float | None = None,
        *,
        n_edges: int | None = None,
    ) -> FoldAction:
        """Validate the slots for ``op``; ``n_edges`` bounds the edge index if given."""
        op = _enum(Op, op, "op")
        uses_edge, uses_side, uses_scope, uses_angle = _SLOTS[op]
        if uses_edge:
            if edge is None:
                raise ActionParseError(f"{op} needs an edge", slot="edge")
            if isinstance(edge, bool) or not isinstance(edge, int):
                raise ActionParseError(f"edge must be an integer, got {edge!r}", slot="edge")
            if edge < 0 or (n_edges is not None and edge >= n_edges):
                bound = f" (the pattern has {n_edges} edges)" if n_edges is not None else ""
                raise ActionParseError(f"edge {edge} is out of range{bound}", slot="edge")
        elif edge is not None:
            raise ActionParseError(f"{op} takes no edge", slot="edge")
        side = _optional(Side, side, "side", uses_side, op)
        scope = _optional(Scope, scope, "scope", uses_scope, op)
        if uses_angle:
            bins = ROTATE_BINS if op is Op.ROTATE else ANGLE_BINS
            if angle is None:
                raise ActionParseError(f"{op} needs an angle", slot="angle")
            if isinstance(angle, bool) or not isinstance(angle, (int, float)):
                raise ActionParseError(f"angle must be a number, got {angle!r}", slot="angle")
            if float(angle) not in bins:
                raise ActionParseError(
                    f"angle {angle} is not one of {', '.join(_fmt(b) for b in bins)}", slot="angle"
                )
            angle = float(angle)
        elif angle is not None:
            raise ActionParseError(f"{op} takes no angle", slot="angle")
        return cls(op, edge, side, scope, angle)

    # ---------------------------------------------------------------- JSON
    def to_dict(self) -> dict[str, Any]:
        return {
            "op": self.op.value,
            "edge": self.edge,
            "side": None if self.side is None else self.side.value,
            "scope": None if self.scope is None else self.scope.value,
            "angle": None if self.angle is None else _num(self.angle),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), separators=(", ", ": "))

    @classmethod
    def from_dict(cls, data: Any, *, n_edges: int | None = None) -> FoldAction:
        if not isinstance(data, dict):
            raise ActionParseError("an action must be a JSON object")
        unknown = set(data) - {"op", "edge", "side", "scope", "angle"}
        if unknown:
            raise ActionParseError(f"unknown key(s) {', '.join(sorted(unknown))}")
        if "op" not in data:
            raise ActionParseError("missing", slot="op")
        return cls.make(
            data["op"],
            data.get("edge"),
            data.get("side"),
            data.get("scope"),
            data.get("angle"),
            n_edges=n_edges,
        )

    @classmethod
    def from_json(cls, text: str, *, n_edges: int | None = None) -> FoldAction:
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, TypeError) as exc:
            raise ActionParseError(f"not valid JSON ({exc})") from None
        return cls.from_dict(data, n_edges=n_edges)

    # ---------------------------------------------------------------- text tokens
    def to_tokens(self) -> list[str]:
        """The five tokens, e.g. ``["valley", "e17", "left", "flap", "180"]``."""
        return [
            self.op.value,
            NONE_TOKEN if self.edge is None else f"e{self.edge}",
            NONE_TOKEN if self.side is None else self.side.value,
            NONE_TOKEN if self.scope is None else self.scope.value,
            NONE_TOKEN if self.angle is None else _fmt(self.angle),
        ]

    def to_text(self) -> str:
        return " ".join(self.to_tokens())

    def __str__(self) -> str:
        return self.to_text()

    @classmethod
    def from_tokens(cls, tokens: list[str], *, n_edges: int | None = None) -> FoldAction:
        if len(tokens) != 5:
            raise ActionParseError(f"an action has 5 tokens, got {len(tokens)}")
        op, edge, side, scope, angle = tokens
        if edge == NONE_TOKEN:
            edge_v = None
        elif edge.startswith("e") and edge[1:].isdigit():
            edge_v = int(edge[1:])
        else:
            raise ActionParseError(f"expected e<index> or {NONE_TOKEN}, got {edge!r}", slot="edge")
        if angle == NONE_TOKEN:
            angle_v = None
        else:
            try:
                angle_v = float(angle)
            except ValueError:
                raise ActionParseError(f"expected a number, got {angle!r}", slot="angle") from None
        return cls.make(
            op,
            edge_v,
            None if side == NONE_TOKEN else side,
            None if scope == NONE_TOKEN else scope,
            angle_v,
            n_edges=n_edges,
        )

    @classmethod
    def from_text(cls, text: str, *, n_edges: int | None = None) -> FoldAction:
        if not isinstance(text, str):
            raise ActionParseError("an action text must be a string")
        return cls.from_tokens(text.split(), n_edges=n_edges)

    # ---------------------------------------------------------------- integer vector
    def to_vector(self) -> list[int]:
        """``[op, edge, side, scope, angle]`` indices for ``MultiDiscrete``; unused = 0."""
        bins = ROTATE_BINS if self.op is Op.ROTATE else ANGLE_BINS
        return [
            OPS.index(self.op),
            0 if self.edge is None else self.edge,
            0 if self.side is None else (0 if self.side is Side.LEFT else 1),
            0 if self.scope is None else (0 if self.scope is Scope.ALL else 1),
            0 if self.angle is None else bins.index(self.angle),
        ]

    @classmethod
    def from_vector(cls, vec: Any, *, n_edges: int | None = None) -> FoldAction:
        """Decode an integer vector; slots the op does not use are ignored."""
        try:
            values = [int(v) for v in vec]
        except (TypeError, ValueError):
            raise ActionParseError("an action vector must hold 5 integers") from None
        if len(values) != 5:
            raise ActionParseError(f"an action vector has 5 entries, got {len(values)}")
        o, e, s, c, a = values
        if not 0 <= o < len(OPS):
            raise ActionParseError(f"op index {o} is out of range", slot="op")
        op = OPS[o]
        uses_edge, uses_side, uses_scope, uses_angle = _SLOTS[op]
        if uses_side and s not in (0, 1):
            raise ActionParseError(f"side index {s} is out of range", slot="side")
        if uses_scope and c not in (0, 1):
            raise ActionParseError(f"scope index {c} is out of range", slot="scope")
        bins = ROTATE_BINS if op is Op.ROTATE else ANGLE_BINS
        if uses_angle and not 0 <= a < len(bins):
            raise ActionParseError(f"angle index {a} is out of range for {op}", slot="angle")
        return cls.make(
            op,
            e if uses_edge else None,
            (Side.LEFT, Side.RIGHT)[s] if uses_side else None,
            (Scope.ALL, Scope.FLAP)[c] if uses_scope else None,
            bins[a] if uses_angle else None,
            n_edges=n_edges,
        )


def uses_slots(op: Op | str) -> tuple[bool, bool, bool, bool]:
    """Which of (edge, side, scope, angle) the op uses."""
    return _SLOTS[_enum(Op, op, "op")]


def _enum(kind: type[Enum], value: Any, slot: str) -> Any:
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except ValueError:
        names = ", ".join(m.value for m in kind)  # type: ignore[attr-defined]
        raise ActionParseError(
            f"unknown {slot} {value!r} (expected one of {names})", slot=slot
        ) from None


def _optional(kind: type[Enum], value: Any, slot: str, used: bool, op: Op) -> Any:
    if not used:
        if value is not None:
            raise ActionParseError(f"{op} takes no {slot}", slot=slot)
        return None
    if value is None:
        raise ActionParseError(f"{op} needs a {slot}", slot=slot)
    return _enum(kind, value, slot)


def _num(x: float) -> float | int:
    return int(x) if float(x).is_integer() else x


def _fmt(x: float) -> str:
    return str(_num(x))
