"""Train the LM proposer by maximum likelihood on expert steps (paper eq. 1).

``learn2fold train lm --config configs/lm.yaml [--out DIR] [--resume] [key=value ...]``
(:func:`train_main`). The loss of one example is −log π_θ(a_t | g, G*, s_t) = −Σ_k log π_θ(a_t,k
| C_t, a_t,<k) under the *grammar-constrained* slot distributions — the same distribution
decoding samples from — so slots an op does not use cost nothing. Examples are every expert
step (and the final ``stop``) of the train split's instances, each paired per epoch with one
of its instance's released training prompts drawn at random.

Optionally (``negatives=<data-engine dir>``, ``unlikelihood_weight > 0``) the data engine's
simulator-verified *invalid* perturbations at expert states add an unlikelihood term
−w · log(1 − π_θ(a⁻ | C)) (Welleck et al., 2019), pushing probability off actions Level-0
rejects.

The run is deterministic for a seed on CPU (seeded shuffles, deterministic kernels), logs to
``<out>/log.csv`` (and TensorBoard where installed), shows a tqdm bar, keeps a resumable
``<out>/last.safetensors`` (every ``save_every`` steps and at each epoch's end; ``--resume``
continues exactly where it stopped), and finishes with ``<out>/model.safetensors``, its
sidecar and ``<out>/tokenizer.json``. CPU by default, CUDA with ``device=auto|cuda``, DDP
under ``torchrun`` (each rank takes every world-size-th batch).
"""

from __future__ import annotations

import io
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import torch

from fold_env.tasks.release import RELEASE, load_prompts
from fold_env.tasks.suite import list_instances
from learnkit.checkpoint import load_training_state, save_training_state
from learnkit.config import config_dict, load_config
from learnkit.runlog import RunLog
from learnkit.runtime import ddp_context, pick_device, seed_everything

from .config import TrainConfig
from .data import StepData, bucketed_batches, collate, load_examples, precompute_geometry
from .decode import slot_argmax, slot_logps
from .model import ProposerLM
from .proposer import Proposer
from .tokenizer import WordTokenizer

__all__ = ["ResumeError", "install", "prompt_table", "train", "train_main"]

#: Config keys that may change between a run and its resumption.
_RESUMABLE = {
    "max_minutes",
    "max_steps",
    "progress",
    "log_every",
    "save_every",
    "workers",
    "threads",
}


class ResumeError(ValueError):
    """``--resume`` without a stopped run to continue, or with another config."""


def train_main(config_path: str | None, overrides: list[str], out: str, resume: bool) -> int:
    """The ``learn2fold train lm`` entry point: 0 on a finished run (or one stopped by
    ``max_minutes`` / ``max_steps``), 2 on a bad config or an impossible ``--resume``."""
    cfg = load_config(TrainConfig, config_path, overrides)
    try:
        train(cfg, out, resume=resume)
    except ResumeError as exc:
        print(f"learn2fold train lm: error: {exc}", file=sys.stderr)
        return 2
    return 0


def prompt_table(tok: WordTokenizer, which: str, ids: list[str]) -> list[list[list[int]]]:
    """Per instance of ``ids``, the token ids of its prompts in set ``which``."""
    index = {iid: i for i, iid in enumerate(ids)}
    table: list[list[list[int]]] = [[] for _ in ids]
    for p in load_prompts(which):
        i = index.get(p.instance)
        if i is not None:
            table[i].append(tok.encode(p.text))
    return [t or [[]] for t in table]


def _param_groups(model: torch.nn.Module, wd: float) -> list[dict]:
    decay = [p for n, p in model.named_parameters() if p.dim() >= 2 and "emb" not in n]
    rest = [p for n, p in model.named_parameters() if not (p.dim() >= 2 and "emb" not in n)]
    return [{"params": decay, "weight_decay": wd}, {"params": rest, "weight_decay": 0.0}]


def _schedule(cfg: TrainConfig, total: int):
    def f(step: int) -> float:
        if step < cfg.warmup_steps:
            return (step + 1) / cfg.warmup_steps
        frac = min(1.0, (step - cfg.warmup_steps) / max(1, total - cfg.warmup_steps))
        return cfg.min_lr_ratio + (1 - cfg.min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * frac))

    return f


