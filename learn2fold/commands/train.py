"""``learn2fold train {wm,lm} [--config C] [--out DIR] [--resume] [key=value ...]``.

Trains one of the learned parts from its YAML config (``configs/wm.yaml``,
``configs/lm.yaml``) with ``key=value`` overrides (``epochs=2 lr=3e-4``). The trainers live
with their models (:mod:`world_model.train`, :mod:`agents.proposer.train`); this module only
parses the command line, so that commands which never train do not import torch.

Each run writes to ``--out`` (default ``runs/<part>``): ``log.csv`` (and TensorBoard
events where the ``tensorboard`` package is installed), ``last.safetensors`` (the training
state a killed run resumes from with ``--resume``) and ``model.safetensors`` with its JSON
sidecar (the weights and config). Exit 0 on a finished run, 2 on a bad config.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

#: part → (module with ``train_main``, default config, what it is)
TRAINERS = {
    "wm": ("world_model.train", "configs/wm.yaml", "the graph world model"),
    "lm": ("agents.proposer.train", "configs/lm.yaml", "the LM proposer"),
}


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
        t.add_argument("--out", default=f"runs/{part}", help="run directory")
        t.add_argument("--resume", action="store_true", help="continue from --out's last state")
        t.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides")
        t.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from learnkit.config import ConfigError

    module = import_module(TRAINERS[args.train_part][0])
    try:
        return int(module.train_main(args.config, args.overrides, args.out, args.resume))
    except ConfigError as exc:
        print(f"learn2fold train {args.train_part}: error: {exc}", file=sys.stderr)
        return 2
