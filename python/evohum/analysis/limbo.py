"""The limbo bests of several studies side by side, seed by seed: limbo posture, forward
bow or neither, from each run's stored best (no simulation).

    evohum limbo-bests runs/confirm-limbo-v2 runs/h14-limbo-v2 --algorithm ga

For every study directory (each variant of it a column) and seed, prints a markdown
table row: the best's fitness, its trunk lean (degrees, back positive), its highest
point (cm) and what it is in the nominal world: "posture" (the task's limbo_posture
verdict), "bow" (under the bar with the trunk leaning forward, the local optimum of
docs/research/reproduction.md, H14), "fell", or "standing" (anything else). A robust run's best
also says in how many of its training worlds it falls (its stored ``fell`` is any
world's). Then the count of each over the seeds, and what F, lean and top are.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from evohum.rundir import BEST, read_best


def classify(metrics: dict, fell: bool) -> str:
    """What a limbo-v2 best is, from its stored metrics."""
    if fell:
        return "fell"
    if metrics.get("limbo_posture"):
        return "posture"
    if metrics.get("clears_bar") and metrics.get("trunk_lean_back_deg", 0.0) < 0:
        return "bow"
    return "standing"


def bests(study: Path, algorithm: str) -> dict[str, dict[int, dict]]:
    """{variant: {seed: the algorithm's best entry of best.json}} of one study."""
    out: dict[str, dict[int, dict]] = {}
    for path in sorted(study.glob(f"runs/*/*-seed*/{BEST}")):
        variant, seed = path.parent.parent.name, int(path.parent.name.rsplit("-seed", 1)[1])
        entry = read_best(path)["algorithms"].get(algorithm)
        if entry is not None:
            out.setdefault(variant, {})[seed] = entry
    return out


def table(studies: list[Path], algorithm: str) -> str:
    columns = [(f"{s.name}/{v}", runs) for s in studies for v, runs in bests(s, algorithm).items()]
    if not columns:
        raise SystemExit(f"no {algorithm} best.json under {', '.join(map(str, studies))}")
    seeds = sorted({seed for _, runs in columns for seed in runs})
    lines = ["| seed | " + " | ".join(name for name, _ in columns) + " |",
             "|---|" + "---|" * len(columns)]
    counts = [Counter() for _ in columns]
    for seed in seeds:
        cells = []
        for (_, runs), count in zip(columns, counts):
            entry = runs.get(seed)
            if entry is None:
                cells.append("–")
                continue
            m = entry["metrics"]
            # metrics are the nominal world's; an unstable episode counts as a fall, as in the scores
            kind = classify(m, bool(m.get("fell", entry["fell"]) or m.get("unstable", False)))
            count[kind] += 1
            robust = m.get("robust")
            falls = f", falls in {robust['fell_worlds']} of {robust['worlds']} worlds" if robust and robust["fell_worlds"] else ""
            cells.append(f"{kind}: F {entry['fitness']:.1f}, lean {m.get('trunk_lean_back_deg', float('nan')):.0f}°, "
                         f"top {m.get('highest_point_cm', float('nan')):.1f} cm{falls}")
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    lines.append("| **count** | " + " | ".join(", ".join(f"{k} {n}" for k, n in sorted(c.items())) for c in counts)
                 + " |")
    lines += ["", "F: the best's stored fitness (a robust run's is the mean over its nominal and perturbed worlds); "
              "lean: the trunk's lean back; top: the robot's highest point, all in the nominal world."]
    return "\n".join(lines)
