"""Benchmark: ``python -m evohum.bench``.

Times 20 s episodes of the packaged HOAP-1 (standing in standby, a random handstand
genome, a robot driven to fall over) on one core: µs per physics step and episodes per
second; then a batch on 1 versus N worker processes, and the share of wall time spent
outside the C++ simulation. With ``mujoco`` installed (``pip install evohum[mujoco]``)
the same URDF, gains and reference trajectories run in MuJoCo in the same process, on
the MuJoCo engine's model (:func:`evohum.physics.engines.mujoco.mujoco_model`).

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

``--prefix-cache [BEST]`` times the prefix cache instead (docs/guide/physics.md): the GA
genome of BEST (default ``examples/handstand-v2-ga.json``) and ``--batch`` of its
single-gene neighbours, a hill-climbing block, on one core with the cache off and on in
turn; the speed-up, the share of steps not simulated again, and whether the results
are identical. The step costs above are timed with the cache off.

``--chunks [BEST]`` times how a batch is cut among the workers instead
(:func:`chunk_cuts_table`): batches of single-gene neighbours of BEST's genome (default
``examples/handstand-v3-x1.5-ga.json``, on its task's physics) cut into the equal
quarters evohum used before and into guided chunks, in turn; the cores kept busy.
"""

from __future__ import annotations

import importlib.util
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from evohum._version import __version__
from evohum.physics.config import PhysicsConfig
from evohum.physics.engines.mujoco import (
    mujoco_model,
)
from evohum.physics.model import Model, load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.search.genome import random_genome
from evohum.search.registry import default_algorithm


# The GA handstand of a source checkout (examples/ is not part of the wheel).
def examples_dir() -> Path:
    """The shipped examples/ (not part of the wheel): a source checkout's, else the
    working directory's."""
    return next((d for d in (Path(__file__).resolve().parents[3] / "examples", Path.cwd() / "examples")
                 if d.is_dir()), Path("examples"))


DEFAULT_CACHE_BEST = examples_dir() / "handstand-v2-ga.json"
DEFAULT_CHUNKS_BEST = examples_dir() / "handstand-v3-x1.5-ga.json"
DEFAULT_WORLDS_BEST = examples_dir() / "limbo-v3-ga.json"
FALL_RAMP_RATE = 2.0  # rad/s: the high-gain "falling" episode's references move at this rate


