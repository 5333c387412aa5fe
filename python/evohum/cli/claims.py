"""``evohum claims`` (``python -m evohum.claims``): the paper's claims C1-C6 tested on a
study, with intervals."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import evohum.analysis.claims as _LIB
from evohum.analysis.claims import analyse, markdown
from evohum.fileio import atomic_write_json, atomic_write_text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m evohum.claims", description=_LIB.__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study", help="a study directory of python -m evohum.study")
    p.add_argument("--no-course", action="store_true", help="skip C6's re-simulation of the limbo bests")
    p.add_argument("--exact", action="store_true",
                   help="v3 physics: also replay each best in the exact capped solution (no welds) and count "
                        "C1/C2/K1 there (several seconds per best)")
    args = p.parse_args(argv)
    try:
        report = analyse(args.study, course=not args.no_course, exact=args.exact)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    atomic_write_json(Path(args.study) / "claims.json", json.loads(json.dumps(report, default=float)))
    text = markdown(report)
    atomic_write_text(Path(args.study) / "claims.md", text)
    print(text)
    return 0
