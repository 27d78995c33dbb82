#!/usr/bin/env bash
# Create (or reuse) the project's virtual environment in .venv and install the project.
#   bash scripts/setup.sh [EXTRAS]     e.g. EXTRAS=dev or dev,render
# The CPU build of torch is installed first and pinned, so that resolving the project's
# `torch>=2.2` never pulls a multi-GB CUDA build. Set L2F_VENV to use another folder.
# Ends by compiling the simulator's kernels (python -m fold_env.sim.warmup).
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
# Compile the simulator's kernels now (numba's cache, and the check's ahead-of-time
# module), so that no later command waits on a compiler: about two minutes once (87 s
# of CPU on a 2-core VM), then a no-op until the code changes
# (docs/design/setup-warmup.md). L2F_SKIP_WARMUP=1 skips it.
if [ "${L2F_SKIP_WARMUP:-0}" = "0" ]; then
  "$PY" -m fold_env.sim.warmup \
    || echo "setup: warning: the kernel warm-up failed; kernels will compile on first use" >&2
fi
