"""Finished robot-ready runs over seeds (``evohum robot-ready DIR...``): one row per run
and the counts per task with 95 % Wilson intervals, and the runs' records
(:func:`copy_records`: what the table and a replay need, no checkpoints;
docs/guide/robot-ready.md)."""

from __future__ import annotations

import shutil
from pathlib import Path

from evohum.analysis.robot import PLAN_FILE, RobotReadyRun, held_behaviour, is_robot_ready_dir, run_seconds
from evohum.fileio import read_json_file
from evohum.rundir import BEST, CONFIG, HISTORY

__all__ = ["ROBOT_COLUMNS", "EXACT_COLUMNS", "OTHER_WORLDS_COLUMNS", "other_worlds_report", "RECORD_FILES", "STAGE_RECORD_FILES", "copy_records", "robot_ready_rows",
           "robot_ready_markdown"]

#: A robot-ready run's files its records keep: the plan, the summary, the course, the
#: best and its report; and each stage's (its configuration, best, history and row).
RECORD_FILES = (PLAN_FILE, "summary.json", "stages.csv", HISTORY, BEST, "robustness.json", "selection.json",
                "robustness-other-worlds.json")
STAGE_RECORD_FILES = (CONFIG, BEST, HISTORY, "stage.json")

#: The columns of robot-ready.csv, one row per run.
ROBOT_COLUMNS = ("run", "task", "seed", "best_fitness", "behaviour", "torque_feasible", "success_rate",
                 "other_engine_behaviour", "sendable", "motors_over_rated", "wall_seconds", "attempts", "chosen",
                 "chosen_attempt", "effort_scale", "skipped_attempts")
#: With ``--exact``: the behaviour replayed in the exact capped solution.
EXACT_COLUMNS = ROBOT_COLUMNS + ("exact_behaviour",)
#: With ``--other-worlds``: the behaviour's share of the report's worlds run in the other
#: engine, and sendable counted on them too (``sendable_held_out``).
OTHER_WORLDS_COLUMNS = ("other_worlds_success_rate", "sendable_held_out")


def other_worlds_report(d: Path) -> dict:
    """The report of a robot-ready run's best with the report's worlds also run in the
    other engine (:func:`~evohum.analysis.robustness.robustness`'s ``other_worlds``), kept
    in ``robustness-other-worlds.json`` beside the run's own report and read from there
    when it is (its records recompute the table without a simulation)."""
    from evohum.analysis.robustness import robustness
    from evohum.fileio import atomic_write_json

    path = d / "robustness-other-worlds.json"
    if path.exists():
        return read_json_file(path, "robustness report")
    run = RobotReadyRun.from_dir(d)
    report = robustness(d / BEST, worlds=run.plan.report_worlds, seed=run.plan.report_seed,
                        algorithms=[run.plan.stages[-1].algorithm], other_worlds=True)
    atomic_write_json(path, report)
    return report


def robot_ready_rows(dirs, exact: bool = False, other_worlds: bool = False) -> list[dict]:
    """One row per finished robot-ready run directory (its summary.json): what a
    table over seeds shows. A directory without a summary is refused by name.
    ``exact``: also replay each best in the exact capped solution (no welds,
    :func:`~evohum.run.replay.exact_scores`) and say whether the behaviour holds there
    (``exact_behaviour``). ``other_worlds``: also the report's worlds in the other engine
    (:func:`other_worlds_report`: :data:`OTHER_WORLDS_COLUMNS`)."""
    from evohum.run.replay import exact_scores

    rows = []
    for d in map(Path, dirs):
        path = d / "summary.json"
        if not path.exists():
            raise FileNotFoundError(f"{d}: no summary.json (not a finished robot-ready run)")
        s = read_json_file(path, "robot-ready summary")
        primary, rate, in_other = held_behaviour(s)
        report = s["report"]
        over = s["motors_over_rated"] if "motors_over_rated" in s else RobotReadyRun.from_dir(d).motors_over_rated()
        on_course = [r for r in s["stages"] if r.get("chosen", True)]  # the stages that led to the best
        rows.append({"run": str(d), "task": s["task"], "effort_scale": float(s.get("effort_scale", 1.0)),
                     "seed": s["seed"], "best_fitness": s["best_fitness"],
                     "behaviour": bool(s["verdicts"].get(primary, False)),
                     "torque_feasible": bool(report.get("torque_feasible")),
                     "success_rate": rate,
                     "other_engine_behaviour": in_other,
                     "sendable": bool(s["sendable"]),
                     "motors_over_rated": ";".join(sorted(over)),
                     "wall_seconds": run_seconds(s["stages"]),
                     # how many rounds of stages the run took, which candidate its validation
                     # sent (empty without one: the last stage's best) and from which round
                     "attempts": int(s.get("attempts", 1)),
                     "chosen": s["selection"]["chosen"] if "selection" in s else "",
                     "chosen_attempt": 1 + int(on_course[-1].get("attempt", 0)),
                     # the attempts whose refinements the plan's retry_when skipped
                     "skipped_attempts": len(s.get("skipped_attempts", ()))})
        if exact:
            algorithm = RobotReadyRun.from_dir(d).plan.stages[-1].algorithm
            rows[-1]["exact_behaviour"] = bool(exact_scores(d / BEST, algorithm)["metrics"].get(primary, False))
        if other_worlds:
            entry = next(iter(other_worlds_report(d)["algorithms"].values()))
            rows[-1].update(other_worlds_success_rate=entry["other_engine_worlds"]["success_rate"],
                            sendable_held_out=bool(entry["sendable_held_out"]))
    return rows


