"""``evohum select``: one candidate per seed from several studies, chosen on validation
worlds and judged on test worlds (:mod:`evohum.analysis.selection`)."""

from __future__ import annotations

import argparse
from pathlib import Path

import evohum.analysis.selection as _LIB
from evohum.analysis.selection import markdown, select, selection_csv
from evohum.search.registry import algorithm_names, default_algorithm


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum select", description=_LIB.__doc__.split("\n\n")[0],
                                epilog="Ties go to the study named first.")
    p.add_argument("studies", nargs="+", type=Path, help="study directories with robustness reports")
    p.add_argument("--validation-seed", type=int, required=True, help="seed of the worlds the choice is made in")
    p.add_argument("--test-seed", type=int, action="append", required=True,
                   help="seed of worlds to judge the chosen candidates in (repeatable)")
    p.add_argument("--algorithm", default=default_algorithm(), choices=algorithm_names())
    p.add_argument("--out", type=Path, help="also write the choice per seed to this CSV")
    args = p.parse_args(argv)
    args.test_seed = list(dict.fromkeys(args.test_seed))
    if args.validation_seed in args.test_seed:
        p.error(f"the validation seed {args.validation_seed} is also a test seed: its worlds chose the candidates")
    rows = select(args.studies, args.validation_seed, args.test_seed, args.algorithm)
    print(markdown(rows, args.validation_seed, args.test_seed))
    if args.out:
        args.out.write_text(selection_csv(rows, args.test_seed))
    return 0
