"""Task selection: which crease pattern and goal an episode uses (Jumanji's "generator").

A :class:`TaskGenerator` is made once per env from the env's arguments and answers
:meth:`TaskGenerator.pick` at every reset with the env's seeded RNG, so seeded runs pick
the same instances. Two sources:

* **OrigamiCode instances** (:mod:`fold_env.tasks`): one instance id, or every instance of
  a category / tier / split. Building an instance replays and grounds its reference
  program (0.1 s for a dog face, up to seconds for a crane), so a built instance is kept:
  for the process, shared by every generator (the envs of a vector env share it), and on
  disk (:class:`TaskCache`: ``$XDG_CACHE_HOME/learn2fold/tasks``, one small file per
  instance, keyed by a hash of the code that builds instances), so a reset draws a cached
  instance instead of rebuilding it, in later processes too.
* **A user's own crease pattern** (``cp=`` a file path or a :class:`CreasePattern`) with a
  ``target``: a FOLD folded frame or :class:`FoldState`, a list of target assignments
  (M/V/F/...) or of target angles, or nothing (the CP's own M/V labels are the goal). The
  CP is used as given (not canonicalized), so target lists follow its edge order.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ...cp.io import load
from ...cp.pattern import CreasePattern, default_fold_angle
from ...sim.actions import FoldAction, Op
from ...sim.state import FoldState
from ...tasks import SPLITS, TIERS, all_categories, get_category, get_instance, list_instances
from ...tasks.registry import PENDING_MODULES
from ...tasks.suite import parse_instance_id
from .specs import SpaceSpec, category_sizes
from .types import EnvTask

__all__ = ["TaskCache", "TaskGenerator", "TaskSelectionError"]

#: Built benchmark tasks of this process, by instance id (shared by every generator).
_BUILT: dict[str, EnvTask] = {}


class TaskSelectionError(ValueError):
    """The env's task arguments name nothing, or contradict each other."""


