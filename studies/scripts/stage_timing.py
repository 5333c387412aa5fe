"""Run a recorded robot-ready stage's configuration again and time it (BENCHMARKS.md,
"Kept world engines"): the stage's config.json from a run or its records, its start
genome taken from the recorded start path, or from the stage of that name beside it
(``--start`` to name another), checked against the recorded start's sha256, into
``OUT``; then check that its best.json is the recorded one, bit for bit (the same
evohum version: a best.json records it).

    EVOHUM_WORLD_ENGINES=0 /usr/bin/time -v python studies/scripts/stage_timing.py \\
        studies/records/rr-limbo-retry4/limbo-retry4-seed4/stages/2-robust /tmp/built
    /usr/bin/time -v python studies/scripts/stage_timing.py \\
        studies/records/rr-limbo-retry4/limbo-retry4-seed4/stages/2-robust /tmp/kept

Prints the stage's seconds and whether its best is the recorded one (exit 1 if not).
"""

import argparse
import sys
import time
from pathlib import Path

from evohum.run.results import file_sha256
from evohum.rundir import read_config
from evohum.run.experiment import Experiment
from evohum.tasks import get_task


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("stage", type=Path, help="a finished stage's directory (config.json, best.json)")
    p.add_argument("out", type=Path, help="where to run it again (must not exist)")
    p.add_argument("--start", type=Path, help="the best.json it starts from (default: the recorded one, or "
                                              "1-search/best.json beside the stage)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    args = p.parse_args(argv)
    if args.out.exists():
        p.error(f"{args.out} exists: give a new directory")
    recorded = read_config(args.stage)
    config = recorded["config"]
    start = config["run"].get("start_from")
    if start is not None:  # the recorded start, or the stage of that name beside this one (records)
        found = args.start or (Path(start) if Path(start).exists() else args.stage.parent / Path(start).parent.name
                               / "best.json")
        if file_sha256(found) != recorded["start"]["sha256"]:
            p.error(f"{found} is not the genome the stage started from (its sha256 differs from the recorded one)")
        config["run"]["start_from"] = str(found)
    t0 = time.perf_counter()
    Experiment(get_task(recorded["task"]), config, out=args.out, figures=False, workers=args.workers).run(progress=False)
    seconds = time.perf_counter() - t0
    same = (args.out / "best.json").read_bytes() == (args.stage / "best.json").read_bytes()
    print(f"{args.stage}: {seconds:.1f} s; best.json {'the recorded one' if same else 'DIFFERS from the recorded one'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
