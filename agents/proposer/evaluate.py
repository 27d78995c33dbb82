"""Evaluate the LM proposer teacher-forced along the expert programs of one split.

``learn2fold eval lm --split {val,test_iid,test_ood} [--checkpoint P] [--limit N]
[--equivalent] [--json]``
(:func:`eval_main`). The prompts of a split are the release's: ``val`` → the validation
prompts; ``test_iid`` / ``test_ood`` → the test prompts whose instance is in that split.
``--limit N`` keeps N of them, drawn without replacement with seed 0 (the same N every run).

For every prompt and every expert step t of its instance (the program's actions and the
final ``stop``), the model sees (prompt, G*, s_t, a_{t-1}) with the expert's own earlier
steps (teacher forcing) and is scored against the expert action a_t:

* ``action_acc``: the most likely whole action under π_θ — the exact argmax over the
  grammar's actions (top-1 of the best-first search, :func:`decode.top_k_ids`) — equals
  a_t;
* ``top8_hit``: a_t is among the 8 most likely whole actions under π_θ (exact top-8 over the
  slot tree; π_θ at temperature 1, no top-p, grammar-constrained), i.e. whether K = 8
  *distinct* greedy proposals would contain the expert's step;
* ``top8_equiv`` (with ``equivalent=True``, ``--equivalent``): the 8 hold a_t or an
  action that Level-0 takes from s_t to the same next state as a_t (another seed edge on
  the same fold line, the other side of a fold that moves the same paper): what the
  planner needs, since it scores next states; ``top8_hit`` is the stricter figure the
  targets are judged on;
* ``op_acc``, ``edge_acc``, ``side_acc``, ``scope_acc``, ``angle_acc``: per slot, the
  constrained argmax given the expert's earlier slots equals the expert's slot, over the
  steps whose expert action *uses* that slot (the op slot: every step; NONE slots are
  forced by the grammar and not counted).

Each figure pools steps over prompts (hits / steps), with a 95% bootstrap interval over
prompts (1,000 resamples of the prompt set, seed 0); ``n`` is the number of prompts,
``n_steps`` the number of scored steps.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from fold_env.tasks.prompts import Prompt
from fold_env.tasks.release import load_prompts
from fold_env.tasks.suite import instance_split

from .data import collate, load_examples
from .decode import slot_argmax, top_k_ids
from .proposer import DEFAULT_CHECKPOINT, Proposer
from .vocab import ids_to_action

__all__ = ["EQUIV_METRIC", "METRICS", "eval_main", "evaluate", "split_prompts"]

METRICS = ("action_acc", "top8_hit", "op_acc", "edge_acc", "side_acc", "scope_acc", "angle_acc")
_SLOT_METRICS = METRICS[2:]
#: The equivalence-aware top-8 (module docstring), computed only when asked for.
EQUIV_METRIC = "top8_equiv"


class _ExpertStates:
    """Whether a proposed action reaches the expert's next state (for ``top8_equiv``), on
    the expert states of :func:`fold_env.tasks.get_instance` (built once per process)."""

    def __init__(self) -> None:
        from fold_env.sim.level0 import Level0Sim

        self.sim = Level0Sim()

    def equivalent(self, iid: str, step: int, candidates: Sequence[tuple[int, ...]]) -> bool:
        from fold_env.tasks import get_instance

        inst = get_instance(iid)
        if step >= len(inst.actions):  # the expert stops: only stop itself is right
            return False
        state, target = inst.states[step], inst.states[step + 1].evolve(t=0)
        for ids in candidates:
            try:
                action = ids_to_action(ids, n_edges=inst.cp.n_edges)
            except ValueError:
                continue
            r = self.sim.step(inst.cp, state, action)
            if r.valid and r.next_state.evolve(t=0) == target:
                return True
        return False


def split_prompts(split: str, limit: int | None = None) -> list[Prompt]:
    """The release's prompts of ``split`` (``limit``: a seeded subset of that many)."""
    if split == "val":
        prompts = load_prompts("val")
    elif split in ("test_iid", "test_ood"):
        prompts = [p for p in load_prompts("test") if instance_split(p.instance) == split]
    else:
        raise ValueError(f"unknown evaluation split {split!r}; expected val, test_iid or test_ood")
    if limit is not None and limit < len(prompts):
        pick = np.random.default_rng(0).choice(len(prompts), size=limit, replace=False)
        prompts = [prompts[i] for i in sorted(pick)]
    return prompts


def _bootstrap(hits: np.ndarray, counts: np.ndarray, n_boot: int, seed: int) -> list[float]:
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(hits), size=(n_boot, len(hits)))
    h, c = hits[idx].sum(1), counts[idx].sum(1)
    vals = h / np.maximum(c, 1)
    return [float(np.percentile(vals, 2.5)), float(np.percentile(vals, 97.5))]


