"""Jumping frog (intermediate tier): the square variant, folded in half to a 1:2 card.

Source: the traditional jumping frog (models.md I7: "1:2 rectangle (index card):
waterbomb-base collapse at each end; fold the front legs (V); fold the sides to the
centre (V); pleat the back half (Pl) to make the spring; fold the back legs (V)").
OrigamiCode's programs start from the unit square and its instances are the square's 8
symmetries (:mod:`fold_env.tasks.symmetry`, :mod:`fold_env.cp.canonical`); a 1:2 sheet
has only 4 and does not fit that machinery, so this is the square variant many diagrams
give: fold the square in half to a 1:2 rectangle first, then fold that two-layer card.

Coordinates: the square is folded along y = ½ (the top half down in front), so the card
is [0, 1] × [0, ½] in the view, two layers, the fold along its long edge y = ½; the head
is the end x = 0, the back the end x = 1. Steps:

1. V: the square in half (y = ½).
2. Pc ×3, collapse: the waterbomb base at the head end — the end square's diagonals and
   the crosswise line x = ¼ through its centre are precreased through both layers, then
   collapsed (the paper labels of the two layers are opposite: one layer faces the
   viewer, the other faces away). The end strip x < ¼ comes over to the front, the side
   triangles fold in between: the head is the triangle with its apex at (¼, ¼) and its
   base on x = ½.
3. V ×2 (flap): the front legs — the front flap's base corners up to the apex (as the
   waterbomb's corners, models.md I5). Each leg then lies above y = ⅛ (below y = ⅜), so
   the side folds that follow pass beside the legs, as the diagram's sides go under them.
4. V ×2: the sides to the centre (lines y = s and y = ½ − s through all layers, the whole
   length, the back layers of the head included).
5. optional V ×2 (flap): the back legs — the folded-in side strips' back ends are folded
   outward along the line from (c, 2s) to (1, s), so their tips stick out past the sides.
6. V, V (flap): the spring, a pleat of the back half — the back end valley folded forward
   at x = ¾ onto the head's base, then that flap's end folded back on itself at x = b
   (a Z-pleat: the frog jumps when its back edge is pressed).

Ops: V, Pc ×3, collapse, V (flap) ×2, V ×2, [V (flap) ×2], V, V (flap): 11–13 steps. Flat
(the action — pressing the spring — is not a fold).

The diagram's one waterbomb per end is only at the head here: folding the square in half
makes a 1:2 card whose back square becomes the body, sides and spring (a second waterbomb
base would use up the whole back square). The front legs go to the apex only: a leg
folded past the apex overlaps the other leg (both flaps come from one layer stack), which
makes every later layer problem several times slower without changing the model's kind.

Parameters: ``sides`` — the side folds' distance s from the long edges (⅛: the edges meet
at the centre line, as in the diagram; less: a gap); ``spring`` — where the pleat's second
fold is (b = ⅝: the flap folded back at its middle; 0.6: a deeper spring); ``back_legs``
— the back legs' hinge start c on the centre line (``none``: not folded). OOD: a
structural holdout, stated in ``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

#: Fold the square in half: the top half (y > ½) down in front, a 1:2 card [0,1]×[0,½].
IN_HALF = S("valley", ((0, 0.5), (1, 0.5)), moving=(0.5, 1), note="in half to a 1:2 card")

#: The head end's waterbomb creases, precreased through both layers: the end square's
#: diagonals and the crosswise line through their crossing (paper points of the back
#: layer, the half y < ½, which lies where it was).
PRECREASES: tuple[S, ...] = (
    S("precrease", ((0, 0), (0.5, 0.5)), moving=(0, 0.5)),
    S("precrease", ((0, 0.5), (0.5, 0)), moving=(0, 0)),
    S("precrease", ((0.25, 0), (0.25, 0.5)), moving=(0, 0.25)),
)

#: The waterbomb base at the head end. The back layer (paper y < ½, face up) folds its
#: diagonals V and the crosswise line M, so the end strip comes over to the front; the
#: front layer (paper y > ½, the mirror image, face down) folds the same lines with the
#: opposite paper senses. The body (x > ½) stays.
WATERBOMB = S(
    "collapse",
    creases=(
        ((0, 0), (0.5, 0.5), "V"),
        ((0, 0.5), (0.5, 0), "V"),
        ((0.25, 0), (0.25, 0.5), "M"),
        ((0, 1), (0.5, 0.5), "M"),
        ((0, 0.5), (0.5, 1), "M"),
        ((0.25, 0.5), (0.25, 1), "V"),
    ),
    hold=(0.75, 0.25),
    note="waterbomb base at the head end",
)


def _front_legs() -> list[S]:
    """The front flap's base corners up to the apex (¼, ¼).

    The front flap is the back layer's end triangle (0,0), (0,½), (¼,¼), mirrored in
    x = ¼: its corner (0,0) lies at (½, 0). The fold onto the apex is the perpendicular
    bisector x − y = ¼, through the flap's paper points (0, ¼) (on x = ½) and (⅛, ⅛) (on
    its side); the other leg is its mirror image in y = ¼."""
    return [
        S(
            "valley",
            ((0, 0.25), (0.125, 0.125)),
            moving=(0.005, 0.01),
            scope="flap",
            flap=(0.005, 0.01),
            note="front leg",
        ),
        S(
            "valley",
            ((0, 0.25), (0.125, 0.375)),
            moving=(0.005, 0.49),
            scope="flap",
            flap=(0.005, 0.49),
            note="front leg",
        ),
    ]


def _sides(s: float) -> list[S]:
    """The long sides in along y = s and y = ½ − s (back-layer body points: their own
    images), through every layer."""
    return [
        S("valley", ((0.6, s), (0.9, s)), moving=(0.75, 0.01), note="side to centre"),
        S("valley", ((0.6, 0.5 - s), (0.9, 0.5 - s)), moving=(0.75, 0.49), note="side to centre"),
    ]


def _back_legs(s: float, c: float) -> list[S]:
    """The side strips' back ends folded outward along (c, 2s)–(1, s) and its mirror image.

    The strip at y < ¼ is two separate layers (the card's raw edges y = 0 and y = 1 meet
    the centre at y = 2s); its paper point (x, 1 − s) of the front half's layer lies at
    (x, s) and (x, 1) at (x, 2s). Moving the inner of the two layers, the outer is in its
    way and folds with it, so both go together. The strip at y > ¼ is one folded flap (the
    card's fold y = ½ at its centre edge y = ½ − 2s)."""
    return [
        S(
            "valley",
            ((c, 1), (1, 1 - s)),
            moving=(0.99, 0.995),
            scope="flap",
            flap=(0.99, 0.995),
            note="back leg",
        ),
        S(
            "valley",
            ((c, 0.5), (1, 0.5 - s)),
            moving=(0.99, 0.495),
            scope="flap",
            flap=(0.99, 0.495),
            note="back leg",
        ),
    ]


def _spring(b: float) -> list[S]:
    """The pleat: the back end forward at x = ¾ (its edge reaches the head's base x = ½),
    then that flap alone folded back on itself at x = b (its part in front of x = b,
    paper x > 3/2 − b, goes back towards x = ¾): a Z seen from the side."""
    return [
        S("valley", ((0.75, 0.2), (0.75, 0.3)), moving=(0.99, 0.25), note="spring: back end up"),
        S(
            "valley",
            ((b, 0.2), (b, 0.3)),
            moving=(0.99, 0.25),
            scope="flap",
            flap=(0.99, 0.25),
            note="spring: fold back",
        ),
    ]


def program(p: Setting) -> list[S]:
    s = float(p["sides"])
    steps = [IN_HALF, *PRECREASES, WATERBOMB, *_front_legs(), *_sides(s)]
    if p["back_legs"] != "none":
        steps += _back_legs(s, float(p["back_legs"]))
    return [*steps, *_spring(float(p["spring"]))]


CATEGORY = Category(
    name="jumping_frog",
    tier="intermediate",
    title="Jumping frog",
    nouns=("jumping frog", "leaping frog", "hopping frog"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "sides",
            (0.125, 0.115, 0.105, 0.095),
            words={
                0.115: "with the sides folded almost to the centre",
                0.105: "with a gap between the side folds",
                0.095: "with a wide gap between the side folds",
            },
            doc="distance of the side folds from the long edges (⅛: the edges meet)",
        ),
        Param(
            "spring",
            (0.625, 0.6),
            words={0.6: "with a deep spring"},
            doc="where the spring's second fold is (⅝: the flap folded back at its middle)",
        ),
        Param(
            "back_legs",
            (0.75, 0.7),
            ood=("none",),
            words={0.7: "with long back legs", "none": "without back legs"},
            doc="start of the back legs' hinge on the centre line (none: not folded)",
        ),
    ),
    program=program,
    ood_doc=(
        "back_legs = none (the back legs left unfolded: two folds less than every training "
        "frog) is held out."
    ),
)
