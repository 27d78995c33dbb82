"""The small-input fast paths of the layer problem agree with the library calls they replace."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from fold_env.cp import canonicalize, load
from fold_env.cp.planarize import candidate_pairs
from fold_env.sim.kernels import components
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.state import FoldState


@pytest.mark.parametrize("seed", range(20))
def test_components_match_csgraph(seed: int) -> None:
    """The components kernel (and the numpy hook-and-shortcut it replaced, which the
    references use) against scipy's csgraph."""
    from reference_numpy_helpers import _components

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    m = int(rng.integers(0, 2 * n))
    a, b = rng.integers(0, n, m), rng.integers(0, n, m)
    g = coo_matrix((np.ones(m), (a, b)), shape=(n, n))
    _, ref = connected_components(g, directed=False)
    for lab in (components(n, a, b), _components(n, a, b)):
        # same partition, each node labelled by the smallest node of its component
        for c in np.unique(ref):
            members = np.flatnonzero(ref == c)
            assert (lab[members] == members.min()).all()


@pytest.mark.parametrize("seed", range(10))
def test_unique_matches_numpy(seed: int) -> None:
    """The numpy references' fast np.unique (reference_numpy_helpers) is np.unique."""
    from reference_numpy_helpers import _unique

    rng = np.random.default_rng(seed)
    x = rng.integers(0, 15, int(rng.integers(0, 40)))
    u, first, inv = _unique(x)
    ru, rfirst, rinv = np.unique(x, return_index=True, return_inverse=True)
    assert np.array_equal(u, ru)
    assert np.array_equal(first, rfirst)
    assert np.array_equal(inv, rinv.ravel())


@pytest.mark.parametrize("seed", range(10))
def test_candidate_pairs_match_brute_force(seed: int) -> None:
    # Both paths (cached all-pairs index for n <= 256, STRtree above) against a direct
    # bounding-box overlap test of every pair.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 80)) if seed < 7 else int(rng.integers(250, 400))
    a, b = rng.random((n, 2)), rng.random((n, 2))
    b = a + 0.05 * (b - a)
    i, j = candidate_pairs(a, b, 1e-9)
    lo, hi = np.minimum(a, b) - 1e-9, np.maximum(a, b) + 1e-9
    expected = {
        (x, y)
        for x in range(n)
        for y in range(x + 1, n)
        if (lo[x] <= hi[y]).all() and (lo[y] <= hi[x]).all()
    }
    assert set(zip(i.tolist(), j.tolist(), strict=True)) == expected


def test_cluster_lowest_index_wins() -> None:
    from fold_env.sim.arrangement import _cluster

    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1e-12, 0.0], [1.0, 1e-12], [2.0, 2.0]])
    lab, reps = _cluster(pts, 1e-9)
    assert lab.tolist() == [0, 1, 0, 1, 2]
    assert reps.tolist() == [0, 1, 4]
    # single linkage: a chain of points each within eps of the next is one cluster
    chain = np.array([[3.0, 0.0], [0.0, 0.0], [2.0, 0.0], [1.0, 0.0]]) * 0.9e-9
    assert _cluster(chain, 1e-9)[0].tolist() == [0, 0, 0, 0]


def test_cached_cp_data_per_pattern() -> None:
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    cp = canonicalize(load(root / "reference_models" / "dog.fold"))[0]
    s = FoldState.initial(cp)
    # vertices_folded goes through the per-CP cache; the identity state is the CP itself
    assert np.array_equal(s.vertices_folded, cp.vertices_coords)
    assert np.array_equal(FoldState.initial(cp).vertices_folded, cp.vertices_coords)


def test_shared_vertices_folded_equal_fresh() -> None:
    """A fold recomputes only the moving faces' vertices; the rest are reused. The result
    is bit for bit what a fresh state computes."""
    from pathlib import Path

    from fold_env.sim.level0 import Level0Sim

    root = Path(__file__).resolve().parents[2]
    cp = canonicalize(load(root / "fold_env" / "data" / "crane.fold"))[0]
    sim = Level0Sim()
    state = FoldState.initial(cp)
    n_checked = 0
    for e in range(cp.n_edges):
        if cp.edges_is_boundary[e]:
            continue
        for action in (f"valley e{e} left all 180", f"mountain e{e} right all 180"):
            r = sim.step(cp, state, action)
            if not r.valid:
                continue
            nxt = r.next_state
            fresh = FoldState(  # same fields, nothing cached
                **{f.name: getattr(nxt, f.name) for f in dataclasses.fields(FoldState)}
            )
            assert "vertices_folded" not in fresh.__dict__
            assert r.next_state.vertices_folded.tobytes() == fresh.vertices_folded.tobytes()
            n_checked += 1
            if n_checked % 5 == 0:
                state = r.next_state
        if n_checked > 40:
            break
    assert n_checked > 10


