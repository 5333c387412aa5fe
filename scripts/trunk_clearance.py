"""How close a stored behaviour's trunk comes to the floor, in each engine.

    python scripts/trunk_clearance.py runs/confirm-handstand-v2/runs/v2/handstand-v2-seed*/best.json

For each file (and its GA genome, or --algorithm), replays the genome in ODE and in
MuJoCo with the episode run on past any fall, recording every physics step, and
prints the lowest point of each fall-rule box (the torso's body box and backpack for
the handstand) over the episode, when it happens, and where each engine's fall rule
first fired. A trunk that clears the floor by a few millimetres in ODE touches it in
MuJoCo, whose contacts are softer (docs/robustness.md, H16).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from evohum.geometry import box_world_vertices
from evohum.model import load_model
from evohum.replay import open_best
from evohum.sim import Simulator, _resolve_geoms


def lowest_points(path: str, algorithm: str, engines=("ode", "mujoco")) -> dict:
    """{engine: {"boxes": {box: (lowest z m, at s)}, "fall_s": s or None}}."""
    model = load_model(None)
    opened = open_best(path, algorithms=[algorithm])
    task = opened.task.judged()
    spec = replace(task.episode_spec(opened.physics.dt), stop_at_fall=False)
    geoms = [f"{b.link}/{b.name}" for b in model.boxes]
    watched = np.flatnonzero(_resolve_geoms(task.fall_on_contact(), geoms))  # the engines' own rule
    out = {}
    for engine in engines:
        physics = replace(opened.physics, engine=engine)
        with Simulator(model, spec, physics, workers=1, points=task.points) as sim:
            result = sim.run_genomes([opened.genome(algorithm)], record_every=1)
        rec = result.recordings[0]
        z = box_world_vertices(np.asarray(rec["links"]), model.link_names, [model.boxes[i] for i in watched])[..., 2]
        low = z.min(axis=2)  # (frames, boxes)
        boxes = {geoms[i]: (float(low[:, k].min()), float(rec["time"][int(np.argmin(low[:, k]))]))
                 for k, i in enumerate(watched)}
        fall = float(result.fall_step[0] * physics.dt) if result.fell[0] else None
        out[engine] = {"boxes": boxes, "fall_s": fall}
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="+", help="best.json or examples/ files")
    p.add_argument("--algorithm", default="ga")
    args = p.parse_args(argv)
    for path in args.files:
        parts = []
        for engine, r in lowest_points(path, args.algorithm).items():
            boxes = ", ".join(f"{name} {1000 * z:.1f} mm at {t:.2f} s" for name, (z, t) in r["boxes"].items())
            fall = "no fall" if r["fall_s"] is None else f"falls at {r['fall_s']:.3f} s"
            parts.append(f"{engine}: {boxes}; {fall}")
        print(f"{path}\n  " + "\n  ".join(parts), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
