"""``learn2fold train {wm,lm,rl} [--config C] [--out DIR] [--resume] [key=value ...]``.

Trains one of the learned parts from its YAML config (``configs/wm.yaml``,
``configs/lm.yaml``, ``configs/rl.yaml``) with ``key=value`` overrides (``epochs=2
lr=3e-4``). ``train rl`` also takes ``--algo {ppo,maskable_ppo} --tier T`` (one baseline
policy per tier; they reach the trainer as the overrides ``algo=`` and ``tier=``, and the
default ``--out`` is ``runs/rl/<algo>-<tier>``). The trainers live with their models
(:mod:`world_model.train`, :mod:`agents.proposer.train`, :mod:`agents.rl.train`); this
module only parses the command line, so that commands which never train do not import
torch.

Each run writes to ``--out`` (default ``runs/<part>``): ``log.csv`` (and TensorBoard
events where the ``tensorboard`` package is installed), ``last.safetensors`` (the training
state a killed run resumes from with ``--resume``) and ``model.safetensors`` with its JSON
sidecar (the weights and config). Exit 0 on a finished run, 2 on a bad config.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

from fold_env.tasks.types import TIERS

#: part → (module with ``train_main``, default config, what it is)
TRAINERS = {
    "wm": ("world_model.train", "configs/wm.yaml", "the graph world model"),
    "lm": ("agents.proposer.train", "configs/lm.yaml", "the LM proposer"),
    "rl": ("agents.rl.train", "configs/rl.yaml", "a PPO / MaskablePPO baseline (one per tier)"),
}
#: part → its own arguments, each passed to the trainer as the override ``name=value``
EXTRA_ARGS = {
    "rl": (
        ("algo", {"required": True, "choices": ("ppo", "maskable_ppo"), "help": "the algorithm"}),
        ("tier", {"required": True, "choices": TIERS, "help": "the tier the policy learns"}),
    ),
}
#: part → its default run directory (formatted with the parsed arguments)
DEFAULT_OUT = {"rl": "runs/rl/{algo}-{tier}"}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "train",
        help="train the world model or the LM proposer",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tsub = p.add_subparsers(dest="train_part", metavar="PART", required=True)
    for part, (_, config, what) in TRAINERS.items():
        t = tsub.add_parser(part, help=f"train {what}")
        t.add_argument("--config", default=config, help=f"YAML config (default {config})")
        for name, kwargs in EXTRA_ARGS.get(part, ()):
            t.add_argument(f"--{name}", **kwargs)
        out = DEFAULT_OUT.get(part, f"runs/{part}").replace("{", "<").replace("}", ">")
        t.add_argument("--out", help=f"run directory (default {out})")
        t.add_argument("--resume", action="store_true", help="continue from --out's last state")
        t.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides")
        t.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from learnkit.config import ConfigError

    part = args.train_part
    extra = [f"{name}={getattr(args, name)}" for name, _ in EXTRA_ARGS.get(part, ())]
    out = args.out or DEFAULT_OUT.get(part, f"runs/{part}").format(**vars(args))
    module = import_module(TRAINERS[part][0])
    try:
        return int(module.train_main(args.config, [*args.overrides, *extra], out, args.resume))
    except ConfigError as exc:
        print(f"learn2fold train {args.train_part}: error: {exc}", file=sys.stderr)
        return 2
