#!/usr/bin/env bash
# Set everything up, then run the main job: the paper's handstand experiment (GA and
# next-ascent hill climbing, Table 3 settings) into runs/handstand, at seed 42, a seed
# no study uses, whose outcome and time README.md gives.
# Extra arguments go to the experiment, e.g.  bash scripts/quickstart.sh --generations 5
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m evohum.experiment handstand --algorithm both --seed 42 --out runs/handstand "$@"
