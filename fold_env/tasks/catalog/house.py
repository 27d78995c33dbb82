"""House (simple tier): folded in half, a cupboard, both doors squashed into a roof.

Source: the traditional house (models.md S8): valley the top edge down to the bottom edge
(y = h); precrease the centre line x = 1/2 through both layers; valley the left and right
edges in to x = d and x = 1 − d (cupboard doors, both layers); squash each door: lift it,
open its pocket and flatten it so its top fold forms the roof. 6 steps in the diagrams,
ops V, Pc, Sq; flat.

Each squash is a ``collapse`` on precreased creases (Level-0's compound folds never make
a crease the paper does not have), so the program first precreases what the squash needs,
as the diagrams' "fold and unfold" does: the door's top corner is folded down along the
roof line through both of its layers and unfolded (paper creases (d, h)–(0, h − d) and
(d, h)–(0, h + d)); the squash then folds those two valleys, unfolds the door's lower hinge
(d, 0)–(d, h) and the old top fold (0, h)–(d, h), and keeps the upper hinge (a mountain).
8 steps, ops V, Pc, collapse. The crease pattern has the reference's creases (every M/V
crease equal) plus, as flat creases (F), the door hinge and top fold the squash unfolded,
which the reference drew as uncreased.

Parameters: ``door`` — the cupboard doors' width d (1/4 in the reference, the doors
meeting at the centre; narrower doors leave a gap and a lower roof); ``fold`` — the height
h of the first fold (1/2 in the reference; lower or higher makes the two layers of the
house unequal); ``centre`` — whether the centre line is precreased (the reference does).
OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def _squash(d: float, h: float, edge: float) -> list[S]:
    """Precrease and squash the door whose hinge is x = d at the sheet's edge x = ``edge``
    (0 or 1): paper points are mirrored in x = 1/2 for the right door."""

    def x(v: float) -> float:
        return v if edge == 0 else 1 - v

    seed = (x(d / 5), h - d / 10)  # in the door's lower layer, inside the roof corner
    return [
        S("precrease", ((x(0), h - d), (x(d), h)), moving=seed, scope="flap", flap=seed),
        S(
            "collapse",
            creases=(
                ((x(0), h - d), (x(d), h), "V"),
                ((x(0), h + d), (x(d), h), "V"),
                ((x(d), 0), (x(d), h), "F"),
                ((x(0), h), (x(d), h), "F"),
            ),
            hold=(0.6, h / 2),  # the back layer's middle, off the centre crease
        ),
    ]


def program(p: Setting) -> list[S]:
    d, h = float(p["door"]), float(p["fold"])
    steps = [S("valley", ((0, h), (1, h)), moving=(0.5, 1))]
    if p["centre"]:
        steps.append(S("precrease", ((0.5, 0), (0.5, h)), moving=(0.8, h / 2)))
    steps += [
        S("valley", ((d, 0), (d, h)), moving=(d / 2, h / 2)),
        S("valley", ((1 - d, 0), (1 - d, h)), moving=(1 - d / 2, h / 2)),
        *_squash(d, h, 0),
        *_squash(d, h, 1),
    ]
    return steps


CATEGORY = Category(
    name="house",
    tier="simple",
    title="House",
    nouns=("house", "paper house", "cottage"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "door",
            (0.25, 0.175, 0.2, 0.225, 0.15),
            words={
                0.175: "with narrow walls",
                0.2: "with fairly narrow walls",
                0.225: "with slightly narrow walls",
                0.15: "with very narrow walls",
            },
        ),
        Param(
            "fold",
            (0.5, 0.45, 0.55, 0.4),
            words={0.45: "a low house", 0.55: "a tall house", 0.4: "a very low house"},
        ),
        Param("centre", (True,), ood=(False,), words={False: "without the centre crease"}),
    ),
    program=program,
    ood_doc=(
        "centre = no (no centre precrease: a crease less than every training house) is held out."
    ),
)
