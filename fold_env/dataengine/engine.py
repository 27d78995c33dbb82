"""The data engine: expert and counterfactual transitions labelled by Level-0 (SPEC §6).

``generate(out_dir, config)`` writes a dataset directory:

* ``manifest.json`` — the config, the plan (which instances go in which shard), and for
  every finished shard its file name, transition count and SHA-256;
* ``shard-00000.npz`` … — compressed numpy archives (no pickles: loaded with
  ``allow_pickle=False``), one per group of instances.

**Plan.** Training instances (``split="train"``) are taken in a seeded order that
round-robins over categories (one setting's symmetric instances at a time), until the expected number of transitions (steps × (1 +
perturbation kinds that apply), counted from the line-mode programs, which need no
folding) reaches ``target_transitions``; they are cut into shards of at most
``instances_per_shard`` that hold whole settings (a setting is grounded once per run). The plan depends only on the registry and the config.

**Shard.** For each instance: build it (replay + ground), then for every expert step k
record the expert transition (s_k, a_k) and every perturbation of
:func:`~fold_env.dataengine.perturb.perturbations` (at s_k, or at the result of its prefix
action when that is valid), each labelled by :meth:`Level0Sim.step`: valid, reason,
attribution, the affected-edge mask (all false on invalid rows: an invalid step changes
nothing), the next state, and derived from them the per-edge ``violation`` target of an
invalid row (:func:`violation_target`) and the ``noop`` flag of a valid row that changes
nothing. The columns are listed in :mod:`fold_env.dataengine.schema`.

**Deterministic, resumable, parallel.** Every random choice is seeded by (seed, instance,
step, kind), so a shard's bytes do not depend on which process made it or when; a shard
whose file exists with the manifest's checksum is not made again; shards run in a process
pool (``workers``) or as Ray tasks (``backend="ray"``, needs the ``ray`` extra). Files are
written atomically, the manifest after every finished shard.
"""

from __future__ import annotations

import hashlib
import io
import json
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..cp.io.atomic import atomic_write_bytes, atomic_write_text
from ..cp.pattern import CreasePattern
from ..sim.actions import FoldAction
from ..sim.level0 import Level0Sim
from ..sim.reasons import Reason
from ..tasks.build import TaskBuildError
from ..tasks.registry import get_category
from ..tasks.suite import get_instance, list_instances, parse_instance_id
from .perturb import KINDS, perturbations, rng_for
from .schema import FORMAT_VERSION

__all__ = [
    "FORMAT_VERSION",
    "KIND_NAMES",
    "REASONS",
    "DataConfig",
    "generate",
    "make_plan",
    "make_shard",
    "violation_target",
]

#: Reason codes by index, as stored in the shards' ``reason`` column.
REASONS: tuple[str, ...] = tuple(r.value for r in Reason)
#: Transition kinds by index, as stored in the ``kind`` column (0 = expert).
KIND_NAMES: tuple[str, ...] = ("expert", *KINDS)


@dataclass(frozen=True)
class DataConfig:
    """Everything that decides a dataset's content (stored in its manifest)."""

    target_transitions: int = 76_000
    seed: int = 0
    split: str = "train"
    instances_per_shard: int = 16
    categories: tuple[str, ...] = ()  # empty: all

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["categories"] = list(self.categories)
        return d


# ----------------------------------------------------------------------------- plan
#: Line-step ops without a seed edge (only skip and swap perturb them), and the ops whose
#: angle slot a ``wrong_angle`` perturbation changes (see ``perturb.perturbations``).
_NO_EDGE_OPS = frozenset({"turn_over", "rotate", "stop"})
_ANGLE_OPS = frozenset({"valley", "mountain", "precrease"})
_PARTIAL_OPS = frozenset({"valley", "mountain"})


def _expected(iid: str) -> int:
    """Transitions an instance is expected to give, from its line program alone (no
    folding): the expert step, the edge kinds (wrong edge, near edge, side, scope, op,
    outline edge) for steps with a seed edge, ``wrong_angle`` for line folds, skip and swap
    before the last step, and ``after_partial`` for a valley or mountain before it. An
    estimate: grounding may split a step, a kind may find nothing to change, and a prefix
    may be invalid."""
    cat, setting, _ = parse_instance_id(iid)
    ops = [step.op for step in cat.program(setting)]
    total = 0
    for k, op in enumerate(ops):
        total += 1 + (0 if op in _NO_EDGE_OPS else 6) + (op in _ANGLE_OPS)
        if k + 1 < len(ops):
            total += 2 + (op in _PARTIAL_OPS)
    return total


