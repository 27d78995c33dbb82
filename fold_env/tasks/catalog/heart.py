"""Heart (simple tier): a strip, two halves folded up at 45°, turned over, lobes rounded.

Source: the traditional heart (models.md S3): precrease both midlines; valley the top edge
down (y = t); valley the bottom edge up to the folded top edge (y = t/2), a strip; valley
each half of the strip up along the 45° line from the centre of its lower edge, so the
lower edges meet on the centre line; turn over; valley the four lobe corners (45°, through
all layers of each corner). 11 steps, ops Pc, V, TO; flat.

Each corner fold is a flap fold seeded in the main sheet's layer of that corner: the paper
in front of it there (the strip's folded-over edges) moves with it, which is the diagrams'
"fold the corner through all layers" without moving anything outside the corner.

Closed forms (paper coordinates): the right half's 45° fold maps the strip by the
reflection R(x, y) = (y − t/2 + 1/2, x − 1/2 + t/2), so the heart's top is at
y = 1/2 + t/2, its sides at x = 1/2 ± t/2, and a lobe corner cut with legs L has its
main-sheet paper line (1, t − L)–(1 − L, t) (outer) or (1 − L, t/2)–(1, t/2 + L) (inner),
the left half's mirrored in x = 1/2.

Parameters: ``top`` — the first fold's height t (3/4 in the reference: smaller gives a
wider, flatter heart); ``lobe`` — the corner cuts' legs as a fraction of the lobe's side
(1 − t)/2 (1 in the reference, 1/8 of the square); ``dip`` — the inner corners' legs as a
multiple of the outer ones' (1 in the reference; larger makes the dip between the lobes
deeper).
OOD: a structural holdout, stated in ``ood_doc`` (``learn2fold tasks list`` prints it).
"""

from __future__ import annotations

from ...sim.program import LineStep as S
from ..types import Category, Param, Setting


def _corner(p: tuple[float, float], q: tuple[float, float], seed: tuple[float, float]) -> S:
    return S("valley", (p, q), moving=seed, scope="flap", flap=seed)


def program(p: Setting) -> list[S]:
    t = float(p["top"])
    lobe = float(p["lobe"]) * (1 - t) / 2
    dip = None if p["dip"] == "none" else float(p["dip"]) * lobe
    steps = [
        S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
        S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
        S("valley", ((0, t), (1, t)), moving=(0.5, 1)),
        S("valley", ((0, t / 2), (1, t / 2)), moving=(0.5, 0)),
        S("valley", ((0.5, t / 2), (0.5 + t / 2, t)), moving=(0.98, t / 2 + 0.02)),
        S("valley", ((0.5, t / 2), (0.5 - t / 2, t)), moving=(0.02, t / 2 + 0.02)),
        S("turn_over"),
    ]
    q = lobe / 4  # seeds a quarter of the legs inside each corner
    if dip is not None:
        r = dip / 4
        steps += [
            _corner((0, t / 2 + dip), (dip, t / 2), (r, t / 2 + r)),
            _corner((1, t / 2 + dip), (1 - dip, t / 2), (1 - r, t / 2 + r)),
        ]
    steps += [
        _corner((0, t - lobe), (lobe, t), (q, t - q)),
        _corner((1, t - lobe), (1 - lobe, t), (1 - q, t - q)),
    ]
    return steps


CATEGORY = Category(
    name="heart",
    tier="simple",
    title="Heart",
    nouns=("heart", "paper heart", "valentine heart"),
    source=__doc__ or "",
    final="flat",
    params=(
        Param(
            "top",
            (0.75, 0.7, 0.725, 0.775, 0.8),
            words={
                0.7: "a wide heart",
                0.725: "a fairly wide heart",
                0.775: "a narrow heart",
                0.8: "a very narrow heart",
            },
        ),
        Param(
            "lobe", (1.0, 0.5, 0.75), words={0.5: "with square lobes", 0.75: "with squarish lobes"}
        ),
        Param(
            "dip",
            (1.0, 1.5, 0.75),
            ood=("none",),
            words={
                1.5: "with a deep dip between the lobes",
                0.75: "with a shallow dip between the lobes",
                "none": "with the inner corners left square",
            },
        ),
    ),
    program=program,
    ood_doc=(
        "dip = none (the inner corners left unfolded: two corner folds less than every "
        "training heart) is held out."
    ),
)
