"""One 25 s episode of a stored behaviour in a process of its own, for timing (wall
clock or instruction counts): as evolved (``welded``: high-gain, held joints welded,
v2), with the motors capped at the joints' efforts (``capped``; held joints unwelded),
v3's exact solution (``v3-exact``: capped efforts and speeds, unwelded) or v3
(``v3``: the same with ``effort_weld = "within_effort"``). FILE defaults to
examples/limbo-v2-ga.json; ``random:TASK:SEED`` or ``quiet:TASK:SEED`` runs a random or
quiet genome of 30 genes (evohum.genome, seeded) of a v2 task instead. BENCHMARKS.md
times them with

    /usr/bin/time -v python scripts/bench_effort_limit.py welded
    valgrind --tool=callgrind --toggle-collect='evohum::Simulator::run_reference*' \\
        python scripts/bench_effort_limit.py v3 examples/limbo-v2-ga.json
"""
import sys
from pathlib import Path
from dataclasses import replace
from evohum.model import load_model
from evohum.replay import open_best
from evohum.sim import Simulator

MODES = ("capped", "welded", "v3-exact", "v3")
if len(sys.argv) not in (2, 3) or sys.argv[1] not in MODES:
    raise SystemExit(f"usage: python scripts/bench_effort_limit.py {'|'.join(MODES)} [FILE]")
mode = sys.argv[1]
source = sys.argv[2] if len(sys.argv) == 3 else str(Path(__file__).resolve().parents[1] / "examples" / "limbo-v2-ga.json")
if source.startswith(("random:", "quiet:")):
    import numpy as np
    from evohum.genome import quiet_genome, random_genome
    from evohum.sim import PhysicsConfig
    from evohum.tasks import get_task
    kind, task_id, seed = source.split(":")
    task = get_task(task_id)()
    physics = PhysicsConfig(**task.physics_defaults)
    n_slots = task.episode_spec(physics.dt).n_slots
    rng = np.random.default_rng(int(seed))
    genome = (random_genome(rng, len(task.groups()), 30, n_slots) if kind == "random"
              else quiet_genome(rng, len(task.groups()), 30, n_slots, p_change=0.1))
else:
    o = open_best(Path(source))
    task, physics, genome = o.task, o.physics, o.genome("ga")
ph = replace(physics, high_gain_effort_limit=mode != "welded", high_gain_velocity_limit=mode.startswith("v3"),
             effort_weld="within_effort" if mode == "v3" else "never")
with Simulator(load_model(), task.episode_spec(ph.dt), ph, workers=1, points=task.points) as sim:
    r = sim.run_genomes([genome])
print(f"{mode} {source}: {int(r.steps[0])} steps, fell {bool(task.evaluate(r, load_model()).fell[0])}")
