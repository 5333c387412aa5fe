"""Ship a run's best genome as an examples/ file, with where it came from.

    python scripts/export_example.py RUN/best.json examples/NAME.json --algorithm ga \
        --how "evolved by the GA: study C, seed 4, the median of seeds 0-9" \
        --command "python -m evohum.study studies/confirm-handstand-v2.toml --out runs/confirm-handstand-v2" \
        --budget "population 100, 50 generations (5,100 evaluations), the paper's"

BEST may also be a run directory still under way: its best so far, from checkpoint.json
(an algorithm that has finished its budget has its final best there). The file is the
run's best.json with only the chosen algorithms and a ``provenance``
block (how, command, budget). ``--task-option KEY=JSON`` writes a task option the run
left at a default that has changed since (a best.json from before ``reward`` was
recorded, say). The file is replayed before it is written: a genome that does not
replay to its stored fitness is refused.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from evohum.replay import replay
from evohum.runio import atomic_write_text


def _best_of(path: Path) -> dict:
    """best.json's document, from the file or from a run directory's checkpoint."""
    if path.is_dir() and (path / "best.json").exists():
        path = path / "best.json"
    if path.is_file():
        return json.loads(path.read_text())
    from evohum.experiment import Experiment
    from evohum.tasks import get_task

    saved = json.loads((path / "config.json").read_text())
    exp = Experiment(get_task(saved["task"]), saved["config"], out=path, workers=1)
    exp.load_checkpoint()
    return exp.best_json()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("best", type=Path, help="a run's best.json, or a run directory (its checkpoint)")
    parser.add_argument("out", type=Path, help="the examples/ file to write")
    parser.add_argument("--algorithm", action="append", required=True, help="algorithm to keep (repeatable)")
    parser.add_argument("--how", required=True, help="how the genome was found")
    parser.add_argument("--command", required=True, help="the command that found it")
    parser.add_argument("--budget", required=True, help="the search budget")
    parser.add_argument("--task-option", action="append", default=[], metavar="KEY=JSON",
                        help="set a task option in the file (e.g. reward='\"paper\"')")
    args = parser.parse_args(argv)

    best = _best_of(args.best)
    missing = [a for a in args.algorithm if a not in best["algorithms"]]
    if missing:
        parser.error(f"{args.best} has no {', '.join(missing)} (it has {', '.join(best['algorithms'])})")
    best["algorithms"] = {a: best["algorithms"][a] for a in args.algorithm}
    for item in args.task_option:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--task-option wants KEY=JSON, got {item!r}")
        best.setdefault("task_options", {})[key] = json.loads(value)
    best["provenance"] = {"how": args.how, "command": args.command, "budget": args.budget}
    text = json.dumps(best, indent=2) + "\n"

    with tempfile.TemporaryDirectory() as tmp:
        candidate = Path(tmp) / args.out.name
        candidate.write_text(text)
        report = replay(candidate, Path(tmp) / "replay", progress=False)  # raises ReplayMismatch
    for name, r in report.items():
        print(f"{name}: replays to {r['fitness']:.3f} (stored {best['algorithms'][name]['fitness']:.3f}), "
              f"{'falls' if r['fell'] else 'stable'}, holds: {r['holds_final_pose']['stays_up']}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
