"""Short descriptions of each category's finished shape, for prompts (:mod:`.prompts`).

Each description is a noun phrase that starts with an article and says what the folded
model looks like ("a bird with long pointed wings, a thin neck and a tail"). A prompt puts
one beside the category's noun and the instance's parameter phrases ("Fold a crane with a
low neck. It should look like a bird with long pointed wings, a thin neck and a tail."), so
a description

* never repeats or contradicts a parameter's phrase (it says "a curved neck", never "a
  long neck", because a swan's ``neck`` parameter says how long the neck is),
* holds at most one "with" list, written "with A, B and C", and never a "without",
* does not name the category's own noun (the prompt names it already).

The grammar check of every phrasing (tests/tasks/test_prompts.py) holds these to account.
Categories not in the suite yet (``registry.PENDING_MODULES``) have descriptions too, so
that they get prompts the day they join.
"""

from __future__ import annotations

__all__ = ["DESCRIPTIONS", "descriptions"]

#: Two descriptions of the finished shape per category, by category name.
DESCRIPTIONS: dict[str, tuple[str, ...]] = {
    # simple
    "dog_face": (
        "a flat face with two floppy ears and a snout",
        "an animal face whose ears hang down on either side",
    ),
    "airplane": (
        "a slim glider with two flat wings and a keel underneath",
        "an arrow-shaped glider that flies when you throw it",
    ),
    "cup": (
        "a flat pocket with a pointed base and an open top",
        "a small vessel that opens at the top and holds water",
    ),
    "heart": (
        "a flat shape with two lobes at the top and a point at the bottom",
        "a flat valentine's token folded from one square",
    ),
    "kabuto": (
        "a traditional Japanese headpiece with two horns and a brim",
        "a warrior's headpiece that a child can wear",
    ),
    "cicada": (
        "a bug with two wings that meet down its back",
        "a flat insect shape with folded wings and a broad body",
    ),
    "swan": (
        "a water bird with a curved neck and a flat body",
        "a graceful bird floating on the water",
    ),
    "house": (
        "a flat building shape with a pointed roof over the front",
        "a little home with a triangular roof and two walls",
    ),
    "pinwheel": (
        "a toy with four vanes that turn in the wind",
        "a flat square whose four points all curl the same way",
    ),
    "fortune_teller": (
        "a finger game with four pockets that opens and closes",
        "a square with four flaps on top and four pockets underneath",
    ),
    # intermediate
    "waterbomb": (
        "a flat triangle that puffs up into a ball",
        "a small paper ball that you inflate by blowing into a hole",
    ),
    "flapping_bird": (
        "a bird whose wings flap when you pull its tail",
        "a toy bird with two broad wings, a neck and a tail",
    ),
    "fish": (
        "a flat swimming creature with a streamlined body and a tail",
        "a simple sea creature swimming to one side",
    ),
    "masu_box": (
        "a flat square blank that opens into a box",
        "a creased square that becomes a Japanese measuring box",
    ),
    "square_twist": (
        "a small square turned within the sheet, with a pleat running out from each side",
        "a flat twist that turns a square and locks it in place",
    ),
    "tulip": (
        "a flower head with petals that open at the top",
        "a cup-shaped bloom folded from one square",
    ),
    "sailboat": (
        "a boat with a sail above its hull",
        "a little sailing vessel with its sail standing up",
    ),
    "jumping_frog": (
        "a frog that hops when you press its back",
        "a small frog with a folded spring under its body",
    ),
    "miura_ori": (
        "a zig-zag grid of parallelograms that folds flat in one move",
        "a sheet pleated into rows of slanted parallelograms",
    ),
    "box_pleat_relief": (
        "a flat sheet with raised pleats crossing it",
        "a relief of square pleats standing up from the sheet",
    ),
    # complex
    "crane": (
        "a bird with long pointed wings, a thin neck and a tail",
        "the traditional Japanese bird of good luck, its wings spread",
    ),
    "twist_tessellation": (
        "a pleated sheet in which squares are twisted flat",
        "a geometric tiling made by twisting squares",
    ),
    "stag_beetle": (
        "an insect with two long pincers at the front",
        "a bug with a pair of jaws and a body",
    ),
    "long_tail_bird": (
        "a perching bird with a tail longer than its body",
        "a bird with a sweeping tail and folded wings",
    ),
    "dove": (
        "a bird of peace with spread wings and a fan of tail feathers",
        "a bird in flight with its wings held out",
    ),
    # pending (not in the suite yet)
    "lily": (
        "a flower with petals spreading out like a star",
        "a trumpet-shaped bloom folded from one square",
    ),
    "traditional_frog": (
        "a sitting animal with front and back legs",
        "a squat animal with its legs spread out to the sides",
    ),
    "dragon": (
        "a creature with wings, a horned head and a tail",
        "a winged beast of legend",
    ),
}


def descriptions(category: str) -> tuple[str, ...]:
    """The descriptions of one category's finished shape (empty for an unknown one)."""
    return DESCRIPTIONS.get(category, ())