class TaskGenerator:
    """Resolves the env's task arguments to a list of candidates and picks one per reset."""

    def __init__(
        self,
        spec: SpaceSpec,
        *,
        task: str | None = None,
        category: str | None = None,
        tier: str | None = None,
        split: str | None = None,
        instance: str | None = None,
        cp: str | os.PathLike[str] | CreasePattern | None = None,
        target: Any = None,
    ) -> None:
        self.spec = spec
        self._cache = _BUILT
        self._user: EnvTask | None = None
        if cp is not None:
            if any(x is not None for x in (task, category, tier, split, instance)):
                raise TaskSelectionError(
                    "cp= (your own crease pattern) cannot be combined with task, category, "
                    "tier, split or instance"
                )
            self._user = _user_task(spec, cp, target)
            self.ids: tuple[str, ...] = (self._user.id,)
            return
        if target is not None:
            raise TaskSelectionError("target= is only used with cp= (your own crease pattern)")
        if task is not None:
            if "/" in task:
                instance = _merge("instance", instance, task)
            elif task in TIERS:
                tier = _merge("tier", tier, task)
            else:
                category = _merge("category", category, task)
        if instance is not None:
            try:
                parse_instance_id(instance)
            except KeyError as exc:
                raise TaskSelectionError(str(exc.args[0])) from None
            self.ids = (instance,)
            return
        if split is None:
            split = "train"
        if split not in SPLITS:
            raise TaskSelectionError(f"unknown split {split!r}; expected one of {SPLITS}")
        if tier is not None and tier not in TIERS:
            raise TaskSelectionError(f"unknown tier {tier!r}; expected one of {TIERS}")
        try:
            if category is not None:
                get_category(category)  # KeyError naming the known categories
                if category in PENDING_MODULES:
                    raise TaskSelectionError(
                        f"category {category!r} is not in the suite yet: "
                        f"{PENDING_MODULES[category]}"
                    )
            ids = list_instances(split=split, category=category, tier=tier)
        except KeyError as exc:
            raise TaskSelectionError(str(exc.args[0])) from None
        if not ids:
            raise TaskSelectionError(
                f"no instance with category={category!r}, tier={tier!r}, split={split!r}"
            )
        self.ids = tuple(ids)

    def pick(self, rng: np.random.Generator, instance: str | None = None) -> EnvTask:
        """The task of the next episode: ``instance`` if given, else one drawn with ``rng``."""
        if self._user is not None:
            if instance is not None and instance != self._user.id:
                raise TaskSelectionError(
                    f"this env folds your own crease pattern; instance {instance!r} is not it"
                )
            return self._user
        if instance is None:
            instance = self.ids[int(rng.integers(len(self.ids)))]
        return self.get(instance)

    def get(self, iid: str) -> EnvTask:
        """The task of one instance id (any OrigamiCode id, not only the selection's)."""
        if self._user is not None and iid == self._user.id:
            return self._user
        got = self._cache.get(iid)
        if got is None:
            try:
                cat, setting, _ = parse_instance_id(iid)
            except KeyError as exc:
                raise TaskSelectionError(str(exc.args[0])) from None
            cats = all_categories()
            tokens = np.array(
                [
                    1 + [c.name for c in cats].index(cat.name),
                    1 + TIERS.index(cat.tier),
                    1 + cat.settings().index(dict(setting)),
                ],
                dtype=np.int64,
            )
            tokens.setflags(write=False)
            disk = TaskCache.default()
            got = disk.load(iid, tokens, cat.name, cat.tier) if disk is not None else None
            if got is None:
                inst = get_instance(iid)
                got = EnvTask(
                    id=iid,
                    cp=inst.cp,
                    start=inst.start,
                    target_alpha=_readonly(np.asarray(inst.target.alpha, dtype=float)),
                    goal_tokens=tokens,
                    target=inst.target,
                    expert_actions=inst.expert_actions,
                    category=cat.name,
                    tier=cat.tier,
                )
                if disk is not None:
                    disk.store(got)
            self._cache[iid] = got
        self.spec.check_fits(got.cp.n_vertices, got.cp.n_edges, iid, fits=self.fitting_caps())
        return got

    @property
    def user_task(self) -> EnvTask | None:
        """The task of a user's own crease pattern (``cp=``), else None."""
        return self._user

    def size_needed(self) -> tuple[int, int] | None:
        """``(vertices, edges)`` of the largest crease pattern this generator can draw (a
        user's own CP: its size; benchmark instances: the largest of their categories,
        :func:`~fold_env.envs.origami.specs.category_sizes`), None where unknown."""
        if self._user is not None:
            return self._user.cp.n_vertices, self._user.cp.n_edges
        ids = self.ids
        if getattr(self, "_size_for", (None,))[0] is not ids:
            sizes = category_sizes()
            cats = {i.split("/", 1)[0] for i in ids}
            need = (
                (max(sizes[c][0] for c in cats), max(sizes[c][1] for c in cats))
                if cats <= set(sizes)
                else None
            )
            self._size_for = (ids, need)
        return self._size_for[1]

    def fitting_caps(self) -> tuple[int, int] | None:
        """The smallest ``(n_max, e_max)`` that fit every task of the selection (None
        where unknown)."""
        return self.size_needed()


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class TaskCache:
    """Built benchmark tasks on disk: one gzipped JSON file per instance (its canonical
    crease pattern as FOLD arrays and its token program), in a folder named by a hash of
    every source file that takes part in building instances (``fold_env/cp``, ``sim``,
    ``tasks``), so that a code change never serves a stale task.

    An entry also holds the target state's arrays (written by this very code, after the
    build verified every step), so loading costs a file read and the crease pattern's
    validation, not the build's replay and grounding search (seconds for a crane). An
    entry without them is replayed through Level-0; one whose target does not carry the
    crease pattern's labels is dropped and the instance is built again. Set
    ``L2F_TASK_CACHE`` to a folder to move the cache, or to ``0`` to turn it off; writes
    are atomic, and a cache that cannot be written is skipped silently.
    """

    _default: TaskCache | bool | None = False

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root) / _code_hash()[:16]

    @classmethod
    def default(cls) -> TaskCache | None:
        if cls._default is False:
            where = os.environ.get("L2F_TASK_CACHE")
            if where in ("0", "off", "no", "false"):
                cls._default = None
            else:
                home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
                cls._default = cls(where or home / "learn2fold" / "tasks")
        return cls._default  # type: ignore[return-value]

    def path(self, iid: str) -> Path:
        digest = hashlib.sha256(iid.encode()).hexdigest()[:24]
        return self.root / iid.split("/", 1)[0] / f"{digest}.json.gz"

    def store(self, task: EnvTask) -> None:
        cp = task.cp
        doc = {
            "id": task.id,
            "vertices_coords": cp.vertices_coords.tolist(),
            "edges_vertices": cp.edges_vertices.tolist(),
            "edges_assignment": cp.edges_assignment.tolist(),
            "edges_foldAngle": cp.edges_foldAngle.tolist(),
            "faces_vertices": [list(f) for f in cp.faces_vertices],
            "actions": [a.to_json() for a in task.expert_actions or ()],
        }
        t = task.target
        if t is not None and t.open_fold is None:
            doc["target"] = {
                "alpha": t.alpha.tolist(),
                "rho": t.rho.tolist(),
                "faces_matrix": t.faces_matrix.tolist(),
                "faces_translation": t.faces_translation.tolist(),
                "pairs": t.pairs.tolist(),
                "above": t.above.tolist(),
                "psi": int(t.psi),
                "flipped": bool(t.flipped),
                "t": int(t.t),
            }
        try:
            from ...cp.io.atomic import atomic_write_bytes

            path = self.path(task.id)
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(path, gzip.compress(json.dumps(doc).encode(), mtime=0))
        except OSError:
            return

    def load(self, iid: str, tokens: np.ndarray, category: str, tier: str) -> EnvTask | None:
        path = self.path(iid)
        try:
            doc = json.loads(gzip.decompress(path.read_bytes()))
        except (OSError, ValueError, EOFError):
            return None
        try:
            if doc.get("id") != iid:
                return None
            cp = CreasePattern.from_arrays(
                doc["vertices_coords"],
                doc["edges_vertices"],
                doc["edges_assignment"],
                doc["edges_foldAngle"],
                doc["faces_vertices"],
            )
            actions = tuple(FoldAction.from_json(a, n_edges=cp.n_edges) for a in doc["actions"])
            start = FoldState.initial(cp)
            state = _stored_state(cp, doc["target"]) if "target" in doc else None
            if state is None:
                state = _replay(cp, start, actions)
            if state is None or list(state.z) != list(cp.edges_assignment):
                return None
        except Exception:  # a damaged or foreign entry: build the instance instead
            return None
        return EnvTask(
            id=iid,
            cp=cp,
            start=start,
            target_alpha=_readonly(np.asarray(state.alpha, dtype=float).copy()),
            goal_tokens=tokens,
            target=state,
            expert_actions=actions,
            category=category,
            tier=tier,
        )


