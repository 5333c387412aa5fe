"""A robot-ready run's first stage taken from a study's run of the same configuration
(docs/research/robot-ready.md, H-RR24), so that a plan ranked on seeds 0-9 does not run
again a search a study already ran.

    python studies/scripts/stage_from_study.py studies/plans/limbo-duty-retry4.toml 3 \\
        runs/robot-plan/limbo-duty-retry4-seed3 studies/records/rr-limbo-search/search/limbo-v3-seed3

A stage's result is a function of its configuration (a run and its resumption give the
same bytes), and a plan's first stage at seed S is configured as a study's run of the
same sizes at seed S (:meth:`evohum.analysis.robot_plan.Stage.config`). This script builds
the plan's stage-1 configuration, refuses unless it equals the study run's recorded one
(its ``config`` and ``episode`` sections and the robot model's hash, all in config.json),
then copies the study run's best.json, config.json and history.csv into the run's
``stages/1-NAME/`` and writes the stage.json the run reads as "finished", with the study's
own wall clock (study.csv's ``wall_seconds``) as the stage's seconds. Only the first
stage, and only a GA-only search, can be taken: later stages start from a path of the run
itself. Then ``python -m evohum.experiment TASK --plan PLAN --seed S --out RUN`` runs the
rest.
"""

import argparse
import csv
import shutil
import sys
import tempfile
from pathlib import Path

from evohum.analysis.robot import stage_row
from evohum.analysis.robot_plan import load_plan
from evohum.fileio import atomic_write_json, read_json_file
from evohum.run.experiment import Experiment
from evohum.tasks import get_task

COPIED = ("best.json", "config.json", "history.csv")


def differences(a, b, where: str = "") -> list[tuple[str, object, object]]:
    """The dotted keys at which two JSON values differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b)) for d in differences(a.get(k), b.get(k), f"{where}.{k}".lstrip("."))]
    return [] if a == b else [(where or "(whole)", a, b)]


def study_row(study_run: Path, seed: int) -> dict:
    """The study.csv row of ``study_run``: ``RECORDS/VARIANT/TASK-seedS`` (two levels up) or
    ``STUDY/runs/VARIANT/TASK-seedS`` (three)."""
    tables = [p / "study.csv" for p in study_run.resolve().parents[1:3] if (p / "study.csv").exists()]
    if not tables:
        raise SystemExit(f"{study_run}: no study.csv two or three levels up (is it a study's run or its records?)")
    table = tables[0]
    with open(table, newline="") as f:
        rows = [r for r in csv.DictReader(f)
                if Path(r["run_dir"]).parts[-2:] == study_run.parts[-2:] and int(r["seed"]) == seed]
    if len(rows) != 1:
        raise SystemExit(f"{table}: expected one row for {study_run.parts[-2]}/{study_run.name}, found {len(rows)}")
    return rows[0]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("plan", type=Path, help="the robot-ready plan file (TOML or JSON)")
    parser.add_argument("seed", type=int, help="the robot-ready run's seed")
    parser.add_argument("run", type=Path, help="the robot-ready run's directory (created; must not hold a run yet)")
    parser.add_argument("study_run", type=Path, help="the study's run directory (or its records) at that seed")
    args = parser.parse_args(argv)

    plan = load_plan(args.plan)
    stage = plan.stages[0]
    if stage.algorithm != "ga":
        raise SystemExit(f"{args.plan}: stage 1 runs {stage.algorithm}; only a GA search is taken from a study")
    recorded = read_json_file(args.study_run / "config.json", "study run's config")
    task_cls = get_task(plan.task)
    with tempfile.TemporaryDirectory() as tmp:
        exp = Experiment(task_cls, stage.config(args.seed, None), out=Path(tmp) / "stage")
        wanted = exp.config_json()
    for key in ("config", "episode"):
        if wanted[key] != recorded.get(key):
            diff = "; ".join(f"{k}: study {a!r}, plan {b!r}" for k, a, b in differences(recorded.get(key), wanted[key]))
            raise SystemExit(f"{args.study_run}: its {key} differs from stage 1 ({stage.name!r}) of {args.plan} at "
                             f"seed {args.seed} ({diff}); nothing copied")
    if wanted["model"]["sha256"] != recorded.get("model", {}).get("sha256"):
        raise SystemExit(f"{args.study_run}: made with another robot model (its sha256 differs from this one's)")

    where = args.run / "stages" / f"1-{stage.name}"
    if (args.run / "robot-ready.json").exists() or where.exists():
        raise SystemExit(f"{args.run} already holds a run or its stage 1; nothing copied")
    row = study_row(args.study_run, args.seed)
    best = read_json_file(args.study_run / "best.json", "study run's best")["algorithms"][stage.algorithm]
    verdicts = exp.verdicts_of(best)  # as the stage's own run gives them, from the best's metrics
    where.mkdir(parents=True)
    for name in COPIED:
        shutil.copyfile(args.study_run / name, where / name)
    seconds = float(row["wall_seconds"])
    ga = {"evaluations": int(row["evaluations"]), "best_fitness": best["fitness"], "verdicts": verdicts,
          "wall_seconds": seconds}
    atomic_write_json(where / "stage.json", {**stage_row(0, stage, ga, seconds), "from_study": str(args.study_run)})
    print(f"{where}: stage 1 ({stage.name}) from {args.study_run} (F = {best['fitness']:.3f}, {seconds:.1f} s there)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
