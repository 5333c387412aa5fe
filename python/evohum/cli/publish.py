"""``evohum publish``: a finished study's summaries into docs/ and its median seed's best
into examples/ (:mod:`evohum.analysis.publish`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import evohum.analysis.publish as _LIB
from evohum.analysis.publish import check_example_name, report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="evohum publish", description=_LIB.__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_LIB.__doc__)
    parser.add_argument("studies", nargs="+", type=Path, help="study directories (python -m evohum.study --out)")
    parser.add_argument("--no-robustness", action="store_true", help="skip the robustness pass over the bests")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--example", metavar="NAME", default="",
                       help="the examples/ file's name without .json (default: <task>-ga)")
    which.add_argument("--no-example", action="store_true", help="summaries only: export no example")
    parser.add_argument("--how", default="", metavar="DOC",
                        help="where the study is written up, for the example's provenance "
                             "(default docs/research/results.md)")
    args = parser.parse_args(argv)
    if args.example and len(args.studies) > 1:
        parser.error("--example names one file: give one study")
    if args.how and args.no_example:
        parser.error("--how is the example's provenance: it has no use with --no-example")
    if args.example:
        try:
            check_example_name(args.example)
        except ValueError as e:
            parser.error(str(e))
    for study in args.studies:
        try:
            out = report(study, robustness=not args.no_robustness, example=None if args.no_example else args.example,
                         how=args.how)
        except ValueError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(f"\n{out['study']}: seeds {out['seeds']}, GA best median {out['ga_best_median']:.2f}, "
              f"median seed {out['median_seed']}")
        print((study / "claims.md").read_text())
    return 0
