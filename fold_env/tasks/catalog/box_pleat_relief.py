"""Box-pleated relief (intermediate tier): a plaid of pleats on the 8×8 box-pleating grid.

Source: box pleating (models.md I10): every crease on a grid line x, y = k/8, the grid
lines precreased, then collapsed at once. This generator draws the relief from pleats
of one grid unit (1/8): vertical pleats (columns) and horizontal pleats (rows) crossing
each other, singly, in pairs facing each other (a box pleat: two pleats whose hidden
strips face, leaving a raised panel between them) or in parallel. Crease assignment, by
construction: a pleat ``l`` at k is V on x = k/8 and M on x = (k+1)/8 (``r``: the mirror,
M then V); its strip between the two lines is turned over in the folded relief, so every
crease crossing that strip has the opposite sense there (the rows' creases change sense
in the columns' strips; the columns keep theirs: folding a row turns whole layers over,
which does not change the sense of a crease as the front of the sheet sees it). Every
crossing is a degree-4 vertex with right angles, three of one sense and one of the
other. Ops: Pc (the grid lines used), one collapse. Flat.

Kept small on purpose (the brief: verify quickly): the pleat crossings need no 45°
gadgets; the swivel/sink gadgets of pixel reliefs (Ku's flippable pixels) are not
modelled here.

Parameters: ``columns`` and ``rows`` — which pleat layout runs each way (``single``, a
``box`` pleat, a ``double`` pair of parallel pleats; OOD rows: ``triple``, three parallel
pleats); ``rows_dir`` — the rows' pleats facing one way or the other (the box pleat
raised or sunk).
"""

from __future__ import annotations

from itertools import pairwise

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting

N = 8  # grid divisions
#: Pleat layouts: (grid index k, direction) for pleats between k/8 and (k+1)/8.
LAYOUTS: dict[str, tuple[tuple[int, str], ...]] = {
    "single": ((3, "l"),),
    "box": ((2, "r"), (5, "l")),
    "double": ((1, "l"), (5, "l")),
    "triple": ((1, "l"), (3, "l"), (5, "l")),
}


def _flip(d: str) -> str:
    return "r" if d == "l" else "l"


def _lines(pleats: tuple[tuple[int, str], ...]) -> dict[int, str]:
    """Grid index → sense (V/M) of the pleat lines of one direction."""
    out: dict[int, str] = {}
    for k, d in pleats:
        out[k] = "V" if d == "l" else "M"
        out[k + 1] = "M" if d == "l" else "V"
    return out


def program(p: Setting) -> list[S]:
    cols = LAYOUTS[str(p["columns"])]
    rows = tuple((k, d if p["rows_dir"] == "l" else _flip(d)) for k, d in LAYOUTS[str(p["rows"])])
    xs, ys = _lines(cols), _lines(rows)
    steps = [
        *(
            S("precrease", ((k / N, 0), (k / N, 1)), moving=(1, 0.5), note="grid")
            for k in sorted(xs)
        ),
        *(
            S("precrease", ((0, k / N), (1, k / N)), moving=(0.5, 1), note="grid")
            for k in sorted(ys)
        ),
    ]
    creases: list[tuple[tuple[float, float], tuple[float, float], str]] = []
    # Columns: whole lines, one sense each.
    creases += [((k / N, 0), (k / N, 1), z) for k, z in xs.items()]
    # Rows: split at the column lines; the sense flips inside each column pleat's strip.
    strips = {k for k, _ in cols}  # the strip [k/8, (k+1)/8] of each column pleat
    cuts = [0, *sorted(xs), N]
    for k, z in ys.items():
        for a, b in pairwise(cuts):
            flipped = a in strips and b == a + 1
            zz = ("M" if z == "V" else "V") if flipped else z
            creases.append(((a / N, k / N), (b / N, k / N), zz))
    hold = (0.3 / N, 0.3 / N)  # the corner cell at (0, 0): outside every pleat
    return [*steps, S("collapse", creases=tuple(creases), hold=hold, note="collapse")]


CATEGORY = Category(
    name="box_pleat_relief",
    tier="intermediate",
    title="Box-pleated relief",
    nouns=("box-pleated relief", "pleated relief", "box pleat tessellation"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "columns",
            ("single", "box", "double"),
            words={
                "single": "with one vertical pleat",
                "box": "with a vertical box pleat",
                "double": "with two vertical pleats",
            },
        ),
        Param(
            "rows",
            ("single", "box", "double"),
            ood=("triple",),
            words={
                "single": "crossed by one horizontal pleat",
                "box": "crossed by a horizontal box pleat",
                "double": "crossed by two horizontal pleats",
                "triple": "crossed by three horizontal pleats",
            },
        ),
        Param("rows_dir", ("l", "r"), words={"r": "the horizontal pleats facing down"}),
    ),
    program=program,
    ood_doc="rows = triple (three parallel horizontal pleats, a structural extrapolation) is "
    "held out.",
)
