"""``evohum torques``: replay a stored behaviour as evolved, with its motors capped at the
joints' torque limits, and with PD servos (:mod:`evohum.diagnostics.torques`)."""

from __future__ import annotations

import argparse

import evohum.diagnostics.torques as _LIB
from evohum.diagnostics.torques import VARIANTS, replay_variants
from evohum.physics.model import load_model
from evohum.search.registry import algorithm_names, default_algorithm


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="evohum torques", description=_LIB.__doc__.split("\n\n")[0],
                                epilog="docs/research/robustness.md (\"What sendable assumes\") reports it on the "
                                       "sendable v2 bests of seeds 0-9.")
    p.add_argument("files", nargs="+", help="best.json or examples/ files")
    p.add_argument("--algorithm", default=default_algorithm(), choices=algorithm_names())
    p.add_argument("--hold", type=float, default=5.0, help="seconds the final pose must hold (default 5)")
    p.add_argument("--cap", type=float, metavar="N", help="cap every motor at N N m instead of its joint's effort")
    args = p.parse_args(argv)
    if args.cap is not None and not args.cap > 0:
        p.error(f"--cap should be > 0 N m, got {args.cap}")
    model = load_model()
    names = [f"capped at {args.cap:g} N m" if n == "capped" and args.cap is not None else n for n in VARIANTS]
    print("| file | " + " | ".join(names) + " |\n|---|" + "---|" * len(VARIANTS))
    for path in args.files:
        cells = []
        for r in replay_variants(path, args.algorithm, args.hold, model, args.cap).values():
            state = "**holds**" if r["verdict"] else ("stays up, verdict lost" if r["stays_up"]
                                                      else f"falls at {r['fall_s']:.2f} s")
            cells.append(f"{state}; peak torque {r['peak_over_effort']:.2f} x effort")
        print(f"| {path} | " + " | ".join(cells) + " |", flush=True)
    return 0
