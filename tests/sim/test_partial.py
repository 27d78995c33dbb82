"""Partial fold angles: 3-D states, the exact 3-D intersection check, and what a 3-D state
allows (docs/ops.md "Partial angles")."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import assume, event, given
from hypothesis import strategies as st
from reference_partial import crossing_length, reference_check
from test_properties import cps, prop_settings
from test_reverse import edge_between

from fold_env.sim.actions import ANGLE_BINS, FoldAction, Op, uses_slots
from fold_env.sim.episode import episode_from_fold, episode_to_fold
from fold_env.sim.level0 import Level0Sim
from fold_env.sim.partial import (
    OVERLAP_RTOL,
    PARTIAL_BINS,
    check_open_fold,
    crossing_pairs,
    rigid_poses,
)
from fold_env.sim.program import LineStep, run_line_program
from fold_env.sim.reasons import Reason
from fold_env.sim.state import FoldState, NotFlatFrameError, fold_axis, rotation3d
from fold_env.sim.verify import verify_state
from fold_env.tasks.catalog._bases import PRECREASES, PRELIMINARY, C

SIM = Level0Sim()


def act(op: str, edge: int | None = None, side: str = "left", scope: str = "all", angle=180.0):  # type: ignore[no-untyped-def]
    """A token action; the slots ``op`` does not use are dropped."""
    used = uses_slots(Op(op))
    slots = {"edge": edge, "side": side, "scope": scope, "angle": angle}
    data = {k: (v if u else None) for (k, v), u in zip(slots.items(), used, strict=True)}
    return FoldAction.from_dict({"op": op, **data})


@pytest.fixture(scope="module")
def half() -> tuple:
    """The unit square with its crease x = 1/2 (precreased: the CP has it)."""
    cp = run_line_program([LineStep("precrease", ((0.5, 0), (0.5, 1)), moving=(1, 0.5))]).final.cp
    e = int(np.flatnonzero(~cp.edges_is_boundary)[0])
    return cp, FoldState.initial(cp), e


@pytest.fixture(scope="module")
def preliminary() -> FoldState:
    return run_line_program([*PRECREASES, PRELIMINARY]).final


def moved_faces(s: FoldState) -> np.ndarray:
    assert s.open_fold is not None
    return np.flatnonzero(s.open_fold.moving)


# ----------------------------------------------------------------------------- canonical
def test_square_folded_in_half_at_90_is_an_l(half) -> None:  # type: ignore[no-untyped-def]
    cp, s0, e = half
    r = SIM.step(cp, s0, act("valley", e, angle=90))
    assert r.valid and r.reason is Reason.OK
    s = r.next_state
    assert not s.is_flat and s0.is_flat and s.t == 1
    assert (
        s.alpha[e] == 90.0
        and s.rho[e] == 0.5
        and r.mask.tolist() == [k == e for k in range(cp.n_edges)]
    )
    v = s.vertices_folded3d
    left = cp.vertices_coords[:, 0] < 0.25
    # the left half stands up at x = 1/2, towards the viewer (+z: valley, not turned over)
    np.testing.assert_allclose(v[left], np.c_[np.full(left.sum(), 0.5), cp.vertices_coords[left, 1], np.full(left.sum(), 0.5)], atol=1e-15)  # fmt: skip
    np.testing.assert_array_equal(v[~left, 2], 0.0)
    rot, _ = s.faces_transform3d()
    moving = moved_faces(s)
    assert len(moving) == 1
    # a valley turns the fronts towards each other: the wall's front faces +x
    np.testing.assert_allclose(rot[moving[0]][:, 2], [1.0, 0.0, 0.0], atol=1e-15)
    assert verify_state(s).valid
    # the base is the flat start: geometry and layer order kept
    assert s.base_state() == s0.evolve(rho=s.rho, t=1)
    # a mountain goes away from the viewer
    m = SIM.step(cp, s0, act("mountain", e, angle=90)).next_state
    assert m.alpha[e] == -90.0 and m.vertices_folded3d[left, 2].min() == -0.5


def test_turned_over_valley_lifts_towards_model_minus_z(half) -> None:  # type: ignore[no-untyped-def]
    cp, s0, e = half
    flipped = SIM.step(cp, s0, act("turn_over", angle=None)).next_state
    s = SIM.step(cp, flipped, act("valley", e, angle=45)).next_state
    assert s.open_fold is not None and s.open_fold.towards == -1
    assert s.vertices_folded3d[:, 2].min() < 0 and s.alpha[e] == -45.0
    # the viewer still sees it come towards them
    assert s.vertices_view3d[:, 2].max() > 0


def test_preliminary_base_flap_lifted_to_90(preliminary: FoldState) -> None:
    s0 = preliminary
    cp = s0.cp
    e = edge_between(cp, (0, 0), C)
    r = SIM.step(cp, s0, act("valley", e, side="right", scope="flap", angle=90))
    assert r.valid, r.info
    s = r.next_state
    assert moved_faces(s).tolist() == [0, 1]  # the two layers of one flap
    flat = SIM.step(cp, s0, act("valley", e, side="right", scope="flap", angle=180))
    assert flat.valid and r.info["moving_faces"] == flat.info["moving_faces"]
    of = s.open_fold
    assert of is not None and set(of.hinges.tolist()) == set(
        np.flatnonzero(flat.next_state.alpha != s0.alpha).tolist()
    )
    # the hinges are halfway between their base angle and the flat fold's
    np.testing.assert_allclose(s.alpha[of.hinges], (s0.alpha[of.hinges] + flat.next_state.alpha[of.hinges]) / 2)  # fmt: skip
    assert verify_state(s).valid
    # the stationary stack keeps its layer order
    assert np.array_equal(s.pairs, s0.pairs) and np.array_equal(s.above, s0.above)


def test_every_bin_of_the_preliminary_flap(preliminary: FoldState) -> None:
    cp = preliminary.cp
    e = edge_between(cp, (0, 0), C)
    keys = set()
    for a in PARTIAL_BINS:
        r = SIM.step(cp, preliminary, act("valley", e, side="right", scope="flap", angle=a))
        assert r.valid and verify_state(r.next_state).valid
        keys.add(r.next_state.key)
    assert len(keys) == len(PARTIAL_BINS)  # the key distinguishes angles


def test_trapped_flap_cannot_rise_through_the_layer_above(preliminary: FoldState) -> None:
    """A mountain (downwards) of the front flap alone would pass through the layers under
    it: the departure rule names the pair. The simulator's own flap takes those layers
    along (paper in the way), and then the fold is fine."""
    s0 = preliminary
    cp = s0.cp
    e = edge_between(cp, (0, 0), C)
    flat = SIM.step(cp, s0, act("mountain", e, side="right", scope="flap", angle=180))
    assert flat.valid
    # what the flap would be without the closure: the front flap alone (faces 0, 1)
    alone = np.zeros(cp.n_faces, dtype=bool)
    alone[[0, 1]] = True
    u, v = cp.edges_vertices[e]
    p, q = s0.vertices_folded[u], s0.vertices_folded[v]
    n = np.array([-(q - p)[1], (q - p)[0]]) / np.linalg.norm(q - p)
    side = 1 if (s0.vertices_folded[list(cp.faces_vertices[0])] @ n - n @ p).max() > 0 else -1
    axis = fold_axis(n, side, -1)
    hit = check_open_fold(s0, alone, p, axis, -1, 90.0)
    assert hit is not None and hit.kind == "departure"
    assert hit.moving_face in (0, 1) and not alone[hit.stationary_face]
    assert s0.order_of(hit.stationary_face, hit.moving_face) == -1  # it lies below
    deps, _ = reference_check(s0, alone, p, axis, -1, 90.0)
    assert (hit.moving_face, hit.stationary_face) in deps
    # with the layers in the way the simulator's flap is valid at every bin
    r = SIM.step(cp, s0, act("mountain", e, side="right", scope="flap", angle=90))
    assert r.valid and len(moved_faces(r.next_state)) == 4


def test_flap_under_a_layer_that_covers_the_hinge_blocks_a_valley(half) -> None:  # type: ignore[no-untyped-def]
    """A stationary face above the flap that overlaps its hinge region (here: the whole
    right half lying on the left half, and the left half lifted as a valley without it)."""
    cp, s0, e = half
    folded = SIM.step(cp, s0, act("valley", e, side="right", angle=180)).next_state
    right = np.flatnonzero(folded.faces_orientation < 0)  # the folded-over half, on top
    alone = folded.faces_orientation > 0  # the lower half alone would rise through it
    n = np.array([1.0, 0.0])
    axis = fold_axis(n, -1, 1)
    hit = check_open_fold(folded, alone, np.array([0.5, 0.0]), axis, 1, 22.5)
    assert hit is not None and (hit.kind, hit.stationary_face) == ("departure", int(right[0]))


def test_partial_needs_the_flat_fold_to_be_valid(half) -> None:  # type: ignore[no-untyped-def]
    cp, s0, _ = half
    outline = int(np.flatnonzero(cp.edges_is_boundary)[0])
    for a in (22.5, 90.0, 157.5):
        r = SIM.step(cp, s0, act("valley", outline, angle=a))
        assert not r.valid and r.reason is Reason.EDGE_NOT_CREASE and r.next_state is s0
    for a in (22.5, 90.0):
        r = SIM.step(cp, s0, act("precrease", outline, angle=a))
        assert not r.valid and r.reason is Reason.EDGE_NOT_CREASE and r.next_state is s0


def test_partial_precrease_swings_to_the_angle_and_back(half) -> None:  # type: ignore[no-untyped-def]
    """A precrease at a partial angle: the valley's swing to that angle, checked the same
    way, then back; the paper, its layers and α are as before, the hinge remembers the
    angle (ρ = angle / 180, never lowered)."""
    cp, s0, e = half
    r = SIM.step(cp, s0, act("precrease", e, angle=90))
    assert r.valid and r.reason is Reason.OK
    s = r.next_state
    assert s.is_flat and s.t == 1 and s.rho[e] == 0.5
    assert r.mask.tolist() == [k == e for k in range(cp.n_edges)]
    assert s.evolve(rho=s0.rho, t=0) == s0  # geometry, α and layer order unchanged
    assert verify_state(s).valid
    deeper = SIM.step(cp, s, act("precrease", e, angle=157.5)).next_state
    assert deeper.rho[e] == 157.5 / 180.0
    full = SIM.step(cp, deeper, act("precrease", e)).next_state
    assert full.rho[e] == 1.0
    again = SIM.step(cp, full, act("precrease", e, angle=45))
    assert again.valid and again.next_state.rho[e] == 1.0 and not again.mask.any()
    # a folded seed cannot be precreased, at any angle
    folded = SIM.step(cp, s0, act("valley", e)).next_state
    r = SIM.step(cp, folded, act("precrease", e, angle=90))
    assert not r.valid and r.reason is Reason.PRECONDITION and r.next_state is folded


# ----------------------------------------------------------------------------- from 3-D
def test_completing_at_180_equals_the_direct_flat_fold(preliminary: FoldState) -> None:
    cp = preliminary.cp
    for e, side in ((edge_between(cp, (0, 0), C), "right"), (edge_between(cp, (0, 1), C), "right")):  # fmt: skip
        for op in ("valley", "mountain"):
            direct = SIM.step(cp, preliminary, act(op, e, side=side, scope="flap"))
            if not direct.valid:
                continue
            s = preliminary
            for a in (45.0, 135.0, 67.5):  # up, further, back down
                r = SIM.step(cp, s, act(op, e, side=side, scope="flap", angle=a))
                assert r.valid, r.info
                s = r.next_state
            done = SIM.step(cp, s, act(op, e, side=side, scope="flap"))
            assert done.valid and done.next_state.is_flat
            got, want = done.next_state, direct.next_state
            assert got.t == preliminary.t + 4
            assert got == want.evolve(t=got.t)  # the canonical key, step counter aside
            for name in ("alpha", "rho", "faces_matrix", "faces_translation", "pairs", "above"):
                assert np.array_equal(getattr(got, name), getattr(want, name)), name


def test_unfold_after_partial_returns_to_the_base(preliminary: FoldState) -> None:
    cp = preliminary.cp
    e = edge_between(cp, (0, 0), C)
    s = SIM.step(cp, preliminary, act("valley", e, side="right", scope="flap", angle=112.5))
    s1 = s.next_state
    assert s1.open_fold is not None
    for hinge in s1.open_fold.hinges.tolist():
        r = SIM.step(cp, s1, act("unfold", hinge, side="left", angle=None))
        assert r.valid and r.next_state.is_flat
        back = r.next_state
        assert back == preliminary.evolve(rho=s1.rho, t=preliminary.t + 2)
        assert (back.rho >= preliminary.rho).all() and back.rho.max() == 1.0
        assert verify_state(back).valid
        # a flat state again: the other ops work
        assert SIM.step(cp, back, act("valley", e, side="right", scope="flap")).valid


def test_only_the_allowed_ops_from_a_3d_state(preliminary: FoldState) -> None:
    cp = preliminary.cp
    e = edge_between(cp, (0, 0), C)
    s = SIM.step(cp, preliminary, act("valley", e, side="right", scope="flap", angle=90)).next_state
    of = s.open_fold
    assert of is not None
    other = next(k for k in np.flatnonzero(~cp.edges_is_boundary).tolist() if k not in of.hinges)
    refused = [
        act("mountain", e, side="right", scope="flap", angle=90),  # the other way
        act("valley", other, angle=90),
        act("valley", other),
        act("mountain", other, scope="flap"),
        act("precrease", e),
        act("unfold", other, angle=None),
        *(act(op, e, angle=None) for op in ("inside_reverse", "outside_reverse")),
        *(act(op, e, angle=None) for op in ("squash", "petal", "rabbit_ear", "sink", "collapse")),
    ]
    for a in refused:
        r = SIM.step(cp, s, a)
        assert not r.valid and r.reason is Reason.NOT_FLAT, (a, r.reason)
        assert r.next_state is s and not r.mask.any()
        assert r.info["attribution"]["faces"] == moved_faces(s).tolist()
    assert Reason("not_flat") is Reason.NOT_FLAT
    # stop, turn_over, rotate keep the open fold
    for a in (act("stop", angle=None), act("turn_over", angle=None), act("rotate", angle=90)):
        r = SIM.step(cp, s, a)
        assert r.valid and r.next_state.open_fold is of
    # bad tokens stay bad tokens
    assert SIM.step(cp, s, [0, 10_000, 0, 0, 0]).reason is Reason.BAD_TOKEN


def test_turn_over_then_the_same_swing_is_the_mountain(half) -> None:  # type: ignore[no-untyped-def]
    cp, s0, e = half
    s = SIM.step(cp, s0, act("valley", e, angle=90)).next_state
    over = SIM.step(cp, s, act("turn_over", angle=None)).next_state
    assert SIM.step(cp, over, act("valley", e)).reason is Reason.NOT_FLAT
    done = SIM.step(cp, over, act("mountain", e))
    assert done.valid
    direct = SIM.step(
        cp, SIM.step(cp, s0, act("valley", e)).next_state, act("turn_over", angle=None)
    )
    assert done.next_state == direct.next_state.evolve(t=done.next_state.t)


def test_determinism(preliminary: FoldState) -> None:
    cp = preliminary.cp
    e = edge_between(cp, (0, 0), C)
    a = act("valley", e, side="right", scope="flap", angle=67.5)
    r1, r2 = SIM.step(cp, preliminary, a), SIM.step(cp, preliminary, a)
    assert r1.next_state == r2.next_state and r1.next_state.key == r2.next_state.key
    assert hash(r1.next_state) == hash(r2.next_state)
    np.testing.assert_array_equal(r1.next_state.vertices_folded3d, r2.next_state.vertices_folded3d)
    assert r1.next_state != SIM.step(cp, preliminary, act("valley", e, side="right", scope="flap", angle=90)).next_state  # fmt: skip


# ----------------------------------------------------------------------------- FOLD
def test_fold_frame_round_trip_of_a_3d_state(preliminary: FoldState) -> None:
    cp = preliminary.cp
    e = edge_between(cp, (0, 0), C)
    s = SIM.step(
        cp, preliminary, act("valley", e, side="right", scope="flap", angle=135)
    ).next_state
    s = SIM.step(cp, s, act("rotate", angle=45)).next_state
    frame = json.loads(json.dumps(s.to_fold_frame()))
    assert frame["frame_attributes"] == ["3D"]
    assert np.asarray(frame["vertices_coords"]).shape == (cp.n_vertices, 3)
    np.testing.assert_allclose(frame["vertices_coords"], s.vertices_view3d)
    back = FoldState.from_fold_frame(cp, frame)
    assert back == s and not back.is_flat
    # a 3-D frame that is not ours: a typed error
    foreign = {k: v for k, v in frame.items() if not k.startswith("l2f:open") and k != "l2f:base_vertices_coords"}  # fmt: skip
    with pytest.raises(NotFlatFrameError):
        FoldState.from_fold_frame(cp, foreign)
    tampered = dict(frame)
    tampered["vertices_coords"] = (np.asarray(frame["vertices_coords"]) + 0.01).tolist()
    with pytest.raises(NotFlatFrameError):
        FoldState.from_fold_frame(cp, tampered)
    # flat states keep their 2-D frames
    assert FoldState.from_fold_frame(cp, json.loads(json.dumps(preliminary.to_fold_frame()))) == preliminary  # fmt: skip
    # whole episodes with a 3-D frame round-trip
    doc = json.loads(json.dumps(episode_to_fold([preliminary, s], [None, None])))
    _, states, _ = episode_from_fold(doc)
    assert states[1] == s


# ----------------------------------------------------------------------------- kernel
def test_crossing_kernel_canonical_cases() -> None:
    """Two unit squares: hinged (L), crossing (X), resting on an edge (T), sharing a
    vertex, piercing, coplanar."""
    cp = run_line_program([]).final.cp  # one square face, corners (0,0)..(1,1)

    def pose(axis_deg: tuple[np.ndarray, float], shift) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
        axis, deg = axis_deg
        return rotation3d(axis, deg), np.asarray(shift, dtype=float)

    ex, ey = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    flat = (np.eye(3), np.zeros(3))
    cases = {
        "L": (flat, pose((ey, -90), [0, 0, 0]), False),  # hinged along x = 0
        "X": (flat, pose((ex, 90), [0, 0.5, -0.5]), True),  # crossing along y = 1/2
        "T": (flat, pose((ex, 90), [0, 0.5, 0]), False),  # an edge on the face's interior
        "vertex": (flat, pose((ey, -45), [1, 1, 0]), False),
        "pierce": (flat, pose((ex, 90), [0.25, 0.5, -0.2]), True),
        "coplanar": (flat, (np.eye(3), np.array([0.5, 0.5, 0])), False),
        "apart": (flat, pose((ex, 90), [0, 0.5, 0.1]), False),
    }
    for name, ((r0, t0), (r1, t1), expect) in cases.items():
        rot, trans = np.stack([r0, r1]), np.stack([t0, t1])
        two = _two_face_cp(cp)
        depth = crossing_pairs(two, rot, trans, np.array([0]), np.array([1]))
        assert (depth[0] > OVERLAP_RTOL) == expect, name
        corners = [r @ np.c_[two.vertices_coords[two.faces_vertices[0]], np.zeros(4)].T for r in (r0, r1)]  # fmt: skip
        ref = crossing_length(corners[0].T + t0, corners[1].T + t1, 1e-9)
        assert (ref > 1e-9) == expect, name
        if expect:
            assert depth[0] == pytest.approx(ref, abs=1e-9)


class _FaceSoup:
    """A stand-in CP: only vertices_coords, faces_vertices and scale are read. A plain
    class, not a SimpleNamespace: per-CP caches hold their CP by weak reference, keyed by
    identity, which a SimpleNamespace does not allow."""

    def __init__(self, **fields: object) -> None:
        self.__dict__.update(fields)


def _two_face_cp(cp):  # type: ignore[no-untyped-def]
    """A CP object with two copies of the unit square face (only vertices_coords,
    faces_vertices and scale are read by the kernel)."""

    return _FaceSoup(
        vertices_coords=cp.vertices_coords,
        faces_vertices=[list(cp.faces_vertices[0]), list(cp.faces_vertices[0])],
        scale=cp.scale,
    )


@st.composite
def polygon_pairs(draw):  # type: ignore[no-untyped-def]
    """Two random convex polygons (random regular-ish k-gons) posed randomly in 3-D."""
    out = []
    for _ in range(2):
        k = draw(st.integers(3, 6))
        angles = np.sort(draw(st.lists(st.floats(0, 2 * np.pi), min_size=k, max_size=k, unique=True)))  # fmt: skip
        r = draw(st.floats(0.3, 1.0))
        pts = np.c_[r * np.cos(angles), r * np.sin(angles)]
        axis = np.array(draw(st.tuples(*[st.floats(-1, 1)] * 3)))
        assume(np.linalg.norm(axis) > 0.1)
        rot = rotation3d(axis / np.linalg.norm(axis), draw(st.floats(0, 360)))
        shift = np.array(draw(st.tuples(*[st.floats(-0.7, 0.7)] * 3)))
        out.append((pts, rot, shift))
    return out


@prop_settings(300)
@given(polygon_pairs())
def test_crossing_kernel_matches_the_reference_on_random_polygons(pair) -> None:  # type: ignore[no-untyped-def]
    (p0, r0, t0), (p1, r1, t1) = pair
    assume(_convex_ok(p0) and _convex_ok(p1))

    two = _FaceSoup(
        vertices_coords=np.vstack([p0, p1]),
        faces_vertices=[list(range(len(p0))), list(range(len(p0), len(p0) + len(p1)))],
        scale=1.0,
    )
    depth = crossing_pairs(two, np.stack([r0, r1]), np.stack([t0, t1]), np.array([0]), np.array([1]))[0]  # fmt: skip
    c0 = np.c_[p0, np.zeros(len(p0))] @ r0.T + t0
    c1 = np.c_[p1, np.zeros(len(p1))] @ r1.T + t1
    ref = crossing_length(c0, c1, 1e-9)
    assume(not 1e-10 < max(ref, depth) < 1e-6)  # clear-cut cases only
    assert (depth > OVERLAP_RTOL) == (ref > OVERLAP_RTOL)
    if ref > 1e-6:
        assert depth == pytest.approx(ref, rel=1e-6, abs=1e-9)


def _convex_ok(p: np.ndarray) -> bool:
    """Strictly convex and CCW with no tiny sides (the kernel's faces are CP faces)."""
    d = np.roll(p, -1, axis=0) - p
    turn = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    return bool((turn > 1e-3).all() and (np.hypot(d[:, 0], d[:, 1]) > 1e-2).all())


# ----------------------------------------------------------------------------- random
def _random_flat_state(name: str, vecs: list[list[int]]) -> FoldState:
    cp = cps()[name]
    s = FoldState.initial(cp)
    for v in vecs:
        r = SIM.step(cp, s, v)
        if r.valid and r.next_state.is_flat:
            s = r.next_state
    return s


def _line_vec(cp):  # type: ignore[no-untyped-def]
    creases = np.flatnonzero(~cp.edges_is_boundary).tolist()
    return st.tuples(
        st.sampled_from([0, 1]), st.sampled_from(creases), st.integers(0, 1), st.integers(0, 1), st.just(7)
    ).map(list)  # fmt: skip


random_programs = st.sampled_from(sorted(cps())).flatmap(
    lambda name: st.tuples(
        st.just(name),
        st.lists(_line_vec(cps()[name]), min_size=0, max_size=4),
        _line_vec(cps()[name]),
        st.integers(0, len(PARTIAL_BINS) - 1),
    )
)


@prop_settings(60)
@given(random_programs)
def test_random_partial_folds_match_the_reference(program) -> None:  # type: ignore[no-untyped-def]
    """On random flat states, a random partial valley / mountain: valid iff its 180° fold
    is and the reference finds no departure and no crossing at any bin up to the angle;
    a valid result verifies and round-trips through FOLD."""
    name, vecs, last, k = program
    base = _random_flat_state(name, vecs)
    cp = base.cp
    vec = [*last[:4], k]
    r = SIM.step(cp, base, vec)
    flat = SIM.step(cp, base, [*last[:4], 7])
    if not flat.valid:
        assert not r.valid and r.reason is flat.reason and r.next_state is base
        return
    # From a flat base the flat fold's rules already imply the 3-D ones (the flap's
    # "paper in the way" closure; docs/design/partial-angles.md): never refused here.
    assert r.valid, r.info
    s = r.next_state
    of = s.open_fold
    assert of is not None and of.angle == ANGLE_BINS[k]
    moving, point, axis, towards = of.moving, of.point, of.axis, of.towards
    for a in [b for b in PARTIAL_BINS if b <= ANGLE_BINS[k]]:
        deps, crossings = reference_check(base, moving, point, axis, towards, a)
        assert not deps
        assert max(crossings.values(), default=0.0) <= OVERLAP_RTOL
    assert verify_state(s).valid
    assert FoldState.from_fold_frame(cp, json.loads(json.dumps(s.to_fold_frame()))) == s


@st.composite
def rigid_motions(draw):  # type: ignore[no-untyped-def]
    """A random flat state, a random set of its faces, and a random axis (any line of the
    model plane: faces may straddle it, so their rotated copies cross the others)."""
    name = draw(st.sampled_from(sorted(cps())))
    vecs = draw(st.lists(_line_vec(cps()[name]), max_size=3))
    base = _random_flat_state(name, vecs)
    n_f = base.cp.n_faces
    moving = np.array(draw(st.lists(st.booleans(), min_size=n_f, max_size=n_f)))
    assume(moving.any() and not moving.all())
    phi = draw(st.floats(0, np.pi))
    point = np.array(draw(st.tuples(st.floats(0, 1), st.floats(0, 1))))
    axis = np.array([np.cos(phi), np.sin(phi), 0.0])
    return base, moving, point, axis, draw(st.sampled_from(PARTIAL_BINS))


@prop_settings(40)
@given(rigid_motions())
def test_crossing_outcome_is_the_same_at_every_bin(motion) -> None:  # type: ignore[no-untyped-def]
    """Why check_open_fold evaluates the crossing test once: for a flat base and any
    rigid rotation of some of its faces about a line of the model plane, every pair's
    outcome is the same at every angle in (0°, 180°) (partial.py's docstring, 2.), even
    when the moving faces straddle the line and do cross the others."""
    base, moving, point, axis, _ = motion
    fa = np.repeat(np.flatnonzero(moving), (~moving).sum())
    fb = np.tile(np.flatnonzero(~moving), moving.sum())
    tol = OVERLAP_RTOL * base.cp.scale
    depths = [
        crossing_pairs(base.cp, *rigid_poses(base, moving, point, axis, a), fa, fb)
        for a in PARTIAL_BINS
    ]
    first = depths[0] > tol
    for d in depths[1:]:
        near = (np.minimum(d, depths[0]) < 1e-6) & (np.maximum(d, depths[0]) > 1e-10)
        assert ((d > tol) == first)[~near].all()


@prop_settings(60)
@given(rigid_motions())
def test_crossing_check_matches_the_reference_on_random_rigid_motions(motion) -> None:  # type: ignore[no-untyped-def]
    base, moving, point, axis, angle = motion
    rot, trans = rigid_poses(base, moving, point, axis, angle)
    fa = np.repeat(np.flatnonzero(moving), (~moving).sum())
    fb = np.tile(np.flatnonzero(~moving), moving.sum())
    depth = crossing_pairs(base.cp, rot, trans, fa, fb)
    _, ref = reference_check(base, moving, point, axis, 1, angle)
    for k, (m, s) in enumerate(zip(fa.tolist(), fb.tolist(), strict=True)):
        want = ref[(m, s)]
        if 1e-10 < max(want, depth[k]) < 1e-6:
            continue  # a near-touch: either answer is within tolerance
        assert (depth[k] > OVERLAP_RTOL) == (want > OVERLAP_RTOL), (m, s, depth[k], want)


@prop_settings(80)
@given(rigid_motions())
def test_crossing_kernel_equals_numpy_bit_for_bit(motion) -> None:  # type: ignore[no-untyped-def]
    """The compiled crossing test gives its numpy reference's depths, to the bit, for every
    pair of random rigid motions (crossing, touching and apart pairs alike)."""
    from reference_crossing import numpy_crossing_pairs

    base, moving, point, axis, angle = motion
    rot, trans = rigid_poses(base, moving, point, axis, angle)
    fa = np.repeat(np.flatnonzero(moving), (~moving).sum())
    fb = np.tile(np.flatnonzero(~moving), moving.sum())
    got = crossing_pairs(base.cp, rot, trans, fa, fb)
    ref = numpy_crossing_pairs(base.cp, rot, trans, fa, fb)
    assert got.tobytes() == ref.tobytes()
    event("crossing" if (ref > OVERLAP_RTOL * base.cp.scale).any() else "no crossing")
