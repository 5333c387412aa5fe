"""``evohum export``: ship a run's best genome as an examples/ file, with where it came
from, replay-checked (:func:`evohum.run.export.export_example`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import evohum.run.export as _LIB
from evohum.run.export import export_example


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="evohum export", description=_LIB.__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_LIB.__doc__)
    parser.add_argument("best", type=Path, help="a run's best.json, or a run directory (its checkpoint)")
    parser.add_argument("out", type=Path, help="the examples/ file to write")
    parser.add_argument("--algorithm", action="append", required=True, help="algorithm to keep (repeatable)")
    parser.add_argument("--how", required=True, help="how the genome was found")
    parser.add_argument("--command", required=True, help="the command that found it")
    parser.add_argument("--budget", required=True, help="the search budget")
    parser.add_argument("--task-option", action="append", default=[], metavar="KEY=JSON",
                        help="set a task option in the file (e.g. reward='\"paper\"')")
    args = parser.parse_args(argv)

    options = {}
    for item in args.task_option:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--task-option wants KEY=JSON, got {item!r}")
        options[key] = json.loads(value)
    provenance = {"how": args.how, "command": args.command, "budget": args.budget}
    try:
        best, report = export_example(args.best, args.out, args.algorithm, provenance, options)
    except ValueError as e:
        parser.error(str(e))
    for name, r in report.items():
        print(f"{name}: replays to {r['fitness']:.3f} (stored {best['algorithms'][name]['fitness']:.3f}), "
              f"{'falls' if r['fell'] else 'stable'}, holds: {r['holds_final_pose']['stays_up']}")
    print(f"wrote {args.out}")
    return 0
