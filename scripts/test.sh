#!/usr/bin/env bash
# Set everything up, then run the C++ tests (ctest) and the Python tests (pytest).
# Extra arguments go to pytest, e.g.  bash scripts/test.sh -m slow  for the long runs.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== ctest"
ctest --test-dir build/ctest --output-on-failure -j 2
echo "== pytest"
.venv/bin/python -m pytest "$@"