def evaluate(
    proposer: Proposer,
    split: str,
    *,
    limit: int | None = None,
    cache_dir: str | Path = "data/lm",
    k: int = 8,
    batch_size: int = 48,
    workers: int = 2,
    n_boot: int = 1000,
    progress: bool = True,
    equivalent: bool = False,
) -> dict[str, Any]:
    """The metrics of the module docstring on one split (see there for definitions)."""
    t0 = time.perf_counter()
    prompts = split_prompts(split, limit)
    ids = list(dict.fromkeys(p.instance for p in prompts))
    data = load_examples(cache_dir, ids, workers=workers, progress=progress)
    rows_of = data.rows_of()
    tok = [proposer.tokenizer.encode(p.text) for p in prompts]
    ex_prompt, ex_row = [], []
    for i, p in enumerate(prompts):
        rows = rows_of[p.instance]
        ex_prompt += [i] * len(rows)
        ex_row += list(rows)
    ex_prompt, ex_row = np.array(ex_prompt), np.array(ex_row)
    order = np.argsort(data.n_edges[ex_row], kind="stable")
    n_p = len(prompts)
    metrics = (*METRICS, EQUIV_METRIC) if equivalent else METRICS
    hits = {m: np.zeros(n_p) for m in metrics}
    counts = {m: np.zeros(n_p) for m in metrics}
    experts = _ExpertStates() if equivalent else None
    model, dev = proposer.model, proposer.device
    from tqdm import tqdm

    bar = tqdm(total=len(order), desc=f"eval lm {split}", unit="step", disable=not progress)
    with torch.inference_mode():
        for s in range(0, len(order), batch_size):
            sel = order[s : s + batch_size]
            rows, pis = ex_row[sel], ex_prompt[sel]
            b = collate(data, rows, [tok[i] for i in pis]).to(dev)
            expert = torch.from_numpy(data.action[rows].astype(np.int64)).to(dev)
            ctx = model.encode(b)
            arg = slot_argmax(model.slot_logits(ctx, expert[:, :4]), expert, ctx).cpu().numpy()
            top = top_k_ids(model, ctx, k)
            exp = expert.cpu().numpy()
            for j, pi in enumerate(pis):
                target = tuple(int(x) for x in exp[j])
                ranked = [ids_ for ids_, _ in top[j]]
                counts["action_acc"][pi] += 1
                counts["top8_hit"][pi] += 1
                hits["action_acc"][pi] += bool(ranked) and ranked[0] == target
                hits["top8_hit"][pi] += target in ranked
                if experts is not None:
                    counts[EQUIV_METRIC][pi] += 1
                    hits[EQUIV_METRIC][pi] += target in ranked or experts.equivalent(
                        prompts[pi].instance, int(data.step[rows[j]]), ranked
                    )
                uses = [True, exp[j, 1] > 0, exp[j, 2] > 0, exp[j, 3] > 0, exp[j, 4] > 0]
                for slot, name in enumerate(_SLOT_METRICS):
                    if uses[slot]:
                        counts[name][pi] += 1
                        hits[name][pi] += arg[j, slot] == exp[j, slot]
            bar.update(len(sel))
    bar.close()
    out: dict[str, Any] = {"split": split, "n": n_p, "n_steps": len(order)}
    for m in metrics:
        value = float(hits[m].sum() / max(1.0, counts[m].sum()))
        out[m] = {"value": value, "ci": _bootstrap(hits[m], counts[m], n_boot, 0)}
    out["k"] = k
    out["seconds"] = round(time.perf_counter() - t0, 1)
    return out


def format_table(results: Sequence[dict[str, Any]]) -> str:
    """A Markdown table of evaluation results (one row per split)."""
    metrics = [m for m in (*METRICS, EQUIV_METRIC) if all(m in r for r in results)]
    head = "| split | prompts | steps | " + " | ".join(metrics) + " |"
    lines = [head, "|" + "---|" * (3 + len(metrics))]
    for r in results:
        cells = [f"{r[m]['value']:.3f} [{r[m]['ci'][0]:.3f}, {r[m]['ci'][1]:.3f}]" for m in metrics]
        lines.append(f"| {r['split']} | {r['n']} | {r['n_steps']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def eval_main(args: argparse.Namespace) -> int:
    """The ``learn2fold eval lm`` entry point."""
    from learnkit.checkpoint import CheckpointError

    # one thread: the model is small, its batches are dominated by per-op overhead, and on a
    # shared 2-core machine a second thread was measured 3.5x slower, not faster
    torch.set_num_threads(1)
    try:
        proposer = Proposer.load(args.checkpoint)
    except (CheckpointError, FileNotFoundError) as exc:
        print(f"learn2fold eval lm: error: {exc}", file=sys.stderr)
        return 2
    res = evaluate(
        proposer,
        args.split,
        limit=args.limit,
        progress=not args.json,
        equivalent=getattr(args, "equivalent", False),
    )
    res["checkpoint"] = str(args.checkpoint or DEFAULT_CHECKPOINT)
    if args.json:
        print(json.dumps(res))
    else:
        print(format_table([res]))
    return 0
