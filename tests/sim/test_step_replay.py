"""Bit-level regression guard of the Level-0 token step on suite instances.

The simple fold's fast path (incremental layer order, arrays built once, see
``linefold._incremental_fold``) must give exactly what the reference path gives
(``Level0Sim(incremental=False)``, which rebuilds the whole layer problem): the same
validity, reason, attribution, moved faces and mask, and a next state with the same
bytes in every array (transforms, vertices, orientation, pairs, orders, angles), not just
an equal canonical key. Replayed: each instance's expert program, then random token
actions (valid and invalid, every simple op and a few others) from states along it and
along short random walks.
"""

from __future__ import annotations

import numpy as np
import pytest

from fold_env.sim.level0 import Level0Sim, StepResult
from fold_env.sim.state import FoldState, _layers_checked
from fold_env.tasks.suite import get_instance, list_instances

SIMPLE = ("valley", "mountain", "precrease", "unfold")


def _fingerprint(state: FoldState) -> tuple:
    arrays = (
        state.alpha,
        state.rho,
        state.faces_matrix,
        state.faces_translation,
        state.pairs,
        state.above,
        state.vertices_folded,
        state.faces_orientation,
    )
    return (
        state.key,
        tuple((a.dtype.str, a.shape, a.tobytes()) for a in arrays),
        (state.psi, state.flipped, state.t, _layers_checked(state)),
    )


def _outcome(r: StepResult) -> tuple:
    info = {k: v for k, v in r.info.items() if k != "time_ms"}
    return (r.valid, r.reason, info, r.mask.dtype.str, r.mask.tobytes(), _fingerprint(r.next_state))


def _actions(rng: np.random.Generator, n_edges: int, creases: np.ndarray) -> list[str]:
    out = []
    for _ in range(16):
        op = SIMPLE[rng.integers(len(SIMPLE))]
        e = (
            int(creases[rng.integers(len(creases))])
            if rng.random() < 0.85
            else int(rng.integers(n_edges))
        )
        side = ("left", "right")[rng.integers(2)]
        scope = ("all", "flap")[rng.integers(2)]
        out.append(f"{op} e{e} {side} {scope} {'-' if op == 'unfold' else '180'}")
    out += [f"valley e{n_edges} left all 180", f"valley e{int(creases[0])} left all 90"]
    out += [
        "turn_over - - - -",
        "rotate - - - 90",
        f"inside_reverse e{int(creases[-1])} left flap -",
    ]
    return out


@pytest.mark.parametrize("category", ["dog_face", "miura_ori", "waterbomb", "crane"])
def test_fast_step_is_bit_identical_to_the_reference(category: str) -> None:
    inst = get_instance(list_instances(category=category)[0])
    cp = inst.cp
    fast, ref = Level0Sim(), Level0Sim(incremental=False)
    for k, action in enumerate(inst.actions):
        r = fast.step(cp, inst.states[k], action)
        assert r.valid and r.next_state == inst.states[k + 1], (k, str(action))
        assert _outcome(r) == _outcome(ref.step(cp, inst.states[k], action)), (k, str(action))

    rng = np.random.default_rng(sum(map(ord, category)))
    creases = np.flatnonzero(~cp.edges_is_boundary)
    n_simple_valid = 0
    for k in sorted(set(rng.integers(0, len(inst.states), 3).tolist())):
        state = inst.states[k]
        for _ in range(3):
            reached = []
            for action in _actions(rng, cp.n_edges, creases):
                r = fast.step(cp, state, action)
                assert _outcome(r) == _outcome(ref.step(cp, state, action)), (k, action)
                if r.valid and action.split()[0] in SIMPLE:
                    reached.append(r.next_state)
            n_simple_valid += len(reached)
            if not reached:
                break
            state = reached[int(rng.integers(len(reached)))]
    assert n_simple_valid > 5
