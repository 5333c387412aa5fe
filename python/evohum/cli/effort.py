"""``evohum effort-scales``: a behaviour's success against the motors' effort scale over
several studies (:mod:`evohum.analysis.effort`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import evohum.analysis.effort as _LIB
from evohum.analysis.effort import write
from evohum.search.registry import algorithm_names, default_algorithm


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum effort-scales", description=_LIB.__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_LIB.__doc__)
    p.add_argument("studies", nargs="+", type=Path, help="study directories (python -m evohum.study --out)")
    p.add_argument("--out", type=Path, required=True, help="folder for effort.csv, effort.md, effort.png")
    p.add_argument("--algorithm", default=default_algorithm(), choices=algorithm_names())
    p.add_argument("--at-least", type=int, default=8, metavar="K",
                   help="the rule: the verdict in at least K of 10 seeds (default 8)")
    p.add_argument("--exact", action="store_true",
                   help="also replay every best in the exact capped solution (effort_weld = never) and count "
                        "the verdict there (a few seconds per best)")
    args = p.parse_args(argv)
    if not 1 <= args.at_least <= 10:
        p.error(f"--at-least should be 1-10 (of 10 seeds), got {args.at_least}")
    try:
        write(args.studies, args.out, args.algorithm, args.at_least, exact=args.exact,
              echo=(lambda line: print(line, flush=True)) if args.exact else None)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print((args.out / "effort.md").read_text())
    print(f"wrote {args.out}/effort.csv, effort.md, effort.png")
    return 0
