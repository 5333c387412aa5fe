"""``evohum study`` (``python -m evohum.study``): plan, run, resume and summarise a grid of
tasks, seeds and variants (docs/study.md)."""


import argparse
import os
import signal
import sys
from pathlib import Path

from evohum.analysis.study.execute import Interrupted
from evohum.analysis.study.plan import plan_study
from evohum.analysis.study.runner import load_study, print_plan, run_study
from evohum.analysis.study.spec import SPEC_KEYS, load_spec
from evohum.cli.common import add_executor_arguments
from evohum.fileio import DirectoryBusy
from evohum.parallel import (
    ClusterError,
    ExecutorUnavailable,
    check_executor,
    limit_blas_threads,
)

# ---------------------------------------------------------------------------------------
# CLI


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m evohum.study",
        description="Run a multi-seed study: a grid of tasks x seeds x named configuration variants, GA and/or "
                    "hill climbing in each run, on all cores; then summarise it with intervals and paired tests "
                    "(study.csv, fig5-<variant>-<task>.png, summary.md, summary.json).",
        epilog="Examples:\n"
               "  python -m evohum.study studies/servo.toml --out runs/servo --dry-run\n"
               "  python -m evohum.study studies/servo.toml --out runs/servo --jobs 2\n"
               "  python -m evohum.study --resume runs/servo                # after Ctrl-C or a crash\n"
               "  python -m evohum.study --resume runs/servo --seeds 0-9     # more seeds for the same study\n"
               "  python -m evohum.study studies/servo.toml --executor ray --ray-address auto   # on a Ray cluster\n"
               "  python -m evohum.study --copy-records runs/servo records/servo     # finished runs' results, to keep\n"
               "  python -m evohum.study --restore-records records/servo runs/servo  # then --resume runs/servo\n"
               "The spec (TOML or JSON) holds tasks, algorithms, seeds, population, generations, base and "
               "variants; see docs/study.md.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", nargs="?", help="study spec file (.toml, or JSON)")
    p.add_argument("--out", help="study directory (default: runs/study-<spec name>)")
    p.add_argument("--resume", metavar="DIR", help="continue the study in DIR (finished runs are kept)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help=f"runs at a time, one process each (default: all cores, here {os.cpu_count()}); "
                        "results do not depend on it")
    add_executor_arguments(p, "runs (one Ray task per run)")
    p.add_argument("--seeds", help="override the spec's seeds, e.g. 0-9 or 0,2,5-7")
    p.add_argument("--dry-run", action="store_true", help="check the spec and print the grid, run nothing")
    p.add_argument("--copy-records", nargs=2, metavar=("DIR", "RECORDS"),
                   help="write the records of the study in DIR (running or not) into RECORDS: study.json, "
                        "study.csv and each finished run's config.json, best.json and history.csv (and a "
                        "MAP-Elites run's archive*.csv; tens of kB a run), what claims, publish and compare "
                        "read; then exit")
    p.add_argument("--restore-records", nargs=2, metavar=("RECORDS", "DIR"),
                   help="make the study directory DIR from RECORDS (or add the runs it lacks), to continue "
                        "with --resume DIR; then exit")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _check_executor_arguments(args: argparse.Namespace) -> None:
    """--executor, --jobs and --ray-address agree; Ray is importable before any run directory is made."""
    if check_executor(args.executor) == "ray":
        if args.jobs is not None:
            raise ValueError("--jobs is for the local executor: on Ray, runs fill the cluster's CPUs")
        if not args.dry_run:
            from evohum.parallel.ray import import_ray

            import_ray()
    elif args.ray_address is not None:
        raise ValueError("--ray-address is for --executor ray")


