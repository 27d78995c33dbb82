"""Line-mode programs of the classic bases that several complex categories start from.

Not a category (it defines no ``CATEGORY``): the preliminary base and the bird base of
``models.md`` §1a (C1), written in paper points on the unit square, as in
``tests/sim/test_compound.py``, the frog base, and the canonical rabbit ear and open sink
of ``docs/ops.md``. The bird base ends seen from the back (its last step is the
back petal fold after a turn over); categories that go on from the front turn it over.
"""

from __future__ import annotations

import numpy as np

from ...sim.program import LineStep as S

__all__ = [
    "BIRD_BASE",
    "FROG_BASE",
    "PRECREASES",
    "PRELIMINARY",
    "R2",
    "T16",
    "bird_base",
    "frog_base_program",
    "frog_petal",
    "kite_rabbit_ear",
    "petal",
    "preliminary_sink",
    "squash",
]

R2 = float(np.sqrt(2))
T16 = float(np.tan(np.pi / 16))  # 11.25° narrowing folds

Point = tuple[float, float]

C = (0.5, 0.5)
# Midline points at distance 1 − √2/2 from the centre, and the petal hinges' diagonal points.
W, SOUTH = (R2 / 2 - 0.5, 0.5), (0.5, R2 / 2 - 0.5)
E, N = (1.5 - R2 / 2, 0.5), (0.5, 1.5 - R2 / 2)
SW, NE = (R2 / 4, R2 / 4), (1 - R2 / 4, 1 - R2 / 4)

#: Both diagonals and both midlines, precreased on the flat square.
PRECREASES: tuple[S, ...] = (
    S("precrease", ((0, 0), (1, 1)), moving=(1, 0)),
    S("precrease", ((0, 1), (1, 0)), moving=(1, 1)),
    S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1)),
    S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5)),
)

#: The preliminary base: V the diagonal (0,1)–(1,0), M both midlines, the diagonal
#: (0,0)–(1,1) flat; the quadrant at (0,0) stays in place, in front; every corner on (0,0).
PRELIMINARY = S(
    "collapse",
    creases=(((0, 1), (1, 0), "V"), ((0, 0.5), (1, 0.5), "M"), ((0.5, 0), (0.5, 1), "M")),
    hold=(0.3, 0.1),
    note="collapse to the preliminary base",
)


def petal(tip: Point, a: Point, b: Point, mid: Point, hold: Point) -> S:
    """Petal fold of the preliminary-base flap whose tip is paper corner ``tip``.

    Its kite creases tip→a, tip→b and their mirror copies in the layers behind (from the
    neighbouring corners) fold M, the hinge a–mid–b folds V, the outer midline pieces
    (edge→a, edge→b) unfold: ``models.md`` §2, petal fold.
    """
    ta, tb = (tip[0], 1 - tip[1]), (1 - tip[0], tip[1])  # the corners beside the tip
    ea, eb = (tip[0], 0.5), (0.5, tip[1])  # the midlines' ends on the tip's edges
    return S(
        "collapse",
        creases=(
            (tip, a, "M"),
            (ta, a, "M"),
            (tip, b, "M"),
            (tb, b, "M"),
            (a, mid, "V"),
            (mid, b, "V"),
            (ea, a, "F"),
            (eb, b, "F"),
        ),
        hold=hold,
        note="petal fold",
    )


def bird_base() -> list[S]:
    """The bird base from the blank square (models.md C1 step 0); ends seen from the back."""
    return [
        *PRECREASES,
        PRELIMINARY,
        # Kite folds of the front flap's lower edges to the centre line, then the top triangle.
        S("precrease", ((0, 0), W), moving=(0.02, 0.3), scope="flap", flap=(0.02, 0.3)),
        S("precrease", ((0, 0), SOUTH), moving=(0.3, 0.02), scope="flap", flap=(0.3, 0.02)),
        S("precrease", (W, SOUTH), moving=(0.45, 0.4), scope="flap", flap=(0.45, 0.4)),
        petal((0, 0), W, SOUTH, SW, hold=(0.9, 0.8)),
        S("turn_over"),
        S("precrease", ((1, 1), E), moving=(0.98, 0.7), scope="flap", flap=(0.98, 0.7)),
        S("precrease", ((1, 1), N), moving=(0.7, 0.98), scope="flap", flap=(0.7, 0.98)),
        petal((1, 1), E, N, NE, hold=(0.3, 0.1)),  # its hinge came with the front's triangle
    ]


BIRD_BASE: tuple[S, ...] = tuple(bird_base())


# --- Frog base (models.md §1b): preliminary base, 4 squashes, 4 petal folds -----------------

