"""Square twist (intermediate tier): Hull's classic twist on a precreased grid, one collapse.

Source: the square twist tessellation unit (models.md I8, Hull's classic form): precrease
the grid lines through the twist and the four lines of the central diamond, then collapse
all twelve creases at once (the twist). With the twist centred and half-diagonal r = 1/4
the precreases are exactly the 4×4 grid and the diamond of the diagram, and the collapse
gives models.md's verified CP: the diamond (½,¼),(¾,½),(½,¾),(¼,½) all V; from each
diamond corner a radial ray along the grid line to the edge, V; and a tangential ray, M
(each corner vertex V,V,V,M). Ops: Pc ×8, collapse (compound, on precreased lines only).
Flat; the twist is not rigidly foldable, which Level-0 does not need (it checks the flat
state only).

Parameters: ``r`` — the diamond's half-diagonal (pleat width); ``centre`` — the twist's
centre shifted along the edges (the pleats stay axis-parallel, the twist stays at 45°: the
off-45° twists with axis-parallel pleats are the unfoldable "bad twists" of models.md);
``side`` — the twist folded towards the front (diamond V) or the back (every label
swapped). OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list``
prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

#: Centre offsets (dx, dy) from the middle of the square.
CENTRES = {"middle": (0.0, 0.0), "right": (0.05, 0.0), "corner": (0.05, 0.05)}


def program(p: Setting) -> list[S]:
    r = float(p["r"])
    dx, dy = CENTRES[str(p["centre"])]
    cx, cy = 0.5 + dx, 0.5 + dy
    e, n, w, s = (cx + r, cy), (cx, cy + r), (cx - r, cy), (cx, cy - r)
    v, m = ("V", "M") if p["side"] == "front" else ("M", "V")
    # A finer grid (as diagrams that start from a precreased 8x8 grid): the half lines
    # between the twist's grid lines, precreased first; they stay flat in the twist.
    fine = [
        *(
            S("precrease", ((x, 0), (x, 1)), moving=(1, 0.5), note="fine grid")
            for x in (cx - r / 2, cx + r / 2)
        ),
        *(
            S("precrease", ((0, y), (1, y)), moving=(0.5, 1), note="fine grid")
            for y in (cy - r / 2, cy + r / 2)
        ),
    ]
    steps = [
        *(fine if p["grid"] == "fine" else []),
        # The grid lines the twist runs on (the 4×4 grid when centred with r = 1/4).
        *(
            S("precrease", ((x, 0), (x, 1)), moving=(1, 0.5), note="grid")
            for x in (cx - r, cx, cx + r)
        ),
        *(
            S("precrease", ((0, y), (1, y)), moving=(0.5, 1), note="grid")
            for y in (cy - r, cy, cy + r)
        ),
        # The diamond's four lines (each runs across the sheet).
        S("precrease", (s, e), moving=(1, 0), note="diamond"),
        S("precrease", (e, n), moving=(1, 1), note="diamond"),
        S("precrease", (n, w), moving=(0, 1), note="diamond"),
        S("precrease", (w, s), moving=(0, 0), note="diamond"),
    ]
    creases = (
        (s, e, v),
        (e, n, v),
        (n, w, v),
        (w, s, v),  # the diamond
        (e, (1, cy), v),
        (n, (cx, 1), v),
        (w, (0, cy), v),
        (s, (cx, 0), v),  # radial rays
        (e, (cx + r, 1), m),
        (n, (0, cy + r), m),
        (w, (cx - r, 0), m),
        (s, (1, cy - r), m),
    )
    hold = (cx + 0.3 * r, cy + 0.1 * r)  # inside the central diamond, off the grid lines
    return [*steps, S("collapse", creases=creases, hold=hold, note="twist")]


CATEGORY = Category(
    name="square_twist",
    tier="intermediate",
    title="Square twist",
    nouns=("square twist", "twist fold", "single square twist"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "r",
            (0.25, 0.2, 0.3, 0.15),
            words={
                0.2: "with narrow pleats",
                0.3: "with wide pleats",
                0.15: "with very narrow pleats",
            },
            doc="half-diagonal of the central diamond (= pleat width)",
        ),
        Param(
            "centre",
            ("middle", "right", "corner"),
            words={"right": "off centre", "corner": "towards a corner"},
        ),
        Param(
            "side",
            ("front", "back"),
            words={"back": "twisted towards the back"},
        ),
        Param(
            "grid",
            ("twist",),
            ood=("fine",),
            words={"fine": "on a finer precreased grid"},
            doc="precrease only the twist's grid lines, or also the half lines between them",
        ),
    ),
    program=program,
    ood_doc=(
        "grid = fine (the half lines between the grid lines precreased too: a crease "
        "structure with four more lines than every training twist) is held out. The centre "
        "offsets and the twist's side do not change the crease structure (side swaps only "
        "the labels), so neither can be a structural holdout."
    ),
)
