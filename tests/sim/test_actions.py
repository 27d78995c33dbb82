"""Token actions: JSON, text and vector forms round-trip exactly; bad input is typed."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fold_env.sim.actions import (
    ANGLE_BINS,
    OPS,
    ROTATE_BINS,
    ActionParseError,
    FoldAction,
    Op,
    uses_slots,
)


@st.composite
def actions(draw: st.DrawFn, n_edges: int = 200) -> FoldAction:
    op = draw(st.sampled_from(OPS))
    e, s, c, a = uses_slots(op)
    return FoldAction.make(
        op,
        draw(st.integers(0, n_edges - 1)) if e else None,
        draw(st.sampled_from(["left", "right"])) if s else None,
        draw(st.sampled_from(["all", "flap"])) if c else None,
        draw(st.sampled_from(ROTATE_BINS if op is Op.ROTATE else ANGLE_BINS)) if a else None,
        n_edges=n_edges,
    )


@given(actions())
def test_json_round_trip(action: FoldAction) -> None:
    text = action.to_json()
    assert FoldAction.from_json(text) == action
    assert FoldAction.from_json(text).to_json() == text
    assert set(json.loads(text)) == {"op", "edge", "side", "scope", "angle"}


@given(actions())
def test_text_round_trip(action: FoldAction) -> None:
    text = action.to_text()
    assert FoldAction.from_text(text) == action
    assert FoldAction.from_text(text).to_text() == text
    assert len(action.to_tokens()) == 5


@given(actions())
def test_vector_round_trip(action: FoldAction) -> None:
    assert FoldAction.from_vector(action.to_vector(), n_edges=200) == action


def test_examples() -> None:
    a = FoldAction.from_json(
        '{"op": "valley", "edge": 17, "side": "left", "scope": "flap", "angle": 180}'
    )
    assert a.to_text() == "valley e17 left flap 180"
    assert FoldAction.from_text("turn_over - - - -").op is Op.TURN_OVER
    assert FoldAction.from_text("rotate - - - 90").angle == 90.0
    assert FoldAction.from_text("valley e3 right all 22.5").angle == 22.5


@pytest.mark.parametrize(
    ("text", "slot"),
    [
        ("fold e1 left all 180", "op"),
        ("valley 17 left all 180", "edge"),
        ("valley e17 up all 180", "side"),
        ("valley e17 left some 180", "scope"),
        ("valley e17 left all 100", "angle"),
        ("valley e17 left all abc", "angle"),
        ("valley - left all 180", "edge"),
        ("turn_over e1 - - -", "edge"),
        ("rotate - - - 180.5", "angle"),
        ("valley e500 left all 180", "edge"),
    ],
)
def test_bad_text_names_the_slot(text: str, slot: str) -> None:
    with pytest.raises(ActionParseError) as info:
        FoldAction.from_text(text, n_edges=200)
    assert info.value.slot == slot


@pytest.mark.parametrize(
    "bad",
    [
        "",
        "not json",
        "[1, 2]",
        '{"edge": 1}',
        '{"op": "valley", "edge": true, "side": "left", "scope": "all", "angle": 180}',
        '{"op": "stop", "extra": 1}',
    ],
)
def test_bad_json_is_a_typed_error(bad: str) -> None:
    with pytest.raises(ActionParseError):
        FoldAction.from_json(bad)


@pytest.mark.parametrize(
    "vec", [[99, 0, 0, 0, 0], [0, 0, 2, 0, 0], [0, 0, 0, 0, 8], [0, 0, 0], "abc", [0, -1, 0, 0, 7]]
)
def test_bad_vectors_are_typed_errors(vec: object) -> None:
    with pytest.raises(ActionParseError):
        FoldAction.from_vector(vec, n_edges=10)


def test_vector_ignores_unused_slots() -> None:
    stop = FoldAction.from_vector([OPS.index(Op.STOP), 5, 1, 1, 3], n_edges=10)
    assert stop == FoldAction(Op.STOP)
