"""Accuracy and cost of the v3 servos (motors capped at the joints' efforts and speeds)
against their exact solution, the way ``python -m evohum.accuracy`` measures a physics
setting (BENCHMARKS.md, "Choosing the step" and "v3 servos").

    python scripts/accuracy_servo_v3.py run LABEL [LABEL ...]   # one process, in turn
    python scripts/accuracy_servo_v3.py report [--json FILE]

``run`` simulates the genome set of evohum.accuracy (both v2 tasks; random, quiet,
the shipped examples and their mutants) under each named setting and stores the
episodes' outcomes in docs/data/servo-v3/LABEL.npz; ``report`` compares every stored
setting with ``exact`` (capped motors, no welds: the full capped solution at 1 ms):
the share of the same fall verdicts and of the same behaviour verdicts (the task's
``verdicts`` metrics), the final reference-point distance of the genomes stable under
both, and the cost per step of the core's own timer.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import evohum.accuracy
from evohum.accuracy import genome_set
from evohum.model import load_model
from evohum.sim import PhysicsConfig, Simulator
from evohum.tasks import get_task

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "servo-v3"
TASKS = ("handstand-v2", "limbo-v2")
# evohum.accuracy looks for examples/ next to its own package directory, which an
# installed (non-editable) evohum does not have: point it at this checkout's.
evohum.accuracy.EXAMPLES = ROOT / "examples"
V2 = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.001)
CAPPED = V2.replace(high_gain_effort_limit=True)            # the capped mode before v3
EXACT = CAPPED.replace(high_gain_velocity_limit=True)      # v3's exact solution: no welds
WITHIN = EXACT.replace(effort_weld="within_effort")        # the lever
SETTINGS = {
    "exact": EXACT,
    "noise": EXACT.replace(gravity=9.81 * (1 + 1e-9)),    # the noise floor
    "within": WITHIN,
    "noise-within": WITHIN.replace(gravity=9.81 * (1 + 1e-9)),  # the same noise, on the lever
    "v2": V2,                                              # cost only: another physics
    "capped": CAPPED,                                      # cost only: no speed cap
}
# Hysteresis variants, named within-N-R: a hinge is welded after N calm steps within
# R x its effort (the default, "within", is N = 10, R = 0.9)


def physics_of(label: str) -> PhysicsConfig:
    if label.startswith("within-"):
        _, n, ratio = label.split("-")
        return WITHIN, {"effort_weld_rejoin_steps": int(n), "effort_weld_rejoin_ratio": float(ratio)}
    if label not in SETTINGS:
        raise SystemExit(f"unknown setting {label!r}: use {', '.join(SETTINGS)} or within-N-R")
    return SETTINGS[label], {}


def sets(args):
    return [genome_set(get_task(t)(), n_random=args.random, n_quiet=args.quiet, n_mutants=args.mutants,
                       seed=args.seed) for t in TASKS]


def run(label: str, args, model) -> None:
    physics, core_overrides = physics_of(label)
    out = {}
    for gs in sets(args):
        spec = gs.task.episode_spec(physics.dt)
        # The rejoin knobs are C++ PhysicsParams fields PhysicsConfig does not carry: set
        # them on the way to the core (one process, so every simulator here gets them).
        original = PhysicsConfig.to_core

        def to_core(self, mu, _original=original):
            p = _original(self, mu)
            for k, v in core_overrides.items():
                setattr(p, k, v)
            return p

        PhysicsConfig.to_core = to_core
        try:
            sim = Simulator(model, spec, physics, workers=1, points=gs.task.points)
        finally:
            PhysicsConfig.to_core = original
        with sim:
            t0 = time.perf_counter()
            result = sim.run_genomes(gs.genomes)
            wall = time.perf_counter() - t0
        scores = gs.task.evaluate(result, model)
        verdict = np.array([[bool(m.get(v, False)) for v in gs.task.verdicts] for m in scores.metrics])
        name = gs.task.name
        out[f"{name}/fell"] = np.asarray(scores.fell, dtype=bool)
        out[f"{name}/verdict"] = verdict
        out[f"{name}/final_points"] = result.final_points
        out[f"{name}/steps"] = result.steps
        out[f"{name}/core_seconds"] = result.wall_seconds
        out[f"{name}/unstable"] = result.unstable
        out[f"{name}/kinds"] = np.array(gs.kinds)
        out[f"{name}/wall"] = np.array(wall)
        print(f"  {label} {name}: {len(gs.genomes)} genomes, {int(result.steps.sum())} steps, "
              f"{result.wall_seconds.sum() / result.steps.sum() * 1e6:.1f} us/step, "
              f"{int((~scores.fell).sum())} stable, {wall:.0f} s", flush=True)
    DATA.mkdir(parents=True, exist_ok=True)
    out["physics"] = np.array(json.dumps({**physics.to_dict(), **core_overrides}))
    np.savez_compressed(DATA / f"{label}.npz", **out)


def report(args) -> dict:
    """Every stored setting against ``exact``; and the noise floor of the lever itself,
    ``noise-within`` against ``within``."""
    pairs = [(p.stem, "exact") for p in sorted(DATA.glob("*.npz"))]
    if (DATA / "noise-within.npz").exists() and (DATA / "within.npz").exists():
        pairs.append(("noise-within", "within"))
    rows = {}
    for label, against in pairs:
        ref = np.load(DATA / f"{against}.npz")
        d = np.load(DATA / f"{label}.npz")
        if against != "exact":
            label = f"{label} against {against}"
        n = same_fall = same_verdict = stable = 0
        errors, steps, core = [], 0, 0.0
        for task in ("handstand", "limbo"):
            if f"{task}/fell" not in d:
                continue
            rf, cf = ref[f"{task}/fell"], d[f"{task}/fell"]
            n += len(rf)
            same_fall += int((rf == cf).sum())
            same_verdict += int((ref[f"{task}/verdict"] == d[f"{task}/verdict"]).all(axis=1).sum())
            stable += int((~cf).sum())
            both = ~rf & ~cf
            if both.any():
                dist = np.linalg.norm(d[f"{task}/final_points"][both] - ref[f"{task}/final_points"][both], axis=2).max(axis=1)
                errors.extend((dist * 100).tolist())
            steps += int(d[f"{task}/steps"].sum())
            core += float(d[f"{task}/core_seconds"].sum())
        e = np.array(errors) if errors else np.array([np.nan])
        rows[label] = {"episodes": n, "same_fall": same_fall / n, "same_verdict": same_verdict / n,
                       "stable": stable, "compared_stable": len(errors),
                       "error_cm": {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)),
                                    "max": float(np.max(e))},
                       "us_per_step": core / steps * 1e6, "physics": json.loads(str(d["physics"]))}
    print("| setting | same fall verdict | same behaviour verdict | stable | final-point distance of stable ones, cm "
          "(median / p95 / max) | µs/step |")
    print("|---|---|---|---|---|---|")
    for label, r in rows.items():
        e = r["error_cm"]
        print(f"| {label} | {100 * r['same_fall']:.1f} % | {100 * r['same_verdict']:.1f} % | {r['stable']}/{r['episodes']} | "
              f"{e['median']:.3f} / {e['p95']:.3f} / {e['max']:.3f} | {r['us_per_step']:.1f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=("run", "report"))
    p.add_argument("labels", nargs="*")
    p.add_argument("--random", type=int, default=40)
    p.add_argument("--quiet", type=int, default=40)
    p.add_argument("--mutants", type=int, default=70)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json")
    args = p.parse_args(argv)
    if args.command == "report":
        report(args)
        return 0
    model = load_model()
    for label in args.labels:
        run(label, args, model)
    return 0


if __name__ == "__main__":
    sys.exit(main())
