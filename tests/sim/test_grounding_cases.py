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
* box-pleated relief: the collapse of a plaid of pleats moves no crease away from its
  label; the reduction to the *smallest* sub-completion cut it down to one pleat, so only
  the single-row layouts grounded (as several collapses). The reduction now minimises
  the away-moves first, and an away-free completion is kept whole: one collapse.
* Miura-ori 4×3: the final collapse changes two parts of the pattern that share no
  vertex; the split search spent its trial budget in a deeper branch and returned before
  completing the later first parts (collapse, then collapse) with one action.
* Miura-ori 5×4: every seed of the final collapse refolds 42 cheaper candidates (bridges
  with no layer order) before its best is proven; the refold cap was 24.
"""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.cp.canonical import canonicalize
from fold_env.sim.actions import Op, Side
from fold_env.sim.completion import SearchLimits, complete
from fold_env.sim.episode import refine_state
from fold_env.sim.ground import _reindex, ground_program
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


BOX_PLEAT = {"columns": "single", "rows": "box", "rows_dir": "l"}


def test_away_free_collapse_is_not_reduced() -> None:
    cat, _run, g = _grounded("box_pleat_relief", BOX_PLEAT)
    n = len(cat.program(BOX_PLEAT))
    assert g.steps == tuple(range(1, n + 1))  # one token per line step
    assert g.actions[-1].op is Op.COLLAPSE
    before, after = g.states[-2], g.states[-1]
    changed = np.flatnonzero(after.alpha != before.alpha)
    z = np.asarray(g.cp.edges_assignment)
    label = np.array([{"V": 180.0, "M": -180.0}.get(x, 0.0) for x in z])
    # every crease of the step goes to its label from flat: no away-move anywhere
    assert (before.alpha[changed] == 0.0).all() and (after.alpha[changed] == label[changed]).all()
    # both column lines and all four row lines fold in the one collapse (not one pleat)
    assert len(changed) > 8


def test_miura_collapse_in_two_parts() -> None:
    setting = {"nx": 4, "ny": 3, "shear": 0.25}
    cat, _run, g = _grounded("miura_ori", setting)
    last = len(cat.program(setting))
    parts = [a for a, k in zip(g.actions, g.steps, strict=True) if k == last]
    assert [a.op for a in parts] == [Op.COLLAPSE, Op.COLLAPSE]
    assert list(g.states[-1].z) == list(g.cp.edges_assignment)


def test_miura_collapse_within_refold_cap() -> None:
    """Each seed's search proves its best within the default caps (no ``precondition``)."""
    setting = {"nx": 5, "ny": 4, "shear": 0.55}
    run = run_line_program(get_category("miura_ori").program(setting), sim=Level0Sim())
    assert run.valid
    # the last step's states on the final canonical CP, as ground_program makes them
    last = run.final
    final = last.cp.replace(edges_assignment=last.z.tolist(), edges_foldAngle=last.alpha)
    canon, m = canonicalize(final)
    before, after = (_reindex(refine_state(s, final), canon, m) for s in run.states[-2:])
    changed = np.flatnonzero(after.alpha != before.alpha)
    # the seed: a changed crease whose face on the non-moving side stays put
    still = (np.abs(after.faces_matrix - before.faces_matrix).max(axis=(1, 2)) <= 1e-9) & (
        np.abs(after.faces_translation - before.faces_translation).max(axis=1) <= 1e-9
    )
    e, side = next(
        (int(e), side)
        for e in changed
        for side, kept in ((Side.LEFT, 1), (Side.RIGHT, 0))
        if still[canon.edges_faces[e, kept]]
    )
    out = complete(before, e, Op.COLLAPSE, side, limits=SearchLimits())
    assert out.valid, out.attribution.message
    assert out.state is not None and out.hinges is not None
    hinges = np.asarray(out.hinges)
    assert set(hinges.tolist()) < set(changed.tolist())  # one of the step's two parts
    assert (out.state.alpha[hinges] == after.alpha[hinges]).all()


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
