"""Draw the canonical case of every implemented op for docs/ops.md.

    python scripts/make_ops_figures.py   # writes docs/img/ops/*.png

Each figure: the crease pattern after the step (changed creases highlighted), the
folded state before, and the folded state after. Line folds and the compound folds are
drawn from their line-mode canonical cases (a compound fold is a line-mode collapse of the
listed precreased creases, which the token ops reproduce: tests/sim/test_completion.py);
``unfold`` and the partial angle are token steps (line mode has neither). The partial-angle
figure shows its 3-D state through the offscreen renderer.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fold_env.render.cp_plot import plot_cp
from fold_env.render.folded2d import plot_folded
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import LineStep as S
from fold_env.sim.program import run_line_program
from fold_env.tasks.catalog import _bases, house

OUT = Path(__file__).resolve().parent.parent / "docs" / "img" / "ops"

HALF = S("valley", ((0.5, 0), (0.5, 1)), moving=(1, 0.5))
TRIANGLE = S("valley", ((1, 0), (0, 1)), moving=(1, 1))
TIP = (0.95, 0.02)
CASES = {
    "valley": ([], S("valley", ((1, 0), (0, 1)), moving=(1, 1))),
    "mountain": ([], S("mountain", ((1, 0), (0, 1)), moving=(1, 1))),
    "precrease": ([], S("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5))),
    "valley_all_layers": ([HALF], S("valley", ((0, 0.5), (0.5, 0.5)), moving=(0.25, 0.9))),
    "valley_flap": (
        [HALF],
        S("valley", ((0.75, 1), (1, 0.75)), moving=(1, 1), scope="flap", flap=(0.99, 0.99)),
    ),
    "inside_reverse": (
        [TRIANGLE],
        S("inside_reverse", ((0.85, 0.0), (0.85, 0.15)), moving=TIP, scope="flap", flap=TIP),
    ),
    "outside_reverse": (
        [TRIANGLE],
        S("outside_reverse", ((0.55, 0.0), (0.85, 0.15)), moving=TIP, scope="flap", flap=TIP),
    ),
    "turn_over": ([HALF], S("turn_over")),
    "rotate": ([HALF], S("rotate", angle=90)),
}


def _split(steps: list[S]) -> tuple[list[S], S]:
    return steps[:-1], steps[-1]


_HOUSE = house.program({"door": 0.25, "fold": 0.5, "centre": True})
_BIRD = _bases.bird_base()
_PETAL = next(k for k, st in enumerate(_BIRD) if st.op == "collapse" and k > 4)
#: Compound folds: the canonical case of each op (docs/ops.md), its last step drawn.
COMPOUND = {
    "collapse": _split([*_bases.PRECREASES, _bases.PRELIMINARY]),
    "squash": _split(_HOUSE[: next(k for k, st in enumerate(_HOUSE) if st.op == "collapse") + 1]),
    "petal": _split(_BIRD[: _PETAL + 1]),
    "rabbit_ear": _split(_bases.kite_rabbit_ear()),
    "sink": _split(_bases.preliminary_sink(0.15)),
}


def crease_label(state) -> object:
    return state.cp.replace(edges_assignment=state.z.tolist(), edges_foldAngle=state.alpha)


def partial_figure() -> None:
    """A valley of the square's horizontal midline at 90°: the flat start and the 3-D
    state, seen from a tilted camera (the hinge runs along x, so the raised half shows)."""
    from fold_env.render import render_state
    from fold_env.sim.state import FoldState

    cp = run_line_program([S("precrease", ((0, 0.5), (1, 0.5)), moving=(0.5, 1))]).final.cp
    e = int(np.flatnonzero(~cp.edges_is_boundary)[0])
    start = FoldState.initial(cp)
    act = {"op": "valley", "edge": e, "side": "right", "scope": "all", "angle": 90}
    res = Level0Sim().step(cp, start, act)
    assert res.valid and not res.next_state.is_flat, res.reason
    fig, axes = plt.subplots(1, 3, figsize=(9, 3), dpi=90)
    plot_cp(crease_label(res.next_state), axes[0], highlight_edges=[e], title="crease pattern")
    plot_folded(start, axes[1], title="before")
    axes[2].imshow(render_state(res.next_state, width=320, height=240, elevation=55.0))
    axes[2].set_axis_off()
    axes[2].set_title("after (3-D, 90°)")
    fig.suptitle("valley at 90° (partial angle)")
    fig.savefig(OUT / "partial_angle.png", bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {OUT / 'partial_angle.png'}")


def unfold_figure() -> None:
    """Token ``unfold`` of the square's folded diagonal: back to the flat sheet, the crease
    remembered (ρ = 1, drawn as a precrease)."""
    run = run_line_program([CASES["valley"][1]])
    state = run.final
    e = int(np.flatnonzero(np.abs(state.alpha) == 180.0)[0])
    res = Level0Sim().step(state.cp, state, f"unfold e{e} left flap -")
    assert res.valid, res.info
    fig, axes = plt.subplots(1, 3, figsize=(9, 3), dpi=90)
    plot_cp(
        crease_label(res.next_state), axes[0], highlight_edges=[e], title="crease pattern after"
    )
    plot_folded(state, axes[1], title="before")
    plot_folded(res.next_state, axes[2], title="after")
    fig.suptitle("unfold")
    fig.savefig(OUT / "unfold.png", bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {OUT / 'unfold.png'}")


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    partial_figure()
    unfold_figure()
    for name, (setup, step) in {**CASES, **COMPOUND}.items():
        run = run_line_program([*setup, step], sim=Level0Sim())
        assert run.valid, (name, run.results[-1].info)
        before, after = run.states[-2], run.states[-1]
        changed = np.flatnonzero(run.results[-1].mask) if after.cp is before.cp else []
        fig, axes = plt.subplots(1, 3, figsize=(9, 3), dpi=90)
        plot_cp(crease_label(after), axes[0], highlight_edges=changed, title="crease pattern after")
        plot_folded(before, axes[1], title="before")
        plot_folded(after, axes[2], title="after")
        fig.suptitle(name.replace("_", " "))
        fig.savefig(OUT / f"{name}.png", bbox_inches="tight")
        plt.close(fig)
        print(f"wrote {OUT / f'{name}.png'}")


if __name__ == "__main__":
    main()