A_RAY = 1 - R2 / 2  # where the squash rays (22.5° off each midline) meet the edges
R4 = R2 / 4


def _rot(p: Point, k: int) -> Point:
    """Paper point p turned k quarter turns counter-clockwise about the centre."""
    x, y = p[0] - 0.5, p[1] - 0.5
    for _ in range(k):
        x, y = -y, x
    return (x + 0.5, y + 0.5)


#: The squash rays, precreased as full lines through the centre on the flat square (a
#: folder pre-marks them to squash accurately; unused parts stay flat creases).
SQUASH_PRECREASES: tuple[S, ...] = (
    S("precrease", ((A_RAY, 0), (1 - A_RAY, 1)), moving=(1, 0)),
    S("precrease", ((1 - A_RAY, 0), (A_RAY, 1)), moving=(1, 0)),
    S("precrease", ((0, A_RAY), (1, 1 - A_RAY)), moving=(0, 1)),
    S("precrease", ((0, 1 - A_RAY), (1, A_RAY)), moving=(0, 1)),
)

# Flap k (k quarter turns from the flap whose spine ends at (1/2, 0)): the diagonal half
# that the squash unfolds (the layer that swings across), and its new label.
_SQUASH_HINGE = {0: ((1, 0), "F"), 1: ((1, 1), "F"), 2: ((1, 1), "U"), 3: ((0, 1), "F")}


def squash(k: int) -> S:
    """Squash the preliminary-base flap whose spine is the midline half c–rot((½, 0), k).

    The spine opens flat (F) onto the base's axis, the rays 22.5° either side fold and one
    layer's hinge diagonal unfolds (flap 2's refolds). The rays' (and flap 2's hinge's)
    senses are left to the stacking (U): a folder flattening the flap does not choose
    them. Written out as M/V they come out the same, but the layer problem is stricter and
    its first solution orders a tie the old stack leaves open differently (flap 3: 4 face
    pairs); the second petal fold (step 20) then finds no layer order. See
    docs/design/compound-completion.md, "Limits".
    """
    hinge, label = _SQUASH_HINGE[k]
    return S(
        "collapse",
        creases=(
            (C, _rot((A_RAY, 0), k), "U"),
            (C, _rot((1 - A_RAY, 0), k), "U"),
            (_rot((0.5, 0), k), C, "F"),
            (C, hinge, label),
        ),
        hold=(0.2, 0.05),
        note="squash",
    )


# Petal points of flap 0: P, P2 on its rays (where the kite creases from the corners end).
_P, _P2 = (R4, 0.5 - R4), (1 - R4, 0.5 - R4)

#: The petal folds' creases, precreased through all layers of the squashed base (each line
#: is folded and unfolded once; every flap lies on the same kite, so one line creases all
#: four flaps): the kite lines from the corners, and the two lines of the middle layer.
PETAL_PRECREASES: tuple[S, ...] = tuple(
    S("precrease", (p, q), moving=C, note="petal precrease")
    for p, q in (
        ((0, 0), _P),
        ((1, 0), _P2),
        ((0.5, 0), _P),
        ((0.5, 0), _P2),
        ((R4, 0), _P),
        ((1 - R4, 0), _P2),
    )
)


def frog_petal(k: int, corner: Point, label: str) -> S:
    """Petal fold of squashed flap k (models.md §1b's frog-base labels, flap 0 turned k
    quarter turns): kite creases from the corners M, the middle layer's 45° creases M and
    its creases parallel to the axis V, the inner rays M, their outer parts unfolded, the
    spine folded again (V). ``corner``, ``label``: one adjacent diagonal half c–corner
    changes to ``label`` so that the centre keeps an even number of folded creases
    (Kawasaki at the centre: each petal folds its spine, so one diagonal must toggle)."""
    segs = (
        ((0, 0), _P, "M"),
        ((1, 0), _P2, "M"),
        ((0.5, 0), _P, "M"),
        ((0.5, 0), _P2, "M"),
        ((R4, 0), _P, "V"),
        ((1 - R4, 0), _P2, "V"),
        (C, _P, "M"),
        (C, _P2, "M"),
        (_P, (A_RAY, 0), "F"),
        (_P2, (1 - A_RAY, 0), "F"),
        ((0.5, 0), C, "V"),
    )
    out = [(_rot(p, k), _rot(q, k), z) for p, q, z in segs]
    out.append((C, corner, label))
    return S("collapse", creases=tuple(out), hold=(0.2, 0.05), note="petal fold")


