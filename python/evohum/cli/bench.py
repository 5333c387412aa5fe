"""``evohum bench`` (``python -m evohum.bench``): simulation speed per step and per
episode, MuJoCo on the same model in the same run, worker scaling, the prefix cache, kept
world engines and Ray (BENCHMARKS.md)."""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import evohum.diagnostics.bench as _LIB
from evohum import _core
from evohum._version import __version__
from evohum.diagnostics.bench import (
    DEFAULT_CACHE_BEST,
    DEFAULT_CHUNKS_BEST,
    DEFAULT_WORLDS_BEST,
    FALL_RAMP_RATE,
    bench_executors,
    best_time,
    chunk_cuts_table,
    evohum_tracking_error,
    median,
    one_episode,
    run_mujoco,
    scenarios,
    props_table,
    servo_v3_table,
    single_gene_neighbours,
)
from evohum.fileio import atomic_write_json
from evohum.parallel import limit_blas_threads
from evohum.physics.config import PhysicsConfig
from evohum.physics.engines.mujoco import MUJOCO_HIGH_GAIN
from evohum.physics.engines.mujoco_highgain import MujocoHighGain
from evohum.physics.model import load_model
from evohum.physics.simulator import Simulator, ode_info
from evohum.physics.spec import EpisodeSpec
from evohum.search.genome import random_genome
from evohum.search.registry import default_algorithm
from evohum.tasks import Handstand


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m evohum.bench", description=_LIB.__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length, s (default 20)")
    parser.add_argument("--iterations", type=int, default=20, help="QuickStep iterations (default 20)")
    parser.add_argument("--servo", choices=("pd", "high_gain"), default="pd",
                        help="servo mode (default pd; high_gain uses the Dantzig stepper, as the v2 tasks do)")
    parser.add_argument("--dt", type=float, default=0.001, help="physics step, s (default 0.001)")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats, best kept (default 3)")
    parser.add_argument("--batch", type=int, default=None,
                        help="episodes in the worker-scaling batch (default 8; with --chunks 100)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="workers to compare with 1 (default: all cores)")
    parser.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo comparison")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--ray", action="store_true",
                        help="time local workers against Ray actors instead (pip install 'evohum[ray]')")
    parser.add_argument("--ray-address", metavar="ADDRESS|auto", help="with --ray: the Ray cluster (default: one started here)")
    parser.add_argument("--ray-batch", type=int, default=100, help="with --ray: episodes per batch (default 100, the paper's population)")
    parser.add_argument("--rounds", type=int, default=5, help="with --ray: batches timed on each executor (default 5)")
    parser.add_argument("--prefix-cache", nargs="?", const=str(DEFAULT_CACHE_BEST), metavar="BEST",
                        help="time the prefix cache instead: a hill-climbing block (the single-gene neighbours of "
                             "BEST's GA genome, default examples/handstand-v2-ga.json) with the cache off and on, "
                             "in turn, on one core")
    parser.add_argument("--world-engines", nargs="?", const=str(DEFAULT_WORLDS_BEST), metavar="BEST",
                        help="time kept perturbed worlds' engines instead: BEST's GA genome (default "
                             "examples/limbo-v3-ga.json) and --batch single-gene neighbours, each in --worlds common "
                             "perturbed worlds as a robust refinement scores them, with an engine built per episode "
                             "and with each world's engine kept (its prefix cache serving it), in turn, on one core")
    parser.add_argument("--worlds", type=int, default=12,
                        help="with --world-engines: the common worlds (default 12, the limbo's refinement's)")
    parser.add_argument("--servo-v3", nargs="*", metavar="BEST",
                        help="time the v3 servos instead: each BEST's GA genome (default: the shipped v2 examples) and "
                             "--batch random and quiet genomes per task, under v2, the capped motors, v3's exact "
                             "solution and v3, on one core (BENCHMARKS.md)")
    parser.add_argument("--chunks", nargs="?", const=str(DEFAULT_CHUNKS_BEST), metavar="BEST",
                        help="time how a batch is cut among the workers instead: --batch (default here 100) "
                             "single-gene neighbours of BEST's genome (default examples/handstand-v3-x1.5-ga.json) "
                             "on --workers processes, the old equal quarters and the guided cut in turn "
                             "(--repeats rounds); busy cores and whether the results are identical")
    parser.add_argument("--props", action="store_true",
                        help="time a prop instead: --batch quiet kick-v1 genomes with its ball and without, on one "
                             "core (BENCHMARKS.md, \"Props\")")
    parser.add_argument("--episode", metavar="FILE",
                        help="only simulate FILE's GA genome once (a best.json or examples/ file, or random:TASK:SEED, "
                             "quiet:TASK:SEED), for timing the whole process with hyperfine or /usr/bin/time -v")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=JSON",
                        help="with --episode: change a physics setting of FILE's (e.g. high_gain_effort_limit=true)")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    limit_blas_threads()
    if args.batch is not None and args.batch < 1:
        parser.error(f"--batch must be at least 1, got {args.batch}")
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")
    modes = [name for name, on in (("--chunks", args.chunks), ("--episode", args.episode), ("--props", args.props),
                                   ("--servo-v3", args.servo_v3 is not None), ("--ray", args.ray),
                                   ("--prefix-cache", args.prefix_cache), ("--world-engines", args.world_engines))
             if on]
    if len(modes) > 1:
        parser.error(f"choose one of {', '.join(modes)}: each times something else")
    if args.chunks:
        return _main_chunks(args, args.batch or 100)
    args.batch = args.batch or 8
    if args.episode:
        try:
            r = one_episode(args.episode, dict(_setting(item) for item in args.set))
        except ValueError as e:
            parser.error(str(e))
        print(f"{args.episode}: {r['steps']} steps, {'fell' if r['fell'] else 'stable'}")
        return 0
    if args.props:
        report = props_table(batch=args.batch, repeats=args.repeats, model=load_model())
        if args.json:
            atomic_write_json(args.json, report)
        return 0
    if args.servo_v3 is not None:
        report = servo_v3_table(args.servo_v3, batch=args.batch, repeats=args.repeats, model=load_model())
        if args.json:
            atomic_write_json(args.json, report)
        return 0
    if args.ray:
        return _main_ray(args)
    if args.prefix_cache:
        return _main_prefix_cache(args)
    if args.world_engines:
        return _main_world_engines(args)
    return _main_steps(args)


