"""OrigamiCode instances that did not ground, as regression cases (``ground.py``,
``completion.py``).

* pinwheel: a double-squash ``collapse`` on the final CP. The least-cost completion from a
  seed of the left pair also "bridged" over to the right pair (three creases moved away
  from their labels to let five more reach theirs); the completion is now reduced to its
  smallest sub-completion, which is exactly the left pair's double squash.
* masu box (two flaps unfolded at once) and Miura-ori (the accordion pleat): changes on
  lines that share no interior vertex, which no one completion reaches; such a step
  grounds to several token actions, each a part of the step.
* crane under flip_x: the petal fold's completion search order follows the CP's indexing,
  and proving the best completion took more local assignments than the old cap.
"""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.sim.actions import Op, Side
from fold_env.sim.completion import complete
from fold_env.sim.ground import ground_program
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.program import run_line_program
from fold_env.tasks.build import instance_id
from fold_env.tasks.registry import get_category
from fold_env.tasks.verify import verify_instance

PINWHEEL = {"strip": 0.25, "book": False, "diagonals": False}


def _grounded(name: str, setting: dict):
    cat = get_category(name)
    run = run_line_program(cat.program(setting), sim=Level0Sim())
    assert run.valid
    return cat, run, ground_program(run)


def test_pinwheel_double_squash_is_one_collapse_per_side() -> None:
    cat, _run, g = _grounded("pinwheel", PINWHEEL)
    n = len(cat.program(PINWHEEL))
    # One token per line step, the two double squashes are collapses.
    assert g.steps == tuple(range(1, n + 1))
    assert [a.op for a in g.actions[-2:]] == [Op.COLLAPSE, Op.COLLAPSE]
    # The left squash from its seed changes only the left pair's creases: the
    # least-cost completion would also fold three creases against their labels to
    # reach the right pair.
    before, after = g.states[-3], g.states[-2]
    a = g.actions[-2]
    assert a.edge is not None and a.side is not None
    out = complete(before, int(a.edge), Op.COLLAPSE, Side(a.side))
    assert out.valid
    changed = set(np.flatnonzero(after.alpha != before.alpha).tolist())
    assert set(np.asarray(out.hinges).tolist()) == changed
    z = np.asarray(g.cp.edges_assignment)
    # every crease the step changes reaches its label (none moved away from it)
    for e in changed:
        assert {"V": 180.0, "M": -180.0, "F": 0.0}[z[e]] == after.alpha[e]


@pytest.mark.parametrize(
    ("name", "setting"),
    [
        ("masu_box", {"wall": 0.25, "diagonals": True, "book": True, "unfold": True}),
        ("miura_ori", {"nx": 2, "ny": 3, "shear": 0.25}),
    ],
)
def test_step_on_disconnected_lines_grounds_to_several_actions(name: str, setting: dict) -> None:
    cat, _run, g = _grounded(name, setting)
    n = len(cat.program(setting))
    assert sorted(set(g.steps)) == list(range(1, n + 1))
    split = [k for k in set(g.steps) if g.steps.count(k) > 1]
    assert split, "the multi-line step grounds to several actions"
    sim = Level0Sim()
    state = g.states[0]
    for a, s in zip(g.actions, g.states[1:], strict=True):
        r = sim.step(g.cp, state, a)
        assert r.valid
        assert r.next_state.key == s.key
        state = r.next_state
    assert list(state.z) == list(g.cp.edges_assignment)


@pytest.mark.parametrize(
    ("name", "setting", "symmetry"),
    [
        ("pinwheel", PINWHEEL, "identity"),
        ("pinwheel", PINWHEEL, "flip_x"),
        ("masu_box", {"wall": 0.25, "diagonals": True, "book": True, "unfold": True}, "rot90"),
        ("miura_ori", {"nx": 2, "ny": 3, "shear": 0.25}, "flip_diag"),
        # the petal fold's completion needed more local assignments than the cap allowed
        # under this symmetry's indexing (transport failed and direct grounding too)
        ("crane", {"neck": 0.4, "tail": 0.42, "head": 0.11470097496349996}, "flip_x"),
    ],
)
def test_instances_verify(name: str, setting: dict, symmetry: str) -> None:
    rep = verify_instance(instance_id(name, setting, symmetry))
    assert rep.ok, rep.message


def test_frog_base_preliminary_collapse_is_not_the_least_cost_completion() -> None:
    """Why the traditional frog (and the lily, which starts from the same base) does not
    ground (docs/design/compound-completion.md, "Limits"): on the frog base's final CP the
    preliminary base's midlines are against their labels (the squash unfolds each spine,
    the petal fold folds it V: M → F → V), so a sub-collapse that folds one midline half V
    instead costs less, is flat at every vertex, has the collapse signature and refolds.
    Under the minimal-change rule no token collapse reproduces step 9; the search also
    stops at the centre vertex (16 edges) before it gets that far. A rule that grounds the
    step must change these facts, and this test with them."""
    from fold_env.cp.canonical import canonicalize
    from fold_env.sim.completion import SIGNATURES, SearchLimits, _Search, changes_between
    from fold_env.sim.compound import edges_on_segment, refold
    from fold_env.sim.episode import refine_state
    from fold_env.sim.ground import _reindex
    from fold_env.tasks.catalog._bases import FROG_BASE

    run = run_line_program(list(FROG_BASE))
    assert run.valid
    last = run.final
    final = last.cp.replace(edges_assignment=last.z.tolist(), edges_foldAngle=last.alpha)
    cp, m = canonicalize(final)
    k = next(i for i, s in enumerate(FROG_BASE) if s.note == "collapse to the preliminary base")
    before = _reindex(refine_state(run.states[k], final), cp, m)
    target = _reindex(refine_state(run.states[k + 1], final), cp, m)

    def fold(segments: list[tuple[tuple[float, float], tuple[float, float], float]]):
        alpha = before.alpha.copy()
        for p, q, x in segments:
            alpha[edges_on_segment(before, p, q)] = x
        return alpha

    c, v, mt = (0.5, 0.5), 180.0, -180.0
    prelim = fold([((0, 1), (1, 0), v), ((0, 0.5), (1, 0.5), mt), ((0.5, 0), (0.5, 1), mt)])
    assert (prelim == target.alpha).all()
    sub = fold([((0, 1), (1, 0), v), (c, (0.5, 0), mt), (c, (1, 0.5), v)])
    seed = int(edges_on_segment(before, c, (1, 0))[0])
    search = _Search(before, Op.COLLAPSE, seed, 0, SearchLimits(), True)

    def cost(alpha: np.ndarray) -> int:
        return sum(search.cost[e][float(alpha[e])] for e in np.flatnonzero(alpha != before.alpha))

    assert cost(sub) < cost(prelim)
    for alpha in (prelim, sub):
        change = changes_between(before, alpha)
        assert SIGNATURES[Op.COLLAPSE](change)
        root = int(cp.edges_faces[seed, 0])
        assert refold(before, alpha, root=root, hinges=np.asarray(change.edges)).valid
    out = complete(before, seed, Op.COLLAPSE, Side.LEFT)
    assert not out.valid and "cap" in (out.attribution.message if out.attribution else "")