def _epoch_plan(cfg: TrainConfig, data: StepData, epoch: int, n_prompts: np.ndarray):
    rng = np.random.default_rng([cfg.seed, epoch])
    batches = list(bucketed_batches(data.n_edges, cfg.batch_size, rng))
    choice = rng.integers(0, 1 << 30, size=len(data)) % n_prompts[data.inst]
    return batches, choice


def teacher_forced(
    model: ProposerLM,
    data: StepData,
    prompts: list[list[list[int]]],
    rows: np.ndarray,
    bs: int = 128,
) -> dict[str, float]:
    """Mean NLL and whole-action teacher-forced accuracy over ``rows`` (first prompt each)."""
    nll = acc = 0.0
    model.eval()
    with torch.inference_mode():
        for s in range(0, len(rows), bs):
            r = rows[s : s + bs]
            b = collate(data, r, [prompts[i][0] for i in data.inst[r]])
            ids = torch.from_numpy(data.action[r].astype(np.int64))
            logits, ctx = model(b, ids)
            nll += float(-slot_logps(logits, ids, ctx).sum())
            acc += float((slot_argmax(logits, ids, ctx) == ids).all(1).sum())
    model.train()
    return {"nll": nll / max(1, len(rows)), "acc": acc / max(1, len(rows))}


