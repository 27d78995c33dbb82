#!/usr/bin/env bash
# The test command: installs what the tests need (dev + render + train + ray extras: the
# env tests run SB3's checker and MaskablePPO, a data-engine test runs the Ray backend),
# then lint, format check and pytest, spread over the machine's cores by pytest-xdist
# (L2F_TEST_WORKERS=0 runs it in one process; a later -n in PYTEST ARGS wins).
#   bash scripts/test.sh [PYTEST ARGS]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh dev,render,train,ray
VENV="${L2F_VENV:-.venv}"
"$VENV/bin/ruff" check .
"$VENV/bin/ruff" format --check .
"$VENV/bin/python" -m pytest -q -n "${L2F_TEST_WORKERS:-auto}" "$@"
