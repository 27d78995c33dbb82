"""Sailboat (intermediate tier): the diagonal-fold sailboat — a sail, a mast, a hull band.

Source: the traditional children's sailboat folded from the diagonal ("triangle") base:
valley the square in half along the diagonal (0,1)–(1,0), corner (0,0) onto (1,1), so the
right angle (1,1) is the top of the sail and the folded long edge is the waterline. Then
the sail: valley the left part of the triangle (both layers — they are joined along the
long edge, so no single layer can move) over along a line from the top point to the
waterline: along the mast (the altitude, the sail a right triangle) or on a line offset
from it (a raked mast, the sail's two tips apart). Then the hull: valley the bottom band
of every layer up along a line parallel to the waterline; its ends stick out past the
sail's sides (a flared hull, as in the diagram) or, optionally, are mountain folded
behind flush with them. Ops: V ×2–3, M ×0–2, flat throughout (the final form is flat).

Not Flat-Folder's Sailboat (``tests/fixtures/flat-folder/001_traditional_Sailboat.fold``):
that one is folded from a four-layer quarter square with a squash, reverse folds and a
rabbit-ear jib, and no step program for it was derived in this task's time box; this
category therefore has no reference crease pattern (see the report).

Parameters: ``hull`` — the hull band's height (distance of its fold line from the
waterline); ``sail`` — ``full`` (no sail fold), ``mast`` (folded on the altitude) or
``raked`` (folded on a line from the top point to a waterline point 0.1 off the mast);
``ends`` — ``flared`` (the band's ends stick out) or ``flush`` (folded behind along the
sail's sides). OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list``
prints it).
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

R2 = float(np.sqrt(2))
BOW = 0.01  # how far beyond the sail's side the square ends are folded (x − y units)


def program(p: Setting) -> list[S]:
    hull, sail, ends = float(p["hull"]), str(p["sail"]), str(p["ends"])
    steps = [S("valley", ((0, 1), (1, 0)), moving=(0, 0), note="fold in half on the diagonal")]
    # The triangle lies on paper's (1,1) half (x + y ≥ 1), whose points are their own images.
    if sail != "full":
        # The waterline point the sail fold reaches: the long edge's middle (½, ½), or 0.1
        # along it towards (1, 0) for the raked mast.
        off = 0.0 if sail == "mast" else 0.1 / R2
        foot = (0.5 + off, 0.5 - off)
        steps.append(
            S(
                "valley",
                ((1, 1), foot),
                moving=(0.2, 0.95),
                note="sail over on the mast" if sail == "mast" else "sail over, raked",
            )
        )
    # The hull fold x + y = 1 + h·√2 (h = the band's height above the waterline): two of its
    # points on the still-unmoved right part of the (1,1) half; the band holds (½+ε, ½+ε).
    c = 1 + hull * R2
    a = (c / 2 + 0.05, c / 2 - 0.05)
    b = (min(0.98, c - 0.02), c - min(0.98, c - 0.02))
    steps.append(S("valley", (a, b), moving=(0.55, 0.47), note="hull band up"))
    if ends == "square":
        # The band's ends stick out past the sail's sides; square them off: mountain the
        # right end behind on the line x − y = 2 − c + BOW, perpendicular to the waterline
        # just beyond the point where the band's fold meets the sail's side x = 1 (the band
        # maps to itself across it, so the end stays inside the hull, and no sail layer is
        # cut). BOW > 0 keeps the line off that vertex, where Level-0's layer bookkeeping
        # failed for one symmetric variant (an internal "stacking of a rigid part changed"
        # for hull 0.11, mast sail, rot270). The line's points are band points: the band's
        # fold keeps x − y, so paper (1 − u, 1 − u − e) lies on it folded.
        e = 2 - c + BOW
        m = (c - 1 - BOW) / 2  # u ≤ m keeps the point on the band's paper (x + y ≥ 1)
        p1, p2 = (1 - 0.25 * m, 1 - 0.25 * m - e), (1 - 0.75 * m, 1 - 0.75 * m - e)
        bow = (0.995, c - 1.05)  # x − y > e: on the end's side
        steps.append(S("mountain", (p1, p2), moving=bow, note="square the bow"))
        if sail == "full":  # the left end too (a folded sail's edge already ends the band)
            steps.append(
                S(
                    "mountain",
                    ((p1[1], p1[0]), (p2[1], p2[0])),
                    moving=(bow[1], bow[0]),
                    note="square the stern",
                )
            )
    # Stand the boat up: the waterline (direction (1, −1)) horizontal, the sail above it.
    steps.append(S("rotate", angle=45.0, note="waterline horizontal"))
    return steps


CATEGORY = Category(
    name="sailboat",
    tier="intermediate",
    title="Sailboat",
    nouns=("sailboat", "sailing boat", "yacht"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "hull",
            (0.07, 0.09, 0.11, 0.13, 0.16),
            words={
                0.07: "with a low hull",
                0.11: "with a tall hull",
                0.13: "with a very tall hull",
                0.16: "with a very deep hull",
            },
            doc="height of the hull band above the waterline",
        ),
        Param(
            "sail",
            ("mast", "raked", "full"),
            words={"raked": "with a raked mast", "full": "with a full triangular sail"},
        ),
        Param("ends", ("flared", "square"), words={"square": "with square hull ends"}),
    ),
    program=program,
    ood_doc=(
        "a full triangular sail with square hull ends (sail = full with ends = square): "
        "each is seen in training, never together."
    ),
    ood_combos=({"sail": "full", "ends": "square"},),
)
