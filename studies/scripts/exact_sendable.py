"""R2 for a ranking study (docs/research/robot-ready.md): its GA bests replayed in the exact
capped solution (no welds within effort), beside the report's sendable.

    python studies/scripts/exact_sendable.py rr-min-x1.5-handstand rr-kick-cap      # from the repository's root
    python studies/scripts/exact_sendable.py --selection rr-select3-x1.5-handstand

A study NAME's bests are its records (``studies/records/NAME/*/TASK-seedS/best.json``) and
its report is ``docs/studies/NAME/robustness.csv`` (20 worlds of seed 0 and MuJoCo's
nominal world). ``--selection NAME``: the bests that ``validation_select.py`` chose, seed
by seed (``docs/studies/NAME/selection.csv``), each judged by its own study's report.
Each best is replayed once (:func:`evohum.analysis.claims.exact_replay`, about a second a
handstand); a seed counts as "sendable and held there" when the report calls it sendable
and the behaviour holds in the exact solution too. Writes ``exact.csv`` into
``docs/studies/NAME/`` and prints the counts with their Wilson intervals.
"""

import argparse
import csv
import glob
import sys
from pathlib import Path

from evohum.analysis.claims import BEHAVIOUR_VERDICTS, exact_replay
from evohum.analysis.stats import wilson_interval
from evohum.fileio import atomic_write_text, csv_text
from evohum.physics.model import load_model

ROOT = Path(__file__).resolve().parents[2]


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def best_of(study: str, task: str, seed: int) -> Path:
    found = glob.glob(str(ROOT / "studies" / "records" / study / "*" / f"{task}-seed{seed}" / "best.json"))
    if len(found) != 1:
        raise SystemExit(f"{study}: expected one record of {task} seed {seed}, found {len(found)}")
    return Path(found[0])


def ga_report(study: str) -> dict[int, dict]:
    """A study's robustness.csv rows of the GA's bests, by seed."""
    return {int(r["seed"]): r for r in read_csv(ROOT / "docs" / "studies" / study / "robustness.csv")
            if r["algorithm"] == "ga"}


def candidates(name: str, selection: bool) -> list[tuple[int, str, str, bool]]:
    """(seed, study, task, report's sendable) of each best to replay."""
    if not selection:
        return [(seed, name, r["task"], r["sendable"] == "1") for seed, r in ga_report(name).items()]
    chosen = [r for r in read_csv(ROOT / "docs" / "studies" / name / "selection.csv") if r["chosen"] == "1"]
    reports = {study: ga_report(study) for study in {r["study"] for r in chosen}}
    return [(int(r["seed"]), r["study"], reports[r["study"]][int(r["seed"])]["task"], r["report_sendable"] == "1")
            for r in chosen]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("studies", nargs="*", help="ranking studies (docs/studies/NAME/robustness.csv and their records)")
    p.add_argument("--selection", action="append", default=[], help="a validation_select.py output (its chosen bests)")
    args = p.parse_args(argv)
    if not args.studies and not args.selection:
        p.error("name at least one study or --selection")
    model = load_model()
    for name, selection in [(s, False) for s in args.studies] + [(s, True) for s in args.selection]:
        rows = []
        found = sorted(candidates(name, selection))
        if not found:
            raise SystemExit(f"{name}: no GA best to replay")
        for seed, study, task, sendable in found:
            verdict = BEHAVIOUR_VERDICTS[task.split("-")[0]]
            got = exact_replay(best_of(study, task, seed), "ga", verdict, model)
            rows.append({"seed": seed, "study": study, "task": task, "report_sendable": int(sendable),
                         "exact_fell": int(got["fell"]), f"exact_{verdict}": int(got["verdict"]),
                         "exact_fitness": f"{got['fitness']:.4f}", "sendable_and_exact": int(sendable and got["verdict"])})
        atomic_write_text(ROOT / "docs" / "studies" / name / "exact.csv", csv_text(list(rows[0]), rows))
        n = len(rows)
        for label, key in (("sendable by the report", "report_sendable"), (f"{verdict} in the exact solution",
                                                                          f"exact_{verdict}"),
                           ("sendable and held in the exact solution", "sendable_and_exact")):
            k = sum(r[key] for r in rows)
            lo, hi = wilson_interval(k, n)
            print(f"{name}: {label} {k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}] %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
