"""One 25 s episode of examples/limbo-v2-ga.json in a process of its own, for timing:
as evolved (high-gain, held joints welded) or with the motors capped at the joints'
efforts (``capped``; held joints unwelded). BENCHMARKS.md times the two with

    farm-bench -n 3 --vs 'python scripts/bench_effort_limit.py welded' -- python scripts/bench_effort_limit.py capped
"""
import sys
from pathlib import Path
from dataclasses import replace
from evohum.model import load_model
from evohum.replay import open_best
from evohum.sim import Simulator
o = open_best(Path(__file__).resolve().parents[1] / "examples" / "limbo-v2-ga.json")
if len(sys.argv) != 2 or sys.argv[1] not in ("capped", "welded"):
    raise SystemExit("usage: python scripts/bench_effort_limit.py capped|welded")
ph = replace(o.physics, high_gain_effort_limit=sys.argv[1] == "capped")
with Simulator(load_model(), o.task.episode_spec(ph.dt), ph, workers=1, points=o.task.points) as sim:
    sim.run_genomes([o.genome("ga")])