def _records(args: argparse.Namespace) -> int:
    """--copy-records DIR RECORDS or --restore-records RECORDS DIR (evohum.analysis.study.records)."""
    if args.spec or args.resume or args.out or args.dry_run or (args.copy_records and args.restore_records):
        raise ValueError("give --copy-records DIR RECORDS or --restore-records RECORDS DIR alone")
    from evohum.analysis.study.records import copy_records, restore_records

    if args.copy_records:
        src, dest = args.copy_records
        got = copy_records(src, dest)
        print(f"wrote the records of {got['finished']} finished runs of {src} into {dest} ({got['bytes'] / 1024:.0f} kB)"
              + (f"; {got['interrupted']} interrupted runs are not results yet and were left out"
                 if got["interrupted"] else ""))
    else:
        src, dest = args.restore_records
        got = restore_records(src, dest)
        print(f"restored {got['restored']} finished runs from {src} into {dest}"
              + (f" ({got['kept']} were there already)" if got["kept"] else "")
              + f"; continue with: python -m evohum.study --resume {dest}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    limit_blas_threads()

    def on_term(signum, frame):  # a killed study stops like an interrupted one
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    out: Path | None = None
    try:
        if args.copy_records or args.restore_records:
            return _records(args)
        _check_executor_arguments(args)
        if args.resume:
            if args.out and Path(args.out) != Path(args.resume):
                raise ValueError("give --resume DIR alone: the study continues in its own directory")
            out = Path(args.resume)
            spec = load_study(out)
            if args.seeds:
                spec = spec.with_seeds(args.seeds)
            if args.spec:
                given = load_spec(args.spec).pinned()
                if args.seeds:
                    given = given.with_seeds(args.seeds)
                a, b = given.to_dict(), spec.to_dict()
                if a != b:
                    diff = [k for k in SPEC_KEYS if a.get(k) != b.get(k)]
                    hint = " (change seeds with --seeds)" if diff == ["seeds"] else ""
                    raise ValueError(f"{args.spec} differs from the spec {out} was started with ({', '.join(diff)}); "
                                     f"resume with --resume {out} alone{hint}, or start a new study")
        else:
            if not args.spec:
                parser.error("a study spec is required (or --resume DIR)")
            spec = load_spec(args.spec)
            if args.seeds:
                spec = spec.with_seeds(args.seeds)
            out = Path(args.out or f"runs/study-{Path(args.spec).stem}")
        if args.jobs is not None and args.jobs < 1:
            raise ValueError(f"--jobs should be >= 1, got {args.jobs}")
        if args.dry_run:
            if not args.resume and (out / "study.json").exists():
                print(f"note: {out} already holds a study; it would need --resume {out}")
            spec = spec.pinned()
            print_plan(spec, plan_study(spec, out), out)
            return 0
        result = run_study(spec, out, resume=bool(args.resume), jobs=args.jobs, progress=not args.no_progress,
                           executor=args.executor, ray_address=args.ray_address)
    except (Interrupted, KeyboardInterrupt):
        where = out if out is not None else "DIR"
        print(f"\ninterrupted: finished runs are kept and interrupted ones are checkpointed; continue with\n"
              f"  python -m evohum.study --resume {where}", file=sys.stderr)
        return 130
    except ClusterError as e:
        where = out if out is not None else "DIR"
        print(f"error: {e}\n  finished runs are kept; continue with: python -m evohum.study --resume {where}",
              file=sys.stderr)
        return 1
    except DirectoryBusy as e:
        where = out if out is not None else "DIR"
        print(f"error: {e}; then continue with: python -m evohum.study --resume {where}", file=sys.stderr)
        return 2
    except (ValueError, FileNotFoundError, FileExistsError, TypeError, ExecutorUnavailable) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"\nstudy {spec.name!r}: {result['finished']} of {result['planned']} runs finished "
          f"({result['ran']} run now) in {out}")
    for rel, err in result["failures"].items():
        print(f"  failed: {rel}: {err}", file=sys.stderr)
    print("  wrote: " + ", ".join(result["files"]))
    return 1 if result["failures"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
