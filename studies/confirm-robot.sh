#!/usr/bin/env bash
# The confirmation of the robot-ready runs on seeds 110-119 (docs/research/robot-ready.md,
# "The confirmation on seeds 110-119": R1-R3, rules fixed before the runs). For one task,
# from the repository's root with evohum installed (source .venv/bin/activate):
#
#   bash studies/confirm-robot.sh handstand      # or limbo, kick; resumable: run it again
#
# Runs the default command (the robot-ready run) at each seed into runs/confirm-robot/TASK-seedS (resuming
# an interrupted run), seed 110 timed by /usr/bin/time -v beside the nominal run at the
# same seed (R3); then the table with the exact capped solution (R1, R2) into
# docs/studies/confirm-robot-TASK/ and the records into studies/records/confirm-robot-TASK/.
set -uo pipefail
task=${1:?usage: bash studies/confirm-robot.sh handstand|limbo|kick [seeds]}
seeds=${2:-"110 111 112 113 114 115 116 117 118 119"}
out=runs/confirm-robot
mkdir -p "$out"
for s in $seeds; do
  d=$out/$task-seed$s
  if [ -f "$d/summary.json" ]; then continue; fi
  timed=()
  [ "$s" = 110 ] && timed=(/usr/bin/time -v -o "$d.time")
  if [ -f "$d/robot-ready.json" ]; then
    "${timed[@]}" python -m evohum.experiment --resume "$d" --no-progress > "$d.log" 2>&1
  else
    "${timed[@]}" python -m evohum.experiment "$task" --seed "$s" --out "$d" --no-progress > "$d.log" 2>&1
  fi
  echo "$task seed $s: exit $? (0 sendable, 3 not, 4 on stronger motors only)"
done
# R3: the nominal run at seed 110 (the paper's GA and hill climbing), timed the same way (run it in the same session as the
# robot-ready run at seed 110: delete both .time files to time them again together).
n=$out/$task-nominal-seed110
if [ ! -f "$n.time" ]; then
  rm -rf "$n"
  /usr/bin/time -v -o "$n.time" python -m evohum.experiment "$task" --preset paper --seed 110 --out "$n" --no-progress > "$n.log" 2>&1
fi
grep -H "Elapsed (wall clock)" "$out/$task-seed110.time" "$n.time"
evohum robot-ready "$out/$task"-seed1?? --exact --out "docs/studies/confirm-robot-$task"
evohum robot-ready "$out/$task"-seed1?? --copy-records "studies/records/confirm-robot-$task"
