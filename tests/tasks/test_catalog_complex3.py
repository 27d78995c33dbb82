"""Complex-tier OrigamiCode category, third batch: the dragon (blintzed bird base).

Every setting folds validly in line mode, the blintzed bird base is the reference bird
base mapped onto the blintzed square's diamond crease for crease (with the blintz layers'
reflected continuations), settings give distinct crease patterns, and the symmetries map
valid programs to valid programs folding the mapped pattern (a sample here; all settings ×
all symmetries in a slow test).

The settings share long prefixes (the base, the narrowing, the neck), so runs are cached
by program prefix: each distinct step sequence is replayed once.
"""

from __future__ import annotations

from dataclasses import replace
from multiprocessing import Queue, get_context
from pathlib import Path

import numpy as np
import pytest
from catalog_helpers import SIM, cp_key, creases, final_cp, fold_prefix_cached, same_lines
from shapely.geometry import LineString, box

from fold_env.cp import load
from fold_env.cp.canonical import apply_symmetry
from fold_env.sim.program import LineStep, run_line_program
from fold_env.sim.state import FoldState
from fold_env.tasks.build import TaskBuildError, build_instance, setting_key
from fold_env.tasks.catalog import dragon
from fold_env.tasks.catalog._bases import BIRD_BASE
from fold_env.tasks.symmetry import SYMMETRY_NAMES, transform_program

REFERENCE = Path(__file__).parent.parent / "reference_models"
CAT = dragon.CATEGORY
SETTINGS = {setting_key(s): s for s in CAT.settings()}

fold = fold_prefix_cached


def folded(key: str, symmetry: str = "identity") -> FoldState:
    return fold(tuple(transform_program(CAT.program(SETTINGS[key]), symmetry)))


def test_settings_count_and_ood_share() -> None:
    settings = CAT.settings()
    share = sum(CAT.is_ood(s) for s in settings) / len(settings)
    assert len(settings) == 30 and share == pytest.approx(0.2)
    assert CAT.tier == "complex" and CAT.source and CAT.ood_doc
    for s in settings:  # every program collapses, and blintzes first
        prog = CAT.program(s)
        assert [st.note for st in prog[:4]] == ["blintz"] * 4
        assert any(st.op == "collapse" for st in prog)


@pytest.mark.parametrize("key", sorted(SETTINGS))
def test_every_setting_folds_validly(key: str) -> None:
    state = folded(key)  # raises naming the first invalid step
    assert state.t == len(CAT.program(SETTINGS[key]))  # every step was replayed
    assert {"M", "V"} <= set(state.z.tolist())


def test_settings_give_distinct_crease_patterns() -> None:
    keys = [cp_key(final_cp(folded(k))) for k in sorted(SETTINGS)]
    assert len(set(keys)) == len(keys)


# --- the blintzed bird base, crease for crease ----------------------------------------------


def _diamond(p: np.ndarray) -> tuple[float, float]:
    """models.md C3's map onto the diamond, after the mirror y = 1/2."""
    x, y = p
    return ((x + y) / 2, 0.5 + (x - y) / 2)


# Each corner's quadrant of the square and the reflection across its blintz line.
_CORNER_MAPS = (
    (box(0, 0, 0.5, 0.5), lambda x, y: (0.5 - y, 0.5 - x)),
    (box(0.5, 0, 1, 0.5), lambda x, y: (y + 0.5, x - 0.5)),
    (box(0.5, 0.5, 1, 1), lambda x, y: (1.5 - y, 1.5 - x)),
    (box(0, 0.5, 0.5, 1), lambda x, y: (y - 0.5, x + 0.5)),
)


def _expected_blintzed_creases() -> dict[str, list]:
    """The reference bird base's creases on the diamond (senses reversed: the base is
    folded blintz side in), their reflected copies in the corner triangles (the blintz
    layers lie face down, so their paper sense is the reference's), and the blintz lines."""
    ref = load(REFERENCE / "bird_base.fold")
    out: dict[str, list] = {"M": [], "V": []}
    flip = {"M": "V", "V": "M"}
    for (a, b), z in zip(ref.edges_vertices, ref.edges_assignment, strict=True):
        if z not in ("M", "V"):
            continue
        p, q = _diamond(ref.vertices_coords[a]), _diamond(ref.vertices_coords[b])
        out[flip[z]].append((p, q))
        for quad, reflect in _CORNER_MAPS:
            piece = quad.intersection(LineString([p, q]))
            if piece.is_empty or piece.length < 1e-9:
                continue
            (u, v) = (reflect(*c) for c in (piece.coords[0], piece.coords[-1]))
            on_edge = any(
                abs(u[i] - v[i]) < 1e-9 and min(abs(u[i]), abs(1 - u[i])) < 1e-9 for i in (0, 1)
            )
            if not on_edge:  # a piece on a midline lands on the raw edge: no crease
                out[z].append((u, v))
    mids = [(0.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.0, 0.5)]
    out["V"] += [(mids[i], mids[(i + 1) % 4]) for i in range(4)]
    return out


