"""The servo's bandwidth against the other engine (docs/research/robot-ready.md, "The
servo's bandwidth"): each refined handstand of four robot-ready studies replayed in ODE
with the high-gain motors' time constant at 0 (the v3 servo), 20 and 50 ms, its
handstand verdict printed beside the robustness report's nominal and MuJoCo verdicts.

    python studies/scripts/servo_bandwidth.py            # from the repository's root, evohum installed
    python studies/scripts/servo_bandwidth.py --chatter  # the torques' step-to-step switching instead

Prints one row per best: study, seed, report nominal, report MuJoCo, ODE at 0, 20, 50 ms
(1: the handstand holds), then the rows where ODE at 20 or 50 ms agrees with MuJoCo and
ODE at 0 does not. ``--chatter``: for two of them (x1.5 seed 2, CMA-ES x1 seed 7), at 0,
5, 10, 20 and 50 ms, the fitness, the mean change of the joints' torques from one 1 ms
step to the next, and the share of steps in which a joint's torque changes sign by more
than 1 N m.
"""

import csv
import glob
import sys
from dataclasses import replace
from pathlib import Path

from evohum.physics.model import load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.run.replay import open_best
from evohum.tasks.evaluation import evaluate

import numpy as np

STUDIES = ("rr-robust-x1.25-handstand", "rr-robust-x1.5-handstand", "rr-mujoco-x1.25-handstand",
           "rr-cmaes-robust-handstand")
TIME_CONSTANTS = (0.0, 0.02, 0.05)
ROOT = Path(__file__).resolve().parents[2]


def chatter() -> None:
    model = load_model()
    for study, seed in (("rr-robust-x1.5-handstand", 2), ("rr-cmaes-robust-handstand", 7)):
        path = glob.glob(str(ROOT / "studies" / "records" / study / "*" / f"handstand-v3-seed{seed}" / "best.json"))[0]
        opened = open_best(path, algorithms=["ga"])
        task = opened.task.judged()  # the nominal world, the task's own rule
        for tau in (0.0, 0.005, 0.01, 0.02, 0.05):
            physics = replace(opened.physics, high_gain_time_constant=tau)
            with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
                genome = opened.genome("ga")
                fitness = evaluate(task, model, sim, [genome]).fitness[0]
                torque = sim.run_genomes(genome[None], record_every=1).recordings[0]["torque"]
            change = np.abs(np.diff(torque, axis=0))
            flips = (np.sign(torque[1:]) != np.sign(torque[:-1])) & (change > 1.0)
            print(f"{study} seed {seed}, {tau * 1000:.0f} ms: F {fitness:.2f}; mean |torque change| a step "
                  f"{change.mean():.3f} N m; steps with a sign change over 1 N m {100 * flips.mean():.2f} %", flush=True)


def main() -> None:
    model = load_model()
    disagree, moved = 0, []
    for study in STUDIES:
        report = {int(r["seed"]): r for r in csv.DictReader(open(ROOT / "docs" / "studies" / study / "robustness.csv"))}
        for path in sorted(glob.glob(str(ROOT / "studies" / "records" / study / "*" / "handstand-v3-seed*" / "best.json"))):
            seed = int(Path(path).parent.name.split("seed")[-1])
            opened = open_best(path, algorithms=["ga"])
            task = opened.task.judged()
            row = [study, seed, int(report[seed]["nominal_verdict"]), int(report[seed]["other_verdict"])]
            for tau in TIME_CONSTANTS:
                physics = replace(opened.physics, high_gain_time_constant=tau)
                with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
                    row.append(int(bool(evaluate(task, model, sim, [opened.genome("ga")]).metrics[0]["handstand"])))
            print(*row, flush=True)
            if row[4] != row[3]:
                disagree += 1
                if row[5] == row[3] or row[6] == row[3]:
                    moved.append(row)
    print(f"ODE (0 ms) and MuJoCo disagree on {disagree} bests; a longer time constant agrees with MuJoCo on "
          f"{len(moved)}: {[(r[0], r[1]) for r in moved]}")


if __name__ == "__main__":
    chatter() if "--chatter" in sys.argv[1:] else main()
