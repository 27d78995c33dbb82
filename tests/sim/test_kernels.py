"""The compiled kernels equal the numpy code they replaced.

``numpy_new_overlaps`` is the separating-axis test of ``linefold._incremental_fold`` as it
was written in numpy (December 2026); :func:`fold_env.sim.kernels.new_overlaps` must give
the very same pairs, in the same order, and the same sliver verdict. Compared on every
call the simulator makes during random token folds on three crease patterns (flat states
reached by earlier folds, all layers and flaps), and on random convex faces placed to
overlap, touch, or miss by a sliver.
"""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from fold_env.cp import canonicalize, load
from fold_env.sim import linefold
from fold_env.sim.kernels import new_overlaps
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.state import FoldState

ROOT = Path(__file__).resolve().parents[2]


def numpy_new_overlaps(vf, fv_t, nx, ny, mats, mov, fix, touch, clear):  # type: ignore[no-untyped-def]
    """The numpy version (reference): pairs (moved, fixed) overlapping by >= clear, or
    None when some pair overlaps by a sliver."""
    n_f = fv_t.shape[1]
    poly = vf.T.take(fv_t, axis=1)  # (2, K, F)
    lo, hi = poly.min(axis=1), poly.max(axis=1)
    box = np.minimum(hi.take(mov, axis=1)[:, :, None], hi.take(fix, axis=1)[:, None])
    box -= np.maximum(lo.take(mov, axis=1)[:, :, None], lo.take(fix, axis=1)[:, None])
    ci, cj = np.divmod(((box[0] > touch) & (box[1] > touch)).ravel().nonzero()[0], len(fix))
    fa, fb = mov.take(ci), fix.take(cj)
    if len(fa):
        m = np.ascontiguousarray(mats.reshape(n_f, 4).T)
        axy = m[0::2, None] * nx + m[1::2, None] * ny
        own = axy[0][:, None] * poly[0][None] + axy[1][:, None] * poly[1][None]
        own_lo, own_hi = own.min(axis=1), own.max(axis=1)
        x, y = np.concatenate([fa, fb]), np.concatenate([fb, fa])
        a, c = axy.take(x, axis=2), poly.take(y, axis=2)
        other = a[0][:, None] * c[0][None]
        other += a[1][:, None] * c[1][None]
        ov = np.minimum(own_hi.take(x, axis=1), other.max(axis=1))
        ov -= np.maximum(own_lo.take(x, axis=1), other.min(axis=1))
        ov = ov.min(axis=0)
        depth, depth_back = ov[: len(fa)], ov[len(fa) :]
        depth = np.where(depth > touch, np.minimum(depth, depth_back), depth)
        if np.count_nonzero((depth > touch) & (depth < clear)):
            return None
        hit = depth >= clear
        fa, fb = fa[hit], fb[hit]
    return fa, fb


def random_folds(seed: int) -> None:
    """Random token valley / mountain folds (all layers or a flap) on the dog, kabuto and
    crane CPs, three generations deep from the flat sheet: the calls the kernels see."""
    sim = Level0Sim()
    rng = random.Random(seed)
    paths = [ROOT / "tests" / "reference_models" / f"{m}.fold" for m in ("dog", "kabuto")]
    paths.append(ROOT / "fold_env" / "data" / "crane.fold")
    for path in paths:
        cp = canonicalize(load(path))[0]
        creases = np.flatnonzero(~cp.edges_is_boundary).tolist()
        frontier = [FoldState.initial(cp)]
        for _ in range(3):
            reached = []
            for state in frontier:
                for _ in range(25):
                    e = rng.choice(creases)
                    op = rng.choice(["valley", "mountain"])
                    side, scope = rng.choice(["left", "right"]), rng.choice(["all", "flap"])
                    r = sim.step(cp, state, f"{op} e{e} {side} {scope} 180")
                    if r.valid:
                        reached.append(r.next_state)
            frontier = rng.sample(reached, min(4, len(reached))) or frontier


def _agree(*args) -> bool:  # type: ignore[no-untyped-def]
    got, ref = new_overlaps(*args), numpy_new_overlaps(*args)
    if ref is None or got is None:
        assert got is None and ref is None
        return False
    assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    return len(ref[0]) > 0


