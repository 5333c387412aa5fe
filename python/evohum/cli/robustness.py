"""``evohum robustness`` (``python -m evohum.robustness``): a best.json's genomes in
perturbed worlds and the other engine, or every best of a study (docs/guide/robustness.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import evohum.analysis.robustness as _LIB
from evohum.analysis.robustness import (
    format_report,
    plot_report,
    robustness,
    study_report_name,
    study_robustness,
    study_robustness_csv,
    study_robustness_markdown,
)
from evohum.fileio import atomic_write_json, atomic_write_text
from evohum.physics.engines import EngineUnavailable
from evohum.physics.perturb import EXTRA_KINDS, KINDS
from evohum.search.registry import algorithm_names


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m evohum.robustness", description=_LIB.__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Example: python -m evohum.robustness examples/limbo.json --worlds 20")
    p.add_argument("file", nargs="?", help="best.json of a run, or a genome file from examples/")
    p.add_argument("--study", metavar="DIR", help="report on every run's best of the study in DIR instead (writes "
                   "DIR/robustness.csv, DIR/robustness.md and one report per run in DIR/robustness/; with --seed S "
                   "other than 0, DIR/robustness-seedS.*; resumable)")
    p.add_argument("--archive", action="store_true",
                   help="with --study: judge every marked elite (all the task's verdicts) of the study's MAP-Elites "
                        "archives instead of each run's best (writes DIR/archive-robustness.csv and .md; resumable)")
    p.add_argument("--worlds", type=int, default=20, help="perturbed worlds per genome (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the perturbed worlds (default 0)")
    p.add_argument("--perturb", default=None,
                   help=f"what to perturb, comma-separated (default: {','.join(KINDS)}, and prop for a task with "
                        f"props such as kick's ball; gains only with pd servos; also contact, ODE's contact softness, "
                        f"when named; known: {','.join(KINDS + EXTRA_KINDS)})")
    p.add_argument("--full-range", action="store_true",
                   help="every world at the full range of every perturbation (default: sizes spread over the ranges)")
    p.add_argument("--hold", type=float, default=5.0,
                   help="seconds the final pose must hold after the motion, the task's own hold included (default 5)")
    p.add_argument("--no-other-engine", action="store_true", help="skip the replay in the other engine")
    p.add_argument("--other-worlds", action="store_true",
                   help="also run the perturbed worlds in the other engine and count sendable on them "
                        "(sendable_held_out; done anyway when the search scored in that engine)")
    p.add_argument("--algorithm", choices=algorithm_names(), action="append",
                   help="which genome to assess (repeatable; default: all in the file)")
    p.add_argument("--out", help="folder for robustness.json and robustness.png (default: robustness-<file stem>)")
    p.add_argument("--workers", type=int, default=None, help="simulation processes (default: all cores)")
    p.add_argument("--model", metavar="FILE", help="robot model file (default: the packaged HOAP-1)")
    p.add_argument("--task-file", metavar="FILE", help="the .py file of a task evolved from a file")
    args = p.parse_args(argv)
    if (args.file is None) == (args.study is None):
        p.error("give a FILE or --study DIR (one of them)")
    if args.other_worlds and (args.study or args.no_other_engine):
        p.error("--other-worlds is for one FILE, with the other engine")
    if args.archive and not args.study:
        p.error("--archive judges the archives of a study: give --study DIR")
    if args.archive and (args.no_other_engine or args.algorithm):
        p.error("--archive judges every MAP-Elites archive of the study, sendable included, which needs the other "
                "engine: leave out --no-other-engine and --algorithm")
    kinds = None if args.perturb is None else [k.strip() for k in args.perturb.split(",") if k.strip()]
    if args.study:
        if kinds is not None or args.full_range or args.hold != 5.0:
            p.error("--study uses the default perturbations, sizes and hold (so that its runs compare)")
        if args.archive:
            return _archive_main(args)
        try:
            rows = study_robustness(args.study, worlds=args.worlds, seed=args.seed, algorithms=args.algorithm,
                                    other=not args.no_other_engine, workers=args.workers)
        except (ValueError, FileNotFoundError, EngineUnavailable) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        return _write_tables(Path(args.study), study_report_name(args.seed), study_robustness_csv(rows),
                             study_robustness_markdown(rows, worlds=args.worlds, seed=args.seed))
    try:
        report = robustness(args.file, worlds=args.worlds, seed=args.seed, kinds=kinds, full_range=args.full_range,
                            hold_seconds=args.hold, other=not args.no_other_engine, algorithms=args.algorithm,
                            workers=args.workers, model=args.model, task_file=args.task_file,
                            other_worlds=args.other_worlds)
    except (ValueError, FileNotFoundError, EngineUnavailable) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out or f"robustness-{Path(args.file).stem}")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "robustness.json", report)
    plot_report(report, out / "robustness.png")
    print(format_report(report))
    print(f"wrote {out}/robustness.json, robustness.png")
    return 0


def _archive_main(args) -> int:
    """``--study DIR --archive``: every marked elite of the study's archives."""
    from evohum.analysis.repertoire import archive_robustness, archive_robustness_csv, repertoire_markdown

    try:
        rows, runs = archive_robustness(args.study, worlds=args.worlds, seed=args.seed, workers=args.workers)
    except (ValueError, FileNotFoundError, KeyError, EngineUnavailable) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return _write_tables(Path(args.study), "archive-" + study_report_name(args.seed), archive_robustness_csv(rows),
                         repertoire_markdown(runs, worlds=args.worlds, seed=args.seed))


def _write_tables(study: Path, stem: str, table: str, md: str) -> int:
    """A study's report: ``<stem>.csv`` and ``<stem>.md`` in the study, the markdown printed."""
    atomic_write_text(study / f"{stem}.csv", table)
    atomic_write_text(study / f"{stem}.md", md)
    print(md)
    print(f"wrote {study}/{stem}.csv, {stem}.md")
    return 0
