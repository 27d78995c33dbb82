#!/usr/bin/env bash
# The main job: installs the project, then runs the demo on a shipped example.
# (Until the Level-0 simulator and the agent land, the demo is `learn2fold info` and a
# picture of the shipped crane crease pattern.)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
VENV="${L2F_VENV:-.venv}"
EXAMPLE="$("$VENV/bin/python" -c 'import fold_env, pathlib; print(pathlib.Path(fold_env.__file__).parent / "data" / "crane.fold")')"
mkdir -p out
"$VENV/bin/learn2fold" info "$EXAMPLE"
"$VENV/bin/learn2fold" render-cp "$EXAMPLE" out/crane_cp.png
