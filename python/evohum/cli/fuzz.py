"""``evohum fuzz TARGET --runs N`` (``python -m evohum.fuzz``): a coverage-guided fuzz
campaign of one of evohum's file readers (docs/guide/fuzzing.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evohum.fuzz import TARGETS, campaign, replay_inputs, saved_inputs


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="evohum fuzz",
        description="Fuzz one of evohum's file readers with atheris (pip install 'evohum[fuzz]'). Every input must "
                    "work or be refused with a clear error; a crash, a hang, a bare exception or a NaN is saved in "
                    "WORK/crashes.",
        epilog="targets:\n" + "\n".join(f"  {name:<11} {t.what}" for name, t in TARGETS.items())
               + "\n\nExamples:\n  evohum fuzz genome --runs 100000\n  python -m evohum.fuzz urdf --runs 20000\n"
                 "  evohum fuzz all --replay          # the saved corpus and crash inputs, as the tests do",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("target", help=f"one of {', '.join(TARGETS)} (or 'all' with --replay)")
    p.add_argument("--runs", type=int, default=100_000, help="executions (default 100000)")
    p.add_argument("--work", metavar="DIR", help="working corpus and crashes (default runs/fuzz/TARGET)")
    p.add_argument("--timeout", type=int, default=5, help="seconds one input may take before it is a hang (default 5)")
    p.add_argument("--max-len", type=int, default=65536, help="longest input in bytes (default 65536)")
    p.add_argument("--replay", action="store_true", help="only replay the saved inputs (no atheris needed)")
    p.add_argument("libfuzzer", nargs="*", help="further libFuzzer flags after --, e.g. -- -max_total_time=600")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    names = list(TARGETS) if args.target == "all" and args.replay else [args.target]
    for name in names:
        if name not in TARGETS:
            print(f"error: unknown fuzz target {name!r}; targets: {', '.join(TARGETS)}", file=sys.stderr)
            return 2
    if args.replay:
        for name in names:
            try:
                n = replay_inputs(name)
            except AssertionError as e:
                print(f"error: {e}", file=sys.stderr)
                return 1
            print(f"{name}: {n} saved inputs replayed, none fails ({len(saved_inputs(name))} files)")
        return 0
    try:
        campaign(args.target, args.runs, Path(args.work or f"runs/fuzz/{args.target}"), timeout=args.timeout,
                 max_len=args.max_len, extra=args.libfuzzer)
    except (ImportError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
