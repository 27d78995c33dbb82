"""Fortune teller (cootie catcher; simple tier): blintz, turn over, blintz again.

Source: the traditional fortune teller (models.md S10): precrease both diagonals; valley
the four corners to the centre (blintz); turn over; valley the four corners of the smaller
square to the centre again (through two layers each); precrease the small square's two
book folds. 13 steps, ops Pc, V, TO. The diagrams end by pushing the four square flaps
together and the fingers into the pockets (every crease part-way at once; Level-0's partial
angles open one fold at a time, docs/ops.md), so the target is the flat-folded model before
that 3-D step.

Parameters: ``inset1`` — how far short of the centre the first blintz brings the corners
(the crease x + y = 1/2 − inset1 at corner (0, 0); 0 in the reference); ``inset2`` — the
same for the second blintz (the crease x = 1/4 − inset2 at the left; 0 in the reference);
``book`` — whether the book folds are precreased (the reference does; without them the
model is one step from a flat "salt cellar"). OOD: a structural holdout, stated in
``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def program(p: Setting) -> list[S]:
    c = 0.5 - float(p["inset1"])  # first blintz creases: x + y = c at corner (0, 0), ...
    a = 0.25 - float(p["inset2"])  # second blintz creases: x = a, x = 1 - a, y = a, y = 1 - a
    b = 1 - a
    steps = [
        S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
        S("precrease", ((0, 1), (1, 0)), moving=(1, 1)),
        S("valley", ((1 - c, 0), (1, c)), moving=(1, 0)),
        S("valley", ((1, 1 - c), (1 - c, 1)), moving=(1, 1)),
        S("valley", ((c, 1), (0, 1 - c)), moving=(0, 1)),
        S("valley", ((0, c), (c, 0)), moving=(0, 0)),
        S("turn_over"),
        # The second blintz lines, by paper points of the uncovered centre of the sheet.
        S("valley", ((a, 0.3), (a, 0.7)), moving=(0.5 * a, 0.5)),
        S("valley", ((0.3, b), (0.7, b)), moving=(0.5, 0.5 * (1 + b))),
        S("valley", ((b, 0.7), (b, 0.3)), moving=(0.5 * (1 + b), 0.5)),
        S("valley", ((0.7, a), (0.3, a)), moving=(0.5, 0.5 * a)),
    ]
    if p["book"]:
        steps += [
            S("precrease", ((0.5, 0.3), (0.5, 0.7)), moving=(0.6, 0.5)),
            S("precrease", ((0.3, 0.5), (0.7, 0.5)), moving=(0.5, 0.6)),
        ]
    return steps


CATEGORY = Category(
    name="fortune_teller",
    tier="simple",
    title="Fortune teller",
    nouns=("fortune teller", "cootie catcher", "salt cellar"),
    source=__doc__ or "",
    final="3d",
    params=(
        Param(
            "inset1",
            (0.0, 0.03, 0.06, 0.09),
            words={
                0.03: "with the corners folded a little short of the centre",
                0.06: "with the corners folded short of the centre",
                0.09: "with the corners folded well short of the centre",
            },
        ),
        Param(
            "inset2",
            (0.0, 0.02, 0.04, 0.06),
            words={
                0.02: "with slightly short inner flaps",
                0.04: "with short inner flaps",
                0.06: "with very short inner flaps",
            },
        ),
        Param("book", (True, False), words={False: "without the book folds"}),
    ),
    program=program,
    ood_doc=(
        "the corners folded to the centre without the book folds (book = no with inset1 = 0):"
        " each is seen in training, never together."
    ),
    ood_combos=({"book": False, "inset1": 0.0},),
)
