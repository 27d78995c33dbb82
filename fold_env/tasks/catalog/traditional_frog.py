"""Traditional frog (complex tier): the frog base, then narrowing folds of its flaps.

Source: the traditional frog of models.md C2, as far as it is exact in Level-0 today. The
frog base (models.md §1b, reproduced crease for crease): precrease diagonals, midlines and
the 8 squash rays, collapse the preliminary base, squash the four flaps, precrease the
petal lines, petal fold the four flaps (``_bases.frog_base_program``). Then the kite
flaps are narrowed: a valley fold of the front flap's edge from the corner point towards
the centre line, optionally a second front edge (valley) and a back edge
(mountain folds, seen from the front). Ops: Pc, collapse (preliminary base, 4 squashes,
4 petal folds), V, M. About 30 steps.

Not modelled: the leg inside-reverse folds and the crimps for the feet (the diagrams' last
third). Level-0's flap fold refuses further folds on the narrowed base with an internal
"stacking of a rigid part changed" precondition (a simulator limit, reported), and the
final inflation is 3-D; the target is the flat frog base with narrowed flaps.

Pending (``registry.PENDING_MODULES``): every setting folds in line mode, under every
symmetry, but grounding stops at step 9, the preliminary-base collapse: on the final CP
it is not the least-cost completion of any seed (the base's midlines end V; see
docs/design/compound-completion.md, "Limits"); the squashes and petal folds stop at the
centre vertex's search cap, and ``back_upper``'s mountain has no token (its flap).

Parameters: ``narrow`` — where the narrowing crease meets the flap's inner edge (the ray
from the petal point to the closed centre), as a fraction of that edge (the reference
T_REF ≈ 0.35 is the 11.25° fold that brings the raw edge onto the centre line);
``front_pair``, ``back_upper`` — optional narrowing of another front edge / a back edge.
OOD: the narrowing reaching farthest up the flap, 0.55.
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting
from ._bases import FROG_BASE, R2

C = np.array([0.5, 0.5])
R4 = R2 / 4

# In the frog base's view, the front flap's petal point P = (√2/4, ½ − √2/4) lies where it
# is on the paper, the corners at the origin and the centre at (√2/2, 0): the 11.25° line
# from the origin meets P–c at this fraction.
_K = float(np.tan(np.pi / 16))
T_REF = float((0.5 - R4 - _K * R4) / ((0.5 - R4) + _K * (R2 / 2 - R4)))

# (op, petal point P, its corner) for the front flap, the second front edge, a back edge.
_FRONT = ("valley", (R4, 0.5 - R4), (0, 0))
_FRONT2 = ("valley", (1 - R4, 0.5 - R4), (1, 0))
_BACK_UPPER = ("mountain", (0.5 + R4, 1 - R4), (1, 1))
# (A mountain of the back flap at (½ + √2/4, √2/4) was dropped: it folds the same crease
# pattern as ``front_pair``'s valley, so settings would not be distinct.)


def narrowing(op: str, p: tuple[float, float], corner: tuple[int, int], t: float) -> S:
    """Fold the kite flap at petal point ``p`` along the line from its corner to the point
    at fraction ``t`` of the edge p → centre (a flap fold: only that flap moves)."""
    p_ = np.asarray(p)
    x = p_ + t * (C - p_)
    m = 0.8 * p_ + 0.2 * np.asarray(corner, float) + 0.02 * (p_ - C)  # inside the flap
    mp = (float(m[0]), float(m[1]))
    return S(
        op,
        ((float(corner[0]), float(corner[1])), (float(x[0]), float(x[1]))),
        moving=mp,
        scope="flap",
        flap=mp,
        note="narrow",
    )


def program(p: Setting) -> list[S]:
    t = float(p["narrow"])
    steps = [*FROG_BASE, narrowing(*_FRONT, t)]
    if p["front_pair"]:
        steps.append(narrowing(*_FRONT2, t))
    if p["back_upper"]:
        steps.append(narrowing(*_BACK_UPPER, t))
    return steps


CATEGORY = Category(
    name="traditional_frog",
    tier="complex",
    title="Traditional frog",
    nouns=("frog", "traditional frog", "origami frog"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "narrow",
            (T_REF, 0.25, 0.3, 0.4, 0.45),
            ood=(0.55,),
            words={
                0.25: "with slightly narrowed legs",
                0.3: "with a little narrowed legs",
                0.4: "with rather narrowed legs",
                0.45: "with strongly narrowed legs",
                0.55: "with very strongly narrowed legs",
            },
        ),
        Param("front_pair", (True, False), words={True: "with both front legs narrowed"}),
        Param("back_upper", (True, False), words={True: "with the upper back leg narrowed"}),
    ),
    program=program,
    ood_doc="narrow = 0.55 (narrowing creases reaching farther up than any in training).",
)
