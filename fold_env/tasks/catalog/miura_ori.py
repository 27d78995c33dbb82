"""Miura-ori (intermediate tier): a parallelogram map fold, pleated, zig-zag creased, collapsed.

Source: the Miura-ori tessellation (models.md I9) folded the way it is folded by hand:
precrease the ny − 1 horizontal lines y = j/ny and pleat them (an accordion, one collapse);
through the pleated stack precrease each zig-zag line once — a single straight line in the
stack lands on every layer as the mirrored zig-zag, line i through paper points
(i/nx + s·(j mod 2), j/ny); then collapse every crease at once into the Miura-ori. Final
labels follow models.md's verified rule: zig-zag line i is M if i is odd, else V; the
horizontal segment k of line j (between its zig-zag vertices) is M iff k + j + 1 is odd
(the "obvious" alternation with k + j has no flat state). Ops: Pc, collapse (pleat),
Pc through all layers, collapse. Flat (the Miura-ori is rigidly foldable with one degree
of freedom; Level-0 checks the flat-folded end state).

Parameters: ``nx``, ``ny`` — the numbers of cell columns and rows; ``shear`` — the zig-zag
offset s as a fraction of the column width (s = shear / nx). OOD: five columns (a
structural extrapolation: more zig-zag lines than any training instance has).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def program(p: Setting) -> list[S]:
    nx, ny, shear = int(p["nx"]), int(p["ny"]), float(p["shear"])
    s = shear / nx
    h = 1.0 / ny

    def zx(i: int, j: int) -> float:  # x of zig-zag line i on horizontal line j
        return i / nx + s * (j % 2)

    steps = [
        S("precrease", ((0, j * h), (1, j * h)), moving=(0.5, 1), note="horizontal")
        for j in range(1, ny)
    ]
    pleat = tuple(((0, j * h), (1, j * h), "V" if j % 2 else "M") for j in range(1, ny))
    hold = (0.3 / nx, 0.5 * h)  # in the bottom-left cell
    steps.append(S("collapse", creases=pleat, hold=hold, note="accordion pleat"))
    # One straight line through the pleated stack is the whole zig-zag line in the sheet.
    steps += [
        S("precrease", ((zx(i, 0), 0), (zx(i, 1), h)), moving=(0, 0.5 * h), note="zig-zag")
        for i in range(1, nx)
    ]
    creases = []
    for i in range(1, nx):
        label = "M" if i % 2 else "V"
        creases += [((zx(i, j), j * h), (zx(i, j + 1), (j + 1) * h), label) for j in range(ny)]
    for j in range(1, ny):
        xs = [0.0, *(zx(i, j) for i in range(1, nx)), 1.0]
        creases += [
            ((xs[k], j * h), (xs[k + 1], j * h), "M" if (k + j + 1) % 2 else "V") for k in range(nx)
        ]
    steps.append(S("collapse", creases=tuple(creases), hold=hold, note="Miura-ori"))
    return steps


CATEGORY = Category(
    name="miura_ori",
    tier="intermediate",
    title="Miura-ori",
    nouns=("Miura-ori", "Miura fold", "map fold"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "nx",
            (2, 3, 4),
            ood=(5,),
            words={
                2: "two columns wide",
                3: "three columns wide",
                4: "four columns wide",
                5: "five columns wide",
            },
            doc="cell columns (nx − 1 zig-zag lines)",
        ),
        Param(
            "ny",
            (3, 4),
            words={3: "with three rows", 4: "with four rows"},
            doc="cell rows (ny − 1 horizontal lines)",
        ),
        Param(
            "shear",
            (0.25, 0.4, 0.55),
            words={0.25: "with a gentle zig-zag", 0.55: "with a steep zig-zag"},
            doc="zig-zag offset as a fraction of the column width",
        ),
    ),
    program=program,
    ood_doc="nx = 5 (five columns: more zig-zag lines than in training) is held out.",
)
