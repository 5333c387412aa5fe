"""Finished robot-ready runs over seeds (``evohum robot-ready DIR...``): one row per run
and the counts per task with 95 % Wilson intervals (docs/guide/robot-ready.md)."""

from __future__ import annotations

from pathlib import Path

from evohum.analysis.robot import RobotReadyRun, held_behaviour
from evohum.fileio import read_json_file

__all__ = ["ROBOT_COLUMNS", "robot_ready_rows", "robot_ready_markdown"]

#: The columns of robot-ready.csv, one row per run.
ROBOT_COLUMNS = ("run", "task", "seed", "best_fitness", "behaviour", "torque_feasible", "success_rate",
                 "other_engine_behaviour", "sendable", "motors_over_rated", "wall_seconds", "effort_scale")


def robot_ready_rows(dirs) -> list[dict]:
    """One row per finished robot-ready run directory (its summary.json): what a
    table over seeds shows. A directory without a summary is refused by name."""
    rows = []
    for d in map(Path, dirs):
        path = d / "summary.json"
        if not path.exists():
            raise FileNotFoundError(f"{d}: no summary.json (not a finished robot-ready run)")
        s = read_json_file(path, "robot-ready summary")
        primary, rate, in_other = held_behaviour(s)
        report = s["report"]
        over = s["motors_over_rated"] if "motors_over_rated" in s else RobotReadyRun.from_dir(d)._motors_over_rated()
        rows.append({"run": str(d), "task": s["task"], "effort_scale": float(s.get("effort_scale", 1.0)),
                     "seed": s["seed"], "best_fitness": s["best_fitness"],
                     "behaviour": bool(s["verdicts"].get(primary, False)),
                     "torque_feasible": bool(report.get("torque_feasible")),
                     "success_rate": rate,
                     "other_engine_behaviour": in_other,
                     "sendable": bool(s["sendable"]),
                     "motors_over_rated": ";".join(sorted(over)),
                     "wall_seconds": s["wall_seconds"]})
    return rows


def robot_ready_markdown(rows: list[dict]) -> str:
    """The rows as a table, and per task and motors (effort scale) the counts with their
    95 % Wilson intervals: runs for stronger motors are never pooled with the HOAP-1's."""
    from evohum.analysis.stats import format_success, success_rate

    lines = ["| run | seed | F | behaviour | in the worlds | other engine | torques | sendable | motors above rated |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        other = "–" if r["other_engine_behaviour"] is None else "yes" if r["other_engine_behaviour"] else "no"
        lines.append(f"| {r['run']} | {r['seed']} | {r['best_fitness']:.2f} | {'yes' if r['behaviour'] else 'no'} | "
                     f"{100 * r['success_rate']:.0f} % | {other} | {'within' if r['torque_feasible'] else 'over'} | "
                     f"{'**yes**' if r['sendable'] else 'no'} | {r['motors_over_rated'] or '–'} |")
    lines.append("")
    for task, scale in sorted({(r["task"], r.get("effort_scale", 1.0)) for r in rows}):
        these = [r for r in rows if r["task"] == task and r.get("effort_scale", 1.0) == scale]
        motors = "the HOAP-1's motors" if scale == 1.0 else f"motors x{scale:g} the HOAP-1's"
        lines.append(f"- {task} on {motors}: behaviour {format_success(success_rate(r['behaviour'] for r in these))}, "
                     f"sendable {format_success(success_rate(r['sendable'] for r in these))}")
    return "\n".join(lines) + "\n"
