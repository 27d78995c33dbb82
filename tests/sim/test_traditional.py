"""Traditional compound moves: grounding names the move a diagram names (models.md §2).

Each op on its canonical case: the grounded token is that op and the tokens replay the
program exactly (every state as grounded, each verified); near misses of each definition
stay ``collapse``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from test_completion import house_program, replay

from fold_env.sim.actions import FoldAction, Op
from fold_env.sim.completion import SIGNATURES, changes_between
from fold_env.sim.ground import ground_program, target_states
from fold_env.sim.program import run_line_program
from fold_env.sim.traditional import traditional_op
from fold_env.tasks.build import build_instance
from fold_env.tasks.catalog._bases import (
    BIRD_BASE,
    PRECREASES,
    PRELIMINARY,
    kite_rabbit_ear,
    preliminary_sink,
)
from fold_env.tasks.registry import get_category
from fold_env.tasks.splits import cp_geometry_hash
from fold_env.tasks.types import TaskInstance

COMPOUND = (Op.SQUASH, Op.PETAL, Op.SINK, Op.RABBIT_EAR, Op.COLLAPSE)


def _compound_ops(actions: Sequence[FoldAction]) -> list[Op]:
    return [a.op for a in actions if a.op in COMPOUND]


def _instance(category: str, **setting: object) -> TaskInstance:
    cat = get_category(category)
    s = next(s for s in cat.settings() if all(s[k] == v for k, v in setting.items()))
    return build_instance(cat, s, "identity")


def test_house_squashes_ground_as_squash() -> None:
    # models.md S8: each door is lifted, opened and pressed flat (new V rays from the
    # hinge's end, the spine and the hinge's upper layer unfold): a squash, twice.
    g = ground_program(run_line_program(house_program()))
    assert _compound_ops(g.actions) == [Op.SQUASH, Op.SQUASH]
    assert replay(g) == g.states[-1]


def test_bird_base_petal_folds_ground_as_petal() -> None:
    # The preliminary base is a collapse (four corners to one point: no single move of
    # models.md §2), each of the two flaps' petal folds is a petal.
    g = ground_program(run_line_program(BIRD_BASE))
    assert _compound_ops(g.actions) == [Op.COLLAPSE, Op.PETAL, Op.PETAL]
    k = g.actions.index(next(a for a in g.actions if a.op is Op.PETAL))
    change = changes_between(g.states[k], g.states[k + 1].alpha)
    assert change.unfolds and not change.flips  # the outer midline pieces open
    assert replay(g) == g.states[-1]


def test_kite_rabbit_ear_grounds_as_rabbit_ear() -> None:
    g = ground_program(run_line_program(kite_rabbit_ear()))
    assert _compound_ops(g.actions) == [Op.RABBIT_EAR]
    assert replay(g) == g.states[-1]


def test_crane_programs_have_two_petals_and_an_inside_reversed_head() -> None:
    inst = _instance("crane")
    assert _compound_ops(inst.actions) == [Op.COLLAPSE, Op.PETAL, Op.PETAL]
    # neck, tail, head: three inside reverse folds, the head last
    assert [a.op for a in inst.actions[-3:]] == [Op.INSIDE_REVERSE] * 3
    assert inst.line_program[-1].op == "inside_reverse"
    assert replay(inst) == inst.states[-1]


def test_swan_head_as_an_outside_reverse() -> None:
    inside = _instance("swan", head_fold="inside")
    outside = _instance("swan", head_fold="outside")
    assert inside.actions[-1].op is Op.INSIDE_REVERSE
    assert outside.actions[-1].op is Op.OUTSIDE_REVERSE
    assert replay(outside) == outside.states[-1]
    # A model of its own: the head's creases lie elsewhere on the paper.
    assert cp_geometry_hash(outside.cp) != cp_geometry_hash(inside.cp)


def test_dove_body_sink_grounds_as_sink() -> None:
    # An open sink: the sink line's pieces fold, every folded crease inside it flips.
    inst = _instance("dove")
    ops = _compound_ops(inst.actions)
    assert ops.count(Op.SINK) == 1 and ops.count(Op.PETAL) == 2
    k = next(i for i, a in enumerate(inst.actions) if a.op is Op.SINK)
    change = changes_between(inst.states[k], inst.states[k + 1].alpha)
    assert change.flips and not change.unfolds
    assert replay(inst) == inst.states[-1]


def test_open_sink_of_the_preliminary_base_point_is_a_sink() -> None:
    # docs/ops.md's canonical sink, read on its own final CP (the whole program does not
    # ground: the preliminary base is not the cheapest completion there).
    run = run_line_program(preliminary_sink(0.15))
    _, states = target_states(run)
    assert traditional_op(states[-2], states[-1].alpha) is Op.SINK


# ----------------------------------------------------------------------------- near misses
def test_the_preliminary_base_collapse_is_not_a_rabbit_ear() -> None:
    # Nothing unfolds or flips and the folds run from the centre, as in a rabbit ear, but
    # six of them (the diagonal's two halves, the midlines' four) where an ear has four;
    # the rabbit_ear token's looser signature accepts the step.
    run = run_line_program([*PRECREASES, PRELIMINARY])
    _, states = target_states(run)
    change = changes_between(states[-2], states[-1].alpha)
    assert SIGNATURES[Op.RABBIT_EAR](change) and not change.unfolds and not change.flips
    assert traditional_op(states[-2], states[-1].alpha) is Op.COLLAPSE
    g = ground_program(run)
    assert g.actions[-1].op is Op.COLLAPSE


@pytest.mark.parametrize(
    ("category", "why"),
    [
        ("waterbomb", "the waterbomb base: eight runs from the centre, not four"),
        ("miura_ori", "a pleated strip refolded: two creases flip, parallel, not from a point"),
        ("pinwheel", "the double squash: two flaps open at once"),
    ],
)
def test_near_misses_stay_collapse(category: str, why: str) -> None:
    inst = _instance(category)
    ops = _compound_ops(inst.actions)
    assert ops and set(ops) == {Op.COLLAPSE}, why
    for k, a in enumerate(inst.actions):
        if a.op is Op.COLLAPSE:
            assert traditional_op(inst.states[k], inst.states[k + 1].alpha) is Op.COLLAPSE


def test_no_change_and_line_folds_are_not_traditional_moves() -> None:
    run = run_line_program([*PRECREASES, PRELIMINARY])
    _, states = target_states(run)
    s = states[-2]
    assert traditional_op(s, s.alpha) is Op.COLLAPSE  # nothing folds
    alpha = s.alpha.copy()
    alpha[int(np.flatnonzero(s.rho)[0])] = 180.0  # one crease: one line
    assert traditional_op(s, alpha) is Op.COLLAPSE
