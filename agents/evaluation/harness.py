"""The evaluation harness: every prompt of a split, ``runs`` episodes each, one method.

``evaluate(EvalConfig(method="full", split="test_ood", runs=2), out_dir)``:

1. **Plan.** The split's prompts from the release (``val``: the 1,150 validation prompts;
   ``test_iid`` / ``test_ood``: the test prompts whose instance is in that split; ``train``:
   the training prompts, for debugging), in the release's order, the first ``limit`` of
   them; each prompt is run ``runs`` times with seeds hashed from (prompt id, run).
2. **Run.** Episodes (:func:`~agents.evaluation.episode.run_episode`) in chunks of one
   instance's prompts, in this process, a process pool (``workers``) or Ray tasks
   (``backend="ray"``). Each finished episode is appended to ``episodes.jsonl`` and
   flushed, so a killed run loses at most the episodes in flight: a rerun with the same
   output folder skips every (prompt, run) already recorded (a torn last line is
   ignored) and the summary is the same as an uninterrupted run's.
3. **Summarize** (:mod:`.report`): every metric of SPEC §10 with its count and 95%
   bootstrap interval, overall, per tier and per category, as JSON, CSV and Markdown,
   plus PNG plots.

Task ids of episodes name OrigamiCode instances; their tasks come from the env's own task
builder (:class:`~fold_env.envs.origami.generator.TaskGenerator`) without caps.
"""

from __future__ import annotations

import json
import os
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from fold_env.envs.origami.generator import TaskGenerator
from fold_env.envs.origami.specs import SpaceSpec
from fold_env.envs.origami.types import EnvTask
from fold_env.sim.level0 import Level0Sim
from fold_env.tasks.release import RELEASE, load_prompts
from fold_env.tasks.suite import SPLITS, instance_split

from .episode import episode_seed, run_episode
from .registry import get_method

__all__ = [
    "EvalConfig",
    "RunFolderError",
    "benchmark_task",
    "evaluate",
    "plan_episodes",
    "read_episodes",
]

#: Episodes end after the expert program's length plus this many more proposed actions.
EXTRA_STEPS = 8
_UNCAPPED = SpaceSpec(n_max=1 << 20, e_max=1 << 20)


@dataclass(frozen=True)
class EvalConfig:
    method: str
    split: str
    runs: int = 2
    limit: int | None = None
    per_category: int | None = None
    workers: int = 1
    backend: str = "process"
    seed: int = 0
    extra_steps: int = EXTRA_STEPS
    options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ValueError(f"unknown split {self.split!r}; expected one of {SPLITS}")
        if (
            self.runs < 1
            or self.workers < 1
            or any(n is not None and n < 1 for n in (self.limit, self.per_category))
        ):
            raise ValueError("runs, workers, limit and per_category must be at least 1")
        if self.backend not in ("process", "ray"):
            raise ValueError("backend must be 'process' or 'ray'")


_GENERATOR: TaskGenerator | None = None


def benchmark_task(iid: str) -> EnvTask:
    """The env task of an OrigamiCode instance (built once per process)."""
    global _GENERATOR
    if _GENERATOR is None:
        _GENERATOR = TaskGenerator(_UNCAPPED)
    return _GENERATOR.get(iid)


def split_prompts(split: str) -> list[dict[str, str]]:
    """The prompts of one split, in release order."""
    if split == "val":
        prompts = load_prompts("val")
    elif split == "train":
        prompts = load_prompts("train")
    else:
        prompts = [p for p in load_prompts("test") if instance_split(p.instance) == split]
    return [{"id": p.id, "instance": p.instance, "text": p.text} for p in prompts]


def plan_episodes(config: EvalConfig) -> list[tuple[dict[str, str], int]]:
    """(prompt, run) pairs, prompt-major."""
    prompts = split_prompts(config.split)
    if config.per_category is not None:
        seen: dict[str, int] = defaultdict(int)
        kept = []
        for p in prompts:
            category = p["instance"].split("/", 1)[0]
            if seen[category] < config.per_category:
                seen[category] += 1
                kept.append(p)
        prompts = kept
    if config.limit is not None:
        prompts = prompts[: config.limit]
    return [(p, r) for p in prompts for r in range(config.runs)]


