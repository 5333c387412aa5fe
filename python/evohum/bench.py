"""Benchmark: ``python -m evohum.bench``.

Times 20 s episodes of the packaged HOAP-1 (standing in standby, a random handstand
genome, a robot driven to fall over) on one core: µs per physics step and episodes per
second; then a batch on 1 versus N worker processes, and the share of wall time spent
outside the C++ simulation. With ``mujoco`` installed (``pip install evohum[mujoco]``)
the same URDF, gains and reference trajectories run in MuJoCo in the same process, on
the MuJoCo engine's model (:func:`evohum.engines.mujoco.mujoco_model`).

With ``--servo high_gain`` MuJoCo runs its counterpart of high-gain joints, timed side
by side with evohum, and both report their worst joint tracking error. The "falling" episode then ramps its references at 2 rad/s instead of
jumping them at t = 0 (a jump is an impulse for joints that follow their references).

``--ray`` times only the executors instead (``evohum[ray]``): batches of the paper's
size (100 random handstand-v2 genomes of 30 genes, the task's own episodes, falls
ending them) through ``Simulator.run_genomes`` on local worker processes and on as
many Ray actors, in turn in one process so that a shared machine's load weighs on both
alike; episodes per second, their ratio, and Ray's overhead per batch (also alone, on
a batch of 10-step episodes). ``--ray-address`` names a cluster; by default a Ray
instance is started on this machine.

``--prefix-cache [BEST]`` times the prefix cache instead (docs/physics.md): the GA
genome of BEST (default ``examples/handstand-v2-ga.json``) and ``--batch`` of its
single-gene neighbours, a hill-climbing block, on one core with the cache off and on in
turn; the speed-up, the share of steps not simulated again, and whether the results
are identical. The step costs above are timed with the cache off.

``--servo-v3 [BEST ...]`` times the v3 servos instead (docs/physics.md): the GA genomes
of the v2 examples (default) and ``--batch`` random and as many quiet genomes per task,
as their tasks run them (25 s, a fall ends an episode), on one core, under v2 (high-gain,
welded), the capped motors unwelded (``high_gain_effort_limit``, before v3), v3's exact
solution (capped efforts and speeds, unwelded) and v3 (``effort_weld = "within_effort"``):
µs per step and each episode's cost over its v2 cost. The welded settings are timed in
turn, best of ``--repeats``; the unwelded ones once.
"""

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

from . import __version__, _core
from .engines.mujoco import MUJOCO_HIGH_GAIN, MUJOCO_HIGH_GAIN_KP, MujocoHighGain, mujoco_model  # noqa: F401
from .genome import random_genome
from .model import Model, load_model
from .sim import EpisodeSpec, PhysicsConfig, Simulator, limit_blas_threads, ode_info
from .tasks import Handstand


# The GA handstand of a source checkout (examples/ is not part of the wheel).
DEFAULT_CACHE_BEST = Path(__file__).resolve().parents[2] / "examples" / "handstand-v2-ga.json"
FALL_RAMP_RATE = 2.0  # rad/s: the high-gain "falling" episode's references move at this rate


def _scenarios(model: Model, sim: Simulator, rng: np.random.Generator, steps: int,
               ramp_rate: float | None = None) -> dict[str, np.ndarray]:
    """Reference trajectories (steps, n_joints) of the three benchmark episodes.

    ``ramp_rate`` (rad/s): the falling episode's references move from standby to the
    tipping angles at this rate (label "falling ramp") instead of jumping there at t = 0."""
    standing = np.tile(model.standby, (steps, 1))
    genome = random_genome(rng, len(sim.spec.groups), 30, sim.spec.n_slots)
    random_ref = sim.reference(genome)[:steps]
    falling = standing.copy()
    for name, angle in (("right_ankle_pitch", 0.8), ("left_ankle_pitch", 0.8), ("right_hip_pitch", 0.6), ("left_hip_pitch", 0.6)):
        falling[:, model.joint_index(name)] = angle
    if ramp_rate is None:
        return {"standing": standing, "random genome": random_ref, "falling": falling}
    t = np.arange(steps)[:, None] * sim.physics.dt
    delta = falling[0] - model.standby
    ramp = model.standby + np.sign(delta) * np.minimum(np.abs(delta), ramp_rate * t)
    return {"standing": standing, "random genome": random_ref, "falling ramp": ramp}


