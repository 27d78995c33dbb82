"""Pinwheel (simple tier): a double cupboard whose four hidden corners are squashed out.

Source: the traditional pinwheel (models.md S9; the crease pattern of the ORIPA
"Pinwheel"): cupboard-fold the left and right edges to x = q and x = 1 − q and unfold;
cupboard-fold the bottom and top edges to y = q and y = 1 − q and keep them; pull each
hidden corner out and squash it flat, the four arms in rotational (windmill) order; flat.

Compound folds in Level-0 only change precreased creases, so the program precreases
what the squashes need while each strip is folded over (as the diagrams' "fold the corner
in and unfold"): each corner's diagonal and the matching line on the strip under it are
one precrease through both layers of the folded strip. Squashes: the two corners of one
side cannot be squashed one at a time here — the side's door hinge (x = q between the two
inner-square corners) must fold together with both corners' squash creases or the paper
does not close (Kawasaki fails at the inner-square corner) — so the program squashes the
left pair, then the right pair, each one ``collapse`` (a "double squash", as diagrams that
pull out both corners of a side at once). Ops V, Pc, collapse. The crease pattern has
every M/V crease of the reference; the strip folds the squashes unfolded, and the
precreased outer halves of the x-strip lines, remain as flat creases (F), which the
reference drew as uncreased.

Parameters: ``strip`` — the cupboard width q (1/4 in the reference; the corner squares
are q × q, the arms' size follows, and below 1/4 a window opens in the middle; wider than 1/4 the top and bottom strips overlap
and the double squash has no layer order); ``book`` — whether both
book folds (the centre lines) are precreased first, as many diagrams start; ``diagonals``
— whether both diagonals are precreased first (guide creases for the squashes). 6 × 2 × 2 =
24 settings; OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list``
prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def _strip_precrease(
    hinge: tuple[tuple[float, float], tuple[float, float]],
    outside: tuple[float, float],
    line: tuple[tuple[float, float], tuple[float, float]],
    seed: tuple[float, float],
    keep: bool,
) -> list[S]:
    """Fold the strip beyond ``hinge`` over (``outside`` is a paper point of the strip),
    precrease ``line`` (paper points on the sheet under the strip) through both layers of
    the corner holding paper point ``seed``, and fold the strip back unless ``keep``."""
    steps = [
        S("valley", hinge, moving=outside),
        S("precrease", line, moving=seed),
    ]
    if not keep:
        steps.append(S("valley", hinge, moving=outside, scope="flap", flap=outside))
    return steps


def program(p: Setting) -> list[S]:
    q = float(p["strip"])
    r = 1 - q
    e = 0.2 * q  # seeds well inside each precreased corner triangle
    steps: list[S] = []
    if p["book"]:
        steps += [
            S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
            S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
        ]
    if p["diagonals"]:
        steps += [
            S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
            S("precrease", ((0, 1), (1, 0)), moving=(1, 1)),
        ]
    # Right strip over: corner (1,0)'s diagonal lies on the bottom strip's line from
    # (1 − 2q, 0) to (1 − q, q); left strip over: corner (0,1)'s on (2q, 1)–(q, 1 − q).
    steps += _strip_precrease(
        ((r, 0), (r, 1)), (1 - q / 2, 0.45), ((1 - 2 * q, 0), (r, q)), (r - e, e / 4), False
    )
    steps += _strip_precrease(
        ((q, 0), (q, 1)), (q / 2, 0.45), ((2 * q, 1), (q, r)), (q + e, 1 - e / 4), False
    )
    # Bottom strip up (kept): corner (0,0)'s diagonal on (0, 2q)–(q, q); top strip down
    # (kept): corner (1,1)'s on (1, 1 − 2q)–(1 − q, 1 − q).
    steps += _strip_precrease(
        ((0, q), (1, q)), (0.45, q / 2), ((0, 2 * q), (q, q)), (e / 4, q + e), True
    )
    steps += _strip_precrease(
        ((0, r), (1, r)), (0.45, 1 - q / 2), ((1, 1 - 2 * q), (r, r)), (1 - e / 4, r - e), True
    )
    left = (
        ((0, 0), (q, q), "V"),
        ((0, 2 * q), (q, q), "M"),
        ((0, q), (q, q), "F"),
        ((q, q), (q, r), "V"),
        ((0, 1), (q, r), "V"),
        ((2 * q, 1), (q, r), "M"),
        ((0, r), (q, r), "F"),
    )
    right = (
        ((1, 1), (r, r), "V"),
        ((1, 1 - 2 * q), (r, r), "M"),
        ((1, r), (r, r), "F"),
        ((r, q), (r, r), "V"),
        ((1, 0), (r, q), "V"),
        ((1 - 2 * q, 0), (r, q), "M"),
        ((1, q), (r, q), "F"),
    )
    hold = (0.5 + 0.1 * q, 0.5 + 0.05 * q)  # inside the centre square, off every crease
    steps += [S("collapse", creases=left, hold=hold), S("collapse", creases=right, hold=hold)]
    return steps


CATEGORY = Category(
    name="pinwheel",
    tier="simple",
    title="Pinwheel",
    nouns=("pinwheel", "windmill", "paper windmill"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "strip",
            (0.25, 0.2, 0.22, 0.23, 0.24, 0.18),
            words={
                0.2: "with an open centre",
                0.22: "with a small open centre",
                0.23: "with a very small open centre",
                0.24: "with a tiny open centre",
                0.18: "with a wide open centre",
            },
        ),
        Param("book", (False, True), words={True: "starting from the book folds"}),
        Param("diagonals", (False, True), words={True: "with the diagonals precreased"}),
    ),
    program=program,
    ood_doc=(
        "both precrease sets before the collapse (book = yes with diagonals = yes): each is "
        "seen in training alone, never together."
    ),
    ood_combos=({"book": True, "diagonals": True},),
)