def read_episodes(path: Path) -> list[dict[str, Any]]:
    """The records of an ``episodes.jsonl`` (a torn last line, from a kill, is skipped)."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def _drop_torn_tail(path: Path) -> None:
    """Cut a last line that a kill left without its newline, so appends start clean."""
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if not data.endswith(b"\n"):
        with path.open("r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)


def _run_chunk(
    method: str,
    options: dict[str, Any],
    items: list[tuple[dict[str, str], int]],
    seed: int,
    extra: int,
) -> list[dict[str, Any]]:
    agent = get_method(method).make(options)
    sim = Level0Sim()
    out = []
    for prompt, run in items:
        task = benchmark_task(prompt["instance"])
        max_steps = len(task.expert_actions or ()) + extra
        out.append(
            run_episode(
                agent,
                task,
                prompt,
                run=run,
                seed=episode_seed(prompt["id"], run, seed),
                max_steps=max_steps,
                method=method,
                sim=sim,
            )
        )
    return out


def _chunks(todo: list[tuple[dict[str, str], int]]) -> list[list[tuple[dict[str, str], int]]]:
    by_instance: dict[str, list[tuple[dict[str, str], int]]] = defaultdict(list)
    for item in todo:
        by_instance[item[0]["instance"]].append(item)
    return list(by_instance.values())


def _execute(config: EvalConfig, chunks: list[list]) -> Iterator[list[dict[str, Any]]]:
    args = (config.method, config.options)
    if config.backend == "ray":
        import ray

        if not ray.is_initialized():
            ray.init(num_cpus=config.workers, include_dashboard=False, log_to_driver=False)
        remote = ray.remote(_run_chunk)
        pending = [remote.remote(*args, c, config.seed, config.extra_steps) for c in chunks]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
        return
    if config.workers <= 1:
        for c in chunks:
            yield _run_chunk(*args, c, config.seed, config.extra_steps)
        return
    with ProcessPoolExecutor(max_workers=config.workers) as pool:
        futures = [
            pool.submit(_run_chunk, *args, c, config.seed, config.extra_steps) for c in chunks
        ]
        for fut in as_completed(futures):
            yield fut.result()


#: The settings an episode's record depends on: a folder's episodes are reused only under
#: the same ones (``runs``, ``limit``, ``per_category``, ``workers`` and ``backend`` only
#: choose or schedule episodes).
_EPISODE_SETTINGS = ("method", "split", "seed", "extra_steps", "options")


class RunFolderError(ValueError):
    """The output folder holds episodes of a run with other settings."""


def _check_same_settings(path: Path, config: EvalConfig) -> None:
    if not path.exists():
        return
    try:
        old = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return  # no readable settings: nothing to compare (the episodes say their method)
    new = json.loads(json.dumps(asdict(config)))  # tuples as lists, like the stored file
    diff = [k for k in _EPISODE_SETTINGS if old.get(k) != new.get(k)]
    if diff:
        raise RunFolderError(
            f"{path.parent} holds a run with other {', '.join(diff)} "
            f"({', '.join(f'{k}={old.get(k)!r}' for k in diff)}); its episodes would be mixed "
            "with this run's: give another output folder"
        )


def evaluate(
    config: EvalConfig,
    out_dir: str | Path,
    *,
    progress: Callable[[Iterable], Iterable] | None = None,
) -> dict[str, Any]:
    """Run (or finish) the evaluation in ``out_dir`` and write its summary; returns it."""
    from .report import write_summary

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _check_same_settings(out / "config.json", config)
    (out / "config.json").write_text(json.dumps(asdict(config), indent=2, sort_keys=True))
    log = out / "episodes.jsonl"
    plan = plan_episodes(config)
    wanted = {(p["id"], r) for p, r in plan}
    have = {(e["prompt_id"], e["run"]) for e in read_episodes(log) if e["method"] == config.method}
    todo = [(p, r) for p, r in plan if (p["id"], r) not in have]
    _drop_torn_tail(log)
    t0 = time.perf_counter()
    results = _execute(config, _chunks(todo))
    if progress is not None:
        results = progress(results)
    with log.open("a") as fh:
        for records in results:
            for rec in records:
                fh.write(json.dumps(rec) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
    wall = time.perf_counter() - t0
    episodes = [
        e
        for e in read_episodes(log)
        if e["method"] == config.method and (e["prompt_id"], e["run"]) in wanted
    ]
    episodes.sort(key=lambda e: (e["prompt_id"], e["run"]))
    meta = {
        "method": config.method,
        "split": config.split,
        "runs": config.runs,
        "release": RELEASE,
        "episodes": len(episodes),
        "planned": len(plan),
        "ran_now": len(todo),
        "wall_s_this_run": round(wall, 1),
        "workers": config.workers,
        "backend": config.backend,
    }
    return write_summary(episodes, out, meta)
