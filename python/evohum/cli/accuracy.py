"""``evohum accuracy`` (``python -m evohum.accuracy``): how dt and the other physics
settings change results, against a reference setting."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import evohum.diagnostics.accuracy as _LIB
from evohum.diagnostics.accuracy import compare, genome_set, table
from evohum.physics.config import PhysicsConfig
from evohum.physics.model import load_model
from evohum.tasks import get_task


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m evohum.accuracy", description=_LIB.__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", default="handstand-v2,limbo-v2", help="task ids (default: handstand-v2,limbo-v2)")
    p.add_argument("--dts", default="0.002,0.005,0.01", help="candidate steps, s (default 0.002,0.005,0.01)")
    p.add_argument("--levers", action="store_true",
                   help="also measure other levers at --lever-dt: 4 contacts per pair, no welding, QuickStep")
    p.add_argument("--lever-dt", type=float, default=0.005, help="the step the levers are measured at (default 0.005)")
    p.add_argument("--engines", action="store_true",
                   help="compare the engines instead: the tasks' own physics in ODE (the reference) and in MuJoCo "
                        "(docs/guide/engines.md, e.g. --tasks handstand-v3,limbo-v3)")
    p.add_argument("--random", type=int, default=30, help="random genomes per task (default 30)")
    p.add_argument("--quiet", type=int, default=30, help="quiet genomes per task (default 30)")
    p.add_argument("--mutants", type=int, default=60, help="mutants of the examples per task (default 60)")
    p.add_argument("--evolved", metavar="DIR", action="append", default=[],
                   help="run or study directories to take evolved genomes from (repeatable): GA populations and bests")
    p.add_argument("--n-evolved", type=int, default=60, help="evolved genomes per task, at most (default 60)")
    p.add_argument("--seed", type=int, default=0, help="seed of the genome set (default 0)")
    p.add_argument("--workers", type=int, default=2, help="simulation processes (default 2)")
    p.add_argument("--json", metavar="FILE", help="write the report as JSON")
    args = p.parse_args(argv)

    model = load_model()
    sets = [genome_set(get_task(t)(), n_random=args.random, n_quiet=args.quiet, n_mutants=args.mutants, seed=args.seed,
                       evolved_from=[Path(d) for d in args.evolved], n_evolved=args.n_evolved)
            for t in args.tasks.split(",")]
    reference = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.001)
    candidates = {f"dt {float(dt) * 1e3:g} ms": reference.replace(dt=float(dt)) for dt in args.dts.split(",")}
    if args.engines:
        physics = {tuple(sorted(s.task.physics_defaults.items())) for s in sets}
        if len(physics) != 1:
            p.error("--engines compares tasks of one physics: give task versions that share it")
        reference = PhysicsConfig(**sets[0].task.physics_defaults)
        candidates = {"mujoco": reference.replace(engine="mujoco")}
    if args.levers:
        at = reference.replace(dt=args.lever_dt)
        candidates[f"dt {args.lever_dt * 1e3:g} ms, 4 contacts per pair"] = at.replace(max_contacts=4)
        candidates[f"dt {args.lever_dt * 1e3:g} ms, no welding"] = at.replace(weld_held_joints=False)
        candidates[f"dt {args.lever_dt * 1e3:g} ms, QuickStep 20"] = at.replace(stepper="quickstep")
    print(f"evohum.accuracy: {sum(len(s.genomes) for s in sets)} genomes, reference "
          + ("the tasks' physics in ODE" if args.engines else "high-gain 1 ms (dantzig)"))
    report = compare(model, sets, reference, candidates, workers=args.workers)
    print(table(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0
