#!/usr/bin/env bash
# A robot-ready plan's runs on the development seeds 0-9 (docs/research/robot-ready.md:
# H-RR14, H-RR15), from the repository's root with evohum installed:
#
#   bash studies/robot-plan.sh studies/plans/handstand-x1.5-retry.toml handstand   # resumable
#   bash studies/robot-plan.sh studies/plans/limbo-select.toml limbo "0 1 2"       # some seeds
#   REUSE=handstand-x1.5-retry bash studies/robot-plan.sh studies/plans/handstand-x1.5-strict.toml handstand
#   SEARCH_FROM=studies/records/rr-limbo-search/search bash studies/robot-plan.sh studies/plans/limbo-duty-retry4.toml limbo
#   REUSE=handstand-x1.5-duty-retry4 REUSE_STAGES="1-strong 1-strong-a*" bash studies/robot-plan.sh \
#     studies/plans/handstand-x1.25-duty-retry4.toml handstand
#
# REUSE_STAGES="1-strong 1-strong-a*": with REUSE, only the finished stage directories these
# patterns name (each attempt's, -aK) come along, for a plan that shares its first stages and
# not the rest (its later stages on other motors, say), and no selection.json; NAME's run
# need not be finished (a stage is once its stage.json is written).
# STOP_AT_MISSES=N: stop once N finished seeds are not sendable (a hypothesis' stopping rule,
# written before its runs: "supported" is then out of reach).
# SEARCH_FROM=DIR: a new seed's first stage is the study run DIR/TASK-seedS, when its
# configuration is the plan's first stage's at that seed (studies/scripts/stage_from_study.py
# checks, and refuses otherwise), so a search a study already ran is not run again; its
# stage clock is the study's.
# REUSE=NAME: a new seed's run starts from the finished stages of plan NAME's run of that
# seed (runs/robot-plan/NAME-seedS/stages, or its records): plans whose stages are the
# same configurations share them, since a stage's result is a function of its
# configuration and start (a run and its resumption give the same bytes), so only the
# validation and the stages NAME never ran are new compute (the candidates NAME validated
# are not replayed again: its selection.json comes along). The stages' own clocks stay in
# stages.csv; wall-clock.txt is this script's process only.
# Each seed's run goes to runs/robot-plan/<plan>-seedS (an interrupted one is resumed).
# After every finished seed the table so far (the report with the exact capped solution,
# R2, and the report's worlds in MuJoCo too) is written to docs/studies/rr-<plan>/ and the
# records to studies/records/rr-<plan>/, so a study cut short keeps what it measured; a
# seed whose records are there and whose run directory is not (a fresh clone) is restored
# from them, not run again, and counted in the table.
set -uo pipefail
source "$(dirname "$0")/lib.sh"
plan=${1:?usage: bash studies/robot-plan.sh PLAN.toml handstand|limbo|kick [seeds]}
task=${2:?usage: bash studies/robot-plan.sh PLAN.toml handstand|limbo|kick [seeds]}
seeds=${3:-"0 1 2 3 4 5 6 7 8 9"}
name=$(basename "$plan" .toml)
out=runs/robot-plan
mkdir -p "$out"
records=studies/records/rr-$name
for s in $seeds; do
  d=$out/$name-seed$s
  fresh=  # set when this seed runs or is restored here: only then does the table change
  if [ ! -e "$d" ] && [ -f "$records/$name-seed$s/summary.json" ]; then
    fresh=1
    mkdir -p "$d" && cp -r "$records/$name-seed$s/." "$d/"
    echo "$name seed $s: restored from $records/$name-seed$s (finished earlier)"
  fi
  if [ ! -e "$d" ] && [ -n "${REUSE:-}" ]; then
    from=$out/$REUSE-seed$s
    [ -f "$from/summary.json" ] || [[ -n ${REUSE_STAGES:-} && -d $from/stages ]] \
      || from=studies/records/rr-$REUSE/$REUSE-seed$s
    if [ -d "$from/stages" ] && [ -n "${REUSE_STAGES:-}" ]; then
      # a stage is finished once its stage.json is written, so a run still under way
      # lends the stages it has finished
      mkdir -p "$d/stages"
      for g in $REUSE_STAGES; do for x in "$from/stages/"$g; do
        [ -f "$x/stage.json" ] && cp -r "$x" "$d/stages/"; done; done
      echo "$name seed $s: starts from $from's stages $(ls "$d/stages" | tr '\n' ' ')"
    elif [ -f "$from/summary.json" ] && [ -d "$from/stages" ]; then
      mkdir -p "$d" && cp -r "$from/stages" "$d/stages"
      # its candidates' validation too: an entry is a function of the stage's best (the run
      # refuses a copied stage its plan would not have run) and of the validation's worlds
      # and seed, which the selection checks before it keeps one
      [ -f "$from/selection.json" ] && cp "$from/selection.json" "$d/selection.json"
      echo "$name seed $s: starts from $from's finished stages"
    fi
  fi
  if [ ! -e "$d" ] && [ -n "${SEARCH_FROM:-}" ]; then
    for from in "$SEARCH_FROM"/*-seed"$s"; do
      [ -d "$from" ] && python studies/scripts/stage_from_study.py "$plan" "$s" "$d" "$from"
    done
  fi
  if [ ! -f "$d/summary.json" ]; then
    fresh=1
    if [ -f "$d/robot-ready.json" ]; then  # a resume appends its clock and log to the first process's
      /usr/bin/time -v -a -o "$d.time" python -m evohum.experiment --resume "$d" --no-progress >> "$d.log" 2>&1
    else
      /usr/bin/time -v -o "$d.time" python -m evohum.experiment "$task" --plan "$plan" --seed "$s" --out "$d" \
        --no-progress > "$d.log" 2>&1
    fi
    echo "$name seed $s: exit $? (0 sendable, 3 not, 4 on stronger motors only)"
  fi
  done_dirs=()
  for f in "$out/$name"-seed*/summary.json; do [ -f "$f" ] && done_dirs+=("$(dirname "$f")"); done
  if [ -n "$fresh" ]; then write_table "docs/studies/rr-$name" "$records" --other-worlds "${done_dirs[@]}"; fi
  # The seed's wall clock (/usr/bin/time -v) kept with its records: the cost varies by seed.
  if [ -f "$d.time" ]; then keep_clock "$records/$name-seed$s" "$d.time"; fi
  if [ -n "${STOP_AT_MISSES:-}" ]; then  # the hypothesis' stopping rule: "supported" out of reach
    misses=$(for f in "${done_dirs[@]}"; do python -c "import json,sys; print(json.load(open(sys.argv[1]))['sendable'])" \
      "$f/summary.json"; done | grep -c False)
    if [ "$misses" -ge "$STOP_AT_MISSES" ]; then
      echo "$name: $misses seeds not sendable (STOP_AT_MISSES=$STOP_AT_MISSES): stopped, the rest not run"; break
    fi
  fi
done
grep -H "Elapsed (wall clock)" "$records/$name"-seed*/wall-clock.txt