def scenarios(model: Model, sim: Simulator, rng: np.random.Generator, steps: int,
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


def best_time(fn, repeats: int) -> float:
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
        seconds = best_time(lambda: rollout.rollout(m, d, initial[None], control), repeats)
        state, _ = rollout.rollout(m, d, initial[None], control)
        out[label] = {"us_per_step": seconds / len(ref) * 1e6, "final_root_z": float(state[0, -1, 1 + 2])}
    return out


def evohum_tracking_error(sim: Simulator, ref: np.ndarray) -> float:
    """The worst |q - q_ref| (rad) of evohum's high-gain joints over an episode."""
    q = sim.run_references(ref, record_every=1).recordings[0]["q"]  # frame k: after k steps
    return float(np.max(np.abs(q - ref[np.minimum(np.arange(len(q)), len(ref) - 1)])))


def median(values: list[float]) -> float:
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
    import ray

    from evohum.parallel.ray import connect
    from evohum.tasks import HandstandV2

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
        out[name] = {"wall_s": times[name], "median_wall_s": median(times[name]),
                     "episodes_per_s": batch / median(times[name]), "dispatch_s": median(dispatch[name])}
    out["ray_over_local"] = out["ray"]["episodes_per_s"] / out["local"]["episodes_per_s"]
    out["overhead_s"] = out["ray"]["median_wall_s"] - out["local"]["median_wall_s"]
    out["ratios"] = [lw / rw for lw, rw in zip(times["local"], times["ray"])]  # per round: ray's speed / local's
    out["median_ratio"] = median(out["ratios"])
    return out


def one_episode(source: str | Path, changes: dict | None = None) -> dict:
    """Simulate one genome once, in this process, with ``changes`` to its physics (for
    timing a whole process: BENCHMARKS.md). ``source``: a best.json or examples/ file
    (its GA genome, with its task and physics), or ``random:TASK:SEED`` /
    ``quiet:TASK:SEED`` (a seeded random or quiet genome of 30 genes of TASK, with the
    task's physics). Returns the episode's steps and whether it fell."""
    from evohum.run.replay import open_best
    from evohum.search.genome import quiet_genome
    from evohum.tasks import get_task

    text = str(source)
    if text.startswith(("random:", "quiet:")):
        try:
            kind, task_id, seed = text.split(":")
            task, seed = get_task(task_id)(), int(seed)
        except ValueError:
            raise ValueError(f"--episode {text!r}: write random:TASK:SEED or quiet:TASK:SEED") from None
        physics = PhysicsConfig.from_dict(task.physics_defaults)
        n_slots = task.episode_spec(physics.dt).n_slots
        rng = np.random.default_rng(seed)
        genome = (random_genome(rng, len(task.groups()), 30, n_slots) if kind == "random"
                  else quiet_genome(rng, len(task.groups()), 30, n_slots, p_change=0.1))
    else:
        opened = open_best(source)
        task, physics = opened.task, opened.physics
        genome = opened.genome(default_algorithm(opened.algorithms))
    physics = PhysicsConfig.from_dict({**physics.to_dict(), **(changes or {})})
    model = load_model()
    with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
        result = sim.run_genomes([genome])
    return {"steps": int(result.steps[0]), "fell": bool(task.evaluate(result, model).fell[0])}


def servo_v3_table(paths: list[Path], *, batch: int, repeats: int, model: Model, echo=print) -> dict:
    """The v3 servos' cost (BENCHMARKS.md): each of ``paths``' GA genomes (default: the
    shipped v2 examples) and ``batch`` random and quiet genomes per task, each as its task
    runs it at 1 ms, timed under v2 (welded), the capped motors before v3, v3's exact
    solution and v3 (``effort_weld = "within_effort"``), and v3 in MuJoCo when it is
    installed; v2 and v3 best of ``repeats`` in turn, the unwelded settings and MuJoCo once. Returns {"episodes": {label: {setting: ...}},
    "summary": {setting: ...}}, printing a line per episode with ``echo``."""
    from evohum.run.replay import open_best
    from evohum.search.genome import quiet_genome

    os.environ["EVOHUM_PREFIX_CACHE"] = "0"  # the same episodes are timed repeatedly
    examples = examples_dir()
    paths = [Path(p) for p in paths] or [examples / n for n in (
        "handstand-v2-ga.json", "handstand-v2-sendable.json", "limbo-v2-ga.json", "limbo-v2-bow-ga.json")]
    rng = np.random.default_rng(0)
    episodes: list[tuple[str, object, np.ndarray]] = []  # (label, task, genome)
    tasks = {}
    for path in paths:
        opened = open_best(path)
        tasks.setdefault(opened.task.id, opened.task)
        episodes.append((path.stem, opened.task, opened.genome(default_algorithm(opened.algorithms))))
    for task_id, task in tasks.items():
        spec = task.episode_spec(0.001)
        length = episodes[[t.id for _, t, _ in episodes].index(task_id)][2].shape[1]
        for k in range(batch):
            episodes.append((f"{task.name} random {k}", task, random_genome(rng, len(spec.groups), length, spec.n_slots)))
        for k in range(batch):
            episodes.append((f"{task.name} quiet {k}", task, quiet_genome(rng, len(spec.groups), length, spec.n_slots, p_change=0.1)))
    v2 = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.001)
    settings = {"v2": v2, "capped": v2.replace(high_gain_effort_limit=True),
                "v3 exact": v2.replace(high_gain_effort_limit=True, high_gain_velocity_limit=True),
                "v3": v2.replace(high_gain_effort_limit=True, high_gain_velocity_limit=True, effort_weld="within_effort")}
    repeats = {"v2": repeats, "capped": 1, "v3 exact": 1, "v3": repeats}
    if importlib.util.find_spec("mujoco") is not None:  # MuJoCo's capped servos on the same episodes
        settings["v3 mujoco"] = settings["v3"].replace(engine="mujoco")
        repeats["v3 mujoco"] = 1
    echo(f"evohum {__version__} bench: v3 servos, {len(episodes)} episodes as their tasks run them (dt 1 ms), "
          f"one core; v2 and v3 best of {repeats['v2']} in turn, the unwelded settings and MuJoCo once")
    sims = {}
    for label, ph in settings.items():
        for task_id, task in tasks.items():
            sims[label, task_id] = Simulator(Scenario.of_task(model, task, ph), workers=1)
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
        echo(f"  {name:<28}" + "".join(f"{label} {row[label]['us_per_step']:6.1f} µs/step x{row[label]['episode_cost_over_v2']:5.2f}"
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
        echo(f"{label:<10} {summary[label]['us_per_step']:7.1f} µs/step overall; episode cost over v2: median "
              f"x{np.median(ratios):.2f}, max x{np.max(ratios):.2f}; all episodes x{summary[label]['total_cost_over_v2']:.2f}")
    return {"episodes": table, "summary": summary, "repeats": repeats}


def props_table(*, batch: int, repeats: int, model: Model, echo=print) -> dict:
    """What a prop costs (docs/research/benchmark-history.md, "Props"): ``batch`` quiet kick-v1 genomes, each
    simulated with kick-v1's ball and with the same episode spec but no props, on one
    core, the prefix cache off, best of ``repeats``. Per-step costs, since the ball
    changes how long an episode lasts (a fall ends it). Returns {"with_ball", "without"}:
    {"us_per_step", "steps", "falls"}, printing one line each with ``echo``."""
    import dataclasses

    from evohum.search.genome import quiet_genome
    from evohum.tasks import get_task

    os.environ["EVOHUM_PREFIX_CACHE"] = "0"  # the same episodes are timed repeatedly
    task = get_task("kick")()
    physics = PhysicsConfig.from_dict(task.physics_defaults)
    spec = task.episode_spec(physics.dt)
    rng = np.random.default_rng(0)
    genomes = np.stack([quiet_genome(rng, len(spec.groups), 8, spec.n_slots, 0.1) for _ in range(batch)])
    out = {}
    for label, s in (("with_ball", spec), ("without", dataclasses.replace(spec, props=()))):
        with Simulator(model, s, physics, workers=1, points=task.points) as sim:
            best = None
            for _ in range(max(1, repeats)):
                r = sim.run_genomes(genomes)
                us = float(r.wall_seconds.sum() / max(1, r.steps.sum()) * 1e6)
                best = us if best is None else min(best, us)
        out[label] = {"us_per_step": round(best, 2), "steps": int(r.steps.sum()), "falls": int(r.fell.sum())}
        echo(f"kick-v1, {label.replace('_', ' ')}: {best:.1f} us per step over {out[label]['steps']} steps, "
             f"{out[label]['falls']} of {batch} fell")
    echo(f"the ball costs x{out['with_ball']['us_per_step'] / out['without']['us_per_step']:.2f} per step")
    return out


def single_gene_neighbours(genome: np.ndarray, n_slots: int, batch: int, rng: np.random.Generator) -> np.ndarray:
    """Up to ``batch`` distinct single-gene neighbours of ``genome`` in the hill
    climber's own neighbourhood, in a random order: a hill-climbing block, int64
    ``(min(batch, n_neighbours), n_groups, length, 2)``."""
    from evohum.search.hillclimb import apply_move, neighbour_moves
    from evohum.search.options import HillClimbOptions

    bounds = HillClimbOptions()
    moves = neighbour_moves(genome, n_slots, bounds.mutation_lower, bounds.mutation_upper)
    return np.stack([apply_move(genome, m, n_slots) for m in moves[rng.permutation(len(moves))[:batch]]])


def equal_quarter_bounds(n_items: int, workers: int) -> np.ndarray:
    """The cut evohum used before guided chunks: ``4 * workers`` equal chunks (kept
    for :func:`chunk_cuts_table`'s comparison), int ``(n_chunks + 1,)``."""
    return np.linspace(0, n_items, min(n_items, workers * 4) + 1).astype(int)


def chunk_cuts_table(path: str | Path, *, batch: int, workers: int, rounds: int, echo=print) -> dict:
    """How busy ``workers`` processes stay on a hill-climbing batch cut each way.

    A batch is ``batch`` distinct single-gene neighbours of BEST's genome (its own task
    and physics; all of them if it has fewer, :func:`single_gene_neighbours`), new ones
    each round; each round times it with the equal quarters and the
    guided cut (:func:`evohum.parallel.local.chunk_bounds`), in alternating order, each
    on a fresh worker pool whose prefix caches hold the incumbent (as a hill climber's
    do). Returns per cut the rounds' wall seconds, the workers' CPU seconds and busy
    cores (CPU / wall), and whether both cuts gave the same results bit for bit."""
    from evohum.parallel.local import chunk_bounds
    from evohum.physics.simulator import run_cut
    from evohum.run.replay import open_best

    opened = open_best(path)
    spec = opened.task.episode_spec(opened.physics.dt)
    model = load_model()
    genome = opened.genome(default_algorithm(opened.algorithms))
    rng = np.random.default_rng(0)
    cuts = {"equal quarters": equal_quarter_bounds, "guided": chunk_bounds}
    report: dict = {name: {"wall_s": [], "cpu_s": [], "busy_cores": []} for name in cuts}
    identical = True
    echo(f"evohum {__version__} bench: chunk cuts on {Path(path).name} ({opened.task.id}), batches of {batch} "
         f"single-gene neighbours, {workers} workers, {rounds} rounds")
    for r in range(rounds):
        block = single_gene_neighbours(genome, spec.n_slots, batch, rng)  # distinct, as a climber's
        results = {}
        for name in (list(cuts) if r % 2 == 0 else list(cuts)[::-1]):
            with Simulator(model, spec, opened.physics, workers=workers, points=opened.task.points) as sim:
                sim.run_genomes(np.stack([genome] * workers))  # start the workers; caches hold the incumbent
                cut = cuts[name](len(block), workers)
                start = time.perf_counter()
                results[name], cpu = run_cut(sim, block, cut)
                wall = time.perf_counter() - start
            for key, value in (("wall_s", wall), ("cpu_s", cpu), ("busy_cores", cpu / wall)):
                report[name][key].append(value)
            echo(f"  round {r + 1}: {name:<14} {len(cut) - 1:3d} chunks, {wall:6.2f} s wall, {cpu:6.2f} s CPU, "
                 f"{cpu / wall:.2f} cores busy")
        a, b = results.values()
        identical &= all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("steps", "fell", "final_links"))
    for name, rows in report.items():
        rows["median_busy_cores"] = median(rows["busy_cores"])
        rows["median_wall_s"] = median(rows["wall_s"])
        rows["median_cpu_s"] = median(rows["cpu_s"])
        echo(f"median {name:<14}: {rows['median_busy_cores']:.2f} cores busy of {workers}, "
             f"{rows['median_wall_s']:.2f} s wall, {rows['median_cpu_s']:.2f} s CPU")
    echo(f"results identical: {identical}")
    report["identical"] = identical
    return report