def _setting(item: str) -> tuple[str, object]:
    key, sep, value = item.partition("=")
    if not sep:
        raise ValueError(f"--set wants KEY=JSON, got {item!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        raise ValueError(f"--set {key}: {value!r} is not JSON (true, 0.002, \"dantzig\")") from None


def _main_steps(args) -> int:
    """Step costs, MuJoCo beside them, and worker scaling (the default bench).

    One function because it prints its table row by row as it measures."""
    # Step costs: the same episodes are timed repeatedly, which the prefix cache would
    # start from stored states (worker processes inherit the setting).
    os.environ["EVOHUM_PREFIX_CACHE"] = "0"

    model = load_model()
    physics = PhysicsConfig(iterations=args.iterations, servo=args.servo, dt=args.dt,
                            stepper="dantzig" if args.servo == "high_gain" else "quickstep")
    task = Handstand()
    spec: EpisodeSpec = replace(task.episode_spec(physics.dt), stop_at_fall=False, fall_on_contact=())
    steps = int(round(args.seconds / physics.dt))
    rng = np.random.default_rng(0)
    report: dict = {
        "evohum": __version__, "ode": ode_info(), "python": sys.version.split()[0],
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.processor() or platform.platform()}",
        "dt": physics.dt, "iterations": physics.iterations, "servo": physics.servo, "stepper": physics.stepper,
        "episode_seconds": args.seconds, "scenarios": {},
    }
    solver = f"QuickStep {physics.iterations} iterations" if physics.stepper == "quickstep" else "Dantzig (dWorldStep)"
    print(f"evohum {__version__} bench: ODE {report['ode']['version']}, {physics.servo} servos, {solver}, "
          f"dt {physics.dt * 1e3:g} ms, {args.seconds:g} s episodes, best of {args.repeats}")
    high_gain = physics.servo == "high_gain"
    mujoco_missing = ""  # why the high-gain MuJoCo comparison cannot run
    if high_gain and not args.no_mujoco:
        try:
            import mujoco
        except ImportError:
            mujoco_missing = "mujoco is not installed (pip install 'evohum[mujoco]')"
        else:
            if not hasattr(mujoco.mjtIntegrator, "mjINT_DISCRETE"):
                mujoco_missing = (f"the high-gain counterpart needs MuJoCo >= 3.13 (its discrete integrator), "
                                  f"found {mujoco.__version__}")
    with Simulator(model, spec, physics, workers=1) as sim:
        refs = scenarios(model, sim, rng, steps, ramp_rate=FALL_RAMP_RATE if high_gain else None)
        initial_links = sim.initial_link_poses()
        side_by_side = None
        if high_gain and not args.no_mujoco and not mujoco_missing:
            side_by_side = MujocoHighGain(model, physics, initial_links)
            mj: dict = {"version": mujoco.__version__, "integrator": "discrete", "solver": "Newton",
                        "actuators": MUJOCO_HIGH_GAIN}
        extra = f"{'worst |q - ref|, rad':>22}" if high_gain else ""
        print(f"{'episode':<16}{'µs/step':>10}{'episodes/s/core':>18}{'real-time factor':>18}{extra}")
        for label, ref in refs.items():
            if side_by_side is None:
                seconds = best_time(lambda: sim.run_references(ref), args.repeats)
            else:
                # In turn, evohum then MuJoCo, best of each: a shared machine's drift
                # then weighs on both alike.
                seconds = mj_seconds = math.inf
                for _ in range(args.repeats):
                    seconds = min(seconds, best_time(lambda: sim.run_references(ref), 1))
                    t0 = time.perf_counter()
                    state = side_by_side.run(ref)
                    mj_seconds = min(mj_seconds, time.perf_counter() - t0)
                mj[label] = {"us_per_step": mj_seconds / steps * 1e6, "final_root_z": float(state[-1, 1 + 2]),
                             "max_tracking_error_rad": side_by_side.tracking_error(state, ref)}
            us = seconds / steps * 1e6
            rtf = args.seconds / seconds
            report["scenarios"][label] = {"us_per_step": us, "episodes_per_s_per_core": 1.0 / seconds,
                                          "real_time_factor": rtf}
            line = f"{label:<16}{us:>10.1f}{1.0 / seconds:>18.2f}{rtf:>18.0f}"
            if high_gain:
                error = evohum_tracking_error(sim, ref)
                report["scenarios"][label]["max_tracking_error_rad"] = error
                line += f"{error:>22.1e}"
            print(line)
        if high_gain:
            report["falling_ramp_rate"] = FALL_RAMP_RATE
            print(f"(falling ramp: the four references move at {FALL_RAMP_RATE:g} rad/s from standby to the pd "
                  "bench's tipping angles; its jump at t = 0 would be an impulse to high-gain joints, not a step cost)")

    # Worker scaling on a batch of random genomes (full-length episodes, no early stop).
    spec_short = replace(spec, n_slots=int(round(args.seconds / task.options.slot_seconds)))
    length = min(30, spec_short.n_slots)
    genomes = np.stack([random_genome(rng, len(spec.groups), length, spec_short.n_slots) for _ in range(args.batch)])
    scaling = {}
    for workers in sorted({1, args.workers}):
        with Simulator(model, spec_short, physics, workers=workers) as sim:
            sim.run_genomes(genomes[:workers])  # start the workers
            t0 = time.perf_counter()
            result = sim.run_genomes(genomes)
            wall = time.perf_counter() - t0
        core = float(np.sum(result.wall_seconds))
        scaling[workers] = {"wall_s": wall, "episodes_per_s": args.batch / wall,
                            "outside_core_share": max(0.0, 1.0 - core / (wall * workers))}
    base = scaling[1]["episodes_per_s"]
    for workers, s in scaling.items():
        s["speedup"] = s["episodes_per_s"] / base
        print(f"{workers} worker(s): {s['episodes_per_s']:.2f} episodes/s, x{s['speedup']:.2f}, "
              f"{100 * s['outside_core_share']:.1f} % of worker time outside the C++ simulation")
    report["workers"] = scaling

    if high_gain and not args.no_mujoco:
        if side_by_side is None:
            print(f"MuJoCo comparison skipped: {mujoco_missing}")
        else:
            report["mujoco"] = mj
            print(f"MuJoCo {mj['version']} ({mj['integrator']} integrator, {mj['solver']}; {mj['actuators']}) "
                  "on the same URDF, references and start pose, timed in turn with evohum:")
            for label in refs:
                ratio = report["scenarios"][label]["us_per_step"] / mj[label]["us_per_step"]
                mj[label]["evohum_over_mujoco"] = ratio
                print(f"  {label:<16}{mj[label]['us_per_step']:>8.1f} µs/step   worst |q - ref| "
                      f"{mj[label]['max_tracking_error_rad']:.1e} rad   evohum/MuJoCo time ratio {ratio:.2f}")
    elif not args.no_mujoco:
        try:
            import mujoco  # noqa: F401
        except ImportError:
            print("MuJoCo comparison skipped: mujoco is not installed (pip install 'evohum[mujoco]')")
        else:
            mj = run_mujoco(model, physics, initial_links, refs, args.repeats)
            report["mujoco"] = mj
            print(f"MuJoCo {mj['version']} ({mj['integrator']}, {mj['solver']}) on the same URDF, gains and references:")
            for label in refs:
                ratio = report["scenarios"][label]["us_per_step"] / mj[label]["us_per_step"]
                mj[label]["evohum_over_mujoco"] = ratio
                print(f"  {label:<16}{mj[label]['us_per_step']:>8.1f} µs/step   evohum/MuJoCo time ratio {ratio:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    return 0


def _main_chunks(args, batch: int) -> int:
    try:
        report = chunk_cuts_table(args.chunks, batch=batch, workers=args.workers, rounds=args.repeats)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        atomic_write_json(args.json, report)
    return 0 if report["identical"] else 1


def _opened_or_said(path: Path):
    """``path``'s best.json opened (:func:`evohum.run.replay.open_best`), or None with the
    reason said on stderr."""
    from evohum.run.replay import open_best

    try:
        return open_best(path)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return None


def _main_prefix_cache(args) -> int:
    from evohum.physics.decoding import GenomeDecoder
    from evohum.physics.engines import make_engine
    from evohum.physics.scenario import Scenario

    path = Path(args.prefix_cache)
    opened = _opened_or_said(path)
    if opened is None:
        return 2
    best, task, physics = opened.best, opened.task, opened.physics
    model = load_model()
    scenario = Scenario.of_task(model, task, physics)
    spec = scenario.spec
    genome = opened.genome(default_algorithm(opened.algorithms))
    block = list(single_gene_neighbours(genome, spec.n_slots, args.batch, np.random.default_rng(0)))
    decoder = GenomeDecoder(scenario)
    refs = [decoder(genome)] + [decoder(g) for g in block]
    print(f"evohum {__version__} bench: the prefix cache on {path.name} ({best['task']}, {physics.servo}, "
          f"dt {physics.dt * 1e3:g} ms), the incumbent then {len(block)} single-gene neighbours, one core, "
          f"{args.repeats} rounds in turn")
    times: dict[str, list[float]] = {"off": [], "on": []}
    stats = None
    results = {}
    for r in range(args.repeats):
        for mode in (("off", "on") if r % 2 == 0 else ("on", "off")):
            engine = make_engine(scenario)
            engine.core.prefix_cache_capacity = 0 if mode == "off" else int(_core.Simulator.default_prefix_cache_entries)
            t0 = time.perf_counter()
            results[mode] = [engine.run_references(x[None]) for x in refs]
            times[mode].append(time.perf_counter() - t0)
            if mode == "on":
                stats = engine.core.prefix_cache_stats()
            print(f"  round {r + 1}: cache {mode:<3} {len(refs) / times[mode][-1]:6.2f} episodes/s "
                  f"({times[mode][-1]:.1f} s)", flush=True)
    identical = all(np.array_equal(a.final_links, b.final_links) and np.array_equal(a.steps, b.steps)
                    for a, b in zip(results["off"], results["on"]))
    total_steps = sum(int(x.steps[0]) for x in results["off"])
    off, on = median(times["off"]), median(times["on"])
    print(f"median: off {len(refs) / off:.2f}, on {len(refs) / on:.2f} episodes/s: x{off / on:.2f}; "
          f"{100 * stats['steps_skipped'] / total_steps:.0f} % of the steps not simulated again "
          f"({stats['resumed']} of {stats['episodes']} episodes resumed); results identical: {identical}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"best": str(path), "task": best["task"], "episodes": len(refs), "rounds": args.repeats,
                       "off_s": times["off"], "on_s": times["on"], "speedup": off / on,
                       "skipped_share": stats["steps_skipped"] / total_steps, "stats": stats,
                       "identical": identical}, f, indent=2)
    return 0 if identical else 1