#: Rough cost of labelling one transition of a step, by the step's op (compound ops and
#: reverse folds run a completion search or a full layer solve; line folds are cheap).
#: Only the order shards are handed to the workers depends on it (longest first, so the
#: last shards to finish are short ones), never a shard's content.
_OP_COST = {"collapse": 20, "squash": 20, "petal": 20, "rabbit_ear": 20, "sink": 20}
_OP_COST.update({"inside_reverse": 5, "outside_reverse": 5})


def _shard_cost(ids: list[str]) -> int:
    """Estimated cost of a shard (see ``_OP_COST``), from the line programs alone."""
    total = 0
    for iid in ids:
        cat, setting, _ = parse_instance_id(iid)
        total += sum(_OP_COST.get(step.op, 1) for step in cat.program(setting))
    return total


def make_plan(config: DataConfig) -> list[list[str]]:
    """The instance ids of every shard (see the module docstring).

    Instances are drawn setting by setting: the symmetric instances of one setting are
    consecutive (and so mostly in one shard), because a process grounds a setting once
    and carries it to its symmetries (:mod:`fold_env.tasks.build`).
    """
    ids = list_instances(split=config.split)
    if config.categories:
        for c in config.categories:
            get_category(c)  # unknown names raise KeyError
        ids = [i for i in ids if i.split("/")[0] in config.categories]
    by_cat: dict[str, dict[str, list[str]]] = {}
    for iid in ids:
        cat, setting, _ = iid.split("/")
        by_cat.setdefault(cat, {}).setdefault(setting, []).append(iid)
    queues: list[list[str]] = []
    for name, settings in by_cat.items():
        keys = list(settings)
        order = rng_for(config.seed, "plan", name).permutation(len(keys))
        queues.append([iid for i in order for iid in settings[keys[i]]])
    chosen: list[str] = []
    total = 0
    while total < config.target_transitions and any(queues):
        for q in queues:
            # one setting's instances at a time from each category, round-robin
            if not q or total >= config.target_transitions:
                continue
            head = q[0].rsplit("/", 1)[0]
            while q and q[0].rsplit("/", 1)[0] == head and total < config.target_transitions:
                iid = q.pop(0)
                chosen.append(iid)
                total += _expected(iid)
    # Shards hold whole settings: a setting split over two shards would be grounded twice
    # when the shards run in different processes (grounding a setting is most of an
    # instance's build; its symmetric instances are carried over from it). A shard closes
    # before a setting that would take it past ``instances_per_shard``; only a setting
    # larger than that (never with the default 16: a setting has at most 8 symmetries) is
    # cut, into shards of its own.
    n = config.instances_per_shard
    groups: dict[str, list[str]] = {}
    for iid in chosen:
        groups.setdefault(iid.rsplit("/", 1)[0], []).append(iid)
    shards: list[list[str]] = []
    cur: list[str] = []
    for group in groups.values():
        if cur and len(cur) + len(group) > n:
            shards.append(cur)
            cur = []
        if len(group) > n:
            shards.extend(group[i : i + n] for i in range(0, len(group), n))
            continue
        cur.extend(group)
    if cur:
        shards.append(cur)
    return shards


# ----------------------------------------------------------------------------- shards
def violation_target(cp: CreasePattern, attribution: dict[str, Any]) -> np.ndarray:
    """Per CP edge, whether an invalid step's attribution localizes its failure there.

    The target of the world model's violation head ĉ (SPEC §7): the edges the attribution
    names, every edge of a face it names, and every edge incident to a vertex it names.
    A failure attributed to faces (a crossed face, a layer conflict) or vertices (where a
    completion got stuck) is so localized on edges, the elements the model predicts on.
    ``attribution`` is a step result's ``info["attribution"]``; empty gives all false."""
    out = np.zeros(cp.n_edges, dtype=bool)
    edges = attribution["edges"]
    if len(edges):
        out[np.asarray(edges, dtype=np.int64)] = True
    if len(attribution["faces"]):
        faces_edges = cp.faces_edges
        for f in attribution["faces"]:
            out[faces_edges[int(f)]] = True
    if len(attribution["vertices"]):
        vertices_edges = cp.vertices_edges
        for v in attribution["vertices"]:
            out[vertices_edges[int(v)]] = True
    return out


