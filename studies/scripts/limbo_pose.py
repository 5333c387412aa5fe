"""Where each limbo best ends, replayed nominally from its best.json alone (docs/research/
robot-ready.md, H-RR27): the trunk's lean back (negative: a forward bow) and the highest
point against the bar, with the task's verdicts (its own rule, no search margins).

    python studies/scripts/limbo_pose.py studies/records/rr-limbo-search/search/limbo-v3-seed*/best.json

Writes CSV to stdout: best, fitness, trunk_lean_back_deg, highest_point_cm, bar_cm,
clears_bar, limbo_posture.
"""

import argparse
import csv
import sys

from evohum.analysis.validation import Scenario, Simulator, load_model, open_best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("best", nargs="+", help="limbo best.json files")
    p.add_argument("--algorithm", default="ga", help="the algorithm whose genome to replay (default ga)")
    args = p.parse_args(argv)
    model = load_model()
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(("best", "fitness", "trunk_lean_back_deg", "highest_point_cm", "bar_cm", "clears_bar",
                  "limbo_posture"))
    for path in args.best:
        opened = open_best(path, algorithms=[args.algorithm])
        task = opened.task.judged()
        if "limbo_posture" not in task.verdicts:
            raise SystemExit(f"{path}: {type(task).__name__} is not a limbo task")
        with Simulator(Scenario.of_task(model, task, opened.physics), workers=1) as sim:
            scores = task.score(sim.run_genomes(opened.genome(args.algorithm)[None]), model)
        m = scores.metrics[0]
        out.writerow((path, f"{float(scores.fitness[0]):.3f}", f"{m['trunk_lean_back_deg']:.1f}",
                      f"{m['highest_point_cm']:.1f}", f"{100 * task.options.bar_height:g}", m["clears_bar"],
                      m["limbo_posture"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
