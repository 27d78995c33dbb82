#!/usr/bin/env bash
# The main job: installs the project (with the render extra; set-up also compiles the
# simulator's kernels), then the full Learn2Fold agent (the shipped LM proposer and world
# model, every step checked by Level-0) folds a benchmark crane that no training instance
# has, printing each step, and writes out/demo.gif (the 3-D folding), out/demo_cards.png
# and out/demo.fold (a multi-frame FOLD episode). It also checks the shipped crane crease
# pattern for flat-foldability.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh render
VENV="${L2F_VENV:-.venv}"
CRANE="$("$VENV/bin/python" -c 'import fold_env, pathlib; print(pathlib.Path(fold_env.__file__).parent / "data" / "crane.fold")')"
mkdir -p out
"$VENV/bin/learn2fold" check "$CRANE" --count-layer-orders --png out/crane_check.png
"$VENV/bin/learn2fold" demo --out out
