# The steps the robot-ready study scripts share, sourced by studies/confirm-robot.sh and
# studies/robot-plan.sh (run from the repository's root, with evohum installed).

# write_table DOCS RECORDS [--other-worlds] RUN_DIR...
# The robustness table of the finished runs RUN_DIR..., with the exact capped solution
# (R2), into DOCS/robot-ready.md, and their records (a fresh clone recomputes every number
# from them) into RECORDS. --other-worlds also runs the report's worlds in MuJoCo and
# counts sendable there (the stricter count). Nothing happens without a run.
write_table() {
  local docs=$1 records=$2 other=()
  shift 2
  if [ "${1:-}" = "--other-worlds" ]; then other=(--other-worlds); shift; fi
  [ $# -gt 0 ] || return 0
  evohum robot-ready "$@" --exact "${other[@]}" --out "$docs" > /dev/null
  evohum robot-ready "$@" --copy-records "$records" > /dev/null
}

# keep_clock KEPT_DIR TIME_FILE...
# The wall clocks of /usr/bin/time -v (each line named by its .time file) kept as
# KEPT_DIR/wall-clock.txt, beside a run's records: a run's cost varies by seed and is
# part of what a study measured. A resumed run's .time holds one clock per process (the
# scripts append), so its wall time is the sum of its lines. Nothing happens when KEPT_DIR
# is not there.
keep_clock() {
  local kept=$1 f
  shift
  [ -d "$kept" ] || return 0
  for f in "$@"; do
    [ -f "$f" ] && grep "Elapsed (wall clock)" "$f" | sed "s|^|$(basename "$f"):|"
  done > "$kept/wall-clock.txt"
}
