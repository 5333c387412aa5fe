#!/usr/bin/env bash
# The confirmation of the robot-ready runs on seeds 110-119 (docs/research/robot-ready.md,
# "The confirmation on seeds 110-119": R1-R3, rules fixed before the runs). For one task,
# from the repository's root with evohum installed (source .venv/bin/activate):
#
#   bash studies/confirm-robot.sh handstand      # or limbo, kick; resumable: run it again
#   PLAN=studies/plans/handstand-x1.5.toml bash studies/confirm-robot.sh handstand   # a plan file's run
#   PLAN=... bash studies/confirm-robot.sh handstand "120 121 122 123 124 125 126 127 128 129"   # other seeds
#
# With PLAN, every run (and its name, TASK-<plan>) is the plan file's (--plan; the
# fallback's motors); the nominal run it is timed against stays the task's --preset paper run.
# Runs the default command (the robot-ready run) at each seed into runs/confirm-robot/TASK-seedS (resuming
# an interrupted run), the first seed (110 by default) timed by /usr/bin/time -v beside the
# nominal run at the same seed (R3; delete both .time files to time them again, on idle
# cores: the first seed's finished run then runs again, and its bytes are checked against
# the earlier run's); after each seed, the table of the seeds finished so far, with the exact
# capped solution (R1, R2), into docs/studies/confirm-robot-TASK/ and the records (R3's clocks
# in the first seed's wall-clock.txt) into studies/records/confirm-robot-TASK/.
set -uo pipefail
source "$(dirname "$0")/lib.sh"
task=${1:?usage: bash studies/confirm-robot.sh handstand|limbo|kick [seeds]}
seeds=${2:-"110 111 112 113 114 115 116 117 118 119"}
first=${seeds%% *}
out=runs/confirm-robot
plan=()
name=$task
if [ -n "${PLAN:-}" ]; then plan=(--plan "$PLAN"); name=$task-$(basename "$PLAN" .toml); name=${name/#$task-$task/$task}; fi
mkdir -p "$out"
n=$out/$task-nominal-seed$first
nominal() {  # R3: the nominal run at the first seed (the paper's GA and hill climbing), timed the same way
  if [ ! -f "$n.time" ]; then
    rm -rf "$n"
    /usr/bin/time -v -o "$n.time" python -m evohum.experiment "$task" --preset paper --seed "$first" --out "$n" \
      --no-progress > "$n.log" 2>&1
  fi
}
table() {  # the table and records of the seeds finished so far (a session cut short keeps them)
  local done_dirs=() t
  for t in $seeds; do [ -f "$out/$name-seed$t/summary.json" ] && done_dirs+=("$out/$name-seed$t"); done
  # with a plan file (the fallback's, whose best is chosen in validation worlds of both engines), the
  # report's worlds are also run in MuJoCo and sendable counted there too, beside R1's count
  write_table "docs/studies/confirm-robot-$name" "studies/records/confirm-robot-$name" ${PLAN:+--other-worlds} \
    "${done_dirs[@]}"
  # R3's clocks kept with the records: the first seed's run and the nominal run, each by /usr/bin/time -v
  if [ -f "$out/$name-seed$first.time" ]; then
    keep_clock "studies/records/confirm-robot-$name/$name-seed$first" "$out/$name-seed$first.time" "$n.time"
  fi
}
for s in $seeds; do
  d=$out/$name-seed$s
  if [ "$s" = "$first" ] && [ -f "$d/summary.json" ] && [ ! -f "$d.time" ]; then
    # R3 asked again (its .time deleted): the finished run moves aside and runs again, timed;
    # the same seed must give the same bytes, which is checked before the copy aside goes
    rm -rf "$d.untimed" && mv "$d" "$d.untimed"
  fi
  if [ -f "$d/summary.json" ]; then continue; fi
  timed=()
  if [ -f "$d/robot-ready.json" ]; then
    # a resume appends its clock and its log to the first process's: R3's time is their sum
    [ "$s" = "$first" ] && timed=(/usr/bin/time -v -a -o "$d.time")
    "${timed[@]}" python -m evohum.experiment --resume "$d" --no-progress >> "$d.log" 2>&1
  else
    [ "$s" = "$first" ] && timed=(/usr/bin/time -v -o "$d.time")
    "${timed[@]}" python -m evohum.experiment "$task" "${plan[@]}" --seed "$s" --out "$d" --no-progress > "$d.log" 2>&1
  fi
  echo "$task seed $s: exit $? (0 sendable, 3 not, 4 on stronger motors only)"
  if [ -d "$d.untimed" ]; then
    if cmp -s "$d/best.json" "$d.untimed/best.json" && cmp -s "$d/trajectory.csv" "$d.untimed/trajectory.csv"; then
      echo "$task seed $s: timed again, the same best.json and trajectory.csv as before" && rm -rf "$d.untimed"
    else
      echo "$task seed $s: timed again, and its best DIFFERS from the earlier run's (kept in $d.untimed)"
    fi
  fi
  # right after the first seed, back to back (delete both .time files to time them again together)
  [ "$s" = "$first" ] && nominal
  table
done
nominal
table
grep -H "Elapsed (wall clock)" "$out/$name-seed$first.time" "$n.time"
cat "docs/studies/confirm-robot-$name/robot-ready.md"
