#!/usr/bin/env bash
# The main job: installs the project (with the render extra), then shows what it does on
# shipped data: the crane crease pattern checked for flat-foldability (with its number of
# layer orders), and the dog face folded from a blank square, written as a multi-frame
# FOLD episode and a GIF. (The Learn2Fold agent joins the demo when it lands.)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh render
VENV="${L2F_VENV:-.venv}"
CRANE="$("$VENV/bin/python" -c 'import fold_env, pathlib; print(pathlib.Path(fold_env.__file__).parent / "data" / "crane.fold")')"
mkdir -p out
"$VENV/bin/learn2fold" info "$CRANE"
"$VENV/bin/learn2fold" check "$CRANE" --count-layer-orders --png out/crane_check.png
"$VENV/bin/learn2fold" fold square --line-mode --program examples/programs/dog.json \
  --out out/dog_episode.fold --gif out/dog_episode.gif
echo "wrote out/crane_check.png, out/dog_episode.fold, out/dog_episode.gif"