def _stored_state(cp: CreasePattern, t: dict[str, Any]) -> FoldState | None:
    """The target state as the build made it (its arrays, bit for bit; it was verified
    when it was built by this code)."""
    from ...sim.state import _mark_layers_checked

    n_e, n_f = cp.n_edges, cp.n_faces
    arrays = {
        "alpha": np.asarray(t["alpha"], dtype=np.float64).reshape(n_e),
        "rho": np.asarray(t["rho"], dtype=np.float64).reshape(n_e),
        "faces_matrix": np.asarray(t["faces_matrix"], dtype=np.float64).reshape(n_f, 2, 2),
        "faces_translation": np.asarray(t["faces_translation"], dtype=np.float64).reshape(n_f, 2),
        "pairs": np.asarray(t["pairs"], dtype=np.int64).reshape(-1, 2),
        "above": np.asarray(t["above"], dtype=np.int8).reshape(-1),
    }
    for a in arrays.values():
        a.setflags(write=False)
    if len(arrays["pairs"]) != len(arrays["above"]):
        return None
    state = FoldState(cp=cp, psi=int(t["psi"]), flipped=bool(t["flipped"]), t=int(t["t"]), **arrays)
    return _mark_layers_checked(state)


def _replay(cp: CreasePattern, start: FoldState, actions: Sequence[FoldAction]) -> FoldState | None:
    """The state the token program reaches from ``start`` (None if a step is invalid)."""
    from ...sim.level0 import Level0Sim

    sim, state = Level0Sim(), start
    for a in actions:
        if a.op is Op.STOP:
            break
        r = sim.step(cp, state, a)
        if not r.valid:
            return None
        state = r.next_state
    return state


