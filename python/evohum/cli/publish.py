"""``evohum publish``: a finished study's summaries into docs/ and its median seed's best
into examples/ (:mod:`evohum.analysis.publish`)."""

from __future__ import annotations

import argparse
from pathlib import Path

import evohum.analysis.publish as _LIB
from evohum.analysis.publish import report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="evohum publish", description=_LIB.__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_LIB.__doc__)
    parser.add_argument("studies", nargs="+", type=Path, help="study C's directories")
    parser.add_argument("--no-robustness", action="store_true", help="skip the robustness pass over the bests")
    args = parser.parse_args(argv)
    for study in args.studies:
        out = report(study, robustness=not args.no_robustness)
        print(f"\n{out['study']}: seeds {out['seeds']}, GA best median {out['ga_best_median']:.2f}, "
              f"median seed {out['median_seed']}")
        print((study / "claims.md").read_text())
    return 0