def robot_ready_markdown(rows: list[dict]) -> str:
    """The rows as a table, and per task and motors (effort scale) the counts with their
    95 % Wilson intervals: runs for stronger motors are never pooled with the HOAP-1's."""
    from evohum.analysis.stats import format_success, success_rate

    exact = bool(rows) and all("exact_behaviour" in r for r in rows)
    held = bool(rows) and all("sendable_held_out" in r for r in rows)
    chosen = any(r.get("chosen") for r in rows)
    lines = ["| run | seed | F | behaviour | in the worlds | other engine | torques | sendable | motors above rated |"
             + (" exact solution |" if exact else "") + (" the worlds in the other engine | sendable there too |"
                                                          if held else "") + (" sent (its attempt of all) |" if chosen else ""),
             "|---|---|---|---|---|---|---|---|---|" + ("---|" if exact else "") + ("---|---|" if held else "")
             + ("---|" if chosen else "")]
    for r in rows:
        other = "–" if r["other_engine_behaviour"] is None else "yes" if r["other_engine_behaviour"] else "no"
        lines.append(f"| {r['run']} | {r['seed']} | {r['best_fitness']:.2f} | {'yes' if r['behaviour'] else 'no'} | "
                     f"{100 * r['success_rate']:.0f} % | {other} | {'within' if r['torque_feasible'] else 'over'} | "
                     f"{'**yes**' if r['sendable'] else 'no'} | {r['motors_over_rated'] or '–'} |"
                     + (f" {'yes' if r['exact_behaviour'] else 'no'} |" if exact else "")
                     + (f" {100 * r['other_worlds_success_rate']:.0f} % | {'yes' if r['sendable_held_out'] else 'no'} |"
                        if held else "")
                     + (f" {r.get('chosen') or '–'} ({r.get('chosen_attempt', 1)} of {r.get('attempts', 1)}"
                        + (f", {r['skipped_attempts']} skipped" if r.get("skipped_attempts") else "") + ") |"
                        if chosen else ""))
    lines.append("")
    for task, scale in sorted({(r["task"], r.get("effort_scale", 1.0)) for r in rows}):
        these = [r for r in rows if r["task"] == task and r.get("effort_scale", 1.0) == scale]
        motors = "the HOAP-1's motors" if scale == 1.0 else f"motors x{scale:g} the HOAP-1's"
        lines.append(f"- {task} on {motors}: behaviour {format_success(success_rate(r['behaviour'] for r in these))}, "
                     f"sendable {format_success(success_rate(r['sendable'] for r in these))}"
                     + (f"; the behaviour in the exact capped solution "
                        f"{format_success(success_rate(r['exact_behaviour'] for r in these))}, sendable and held there "
                        f"{format_success(success_rate(r['sendable'] and r['exact_behaviour'] for r in these))}"
                        if exact else "")
                     + (f"; sendable also in the report's worlds run in the other engine "
                        f"{format_success(success_rate(r['sendable_held_out'] for r in these))}" if held else ""))
    return "\n".join(lines) + "\n"


def copy_records(dirs, records: str | Path) -> list[Path]:
    """Copy each robot-ready run directory's records into ``records/<its name>/``
    (:data:`RECORD_FILES`, and :data:`STAGE_RECORD_FILES` of every stage; tens of kB a
    run), so that the table (``evohum robot-ready RECORDS/*``) and a replay of each best
    recompute from them. A directory that is not a robot-ready run is refused by name;
    the files a run has not written yet (an unfinished run) are skipped. Returns the
    folders written."""
    written = []
    for d in map(Path, dirs):
        if not is_robot_ready_dir(d):
            raise FileNotFoundError(f"{d}: not a robot-ready run directory (no {PLAN_FILE})")
        target = Path(records) / d.name
        for name in RECORD_FILES:
            if (d / name).exists():
                target.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(d / name, target / name)
        for stage in sorted(p for p in (d / "stages").glob("*") if p.is_dir()):
            for name in STAGE_RECORD_FILES:
                if (stage / name).exists():
                    (target / "stages" / stage.name).mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(stage / name, target / "stages" / stage.name / name)
        written.append(target)
    return written