def _main_world_engines(args) -> int:
    from evohum.physics.perturb import robust_worlds
    from evohum.physics.scenario import Scenario
    from evohum.physics.simulator import EpisodeRunner

    if args.worlds < 1:
        print(f"error: --worlds must be at least 1, got {args.worlds}", file=sys.stderr)
        return 2
    path = Path(args.world_engines)
    opened = _opened_or_said(path)
    if opened is None:
        return 2
    task, physics = opened.task, opened.physics
    model = load_model()
    scenario = Scenario.of_task(model, task, physics)
    genome = opened.genome(default_algorithm(opened.algorithms))
    family = [genome, *single_gene_neighbours(genome, scenario.spec.n_slots, args.batch, np.random.default_rng(0))]
    worlds = robust_worlds(0, genome, args.worlds, model, scenario.spec, physics, task.robust_scoring().kinds,
                           common=True)
    batch = np.stack([g for g in family for _ in worlds])  # genome by genome, as a robust batch is
    per_episode = [w for _ in family for w in worlds]
    print(f"evohum {__version__} bench: kept world engines on {path.name} ({opened.best['task']}), the genome and "
          f"{len(family) - 1} single-gene neighbours in {len(worlds)} common perturbed worlds ({len(batch)} "
          f"episodes), one core, {args.repeats} rounds in turn")
    times: dict[str, list[float]] = {"built": [], "kept": []}
    results, stats = {}, {}
    for r in range(args.repeats):
        for mode in (("built", "kept") if r % 2 == 0 else ("kept", "built")):
            runner = EpisodeRunner(scenario, keep_worlds=0 if mode == "built" else len(worlds))
            t0 = time.perf_counter()
            results[mode] = runner.run("genomes", batch, 0, per_episode)
            times[mode].append(time.perf_counter() - t0)
            if mode == "kept":
                stats = runner.world_cache_stats()
            print(f"  round {r + 1}: engines {mode:<5} {len(batch) / times[mode][-1]:6.2f} episodes/s "
                  f"({times[mode][-1]:.1f} s)", flush=True)
    difference = results["built"].first_difference(results["kept"])  # every result field, bit for bit
    identical = not difference
    built, kept = median(times["built"]), median(times["kept"])
    skipped = stats.get("steps_skipped", 0) / max(1, int(results["built"].steps.sum()))
    print(f"median: built {len(batch) / built:.2f}, kept {len(batch) / kept:.2f} episodes/s: x{built / kept:.2f}; "
          f"{100 * skipped:.0f} % of the steps not simulated again ({stats.get('resumed', 0)} of "
          f"{stats.get('episodes', 0)} episodes resumed); the kept caches hold {stats.get('entries', 0)} states; "
          f"results identical: {identical}" + (f" (first difference: {difference})" if difference else ""))
    if args.json:
        atomic_write_json(args.json, {"best": str(path), "task": opened.best["task"], "episodes": len(batch),
                                      "worlds": len(worlds), "rounds": args.repeats, "built_s": times["built"],
                                      "kept_s": times["kept"], "speedup": built / kept, "skipped_share": skipped,
                                      "stats": stats, "identical": identical})
    return 0 if identical else 1