def test_incremental_simple_folds_match_the_full_rebuild(monkeypatch: pytest.MonkeyPatch) -> None:
    """Token folds from states reached by earlier folds: the incremental layer maintenance
    gives the very verdict, reason and next state (pairs and orders included) that
    rebuilding the whole layer problem gives, and it is the path actually taken."""
    import random
    from pathlib import Path

    from fold_env.sim import linefold
    from fold_env.sim.level0 import Level0Sim

    taken: list[str] = []
    inner = linefold._incremental_fold

    def spy(*args, **kwargs):
        out = inner(*args, **kwargs)
        taken.append(out if isinstance(out, str) else "incremental")
        return out

    monkeypatch.setattr(linefold, "_incremental_fold", spy)
    root = Path(__file__).resolve().parents[1]
    models = [canonicalize(load(root / "reference_models" / f"{m}.fold"))[0] for m in ("dog", "kabuto")]  # fmt: skip
    inc, full = Level0Sim(), Level0Sim(incremental=False)
    rng = random.Random(7)
    n_valid = 0
    for cp in models:
        creases = np.flatnonzero(~cp.edges_is_boundary).tolist()
        actions = [
            f"{op} e{e} {side} {scope} 180"
            for op in ("valley", "mountain")
            for e in creases
            for side in ("left", "right")
            for scope in ("all", "flap")
        ]
        frontier = [FoldState.initial(cp)]
        for _ in range(3):
            reached = []
            for state in frontier:
                for action in rng.sample(actions, min(len(actions), 30)):
                    r, ref = inc.step(cp, state, action), full.step(cp, state, action)
                    assert (r.valid, r.reason) == (ref.valid, ref.reason), action
                    assert r.info["attribution"] == ref.info["attribution"], action
                    if r.valid:
                        assert r.next_state == ref.next_state, action
                        assert np.array_equal(r.next_state.pairs, ref.next_state.pairs)
                        assert np.array_equal(r.next_state.above, ref.next_state.above)
                        assert np.array_equal(r.next_state.alpha, ref.next_state.alpha)
                        reached.append(r.next_state)
                        n_valid += 1
            frontier = rng.sample(reached, min(len(reached), 4))
    assert n_valid > 100
    # every valid step from a checked state went the incremental way
    assert taken.count("incremental") >= n_valid, set(taken)


