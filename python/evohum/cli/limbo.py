"""``evohum limbo-bests``: the limbo bests of several studies side by side, seed by seed
(:mod:`evohum.analysis.limbo`)."""

from __future__ import annotations

import argparse
from pathlib import Path

import evohum.analysis.limbo as _LIB
from evohum.analysis.limbo import table
from evohum.search.registry import algorithm_names, default_algorithm


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum limbo-bests", description=_LIB.__doc__.split("\n\n")[0])
    p.add_argument("studies", nargs="+", type=Path, help="study directories (python -m evohum.study --out)")
    p.add_argument("--algorithm", default=default_algorithm(), choices=algorithm_names())
    args = p.parse_args(argv)
    print(table(args.studies, args.algorithm))
    return 0