def _time(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_mujoco(model: Model, physics: PhysicsConfig, initial_links: np.ndarray, refs: dict[str, np.ndarray], repeats: int) -> dict:
    import mujoco
    from mujoco import rollout

    m, _ = mujoco_model(model, physics)
    d = mujoco.MjData(m)
    # Start from evohum's settled pose: the root's pose and the standby angles.
    d.qpos[:7] = initial_links[0]
    for i, name in enumerate(model.joint_names):
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = model.standby[i]
    mujoco.mj_forward(m, d)
    state_kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    initial = np.empty(mujoco.mj_stateSize(m, state_kind))
    mujoco.mj_getState(m, d, initial, state_kind)
    order = [m.actuator(name).id for name in model.joint_names]
    out = {"version": mujoco.__version__, "integrator": "implicitfast", "solver": "Newton"}
    for label, ref in refs.items():
        control = np.zeros((1, len(ref), m.nu))
        control[0][:, order] = ref
        seconds = _time(lambda: rollout.rollout(m, d, initial[None], control), repeats)
        state, _ = rollout.rollout(m, d, initial[None], control)
        out[label] = {"us_per_step": seconds / len(ref) * 1e6, "final_root_z": float(state[0, -1, 1 + 2])}
    return out


def _evohum_tracking_error(sim: Simulator, ref: np.ndarray) -> float:
    """The worst |q - q_ref| (rad) of evohum's high-gain joints over an episode."""
    q = sim.run_references(ref, record_every=1).recordings[0]["q"]  # frame k: after k steps
    return float(np.max(np.abs(q - ref[np.minimum(np.arange(len(q)), len(ref) - 1)])))


def _median(values: list[float]) -> float:
    return float(np.median(values))


def bench_executors(model: Model, *, batch: int, workers: int, rounds: int, address: str | None,
                    seed: int = 0) -> dict:
    """Local worker processes against Ray actors (as many of each) on batches of
    ``batch`` random handstand-v2 genomes: per round one batch on each, in turn (the
    first alternating), after a warm-up batch on each. Returns the figures (seconds of
    wall time per batch, episodes per second, medians over the rounds, ``ray_over_local``
    the ratio of Ray's to local's episodes per second, ``overhead_s`` Ray's median extra
    wall time per batch, ``dispatch_s`` each one's median wall time for a batch of
    10-step episodes: the cost of moving a batch with no physics in it)."""
    from .distributed import connect
    from .tasks import HandstandV2

    import ray

    owns = connect(address)
    task = HandstandV2()
    physics = PhysicsConfig.from_dict(HandstandV2.physics_defaults)
    spec = task.episode_spec(physics.dt)
    rng = np.random.default_rng(seed)
    genomes = np.stack([random_genome(rng, len(spec.groups), 30, spec.n_slots) for _ in range(batch)])
    tiny = replace(spec, n_slots=1, steps_per_slot=10, hold_steps=0)
    tiny_genomes = np.zeros((batch, len(spec.groups), 1, 2), dtype=np.int64)
    times: dict[str, list[float]] = {"local": [], "ray": []}
    dispatch: dict[str, list[float]] = {"local": [], "ray": []}
    results = {}
    try:
        with (Simulator(model, spec, physics, workers=workers) as local,
              Simulator(model, spec, physics, workers=workers, executor="ray") as on_ray):
            sims = {"local": local, "ray": on_ray}
            for name, sim in sims.items():  # warm-up: workers started, code paged in
                results[name] = sim.run_genomes(genomes[:workers * 2])
            for r in range(rounds):
                for name in (("local", "ray") if r % 2 == 0 else ("ray", "local")):
                    t0 = time.perf_counter()
                    results[name] = sims[name].run_genomes(genomes)
                    times[name].append(time.perf_counter() - t0)
                    print(f"  round {r + 1}: {name:<5} {batch / times[name][-1]:6.2f} episodes/s "
                          f"({times[name][-1]:.2f} s)", flush=True)
        # Afterwards, so that only one pool of each lives at a time (one CPU per actor).
        with (Simulator(model, tiny, physics, workers=workers) as local,
              Simulator(model, tiny, physics, workers=workers, executor="ray") as on_ray):
            sims = {"local": local, "ray": on_ray}
            for name, sim in sims.items():
                sim.run_genomes(tiny_genomes)
            for r in range(rounds):
                for name in (("local", "ray") if r % 2 == 0 else ("ray", "local")):
                    t0 = time.perf_counter()
                    sims[name].run_genomes(tiny_genomes)
                    dispatch[name].append(time.perf_counter() - t0)
        identical = all(np.array_equal(getattr(results["local"], k), getattr(results["ray"], k))
                        for k in ("steps", "fell", "final_points", "final_links", "final_q"))
        steps = int(np.sum(results["local"].steps))
    finally:
        if owns:
            ray.shutdown()
    out = {"batch": batch, "workers": workers, "rounds": rounds, "task": task.id, "genes": 30,
           "physics_steps_per_batch": steps, "identical": identical, "ray": ray.__version__}
    for name in times:
        out[name] = {"wall_s": times[name], "median_wall_s": _median(times[name]),
                     "episodes_per_s": batch / _median(times[name]), "dispatch_s": _median(dispatch[name])}
    out["ray_over_local"] = out["ray"]["episodes_per_s"] / out["local"]["episodes_per_s"]
    out["overhead_s"] = out["ray"]["median_wall_s"] - out["local"]["median_wall_s"]
    out["ratios"] = [lw / rw for lw, rw in zip(times["local"], times["ray"])]  # per round: ray's speed / local's
    out["median_ratio"] = _median(out["ratios"])
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m evohum.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=20.0, help="episode length, s (default 20)")
    parser.add_argument("--iterations", type=int, default=20, help="QuickStep iterations (default 20)")
    parser.add_argument("--servo", choices=("pd", "high_gain"), default="pd",
                        help="servo mode (default pd; high_gain uses the Dantzig stepper, as the v2 tasks do)")
    parser.add_argument("--dt", type=float, default=0.001, help="physics step, s (default 0.001)")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats, best kept (default 3)")
    parser.add_argument("--batch", type=int, default=8, help="episodes in the worker-scaling batch (default 8)")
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
    parser.add_argument("--servo-v3", nargs="*", metavar="BEST",
                        help="time the v3 servos instead: v2, capped unwelded, v3 exact and v3 within_effort on the "
                             "same genomes (default: the v2 examples' GA genomes, plus --batch random and quiet ones)")
    args = parser.parse_args(argv)
    limit_blas_threads()
    if args.servo_v3 is not None:
        return _main_servo_v3(args)
    if args.ray:
        return _main_ray(args)
    if args.prefix_cache:
        return _main_prefix_cache(args)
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
        refs = _scenarios(model, sim, rng, steps, ramp_rate=FALL_RAMP_RATE if high_gain else None)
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
                seconds = _time(lambda: sim.run_references(ref), args.repeats)
            else:
                # In turn, evohum then MuJoCo, best of each: a shared machine's drift
                # then weighs on both alike.
                seconds = mj_seconds = math.inf
                for _ in range(args.repeats):
                    seconds = min(seconds, _time(lambda: sim.run_references(ref), 1))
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
                error = _evohum_tracking_error(sim, ref)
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