@pytest.mark.parametrize("op", ["valley", "mountain"])
@pytest.mark.parametrize("layer", ["top", "bottom"])
@pytest.mark.parametrize("c", [0.5, 0.6, 0.7])
def test_incremental_flap_fold_across_fixed_layers(
    op: str, layer: str, c: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The bottom strip of the square folded up (a 2-layer band between y = 0.4 and 0.8),
    then one layer folded along y = c: line mode splits only the flap, so the fold line
    crosses the other, fixed layer and the hinge constraints against a crossed face are
    built. The result is the full rebuild's. The split state is marked checked only after
    ``verify_state`` accepts it (the premise of the incremental path)."""
    from fold_env.sim import linefold
    from fold_env.sim.linefold import flap_region, fold_along_line, side_of_faces
    from fold_env.sim.program import unit_square
    from fold_env.sim.split import split_along_line
    from fold_env.sim.state import _layers_checked, _mark_layers_checked
    from fold_env.sim.verify import verify_state

    strip = Level0Sim().fold_line(FoldState.initial(unit_square()), [[0.0, -1.0], -0.4])
    assert strip.valid
    state = strip.next_state
    n, d = np.array([0.0, 1.0]), c  # the paper above y = c moves
    towards = 1 if op == "valley" else -1
    at = np.array([0.5, (c + 0.8) / 2])  # both layers lie there
    vf = state.vertices_folded
    faces = [
        f
        for f, cyc in enumerate(state.cp.faces_vertices)
        if (vf[list(cyc)].min(axis=0) < at).all() and (vf[list(cyc)].max(axis=0) > at).all()
    ]
    assert len(faces) == 2
    top = faces[0] if state.order_of(faces[0], faces[1]) > 0 else faces[1]
    seed = top if layer == "top" else next(f for f in faces if f != top)
    flap = flap_region(state, n, d, seed, moving_side=1, towards=towards)
    split, _, parent = split_along_line(state, n, d, faces=flap)
    assert not _layers_checked(split) and verify_state(split).valid
    _mark_layers_checked(split)
    sides = side_of_faces(split, n, d)
    kw = dict(moving_side=1, towards=towards, scope="flap", flap_mask=flap[parent])
    taken: list[object] = []
    inner = linefold._incremental_fold
    monkeypatch.setattr(
        linefold, "_incremental_fold", lambda *a, **k: taken.append(inner(*a, **k)) or taken[-1]
    )
    got = fold_along_line(split, n, d, **kw)
    ref = fold_along_line(split, n, d, incremental=False, **kw)
    assert (got.valid, got.reason) == (ref.valid, ref.reason)
    assert got.attribution == ref.attribution
    assert got.valid
    assert got.state == ref.state and np.array_equal(got.state.pairs, ref.state.pairs)
    assert verify_state(got.state).valid and _layers_checked(got.state)
    crossed_fixed = (sides[0] == 0) & ~flap[parent]
    if (layer, op) in (("top", "valley"), ("bottom", "mountain")):
        # nothing is in the way: the other layer stays, crossed by the fold line, and the
        # incremental path (not the rebuild) produced the state
        assert crossed_fixed.any()
        assert len(taken) == 1 and not isinstance(taken[0], str), taken


def test_lines_clearly_cut_agrees_with_side_of_faces():
    """The batched line test used by the cheap env masks: where it says "cut", the
    simulator's own side_of_faces marks a face crossed (soundness); and away from the
    margin it finds every crossing."""
    from pathlib import Path

    from fold_env.sim.linefold import line_through, lines_clearly_cut, side_of_faces

    root = Path(__file__).resolve().parents[2]
    crane = canonicalize(load(root / "fold_env" / "data" / "crane.fold"))[0]
    sim = Level0Sim()
    state = FoldState.initial(crane)
    states = [state]
    rng = np.random.default_rng(0)
    for _ in range(30):  # a few folded states too
        e = int(rng.integers(crane.n_edges))
        res = sim.step(crane, states[-1], f"valley e{e} left all 180")
        if res.valid:
            states.append(res.next_state)
    assert len(states) > 1
    edges = np.arange(crane.n_edges)
    for st in states:
        cut = lines_clearly_cut(st, edges)
        for e in edges.tolist():
            u, v = crane.edges_vertices[e]
            n, d = line_through(st.vertices_folded[u], st.vertices_folded[v])
            side, s = side_of_faces(st, n, d)
            crossed = bool((side == 0).any())
            assert crossed >= cut[e], e  # cut implies crossed
            deep = 1e-6 * crane.scale
            clear = any(
                s[list(f)].min() < -deep and s[list(f)].max() > deep for f in crane.faces_vertices
            )
            assert cut[e] >= clear, e  # a clear crossing is found
        assert cut.any()


def test_layer_marks_of_loaded_starts_and_compound_results(monkeypatch: pytest.MonkeyPatch) -> None:
    """The incremental path builds on states known to be checked. An unfolded sheet is one
    whatever made it (here a FOLD frame round trip, as a loaded task start is); a folded
    state read back is not (nothing checked its order). A verified compound op's result
    is one (its pairs are the folded geometry's and its order was checked), so the simple
    folds after a collapse take the incremental path, with the full rebuild's results."""
    from fold_env.sim import linefold
    from fold_env.sim.state import _layers_checked
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category="waterbomb", split="train")[0])
    cp = inst.cp
    start = FoldState.from_fold_frame(cp, inst.start.to_fold_frame())
    assert start == inst.start and "_layers_checked" not in start.__dict__
    assert _layers_checked(start)
    folded = FoldState.from_fold_frame(cp, inst.target.to_fold_frame())
    assert len(folded.pairs) and not _layers_checked(folded)

    taken: list[object] = []
    inner = linefold._incremental_fold
    monkeypatch.setattr(
        linefold, "_incremental_fold", lambda *a, **k: taken.append(inner(*a, **k)) or taken[-1]
    )
    inc, full = Level0Sim(), Level0Sim(incremental=False)
    state, after_compound = start, 0
    for action in inst.actions:
        n_before = len(taken)
        r, ref = inc.step(cp, state, action), full.step(cp, state, action)
        assert r.valid and ref.valid and r.next_state == ref.next_state, action
        assert np.array_equal(r.next_state.pairs, ref.next_state.pairs), action
        if action.op.value in ("collapse", "squash", "petal", "rabbit_ear", "sink"):
            assert _layers_checked(r.next_state), action
            after_compound = 1
        elif action.op.value in ("valley", "mountain", "precrease") and len(taken) > n_before:
            # the path taken from a checked state is the incremental one
            assert not isinstance(taken[-1], str), (action, taken[-1])
            after_compound += after_compound > 0
        state = r.next_state
    assert state == inst.target
    assert after_compound > 1  # some simple fold came after a compound op
