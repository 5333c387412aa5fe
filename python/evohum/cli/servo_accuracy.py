"""``evohum servo-accuracy``: the v3 servos against their exact solution, on the accuracy
genome set of both v2 tasks (:mod:`evohum.diagnostics.servo_accuracy`, BENCHMARKS.md)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import evohum.diagnostics.servo_accuracy as _LIB
from evohum.diagnostics.servo_accuracy import genome_sets, report, report_markdown, run, stored_genome_sets
from evohum.physics.model import load_model


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum servo-accuracy", description=_LIB.__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=("run", "report"), help="run: simulate and store; report: compare")
    p.add_argument("labels", nargs="*", help="with run: settings (exact, noise, within, noise-within, v2, capped, "
                                             "within-N-R, mujoco, exact-reversed)")
    p.add_argument("--data", type=Path, default=Path("docs/data/servo-v3"), help="where the outcomes are stored")
    p.add_argument("--random", type=int, default=40, help="random genomes per task (default 40)")
    p.add_argument("--quiet", type=int, default=40, help="quiet genomes per task (default 40)")
    p.add_argument("--mutants", type=int, default=70, help="mutants of the examples per task (default 70)")
    p.add_argument("--seed", type=int, default=0, help="the genome set's seed (default 0)")
    p.add_argument("--evolved", type=Path, action="append", metavar="DIR",
                   help="also genomes evolved by the runs under DIR (repeatable; a study or run directory)")
    p.add_argument("--n-evolved", type=int, default=60, help="evolved genomes per task at most (default 60)")
    p.add_argument("--genomes", type=Path, metavar="FILE",
                   help="with run: simulate the genome set FILE holds (a data folder's genomes.npz) instead of "
                        "drawing one (--random, --quiet, --mutants, --seed, --evolved are then not used)")
    p.add_argument("--effort-scale", type=float, default=1.0, metavar="X",
                   help="with run: every setting's efforts scaled by X (physics effort_scale; default 1)")
    p.add_argument("--json", help="with report: also write the rows as JSON")
    args = p.parse_args(argv)
    if args.command == "report":
        try:
            rows = report(args.data)
        except (ValueError, FileNotFoundError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(report_markdown(rows))
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
        return 0
    if not args.labels:
        p.error("run needs at least one setting")
    if not args.effort_scale > 0:
        p.error(f"--effort-scale should be > 0, got {args.effort_scale}")
    for d in args.evolved or []:
        if not d.is_dir():
            p.error(f"--evolved {d}: no such directory")
    if args.genomes is not None:
        if args.evolved:
            p.error("--genomes and --evolved: the stored set is simulated as it is; give one of them")
        try:
            sets = stored_genome_sets(args.genomes)
        except ValueError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    else:
        sets = genome_sets(n_random=args.random, n_quiet=args.quiet, n_mutants=args.mutants, seed=args.seed,
                           evolved_from=args.evolved, n_evolved=args.n_evolved)
    model = load_model()
    for label in args.labels:
        try:
            run(label, sets, model, args.data, effort_scale=args.effort_scale)
        except ValueError as e:
            p.error(str(e))
    return 0