def _main_ray(args) -> int:
    from evohum.parallel import ExecutorUnavailable

    try:
        from evohum.parallel.ray import import_ray

        import_ray()
    except ExecutorUnavailable as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"evohum {__version__} bench: local worker processes against Ray actors, {args.workers} of each, "
          f"batches of {args.ray_batch} random handstand-v2 genomes, {args.rounds} rounds in turn")
    report = bench_executors(load_model(), batch=args.ray_batch, workers=args.workers, rounds=args.rounds,
                             address=args.ray_address)
    report["machine"] = f"{platform.machine()} {os.cpu_count()} cores, {platform.processor() or platform.platform()}"
    for name in ("local", "ray"):
        r = report[name]
        print(f"{name:<6} median {r['episodes_per_s']:6.2f} episodes/s ({r['median_wall_s']:.2f} s per batch); "
              f"a batch of {args.ray_batch} 10-step episodes: {1e3 * r['dispatch_s']:.1f} ms")
    print(f"Ray / local episodes per second: {report['ray_over_local']:.3f} of the medians, "
          f"{report['median_ratio']:.3f} the median of the rounds' ratios (per round: "
          f"{', '.join(f'{x:.3f}' for x in report['ratios'])}); Ray's overhead per batch "
          f"{1e3 * report['overhead_s']:+.0f} ms; results identical: {'yes' if report['identical'] else 'NO'}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    return 0 if report["identical"] else 1
