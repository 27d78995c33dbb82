"""Verify OrigamiCode instances: build, replay both programs, check every state.

:func:`verify_instance` rebuilds an instance from its category
(:func:`~fold_env.tasks.build.build_instance`), then

1. replays the grounded token program on G* with :meth:`Level0Sim.step` from the unfolded
   start: every step must be valid, every state must pass the from-scratch
   :func:`~fold_env.sim.verify.verify_state`, and the last state must equal the target;
2. replays the instance's own line-mode program (the category's program mapped by the
   symmetry) from the blank square: every step must be valid and its final crease
   pattern, canonicalized, must be G* (coordinates, edges and M/V/F labels) — so a
   symmetric instance built by transport is checked against its own program too.
It also returns the instance's *sequence key* (a hash of the canonical CP with its labels
and of the token program), by which duplicates are found: two instances with the same key
are the same (CP, program) pair; and the release's two hashes (:mod:`.splits`: the CP
geometry reduced over the 8 symmetries, the token program), which ``learn2fold tasks
verify`` compares with the stored release.

:func:`verify_suite` runs it over many ids, in parallel over processes when asked.
"""

from __future__ import annotations

import hashlib
import time
from collections import Counter
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field

import numpy as np

from ..cp.canonical import canonicalize
from ..sim.level0 import Level0Sim
from ..sim.program import run_line_program
from ..sim.verify import verify_state
from .build import TaskBuildError, build_instance
from .splits import cp_geometry_hash, program_hash
from .suite import parse_instance_id
from .types import TaskInstance

__all__ = ["InstanceReport", "sequence_key", "verify_instance", "verify_suite"]


@dataclass
class InstanceReport:
    id: str
    category: str
    tier: str
    ok: bool
    steps: int = 0
    ops: list[str] = field(default_factory=list)
    #: How often each op occurs in the token program.
    op_counts: dict[str, int] = field(default_factory=dict)
    failed_step: int | None = None
    reason: str = ""
    message: str = ""
    key: str = ""
    cp_hash: str = ""
    program_hash: str = ""
    n_edges: int = 0
    n_faces: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def sequence_key(inst: TaskInstance) -> str:
    """A hash of (canonical CP with labels, token program): equal keys = duplicates."""
    cp = inst.cp
    h = hashlib.sha256()
    h.update(np.round(np.asarray(cp.vertices_coords), 9).tobytes())
    h.update(np.asarray(cp.edges_vertices, dtype=np.int64).tobytes())
    h.update("".join(cp.edges_assignment).encode())
    h.update("|".join(a.to_text() for a in inst.actions).encode())
    return h.hexdigest()[:32]


def verify_instance(iid: str, *, sim: Level0Sim | None = None) -> InstanceReport:
    """Build and independently replay one instance (see the module docstring)."""
    t0 = time.perf_counter()
    sim = sim or Level0Sim()
    cat, setting, g = parse_instance_id(iid)
    rep = InstanceReport(id=iid, category=cat.name, tier=cat.tier, ok=False)
    try:
        inst = build_instance(cat, setting, g, sim=sim)
    except TaskBuildError as exc:
        rep.failed_step, rep.reason, rep.message = exc.step, "build", str(exc)
        rep.seconds = time.perf_counter() - t0
        return rep
    rep.steps, rep.n_edges, rep.n_faces = inst.n_steps, inst.cp.n_edges, inst.cp.n_faces
    rep.cp_hash, rep.program_hash = cp_geometry_hash(inst.cp), program_hash(inst.actions)
    rep.op_counts = dict(sorted(Counter(a.op.value for a in inst.actions).items()))
    rep.ops = list(rep.op_counts)
    state = inst.start
    for k, action in enumerate(inst.actions):
        result = sim.step(inst.cp, state, action)
        if not result.valid:
            rep.failed_step, rep.reason = k, result.reason.value
            rep.message = f"token step {k} ({action.to_text()}) is invalid"
            break
        state = result.next_state
        check = verify_state(state)
        if not check.valid:
            rep.failed_step, rep.reason = k, check.reason.value
            rep.message = f"state after token step {k} fails the from-scratch check"
            break
    else:
        if state.evolve(t=0).key != inst.target.evolve(t=0).key:
            rep.reason, rep.message = "target", "the token program does not reach the target"
        else:
            problem = _line_program_problem(inst, sim)
            if problem:
                rep.reason, rep.message = "line_program", problem
            else:
                rep.ok = True
                rep.key = sequence_key(inst)
    rep.seconds = time.perf_counter() - t0
    return rep


def _line_program_problem(inst: TaskInstance, sim: Level0Sim) -> str:
    run = run_line_program(inst.line_program, sim=sim)
    if not run.valid:
        k = run.failed_step
        return f"line-mode step {k} is invalid ({run.results[k].reason.value})"
    last = run.final
    final, _ = canonicalize(
        last.cp.replace(edges_assignment=last.z.tolist(), edges_foldAngle=last.alpha)
    )
    cp = inst.cp
    if (
        final.n_edges != cp.n_edges
        or not np.allclose(final.vertices_coords, cp.vertices_coords, atol=1e-9 * cp.scale)
        or not np.array_equal(final.edges_vertices, cp.edges_vertices)
        or list(final.edges_assignment) != list(cp.edges_assignment)
    ):
        return "the line-mode program's crease pattern is not G*"
    return ""


def _one(iid: str) -> InstanceReport:
    return verify_instance(iid)


def verify_suite(ids: Iterable[str], *, workers: int = 1) -> Iterator[InstanceReport]:
    """Reports for ``ids`` in order; ``workers > 1`` uses that many processes."""
    ids = list(ids)
    if workers <= 1:
        sim = Level0Sim()
        for iid in ids:
            yield verify_instance(iid, sim=sim)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        yield from pool.map(_one, ids, chunksize=8)
