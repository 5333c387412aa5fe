"""``evohum robot-ready DIR...``: finished robot-ready runs side by side (one row per
run: the behaviour, its share of the report's worlds, the other engine, the torques,
sendable, the motors held above their rated torque), with the counts and their 95 %
Wilson intervals per task (docs/guide/robot-ready.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evohum.analysis.robot_table import ROBOT_COLUMNS, robot_ready_markdown, robot_ready_rows
from evohum.fileio import atomic_write_text, csv_text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum robot-ready", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Example: evohum robot-ready runs/handstand-robot-seed1* --out docs/studies/x")
    p.add_argument("runs", nargs="+", help="robot-ready run directories (python -m evohum.experiment --preset robot)")
    p.add_argument("--out", help="also write robot-ready.csv and robot-ready.md into this folder")
    args = p.parse_args(argv)
    try:
        rows = robot_ready_rows(args.runs)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    md = robot_ready_markdown(rows)
    print(md)
    if args.out:
        out = Path(args.out)
        atomic_write_text(out / "robot-ready.csv", csv_text(ROBOT_COLUMNS, rows))
        atomic_write_text(out / "robot-ready.md", md)
        print(f"wrote {out}/robot-ready.csv, robot-ready.md")
    return 0