def _main_prefix_cache(args) -> int:
    from .config import HillClimbOptions
    from .decoding import GenomeDecoder
    from .engines import make_engine
    from .hillclimb import apply_move, neighbour_moves
    from .replay import open_best

    path = Path(args.prefix_cache)
    try:
        opened = open_best(path)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    best, task, physics = opened.best, opened.task, opened.physics
    spec = task.episode_spec(physics.dt)
    model = load_model()
    genome = opened.genome("ga" if "ga" in opened.algorithms else opened.algorithms[0])
    bounds = HillClimbOptions()  # the hill climber's own neighbourhood
    moves = neighbour_moves(genome, spec.n_slots, bounds.mutation_lower, bounds.mutation_upper)
    rng = np.random.default_rng(0)
    block = [apply_move(genome, m, spec.n_slots) for m in moves[rng.permutation(len(moves))[:args.batch]]]
    decoder = GenomeDecoder(model, spec, physics.dt)
    refs = [decoder(genome)] + [decoder(g) for g in block]
    print(f"evohum {__version__} bench: the prefix cache on {path.name} ({best['task']}, {physics.servo}, "
          f"dt {physics.dt * 1e3:g} ms), the incumbent then {len(block)} single-gene neighbours, one core, "
          f"{args.repeats} rounds in turn")
    times: dict[str, list[float]] = {"off": [], "on": []}
    stats = None
    results = {}
    for r in range(args.repeats):
        for mode in (("off", "on") if r % 2 == 0 else ("on", "off")):
            engine = make_engine(model, spec, physics, task.points)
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
    off, on = _median(times["off"]), _median(times["on"])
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