def frog_base_program() -> list[S]:
    """The frog base from the blank square (models.md §1b, crease for crease).

    Precrease diagonals, midlines and the squash rays; collapse the preliminary base;
    squash the four flaps (order 0, 2, 3, 1); precrease the petal lines; petal fold the four flaps. The flaps
    go in the order 0, 1, 3, 2 (spines at (½,0), (1,½), (0,½), (½,1)); each petal changes
    one diagonal half so that the centre's folded creases stay even, ending with the
    preliminary base's diagonals (V (0,1)–(1,0), F (0,0)–(1,1)). Ends with the closed
    point (the paper centre) at one end, the four corners at the other.
    """
    return [
        *PRECREASES,
        *SQUASH_PRECREASES,
        PRELIMINARY,
        *(squash(k) for k in (0, 2, 3, 1)),
        *PETAL_PRECREASES,
        frog_petal(0, (1, 0), "V"),
        frog_petal(1, (1, 1), "V"),
        frog_petal(3, (0, 1), "V"),
        frog_petal(2, (1, 1), "F"),
    ]


FROG_BASE: tuple[S, ...] = tuple(frog_base_program())


def kite_rabbit_ear() -> list[S]:
    """A rabbit ear of the square's triangle (0,0), (1,0), (0,1) — the kite corner of the
    fish base, one ear only (``docs/ops.md``, rabbit ear's canonical case).

    Precrease the diagonal (0,0)–(1,1) and the kite lines from (1,0) and (0,1) (each edge
    there onto the axis (1,0)–(0,1)); they meet the diagonal at the triangle's incentre
    I = (1 − √2/2, 1 − √2/2). Precrease the ear's spine x = 1 − √2/2 (I is its foot's
    perpendicular). Collapse: the three bisectors I–(0,0), I–(1,0), I–(0,1) fold M and the
    spine's lower piece (1 − √2/2, 0)–I folds V; the sheet beyond the two kite lines (the
    half towards (1,1), cut only by the flat diagonal) stays, the regions between the kite
    lines and the edges at (0,0) fold onto it and the ear lies flat along the spine.
    """
    a, t = 1 - R2 / 2, R2 - 1  # incentre coordinate; tan 22.5°
    inc = (a, a)
    return [
        S("precrease", ((0, 0), (1, 1)), moving=(1, 0), note="diagonal"),
        S("precrease", ((1, 0), (0, t)), moving=(0, 0), note="kite line"),
        S("precrease", ((0, 1), (t, 0)), moving=(0, 0), note="kite line"),
        S("precrease", ((a, 0), (a, 1)), moving=(0, 0.5), note="ear spine"),
        S(
            "collapse",
            creases=(
                ((a, 0), inc, "V"),
                ((0, 0), inc, "M"),
                ((0, 1), inc, "M"),
                ((1, 0), inc, "M"),
            ),
            hold=(0.6, 0.3),
            note="rabbit ear",
        ),
    ]


def preliminary_sink(depth: float) -> list[S]:
    """Open-sink the closed point of the preliminary base ``depth`` deep (``docs/ops.md``,
    sink's canonical case).

    The preliminary base (``PRECREASES``, ``PRELIMINARY``); precrease the line across its
    closed point (the paper centre C) ``depth`` below the tip through every layer — on the
    paper the diamond through the diagonal points at ``depth`` from C and the midline
    points at ``depth``·√2; then the sink: the diamond's 8 pieces fold M and every folded
    crease inside it flips (the midline pieces M → V, the V diagonal's pieces V → M; the
    flat diagonal's pieces stay flat), so the point goes inside between the layers.
    """
    c = np.array([0.5, 0.5])
    mids = [c + depth * R2 * np.array(d, float) for d in ((1, 0), (0, 1), (-1, 0), (0, -1))]
    diags = [c + depth / R2 * np.array(d, float) for d in ((1, 1), (-1, 1), (-1, -1), (1, -1))]

    def pt(v: np.ndarray) -> Point:
        return (float(v[0]), float(v[1]))

    ring = []
    for k in range(4):
        ring += [(pt(mids[k]), pt(diags[k]), "M"), (pt(diags[k]), pt(mids[(k + 1) % 4]), "M")]
    centre = (0.5, 0.5)
    inside = [(centre, pt(m), "V") for m in mids]  # the midlines' pieces, M before
    inside += [(centre, pt(diags[1]), "M"), (centre, pt(diags[3]), "M")]  # the V diagonal's
    near = pt(c + depth * np.array([0.3, 0.05]))  # a point of the sunk tip, off every crease
    return [
        *PRECREASES,
        PRELIMINARY,
        S("precrease", (pt(mids[0]), pt(diags[0])), moving=near, note="sink line"),
        S("collapse", creases=(*ring, *inside), hold=(0.3, 0.1), note="open sink"),
    ]
