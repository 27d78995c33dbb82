"""Task selection: which crease pattern and goal an episode uses (Jumanji's "generator").

A :class:`TaskGenerator` is made once per env from the env's arguments and answers
:meth:`TaskGenerator.pick` at every reset with the env's seeded RNG, so seeded runs pick
the same instances. Two sources:

* **OrigamiCode instances** (:mod:`fold_env.tasks`): one instance id, or every instance of
  a category / tier / split. Instances are built on first use and kept for the process
  (building replays the reference program: ~0.1 s for the dog face, seconds for a crane).
* **A user's own crease pattern** (``cp=`` a file path or a :class:`CreasePattern`) with a
  ``target``: a FOLD folded frame or :class:`FoldState`, a list of target assignments
  (M/V/F/...) or of target angles, or nothing (the CP's own M/V labels are the goal). The
  CP is used as given (not canonicalized), so target lists follow its edge order.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...cp.io import load
from ...cp.pattern import CreasePattern, default_fold_angle
from ...sim.state import FoldState
from ...tasks import SPLITS, TIERS, all_categories, get_category, get_instance, list_instances
from ...tasks.registry import PENDING_MODULES
from ...tasks.suite import parse_instance_id
from .specs import SpaceSpec
from .types import EnvTask

__all__ = ["TaskGenerator", "TaskSelectionError"]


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
        self._cache: dict[str, EnvTask] = {}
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
            inst = get_instance(iid)
            self.spec.check_fits(inst.cp.n_vertices, inst.cp.n_edges, iid)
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
            target_alpha = np.asarray(inst.target.alpha, dtype=float)
            got = EnvTask(
                id=iid,
                cp=inst.cp,
                start=inst.start,
                target_alpha=target_alpha,
                goal_tokens=tokens,
                target=inst.target,
                expert_actions=inst.expert_actions,
                category=cat.name,
                tier=cat.tier,
            )
            self._cache[iid] = got
        return got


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
    spec.check_fits(cp.n_vertices, cp.n_edges, source)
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