#: A missing prefix in the ``prefix`` column.
_NO_PREFIX = [-1] * 5


class _Columns:
    """Growing columns of one shard; variable-length fields in CSR form (values + offsets).

    The columns and their meaning: :mod:`fold_env.dataengine.schema`."""

    def __init__(self) -> None:
        self.scalar: dict[str, list[Any]] = {
            k: []
            for k in (
                "instance",
                "step",
                "kind",
                "action",
                "prefix",
                "valid",
                "noop",
                "reason",
                "psi",
                "flipped",
                "t",
                "next_psi",
                "next_flipped",
                "next_t",
            )
        }
        self.ragged: dict[str, list[np.ndarray]] = {
            k: []
            for k in (
                "alpha",
                "rho",
                "next_alpha",
                "next_rho",
                "mask",
                "violation",
                "attr_vertices",
                "attr_edges",
                "attr_faces",
            )
        }

    def add(
        self,
        inst_idx: int,
        k: int,
        kind: int,
        state: Any,
        action: FoldAction,
        r: Any,
        *,
        prefix: FoldAction | None,
        noop: bool,
        violation: np.ndarray,
    ) -> None:
        s = self.scalar
        nxt = r.next_state
        s["instance"].append(inst_idx)
        s["step"].append(k)
        s["kind"].append(kind)
        s["action"].append(action.to_vector())
        s["prefix"].append(_NO_PREFIX if prefix is None else prefix.to_vector())
        s["valid"].append(bool(r.valid))
        s["noop"].append(noop)
        s["reason"].append(REASONS.index(r.reason.value))
        s["psi"].append(state.psi)
        s["flipped"].append(bool(state.flipped))
        s["t"].append(state.t)
        s["next_psi"].append(nxt.psi)
        s["next_flipped"].append(bool(nxt.flipped))
        s["next_t"].append(nxt.t)
        g = self.ragged
        g["alpha"].append(state.alpha.astype(np.float32))
        g["rho"].append(state.rho.astype(np.float32))
        g["next_alpha"].append(nxt.alpha.astype(np.float32))
        g["next_rho"].append(nxt.rho.astype(np.float32))
        g["mask"].append(np.asarray(r.mask, dtype=bool))
        g["violation"].append(violation)
        att = r.info["attribution"]
        g["attr_vertices"].append(np.asarray(att["vertices"], dtype=np.int32))
        g["attr_edges"].append(np.asarray(att["edges"], dtype=np.int32))
        g["attr_faces"].append(np.asarray(att["faces"], dtype=np.int32))

    def arrays(self) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        dtypes = {
            "action": np.int32,
            "prefix": np.int32,
            "valid": bool,
            "noop": bool,
            "flipped": bool,
            "next_flipped": bool,
        }
        for k, v in self.scalar.items():
            arr = np.asarray(v, dtype=dtypes.get(k, np.int32))
            out[k] = arr.reshape(-1, 5) if k in ("action", "prefix") else arr
        for k, parts in self.ragged.items():
            lengths = np.array([len(p) for p in parts], dtype=np.int64)
            out[f"{k}_offsets"] = np.concatenate([[0], np.cumsum(lengths)])
            dt = parts[0].dtype if parts else np.float32
            out[k] = np.concatenate(parts) if parts else np.zeros(0, dtype=dt)
        return out


def _expert_result(sim: Level0Sim, state: Any, nxt: Any) -> Any:
    """The expert step's :class:`StepResult` from the instance's own next state.

    The instance's states are the results of ``Level0Sim.step`` on its token program (the
    build replays, or for the identity the grounding keeps, each step's result; the
    simulator is deterministic), so the expert transition is that result: valid, ``ok``,
    empty attribution, the mask of what changed. Recomputing it would run the step (a
    completion search for a compound op) a second time. ``_valid`` is the simulator's own
    constructor of that result, so the labels cannot drift from ``step``'s."""
    return sim._valid(state, nxt, None, time.perf_counter())


def _bump(stats: dict[str, int], key: str, n: int = 1) -> None:
    stats[key] = stats.get(key, 0) + n