def _main_servo_v3(args) -> int:
    from .genome import quiet_genome
    from .replay import open_best

    os.environ["EVOHUM_PREFIX_CACHE"] = "0"  # the same episodes are timed repeatedly
    # examples/ is not part of the wheel: a source checkout's, or the working directory's
    examples = next((d for d in (Path(__file__).resolve().parents[2] / "examples", Path.cwd() / "examples")
                     if d.is_dir()), Path("examples"))
    paths = [Path(p) for p in args.servo_v3] or [examples / n for n in (
        "handstand-v2-ga.json", "handstand-v2-sendable.json", "limbo-v2-ga.json", "limbo-v2-bow-ga.json")]
    model = load_model()
    rng = np.random.default_rng(0)
    episodes: list[tuple[str, object, np.ndarray]] = []  # (label, task, genome)
    tasks = {}
    for path in paths:
        opened = open_best(path)
        tasks.setdefault(opened.task.id, opened.task)
        episodes.append((path.stem, opened.task, opened.genome("ga" if "ga" in opened.algorithms else opened.algorithms[0])))
    for task_id, task in tasks.items():
        spec = task.episode_spec(0.001)
        length = episodes[[t.id for _, t, _ in episodes].index(task_id)][2].shape[1]
        for k in range(args.batch):
            episodes.append((f"{task.name} random {k}", task, random_genome(rng, len(spec.groups), length, spec.n_slots)))
        for k in range(args.batch):
            episodes.append((f"{task.name} quiet {k}", task, quiet_genome(rng, len(spec.groups), length, spec.n_slots, p_change=0.1)))
    v2 = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.001)
    settings = {"v2": v2, "capped": v2.replace(high_gain_effort_limit=True),
                "v3 exact": v2.replace(high_gain_effort_limit=True, high_gain_velocity_limit=True),
                "v3": v2.replace(high_gain_effort_limit=True, high_gain_velocity_limit=True, effort_weld="within_effort")}
    repeats = {"v2": args.repeats, "capped": 1, "v3 exact": 1, "v3": args.repeats}
    print(f"evohum {__version__} bench: v3 servos, {len(episodes)} episodes as their tasks run them (dt 1 ms), "
          f"one core; v2 and v3 best of {args.repeats} in turn, the unwelded settings once")
    sims = {}
    for label, ph in settings.items():
        for task_id, task in tasks.items():
            sims[label, task_id] = Simulator(model, task.episode_spec(ph.dt), ph, workers=1, points=task.points)
    table = {}
    for name, task, genome in episodes:
        row = {}
        for label in settings:
            best = None
            for _ in range(repeats[label]):
                r = sims[label, task.id].run_genomes(genome[None])
                if best is None or r.wall_seconds[0] < best[0]:
                    best = (float(r.wall_seconds[0]), int(r.steps[0]), bool(task.evaluate(r, model).fell[0]))
            row[label] = {"core_s": best[0], "steps": best[1], "us_per_step": best[0] / best[1] * 1e6, "fell": best[2]}
        for label in settings:
            row[label]["episode_cost_over_v2"] = row[label]["core_s"] / row["v2"]["core_s"]
        table[name] = row
        print(f"  {name:<28}" + "".join(f"{label} {row[label]['us_per_step']:6.1f} µs/step x{row[label]['episode_cost_over_v2']:5.2f}"
                                         f"{' fell' if row[label]['fell'] else '     '}  " for label in settings), flush=True)
    for sim in sims.values():
        sim.close()
    summary = {}
    for label in settings:
        core = sum(row[label]["core_s"] for row in table.values())
        steps = sum(row[label]["steps"] for row in table.values())
        ratios = [row[label]["episode_cost_over_v2"] for row in table.values()]
        summary[label] = {"us_per_step": core / steps * 1e6, "total_core_s": core,
                          "episode_cost_over_v2": {"median": float(np.median(ratios)), "max": float(np.max(ratios))},
                          "total_cost_over_v2": core / sum(row["v2"]["core_s"] for row in table.values())}
        print(f"{label:<10} {summary[label]['us_per_step']:7.1f} µs/step overall; episode cost over v2: median "
              f"x{np.median(ratios):.2f}, max x{np.max(ratios):.2f}; all episodes x{summary[label]['total_cost_over_v2']:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"episodes": table, "summary": summary, "repeats": args.repeats}, f, indent=2)
    return 0


def _main_ray(args) -> int:
    from .sim import ExecutorUnavailable

    try:
        from .distributed import import_ray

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


if __name__ == "__main__":
    raise SystemExit(main())
