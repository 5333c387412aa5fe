"""``evohum robot-ready DIR...``: finished robot-ready runs side by side (one row per
run: the behaviour, its share of the report's worlds, the other engine, the torques,
sendable, the motors held above their rated torque), with the counts and their 95 %
Wilson intervals per task (docs/guide/robot-ready.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evohum.analysis.robot_table import (
    EXACT_COLUMNS,
    OTHER_WORLDS_COLUMNS,
    ROBOT_COLUMNS,
    copy_records,
    robot_ready_markdown,
    robot_ready_rows,
)
from evohum.fileio import atomic_write_text, csv_text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum robot-ready", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Example: evohum robot-ready runs/handstand-robot-seed1* --out docs/studies/x")
    p.add_argument("runs", nargs="+", help="robot-ready run directories (python -m evohum.experiment --preset robot)")
    p.add_argument("--out", help="also write robot-ready.csv and robot-ready.md into this folder")
    p.add_argument("--exact", action="store_true",
                   help="also replay each best in the exact capped solution (no welds) and count the behaviour there")
    p.add_argument("--other-worlds", action="store_true",
                   help="also run each best's report worlds in the other engine and count sendable on them "
                        "(kept in the run's robustness-other-worlds.json; a stricter check for a best chosen in "
                        "validation worlds)")
    p.add_argument("--copy-records", metavar="RECORDS",
                   help="copy each run's records (plan, summary, stages, history, best, report, and each stage's "
                        "config, best, history; no checkpoints) into RECORDS/<run name>/, then exit")
    args = p.parse_args(argv)
    if args.copy_records:
        try:
            written = copy_records(args.runs, args.copy_records)
        except FileNotFoundError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(f"wrote the records of {len(written)} run(s) into {args.copy_records}")
        return 0
    try:
        rows = robot_ready_rows(args.runs, exact=args.exact, other_worlds=args.other_worlds)
    except (FileNotFoundError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    md = robot_ready_markdown(rows)
    print(md)
    if args.out:
        out = Path(args.out)
        columns = (EXACT_COLUMNS if args.exact else ROBOT_COLUMNS) + (OTHER_WORLDS_COLUMNS if args.other_worlds else ())
        atomic_write_text(out / "robot-ready.csv", csv_text(columns, rows))
        atomic_write_text(out / "robot-ready.md", md)
        print(f"wrote {out}/robot-ready.csv, robot-ready.md")
    return 0
