"""``evohum compare STUDY... --task T``: the algorithms of several studies side by side on
one task: success with Wilson intervals, best fitness and wall time per run, paired
tests on common seeds, and best-so-far against evaluations with 95 % bands
(:mod:`evohum.analysis.compare`; docs/research/search.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evohum.analysis.compare import compare_csv, compare_markdown, compare_rows, plot_compare
from evohum.fileio import atomic_write_text


def _variants(pairs: list[str]) -> dict[str, str]:
    out = {}
    for pair in pairs:
        algorithm, sep, variant = pair.partition("=")
        if not sep or not algorithm or not variant:
            raise ValueError(f"--variant takes ALGORITHM=VARIANT, got {pair!r}")
        out[algorithm] = variant
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum compare", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Example: evohum compare docs/studies/confirm-handstand-v3 runs/s1-cmaes-handstand "
                                       "runs/s1-mapelites-handstand --task handstand-v3 --out docs/studies/s2-handstand")
    p.add_argument("studies", nargs="+", help="study directories (python -m evohum.study --out) or their study.csv")
    p.add_argument("--task", required=True, help="the task id to compare on, e.g. handstand-v3")
    p.add_argument("--variant", action="append", default=[], metavar="ALGORITHM=VARIANT",
                   help="the variant an algorithm's runs come from, where a study has several (repeatable)")
    p.add_argument("--exact", action="store_true",
                   help="v3 physics: also replay each best at hand in the exact capped solution (no welds) and count "
                        "success there (a few seconds per best)")
    p.add_argument("--out", help="also write compare.csv, compare.md and evaluations-<task>.png into this folder")
    args = p.parse_args(argv)
    try:
        rows = compare_rows(args.studies, args.task, _variants(args.variant), exact=args.exact)
    except (FileNotFoundError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    md = compare_markdown(rows, args.task)
    print(md)
    if args.out:
        out = Path(args.out)
        atomic_write_text(out / "compare.csv", compare_csv(rows))
        atomic_write_text(out / "compare.md", md)
        figure = plot_compare(rows, out / f"evaluations-{args.task}.png",
                              f"{args.task}: best so far against evaluations")
        print(f"wrote {out}/compare.csv, compare.md" + (f", {figure.name}" if figure else ""))
    return 0
