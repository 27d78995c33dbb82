"""Stable reason codes for step results, with attribution.

A code never changes meaning once released; new codes may be added. Attribution names
the vertices, edges and faces that cause a failure (the paper's "causal attribution").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

__all__ = ["Attribution", "Reason"]


class Reason(str, Enum):
    OK = "ok"
    BAD_TOKEN = "bad_token"  # malformed or out-of-range action
    EDGE_NOT_CREASE = "edge_not_crease"  # the seed edge is the paper's outline
    LINE_CUTS_FACE = "line_cuts_face"  # the fold line crosses a face where the CP has no crease
    TEAR = "tear"  # a moving face is joined to a fixed one off the fold line
    KAWASAKI = "kawasaki"
    MAEKAWA = "maekawa"
    BIG_LITTLE_BIG = "big_little_big"
    NO_LAYER_ORDER = "no_layer_order"  # no consistent stacking of the overlapping faces
    SELF_INTERSECTION = "self_intersection"  # the motion or the result passes paper through paper
    PRECONDITION = "precondition"  # the op's own requirement is not met (see the message)
    NOTHING_MOVES = "nothing_moves"  # the chosen side holds no paper
    UNSUPPORTED = "unsupported"  # the op is not available in this simulator version
    NOT_FLAT = "not_flat"  # the op needs a flat state; the state has an open (partial) fold

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Attribution:
    """Where a failure is: element ids of the CP the step ran on, and a message."""

    vertices: tuple[int, ...] = ()
    edges: tuple[int, ...] = ()
    faces: tuple[int, ...] = ()
    message: str = ""
    extra: dict[str, object] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        return {
            "vertices": list(self.vertices),
            "edges": list(self.edges),
            "faces": list(self.faces),
            "message": self.message,
        }
