#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment in .venv and install the project.
#   bash scripts/setup.sh [EXTRAS]     e.g. EXTRAS=dev or dev,render
# The CPU build of torch is installed first and pinned, so that resolving the project's
# `torch>=2.2` never pulls a multi-GB CUDA build. Set L2F_VENV to use another folder.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
VENV="${L2F_VENV:-.venv}"
EXTRAS="${1:-}"
PYTHON="${PYTHON:-python3}"

if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
PY="$VENV/bin/python"
PIP=("$PY" -m pip install --quiet --disable-pip-version-check)

if ! "$PY" -c "import torch" >/dev/null 2>&1; then
  # The +cpu wheel comes from a local wheel store where there is one, else from
  # PyTorch's CPU index (PyPI itself only has the CUDA build for Linux).
  "${PIP[@]}" "torch==2.13.0+cpu" 2>/dev/null \
    || "${PIP[@]}" "torch==2.13.0" --index-url https://download.pytorch.org/whl/cpu
fi
if [ -n "$EXTRAS" ]; then
  "${PIP[@]}" -e ".[$EXTRAS]"
else
  "${PIP[@]}" -e .
fi
