"""Masu box (intermediate tier), flat stage: the blintzed, precreased blank before the walls.

Source: the traditional masu box (models.md I6). Precrease the diagonals and the book
folds (midlines); blintz (valley the four corners to the centre); fold two opposite sides
of the blintzed square to the centre line and unfold, then the other two (precreases
through all layers: these are the walls' lines); unfold two opposite blintz flaps. Ops:
Pc, V ×4, Pc ×4, collapse (the unfolding of two flaps, a compound move on folded creases).

Modelled flat, stated plainly: the remaining steps raise the walls (the wall and corner
creases go to 90° and the 45° corner creases to partial angles) and fold the flaps over
the walls into the bottom — 3-D assembly, which Level-0 (flat states only, no partial
angles) cannot represent. The target is the flat blank the box is raised from.

Parameters: ``wall`` — how far from the blintzed square's centre line the wall lines run
(¼ of the sheet = the sides folded to the centre, as in the diagram; other values make a
deeper or shallower box); ``diagonals`` and ``book`` — whether the first precreases
(diagonals, midlines) are made; ``unfold`` — whether two opposite blintz flaps are
unfolded at the end. OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks
list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

# Blintz: each corner to the centre along the line joining the adjacent edge midpoints.
BLINTZ = (
    S("valley", ((0.5, 0), (0, 0.5)), moving=(0, 0), note="blintz"),
    S("valley", ((0.5, 0), (1, 0.5)), moving=(1, 0), note="blintz"),
    S("valley", ((1, 0.5), (0.5, 1)), moving=(1, 1), note="blintz"),
    S("valley", ((0.5, 1), (0, 0.5)), moving=(0, 1), note="blintz"),
)


def program(p: Setting) -> list[S]:
    c = float(p["wall"])
    steps: list[S] = []
    if p["diagonals"]:
        steps += [
            S("precrease", ((0, 0), (1, 1)), moving=(1, 0), note="diagonal"),
            S("precrease", ((0, 1), (1, 0)), moving=(1, 1), note="diagonal"),
        ]
    if p["book"]:
        steps += [
            S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1), note="book fold"),
            S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5), note="book fold"),
        ]
    steps += BLINTZ
    # Wall lines x − y = ±c and x + y = 1 ± c, through all layers. The points named are
    # on the sheet's middle layer (the blintzed square under the flaps), which stays put.
    walls = [
        ((0.5, 0.5 - c), (0.5 + c, 0.5), (1, 0)),  # x − y = c, the side at (1, 0) moves
        ((0.5 - c, 0.5), (0.5, 0.5 + c), (0, 1)),  # x − y = −c
        ((0.5, 0.5 - c), (0.5 - c, 0.5), (0, 0)),  # x + y = 1 − c
        ((0.5 + c, 0.5), (0.5, 0.5 + c), (1, 1)),  # x + y = 1 + c
    ]
    steps += [S("precrease", (a, b), moving=m, note="wall") for a, b, m in walls]
    if p["unfold"]:
        steps.append(
            S(
                "collapse",
                creases=(((0.5, 0), (0, 0.5), "F"), ((1, 0.5), (0.5, 1), "F")),
                hold=(0.47, 0.43),
                note="unfold two opposite flaps",
            )
        )
    return steps


CATEGORY = Category(
    name="masu_box",
    tier="intermediate",
    title="Masu box (flat blank)",
    nouns=("masu box", "box", "masu"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "wall",
            (0.25, 0.2, 0.3, 0.15),
            words={0.2: "with low walls", 0.3: "with high walls", 0.15: "with very low walls"},
            doc="distance of the wall lines from the centre lines (¼: sides to the centre)",
        ),
        Param("diagonals", (True, False), words={False: "without the diagonal precreases"}),
        Param("book", (True, False), words={False: "without the book-fold precreases"}),
        Param("unfold", (True, False), words={False: "with all four flaps still folded in"}),
    ),
    program=program,
    ood_doc=(
        "a box without any of the first precreases (diagonals = no with book = no): each is "
        "left out alone in training, never both."
    ),
    ood_combos=({"diagonals": False, "book": False},),
)