def test_blintzed_bird_base_is_the_mapped_reference_bird_base() -> None:
    state = fold(dragon.BLINTZED_BIRD_BASE)
    want = _expected_blintzed_creases()
    assert want["M"] and want["V"]
    for z in ("M", "V"):
        assert same_lines(creases(state, z), want[z]), z


def test_blintz_outside_fails_at_the_front_petal_fold() -> None:
    # Why the module folds the base blintz side in: the plain R45° map with the senses kept
    # (blintz layers outside) cannot lift the front petal.
    def rot45(p):  # type: ignore[no-untyped-def]
        if p is None:
            return None
        x, y = p[0] - 0.5, p[1] - 0.5
        return (0.5 + (x - y) / 2, 0.5 + (x + y) / 2)

    def outside(s: LineStep) -> LineStep:
        cr = []
        for p, q, z in s.creases:  # the diamond's segment, then its continuations
            cr.append((rot45(p), rot45(q), z))
            cr.extend(dragon._continuations(rot45(p), rot45(q), z))  # the opposite sense
        th = None if s.through is None else (rot45(s.through[0]), rot45(s.through[1]))
        return replace(
            s, through=th, moving=rot45(s.moving), flap=rot45(s.flap), hold=rot45(s.hold),
            creases=tuple(cr),
        )  # fmt: skip

    prog = [*dragon.BLINTZ, *(outside(s) for s in BIRD_BASE)]
    run = run_line_program(prog, sim=SIM)
    k = run.failed_step
    assert k is not None and prog[k].note == "petal fold" and prog[k - 1].op == "precrease"
    assert run.results[k].reason == "no_layer_order"


# --- symmetries ----------------------------------------------------------------------------


def _symmetry_sample() -> list[tuple[str, str]]:
    keys = sorted(SETTINGS)
    return [(keys[(7 * k + 3) % len(keys)], g) for k, g in enumerate(SYMMETRY_NAMES[1:])]


def _check_symmetric(key: str, symmetry: str) -> None:
    mapped = apply_symmetry(final_cp(folded(key)), symmetry)
    assert cp_key(final_cp(folded(key, symmetry))) == cp_key(mapped)


@pytest.mark.parametrize(("key", "symmetry"), _symmetry_sample())
def test_symmetric_programs_fold_the_mapped_crease_pattern(key: str, symmetry: str) -> None:
    _check_symmetric(key, symmetry)


@pytest.mark.slow
@pytest.mark.parametrize("symmetry", SYMMETRY_NAMES[1:])
def test_every_setting_folds_under_every_symmetry(symmetry: str) -> None:
    for key in sorted(SETTINGS):
        _check_symmetric(key, symmetry)


GROUNDING_LIMIT_S = 30


def _build_reference(out: Queue) -> None:  # type: ignore[type-arg]
    setting = CAT.settings()[0]
    try:
        inst = build_instance(CAT, setting, "identity")
        out.put(("ok", inst.n_steps, inst.ood is CAT.is_ood(setting)))
    except TaskBuildError as exc:
        out.put(("error", str(exc), False))


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    # the answer comes in about 20 s here: a slower machine may hit the time limit first
    raises=(AssertionError, TimeoutError),
    reason=(
        "grounding fails at step 13, the front petal fold of the blintzed base: the petal "
        "completion that reproduces it cannot be proven the least-cost one within the node "
        "cap (docs/design/complex-tier-pending.md), so no token action reproduces the step; "
        "with the compiled completion search the split trials reach that answer within the "
        "time limit (the Python search ran over 15 min)"
    ),
)
def test_build_instance_grounds_the_reference_setting() -> None:
    # In a child process, so a grounding search that does not end is stopped.
    ctx = get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=_build_reference, args=(out,))
    child.start()
    child.join(GROUNDING_LIMIT_S)
    if child.is_alive():
        child.kill()
        child.join()
        raise TimeoutError(f"build_instance ran over {GROUNDING_LIMIT_S} s")
    status, detail, ood_ok = out.get(timeout=10)
    assert status == "ok", detail
    assert detail > 0 and ood_ok