_CODE_HASH: str | None = None


def _code_hash() -> str:
    """Hash of the source files that build benchmark instances."""
    global _CODE_HASH
    if _CODE_HASH is None:
        pkg = Path(__file__).resolve().parents[2]
        h = hashlib.sha256()
        for sub in ("cp", "sim", "tasks"):
            for f in sorted((pkg / sub).rglob("*.py")):
                h.update(str(f.relative_to(pkg)).encode() + b"\0" + f.read_bytes())
        _CODE_HASH = h.hexdigest()
    return _CODE_HASH


def _merge(what: str, given: str | None, from_task: str) -> str:
    if given is not None and given != from_task:
        raise TaskSelectionError(f"task={from_task!r} contradicts {what}={given!r}")
    return from_task


def _user_task(spec: SpaceSpec, cp_arg: Any, target: Any) -> EnvTask:
    if isinstance(cp_arg, CreasePattern):
        cp, source = cp_arg, "cp"
    else:
        source = os.fspath(cp_arg)
        cp = load(source)
    spec.check_fits(cp.n_vertices, cp.n_edges, source, fits=(cp.n_vertices, cp.n_edges))
    start = FoldState.initial(cp)
    alpha, tgt_state = _target_alpha(cp, target)
    tokens = np.zeros(3, dtype=np.int64)
    tokens.setflags(write=False)
    return EnvTask(
        id=f"user:{os.path.basename(source)}",
        cp=cp,
        start=start,
        target_alpha=alpha,
        goal_tokens=tokens,
        target=tgt_state,
    )


def _target_alpha(cp: CreasePattern, target: Any) -> tuple[np.ndarray, FoldState | None]:
    """Target angles (degrees) per edge of ``cp`` from any accepted ``target`` form."""
    n_e = cp.n_edges
    if target is None:
        return _from_assignment(cp, cp.edges_assignment), None
    if isinstance(target, FoldState):
        if target.cp.n_edges != n_e:
            raise TaskSelectionError("the target state belongs to another crease pattern")
        return np.asarray(target.alpha, dtype=float), target
    if isinstance(target, (str, os.PathLike)):
        path = os.fspath(target)
        try:
            with open(path, encoding="utf-8") as fh:
                data = json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise TaskSelectionError(f"{path}: cannot read the target ({exc})") from None
        frame = data
        if data.get("file_frames"):
            frame = data["file_frames"][-1]  # the last frame: the folded result
        if "edges_foldAngle" in frame and "vertices_coords" in frame and "faceOrders" in frame:
            try:
                state = FoldState.from_fold_frame(cp, frame)
            except (KeyError, ValueError, IndexError) as exc:
                raise TaskSelectionError(f"{path}: not a folded frame of this CP ({exc})") from None
            return _checked(np.asarray(state.alpha, float), n_e, path), state
        if "edges_foldAngle" in frame:
            return _checked(np.asarray(frame["edges_foldAngle"], float), n_e, path), None
        if "edges_assignment" in frame:
            return _from_assignment(cp, _checked(frame["edges_assignment"], n_e, path)), None
        raise TaskSelectionError(f"{path}: no edges_foldAngle or edges_assignment in the target")
    if isinstance(target, Sequence) or isinstance(target, np.ndarray):
        arr = np.asarray(target)
        _checked(arr, n_e, "target")
        if arr.dtype.kind in "US":
            return _from_assignment(cp, arr), None
        if arr.dtype.kind in "fiu":
            alpha = arr.astype(float)
            if not np.isfinite(alpha).all() or (np.abs(alpha) > 180).any():
                raise TaskSelectionError("target angles must be finite and within ±180°")
            return alpha, None
    raise TaskSelectionError(
        "target must be a FOLD file, a FoldState, a list of assignments or of angles, or None"
    )


def _checked(values: Any, n_e: int, source: str) -> Any:
    if len(values) != n_e:
        raise TaskSelectionError(
            f"{source}: the target has {len(values)} edges, the crease pattern {n_e}"
        )
    return values


def _from_assignment(cp: CreasePattern, assignment: Any) -> np.ndarray:
    alpha = np.array([default_fold_angle(str(a)) for a in assignment], dtype=float)
    alpha[np.asarray(cp.edges_is_boundary)] = 0.0
    return alpha
