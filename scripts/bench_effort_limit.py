"""One 25 s episode of a stored behaviour in a process of its own, for timing (wall
clock or instruction counts): as evolved (``welded``: high-gain, held joints welded,
v2), with the motors capped at the joints' efforts (``capped``; held joints unwelded),
v3's exact solution (``v3-exact``: capped efforts and speeds, unwelded) or v3
(``v3``: the same with ``effort_weld = "within_effort"``). FILE defaults to
examples/limbo-v2-ga.json. BENCHMARKS.md times them with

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
path = Path(sys.argv[2]) if len(sys.argv) == 3 else Path(__file__).resolve().parents[1] / "examples" / "limbo-v2-ga.json"
o = open_best(path)
ph = replace(o.physics, high_gain_effort_limit=mode != "welded", high_gain_velocity_limit=mode.startswith("v3"),
             effort_weld="within_effort" if mode == "v3" else "never")
with Simulator(load_model(), o.task.episode_spec(ph.dt), ph, workers=1, points=o.task.points) as sim:
    sim.run_genomes([o.genome("ga")])