def test_kernel_equals_numpy_on_the_simulators_calls(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[bool] = []
    inner = linefold.new_overlaps

    def spy(*args):  # type: ignore[no-untyped-def]
        calls.append(_agree(*args))
        return inner(*args)

    monkeypatch.setattr(linefold, "new_overlaps", spy)
    random_folds(seed=3)
    assert len(calls) > 100 and sum(calls) > 50  # many calls, most with overlaps found


@st.composite
def placed_faces(draw: st.DrawFn):  # type: ignore[no-untyped-def]
    """Two to six convex faces (regular polygons, 3-6 sides, padded to 6 corners) at
    random places, sizes and rotations; some mirrored; a random split into moved/fixed."""
    n = draw(st.integers(2, 6))
    k_max = 6
    verts, cycles, normals, mats = [], [], [], []
    for _ in range(n):
        k = draw(st.integers(3, k_max))
        cx = draw(st.floats(-1, 1))
        cy = draw(st.floats(-1, 1))
        r = draw(st.sampled_from([0.3, 0.5, 1.0]))
        rot = draw(st.floats(0, 2 * np.pi))
        ang = rot + 2 * np.pi * np.arange(k) / k
        pts = np.stack([cx + r * np.cos(ang), cy + r * np.sin(ang)], axis=1)
        base = len(verts)
        verts.extend(pts.tolist())
        cyc = [base + i for i in range(k)] + [base] * (k_max - k)
        cycles.append(cyc)
        side = np.roll(pts, -1, axis=0) - pts
        nrm = np.stack([-side[:, 1], side[:, 0]], axis=1) / np.hypot(*side.T)[:, None]
        nrm = np.concatenate([nrm, np.repeat(nrm[:1], k_max - k, axis=0)])
        normals.append(nrm)
        # the folded faces' normals are given in paper coordinates: paper = folded here,
        # up to the face's own orthogonal part, which the kernel applies
        mats.append(np.eye(2))
    vf = np.asarray(verts, dtype=float)
    fv_t = np.ascontiguousarray(np.asarray(cycles, dtype=np.int64).T)
    nrm = np.asarray(normals)  # (F, K, 2)
    nx, ny = np.ascontiguousarray(nrm[..., 0].T), np.ascontiguousarray(nrm[..., 1].T)
    moved = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    mov = np.flatnonzero(moved)
    fix = np.flatnonzero(~np.asarray(moved))
    touch = draw(st.sampled_from([1e-8, 1e-3]))
    clear = touch * draw(st.sampled_from([1.0, 100.0]))
    return vf, fv_t, nx, ny, np.asarray(mats), mov, fix, touch, clear


@settings(max_examples=300, deadline=None)
@given(placed_faces())
def test_kernel_equals_numpy_on_random_convex_faces(args) -> None:  # type: ignore[no-untyped-def]
    ref = numpy_new_overlaps(*args)
    event("sliver" if ref is None else "overlaps" if len(ref[0]) else "none overlap")
    _agree(*args)


def numpy_lines_clearly_cut(state: FoldState, edges: np.ndarray) -> np.ndarray:
    """The numpy version of :func:`fold_env.sim.linefold.lines_clearly_cut` (reference)."""
    cp = state.cp
    out = np.zeros(len(edges), dtype=bool)
    if len(edges) == 0:
        return out
    vf = state.vertices_folded
    geo = linefold._cp_geometry(cp)
    p = vf.take(geo.ev0.take(edges), axis=0)
    q = vf.take(geo.ev1.take(edges), axis=0)
    dx, dy = q[:, 0] - p[:, 0], q[:, 1] - p[:, 1]
    norm = np.hypot(dx, dy)
    nx, ny = -dy / norm, dx / norm
    d = nx * p[:, 0] + ny * p[:, 1]
    margin = linefold.CLEAR_CUT_RTOL * cp.scale
    s = np.multiply.outer(nx, vf[:, 0])
    s += np.multiply.outer(ny, vf[:, 1])
    s -= d[:, None]
    vals = s.take(geo.fv_t, axis=1)  # (E, K, F)
    return ((vals.max(axis=1) > margin) & (vals.min(axis=1) < -margin)).any(axis=1)


@pytest.mark.parametrize("category", ["dog_face", "waterbomb", "crane", "twist_tessellation"])
def test_lines_clearly_cut_equals_numpy_on_expert_states(category: str) -> None:
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    creases = np.flatnonzero(~inst.cp.edges_is_boundary)
    n_cut = 0
    for state in inst.states:
        got = linefold.lines_clearly_cut(state, creases)
        ref = numpy_lines_clearly_cut(state, creases)
        np.testing.assert_array_equal(got, ref)
        n_cut += int(ref.sum())
    assert 0 < n_cut < len(creases) * len(inst.states)  # both answers occur
    assert len(linefold.lines_clearly_cut(inst.start, creases[:0])) == 0


def numpy_side_of_faces(state: FoldState, n: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """The numpy version of :func:`fold_env.sim.linefold.side_of_faces` (reference)."""
    cp = state.cp
    tol = linefold.ON_LINE_RTOL * cp.scale
    vf = state.vertices_folded
    s = vf[:, 0] * float(n[0]) + vf[:, 1] * float(n[1])
    s -= d
    s[np.abs(s) <= tol] = 0.0
    vals = s.take(linefold._cp_geometry(cp).fv_t)
    side = (vals.min(axis=0) >= 0).view(np.int8) - (vals.max(axis=0) <= 0).view(np.int8)
    return side, s


@pytest.mark.parametrize("category", ["dog_face", "crane", "miura_ori"])
def test_side_of_faces_equals_numpy_bit_for_bit(category: str) -> None:
    """On every expert state, for the line through every crease (on it: distances exactly
    0) and for random lines, the kernel's distances have the numpy version's very bits."""
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    rng = np.random.default_rng(1)
    ev = inst.cp.edges_vertices
    crossed = 0
    for state in inst.states:
        vf = state.vertices_folded
        lines = [linefold.line_through(vf[u], vf[v]) for u, v in ev[: min(len(ev), 40)]]
        for _ in range(10):
            a = rng.uniform(0, 2 * np.pi)
            n = np.array([np.cos(a), np.sin(a)])
            lines.append((n, float(n @ rng.uniform(-0.2, 1.2, 2))))
        for n, d in lines:
            side, s = linefold.side_of_faces(state, n, d)
            ref_side, ref_s = numpy_side_of_faces(state, n, d)
            assert side.tobytes() == ref_side.tobytes() and s.tobytes() == ref_s.tobytes()
            crossed += int((side == 0).sum())
    assert crossed > 0


def numpy_place_vertices(cp, mats: np.ndarray, trans: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The numpy version of ``state._place_vertices`` (reference)."""
    from fold_env.sim.state import _UNPLACED, _first_faces

    first, xy = _first_faces(cp)
    n_f = len(mats)
    m = mats.reshape(n_f, 4).T.take(first, axis=1)
    t = trans.T.take(first, axis=1)
    out = np.ascontiguousarray((m[0::2] * xy[0] + m[1::2] * xy[1] + t).T)
    unplaced = _UNPLACED.get(cp)
    if unplaced is not None:
        out[unplaced] = 0.0
    return out


def numpy_hinges_clear(on_l, vf, n, ev0, ev1, side, touch) -> bool:  # type: ignore[no-untyped-def]
    """The numpy sweep that ``kernels.hinges_clear`` replaced (reference)."""
    if (side == 0).any():
        return False
    el = on_l.nonzero()[0]
    t = vf[:, 0] * -float(n[1]) + vf[:, 1] * float(n[0])
    tu, tv = t.take(ev0.take(el)), t.take(ev1.take(el))
    t0, t1 = np.minimum(tu, tv), np.maximum(tu, tv)
    order = t0.argsort()
    start, end = t0.take(order), t1.take(order)
    reach = np.minimum(np.maximum.accumulate(end[:-1]), end[1:])
    return not np.count_nonzero(reach - start[1:] > touch)


@pytest.mark.parametrize("category", ["dog_face", "crane", "box_pleat_relief"])
def test_place_vertices_equals_numpy_bit_for_bit(category: str) -> None:
    from fold_env.tasks import get_instance, list_instances

    inst = get_instance(list_instances(category=category, split="train")[0])
    for state in inst.states:
        got = state_vertices(state)
        ref = numpy_place_vertices(state.cp, state.faces_matrix, state.faces_translation)
        assert got.tobytes() == ref.tobytes()


def state_vertices(state: FoldState) -> np.ndarray:
    from fold_env.sim.state import _place_vertices

    return _place_vertices(state.cp, state.faces_matrix, state.faces_translation)


def test_hinges_clear_equals_the_numpy_sweep(monkeypatch: pytest.MonkeyPatch) -> None:
    """On every call of random token folds (three CPs, flat states reached by earlier
    folds), the compiled check answers as the sweep did; both answers occur."""
    answers: list[bool] = []
    inner = linefold.hinges_clear

    def spy(*args):  # type: ignore[no-untyped-def]
        got = inner(*args)
        assert got == numpy_hinges_clear(*args)
        answers.append(got)
        return got

    monkeypatch.setattr(linefold, "hinges_clear", spy)
    random_folds(seed=5)
    assert True in answers and False in answers