def _record(
    cols: _Columns,
    stats: dict[str, int],
    cp: CreasePattern,
    inst_idx: int,
    k: int,
    kind: str,
    state: Any,
    action: FoldAction,
    r: Any,
    prefix: FoldAction | None,
    noop: bool,
) -> None:
    """Add one labelled row (its violation target derived here) and count it."""
    if r.valid:
        violation = np.zeros(cp.n_edges, dtype=bool)
    else:
        violation = violation_target(cp, r.info["attribution"])
        _bump(stats, "violation:rows")
        _bump(stats, "violation:edges", int(np.count_nonzero(violation)))
        if not violation.any():
            _bump(stats, f"violation:empty:{r.reason.value}")
    cols.add(
        inst_idx,
        k,
        KIND_NAMES.index(kind),
        state,
        action,
        r,
        prefix=prefix,
        noop=noop,
        violation=violation,
    )
    if kind == "expert":
        _bump(stats, "expert")
    else:
        _bump(stats, f"{kind}:{'valid' if r.valid else 'invalid'}")
    if noop:
        _bump(stats, f"{kind}:noop")
    _bump(stats, f"reason:{r.reason.value}")


def make_shard(ids: list[str], seed: int) -> tuple[bytes, int, dict[str, int]]:
    """The shard's ``.npz`` bytes, its transition count and its counts.

    Counts (summed over shards into the manifest and the report): ``expert``;
    ``KIND:valid`` / ``KIND:invalid`` per perturbation kind; ``reason:REASON``;
    ``KIND:noop`` (expert included); ``violation:rows`` (invalid rows),
    ``violation:edges`` (their violation-target edges, summed) and
    ``violation:empty:REASON`` (invalid rows whose attribution names nothing, so whose
    target is empty); ``build_failed``."""
    sim = Level0Sim()
    cols = _Columns()
    cps: dict[str, list[np.ndarray]] = {"coords": [], "edges": [], "assign": [], "faces": []}
    stats: dict[str, int] = {}
    kept_ids: list[str] = []
    for iid in ids:
        try:
            inst = get_instance(iid)
        except TaskBuildError:
            _bump(stats, "build_failed")
            continue
        idx = len(kept_ids)
        kept_ids.append(iid)
        cp = inst.cp
        cps["coords"].append(np.asarray(cp.vertices_coords, dtype=np.float64))
        cps["edges"].append(np.asarray(cp.edges_vertices, dtype=np.int32))
        cps["assign"].append(np.frombuffer("".join(cp.edges_assignment).encode(), dtype=np.uint8))
        faces = [np.asarray(f, dtype=np.int32) for f in cp.faces_vertices]
        cps["faces"].append(np.concatenate([[len(faces)], [len(f) for f in faces], *faces]))
        acts = inst.actions
        # Steps already labelled on this instance, by (state index, action): ``skip`` at
        # s_k and the first half of ``swap`` at s_k are the same step (a_{k+1} at s_k), and
        # a perturbation may coincide with an expert action. Step is deterministic, so a
        # repeated (state, action) is looked up, not re-run.
        memo: dict[tuple[int, FoldAction], Any] = {}
        # Canonical keys without the step counter (``noop``), by state object; the states
        # are kept alive alongside, so an id is never reused while it is in the table.
        keys: dict[int, tuple[Any, bytes]] = {}

        def key0(state: Any, keys: dict = keys) -> bytes:
            got = keys.get(id(state))
            if got is None:
                got = keys[id(state)] = (state, state.evolve(t=0).key)
            return got[1]

        def step(k: int, state: Any, action: FoldAction, memo: dict = memo, cp: Any = cp) -> Any:
            key = (k, action)
            got = memo.get(key)
            if got is None:
                got = memo[key] = sim.step(cp, state, action)
            return got

        for k, a in enumerate(acts):
            s = inst.states[k]
            r = _expert_result(sim, s, inst.states[k + 1])
            memo[(k, a)] = r
            rows = [("expert", s, a, r, None)]
            for kind, b, prefix in perturbations(cp, acts, k, seed=seed, instance=iid):
                if prefix is None:
                    rows.append((kind, s, b, step(k, s, b), None))
                    continue
                first = step(k, s, prefix)
                if first.valid:  # else the row's state does not exist: no row
                    base = first.next_state
                    rows.append((kind, base, b, sim.step(cp, base, b), prefix))
            for kind, base, b, rb, prefix in rows:
                noop = bool(rb.valid) and key0(rb.next_state) == key0(base)
                _record(cols, stats, cp, idx, k, kind, base, b, rb, prefix, noop)
    arrays = cols.arrays()
    arrays["instance_ids"] = np.array(kept_ids, dtype=np.str_)
    for name, parts in cps.items():
        lengths = np.array([len(p) for p in parts], dtype=np.int64)
        arrays[f"cp_{name}_offsets"] = np.concatenate([[0], np.cumsum(lengths)])
        arrays[f"cp_{name}"] = np.concatenate(parts) if parts else np.zeros(0)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue(), len(arrays["kind"]), stats


