"""Diagram captions of token actions, read off the steps (fold_env.sim.caption)."""

from __future__ import annotations

import pytest

from fold_env.sim.caption import caption, captions
from fold_env.sim.level0 import Level0Sim
from fold_env.tasks.build import build_instance
from fold_env.tasks.registry import get_category
from fold_env.tasks.types import TaskInstance


def _instance(name: str, symmetry: str = "identity") -> TaskInstance:
    cat = get_category(name)
    return build_instance(cat, cat.settings()[0], symmetry)


def test_house_captions_say_the_move_the_part_and_the_direction() -> None:
    inst = _instance("house")
    assert captions(inst.states, inst.actions) == [
        "valley fold the paper downwards",  # the top half down onto the bottom
        "fold and unfold all layers to the right",  # the centre precrease
        "valley fold all layers to the right",  # the left door
        "valley fold all layers to the left",  # the right door
        "fold and unfold the front flap down and to the left",
        "squash fold the front flap to the left",
        "fold and unfold the front flap down and to the right",
        "squash fold the front flap to the right",
    ]


@pytest.mark.parametrize(("symmetry", "first"), [("rot90", "to the right"), ("rot180", "upwards")])
def test_directions_are_in_the_viewer_s_frame(symmetry: str, first: str) -> None:
    # The same house turned on the table: the first fold goes another way.
    inst = _instance("house", symmetry)
    assert captions(inst.states[:2], inst.actions[:1]) == [f"valley fold the paper {first}"]


def test_crane_captions_name_its_petal_folds_turns_and_reverse_folds() -> None:
    inst = _instance("crane")
    said = captions(inst.states, inst.actions)
    assert len(said) == len(inst.actions)
    petals = [c for c, a in zip(said, inst.actions, strict=True) if a.op.value == "petal"]
    assert len(petals) == 2 and all(c.startswith("petal fold the front flap up") for c in petals)
    assert said.count("turn the model over") == 2
    assert said[4] == "collapse the model"  # the preliminary base: no single direction
    assert all(c.startswith("inside reverse fold the point") for c in said[-3:])


def test_the_part_and_the_direction_come_from_the_moving_faces() -> None:
    # Told no face moved, the caption names no part but the model and no direction.
    inst = _instance("house")
    r = Level0Sim().step(inst.cp, inst.states[0], inst.actions[0])
    assert caption(inst.states[0], inst.actions[0], inst.states[1], []) == "valley fold the model"
    moving = r.info["moving_faces"]
    assert caption(inst.states[0], inst.actions[0], inst.states[1], moving) == (
        "valley fold the paper downwards"
    )