def train(cfg: TrainConfig, out: str | Path, *, resume: bool = False) -> Path:
    """Run one training; returns the path of the final ``model.safetensors``."""
    out = Path(out)
    last = out / "last.safetensors"
    run_cfg = config_dict(cfg)
    if resume:  # checked first: a run that cannot resume fails before any work
        if not last.exists():
            raise ResumeError(f"--resume: {last} does not exist (nothing to resume)")
        with open(last.with_suffix(".json")) as fh:
            old = json.load(fh).get("config", {})
        diff = sorted(k for k in run_cfg if k not in _RESUMABLE and old.get(k) != run_cfg[k])
        if diff:
            raise ResumeError(f"--resume: the config differs from the stopped run's in {diff}")
    device = pick_device(cfg.device)
    ddp = ddp_context(device)
    if device.type == "cuda" and ddp.world_size > 1:
        device = torch.device("cuda", ddp.local_rank)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    seed_everything(cfg.seed)
    t_start = time.perf_counter()

    # ---------------------------------------------------------------- data
    ids = list_instances(split="train")
    if cfg.max_instances:
        ids = ids[: cfg.max_instances]
    progress = cfg.progress and ddp.is_main
    if ddp.world_size > 1 and not ddp.is_main:
        torch.distributed.barrier()  # rank 0 builds the cache first
    data = load_examples(cfg.cache_dir, ids, workers=cfg.workers, progress=progress)
    if ddp.world_size > 1 and ddp.is_main:
        torch.distributed.barrier()
    precompute_geometry(data)
    t_data = time.perf_counter() - t_start
    tok = WordTokenizer.build(
        (p.text for p in load_prompts("train")),
        min_count=cfg.vocab_min_count,
        max_len=cfg.max_prompt,
    )
    prompts = prompt_table(tok, "train", ids)
    n_prompts = np.array([len(p) for p in prompts])
    val = None
    if cfg.val_prompts and ddp.is_main:
        val = _val_sample(cfg, tok)

    # ---------------------------------------------------------------- model
    model = ProposerLM(cfg.model_config(len(tok))).to(device)
    net: torch.nn.Module = model
    if ddp.world_size > 1:
        net = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == "cuda" else None
        )
    opt = torch.optim.AdamW(_param_groups(model, cfg.weight_decay), lr=cfg.lr, betas=(0.9, 0.98))
    # one optimizer step takes one batch per rank: an epoch is its batches // world size
    # rounds (under DDP the last incomplete round is dropped, so every rank steps alike)
    per_epoch = math.ceil(len(data) / cfg.batch_size) // ddp.world_size
    total = per_epoch * cfg.epochs
    sched = torch.optim.lr_scheduler.LambdaLR(opt, _schedule(cfg, total))
    counters = {"epoch": 0, "batch": 0, "step": 0, "seconds": 0.0, "examples": 0}
    if resume:
        counters = load_training_state(last, model, opt, sched)
    negatives = _negatives(cfg, data, ids) if cfg.unlikelihood_weight > 0 else None

    # ---------------------------------------------------------------- loop
    log = RunLog(out) if ddp.is_main else None
    val_log = RunLog(out / "val", tensorboard=False) if ddp.is_main and val is not None else None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=counters["step"], desc="train lm", disable=not progress)
    seconds0, t0 = counters["seconds"], time.perf_counter()
    stopped = False
    model.train()
    run = {"sum": 0.0, "n": 0, "acc": np.zeros(5), "ul": 0.0}
    for epoch in range(counters["epoch"], cfg.epochs):
        batches, choice = _epoch_plan(cfg, data, epoch, n_prompts)
        for bi in range(counters["batch"], len(batches) // ddp.world_size):
            rows = batches[bi * ddp.world_size + ddp.rank]
            b = collate(
                data,
                rows,
                [prompts[i][c] for i, c in zip(data.inst[rows], choice[rows], strict=True)],
            )
            b = b.to(device)
            ids = torch.from_numpy(data.action[rows].astype(np.int64)).to(device)
            logits, ctx = net(b, ids)
            lp = slot_logps(logits, ids, ctx)
            loss = -lp.sum(1).mean()
            if negatives is not None:
                ul = _unlikelihood(model, ctx, negatives, rows)
                loss = loss + cfg.unlikelihood_weight * ul
                run["ul"] += float(ul.detach())
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.grad_clip:
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            sched.step()
            counters["step"] += 1
            counters["batch"] = bi + 1
            counters["examples"] += len(rows)
            run["sum"] += float(loss.detach())
            run["n"] += 1
            with torch.no_grad():
                run["acc"] += (slot_argmax(logits, ids, ctx) == ids).float().mean(0).cpu().numpy()
            bar.update(1)
            elapsed = seconds0 + time.perf_counter() - t0
            if log is not None and counters["step"] % cfg.log_every == 0:
                acc = run["acc"] / run["n"]
                log.log(
                    counters["step"],
                    epoch=epoch,
                    loss=run["sum"] / run["n"],
                    unlikelihood=run["ul"] / run["n"],
                    lr=sched.get_last_lr()[0],
                    **{
                        f"tf_{n}": float(a)
                        for n, a in zip(("op", "edge", "side", "scope", "angle"), acc, strict=True)
                    },
                    examples_per_s=counters["examples"] / max(elapsed, 1e-9),
                    seconds=elapsed,
                )
                bar.set_postfix(loss=f"{run['sum'] / run['n']:.3f}")
                run = {"sum": 0.0, "n": 0, "acc": np.zeros(5), "ul": 0.0}
            if ddp.is_main and counters["step"] % cfg.save_every == 0:
                counters["seconds"] = elapsed
                save_training_state(last, model, opt, sched, counters, {"config": run_cfg})
            if (cfg.max_minutes and elapsed > 60 * cfg.max_minutes) or (
                cfg.max_steps and counters["step"] >= cfg.max_steps
            ):
                stopped = True
                break
        if stopped:
            break
        counters["epoch"], counters["batch"] = epoch + 1, 0
        counters["seconds"] = seconds0 + time.perf_counter() - t0
        if ddp.is_main:
            save_training_state(last, model, opt, sched, counters, {"config": run_cfg})
            if val is not None and val_log is not None:
                m = teacher_forced(model, *val)
                val_log.log(counters["step"], epoch=epoch, val_nll=m["nll"], val_tf_acc=m["acc"])
                bar.write(
                    f"epoch {epoch}: val nll {m['nll']:.3f}, teacher-forced action acc {m['acc']:.3f}"
                )
    bar.close()
    counters["seconds"] = seconds0 + time.perf_counter() - t0
    path = out / "model.safetensors"
    if ddp.is_main:
        save_training_state(last, model, opt, sched, counters, {"config": run_cfg})
        summary = {
            "config": run_cfg,
            "release": RELEASE,
            "train_instances": len(ids),
            "train_examples": len(data),
            "steps": counters["step"],
            "train_seconds": round(counters["seconds"], 1),
            "data_seconds": round(t_data, 1),
            "finished": not stopped,
            "n_params": model.n_params(),
            "torch_threads": torch.get_num_threads(),
        }
        Proposer(model, tok).save(path, training=summary)
        for lg in (log, val_log):
            if lg is not None:
                lg.close()
        print(
            f"learn2fold train lm: {'stopped at the time limit' if stopped else 'done'}: {path} "
            f"({counters['step']} steps, {counters['seconds'] / 60:.1f} min training, "
            f"{t_data:.0f} s data)",
            file=sys.stderr,
        )
    return path


def _val_sample(cfg: TrainConfig, tok: WordTokenizer):
    """A fixed sample of val prompts' instances for the per-epoch teacher-forced check."""
    ps = load_prompts("val")
    rng = np.random.default_rng(cfg.seed)
    pick = sorted(rng.choice(len(ps), size=min(cfg.val_prompts, len(ps)), replace=False))
    vids = list(dict.fromkeys(ps[i].instance for i in pick))
    data = load_examples(cfg.cache_dir, vids, workers=cfg.workers, progress=False)
    table = [[tok.encode(ps[i].text)] for i in pick]
    by_inst = {ps[i].instance: t for i, t in zip(pick, table, strict=True)}
    prompts = [by_inst[iid] for iid in vids]
    return data, prompts, np.arange(len(data))


# ----------------------------------------------------------------------------- negatives
def _negatives(cfg: TrainConfig, data: StepData, ids: list[str]) -> dict[int, np.ndarray]:
    """Example row → the slot ids of the data engine's invalid actions at that expert state
    (rows whose state is s_k itself, ``prefix`` all −1)."""
    from fold_env.sim.actions import FoldAction

    from .vocab import action_to_ids

    root = Path(cfg.negatives)
    manifest = json.loads((root / "manifest.json").read_text())
    row_of = {
        (data.ids[i], int(s)): r for r, (i, s) in enumerate(zip(data.inst, data.step, strict=True))
    }
    import hashlib

    out: dict[int, list] = {}
    for name, entry in manifest.get("shards", {}).items():
        raw = (root / name).read_bytes()
        if hashlib.sha256(raw).hexdigest() != entry.get("sha256"):
            raise ValueError(f"{root / name}: checksum differs from the manifest's")
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            inst_ids = [str(x) for x in z["instance_ids"]]
            bad = ~z["valid"] & (z["prefix"] < 0).all(1)
            for r in np.nonzero(bad)[0]:
                key = (inst_ids[int(z["instance"][r])], int(z["step"][r]))
                row = row_of.get(key)
                if row is None:
                    continue
                try:
                    a = FoldAction.from_vector(z["action"][r])
                except ValueError:
                    continue
                out.setdefault(row, []).append(action_to_ids(a))
    return {k: np.unique(np.array(v, dtype=np.int64), axis=0) for k, v in out.items()}


def _unlikelihood(
    model: ProposerLM, ctx, negatives: dict[int, np.ndarray], rows: np.ndarray
) -> torch.Tensor:
    """Mean −log(1 − π_θ(a⁻ | C)) over the batch's negatives (0 when it has none), on the
    batch's own encoded contexts."""
    pairs = [(i, a) for i, r in enumerate(rows) for a in negatives.get(int(r), ())]
    dev = ctx.mask.device
    if not pairs:
        return torch.zeros((), device=dev)
    sub = ctx.select(torch.tensor([p[0] for p in pairs], device=dev))
    ids = torch.tensor(np.array([p[1] for p in pairs]), device=dev)
    logp = slot_logps(model.slot_logits(sub, ids[:, :4]), ids, sub).sum(1).clamp(max=-1e-6)
    return -torch.log1p(-torch.exp(logp)).mean()


def install(run_dir: str | Path, dest: str | Path | None = None) -> Path:
    """Copy a finished run's ``model.safetensors`` (+ sidecar, tokenizer) to the shipped
    checkpoint's place (``agents/proposer/checkpoints/lm_default.*``), checking it loads."""
    import shutil

    from .proposer import DEFAULT_CHECKPOINT

    src = Path(run_dir) / "model.safetensors"
    Proposer.load(src)  # refuses a broken run before anything is overwritten
    dst = Path(DEFAULT_CHECKPOINT if dest is None else dest)
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = dst.with_suffix(".tmp")
    shutil.copyfile(src, tmp)
    tmp.replace(dst)
    meta = json.loads(src.with_suffix(".json").read_text())
    meta["installed_from"] = str(run_dir)
    from fold_env.cp.io.atomic import atomic_write_text

    atomic_write_text(dst.with_suffix(".json"), json.dumps(meta, indent=2, sort_keys=True) + "\n")
    shutil.copyfile(
        src.parent / meta.get("tokenizer", "tokenizer.json"), dst.parent / "tokenizer.json"
    )
    return dst