def _shard_task(args: tuple[list[str], int]) -> tuple[bytes, int, dict[str, int]]:
    return make_shard(*args)


# ----------------------------------------------------------------------------- driver
@dataclass
class GenerateReport:
    out_dir: str
    shards: int
    made: int
    skipped: int
    transitions: int
    seconds: float
    stats: dict[str, int] = field(default_factory=dict)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def generate(
    out_dir: str | Path,
    config: DataConfig = DataConfig(),
    *,
    workers: int = 1,
    backend: str = "process",
    progress: Callable[[int, int], None] | None = None,
) -> GenerateReport:
    """Make (or finish) the dataset in ``out_dir``; see the module docstring."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = make_plan(config)
    mpath = out / "manifest.json"
    manifest: dict[str, Any] = {
        "format": FORMAT_VERSION,
        "config": config.to_dict(),
        "reasons": list(REASONS),
        "kinds": list(KIND_NAMES),
        "plan": plan,
        "shards": {},
    }
    if mpath.exists():
        old = json.loads(mpath.read_text())
        if old.get("format") != FORMAT_VERSION:
            raise ValueError(
                f"{out} holds a dataset of format {old.get('format')} (this engine writes "
                f"format {FORMAT_VERSION}); use a new directory"
            )
        if old.get("config") != manifest["config"] or old.get("plan") != plan:
            raise ValueError(
                f"{out} holds a dataset made with another config or plan; use a new directory"
            )
        manifest["shards"] = old.get("shards", {})
    todo = []
    for i in range(len(plan)):
        name = f"shard-{i:05d}.npz"
        entry = manifest["shards"].get(name)
        path = out / name
        if entry and path.exists() and _sha256(path.read_bytes()) == entry["sha256"]:
            continue
        todo.append(i)
    skipped = len(plan) - len(todo)

    def finish(i: int, data: bytes, n: int, stats: dict[str, int]) -> None:
        name = f"shard-{i:05d}.npz"
        atomic_write_bytes(out / name, data)
        manifest["shards"][name] = {"transitions": n, "sha256": _sha256(data), "stats": stats}
        atomic_write_text(mpath, json.dumps(manifest, indent=1, sort_keys=True))
        if progress is not None:
            progress(len(manifest["shards"]), len(plan))

    atomic_write_text(mpath, json.dumps(manifest, indent=1, sort_keys=True))
    if backend == "ray":
        _run_ray(plan, todo, config.seed, finish)
    elif workers <= 1:
        for i in todo:
            finish(i, *make_shard(plan[i], config.seed))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            order = sorted(todo, key=lambda i: -_shard_cost(plan[i]))  # longest first
            futs = {pool.submit(_shard_task, (plan[i], config.seed)): i for i in order}
            for fut in as_completed(futs):
                finish(futs[fut], *fut.result())
    total_stats: dict[str, int] = {}
    for entry in manifest["shards"].values():
        for k, v in entry["stats"].items():
            total_stats[k] = total_stats.get(k, 0) + v
    return GenerateReport(
        out_dir=str(out),
        shards=len(plan),
        made=len(todo),
        skipped=skipped,
        transitions=sum(e["transitions"] for e in manifest["shards"].values()),
        seconds=time.perf_counter() - t0,
        stats=total_stats,
    )


def _run_ray(
    plan: list[list[str]],
    todo: list[int],
    seed: int,
    finish: Callable[[int, bytes, int, dict[str, int]], None],
) -> None:
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise RuntimeError(
            "--backend ray needs the 'ray' extra: pip install 'learn2fold[ray]'"
        ) from exc
    if not ray.is_initialized():
        ray.init(ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(make_shard)
    order = sorted(todo, key=lambda i: -_shard_cost(plan[i]))  # longest first
    pending = {remote.remote(plan[i], seed): i for i in order}
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        ref = done[0]
        finish(pending.pop(ref), *ray.get(ref))
