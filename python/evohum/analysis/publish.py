"""Summarise study C (the v2 tasks at the paper's budget) into docs/ and examples/.

    evohum publish runs/confirm-handstand-v2 runs/confirm-limbo-v2 [--no-robustness]

For each study directory (finished or not; only finished runs count):

1. the study's own outputs from its finished runs (study.csv, fig5-*.png, summary.*),
   then ``python -m evohum.claims`` (claims.md, claims.json) and, unless
   ``--no-robustness``, ``python -m evohum.robustness --study --algorithm ga`` on the
   GA's bests (robustness.csv, .md);
2. those summaries copied into ``docs/studies/<study name>/`` (never the runs);
3. the GA best of the median seed (by GA best fitness, the lower median) exported to
   ``examples/<task>-ga.json`` with its provenance and replay-checked
   (``evohum export``), its filmstrip into the docs folder and
   ``docs/media/<task>-filmstrip.png``, its GIF into ``docs/media/<task>.gif``;
4. a markdown table of the claims, printed for docs/research/results.md.

Run it from the repository root with evohum installed (the GIF needs the [video] extra).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

SUMMARIES = ("study.csv", "summary.md", "summary.json", "claims.md", "claims.json", "robustness.csv",
             "robustness.md")


def _run(root: Path, *args: str) -> None:
    print("+ " + " ".join(args), flush=True)
    subprocess.run([sys.executable, *args], check=True, cwd=root)


def _finished_ga(study: Path) -> list[tuple[int, float, Path]]:
    """(seed, GA best fitness, run directory) of every finished run, by seed."""
    rows = []
    for best in sorted(study.glob("runs/*/*/best.json")):
        data = json.loads(best.read_text())
        if "ga" in data["algorithms"]:
            seed = int(best.parent.name.rsplit("seed", 1)[1])
            rows.append((seed, float(data["algorithms"]["ga"]["fitness"]), best.parent))
    return sorted(rows)


def report(study: Path, robustness: bool, root: Path | None = None) -> dict:
    """Publish one study into the checkout at ``root`` (default: the current directory)."""
    root = Path.cwd() if root is None else Path(root)
    from evohum.analysis.study import load_study, plan_study, write_outputs

    spec = load_study(study)
    planned = plan_study(spec, study)
    if not any(r.status == "finished" for r in planned):
        raise SystemExit(f"{study}: no finished run yet")
    write_outputs(study, spec, planned)
    _run(root, "-m", "evohum.claims", str(study))
    if robustness:  # the GA's bests: what a user would send to the robot
        _run(root, "-m", "evohum.robustness", "--study", str(study), "--algorithm", "ga")
    docs = root / "docs" / "studies" / spec.name
    docs.mkdir(parents=True, exist_ok=True)
    for name in SUMMARIES:
        if (study / name).exists():
            shutil.copy2(study / name, docs / name)
            if name.endswith((".md", ".json")):  # name the study as the docs' commands make it
                text = (docs / name).read_text().replace(str(study), f"runs/{spec.name}")
                (docs / name).write_text(text)
    for fig in study.glob("fig5-*.png"):
        shutil.copy2(fig, docs / fig.name)

    runs = _finished_ga(study)
    fitness = [f for _, f, _ in runs]
    order = sorted(runs, key=lambda r: r[1])
    median_seed, median_fitness, run_dir = order[(len(order) - 1) // 2]
    task = json.loads((run_dir / "best.json").read_text())["task"]
    example = root / "examples" / f"{task}-ga.json"
    seeds = ", ".join(str(s) for s, _, _ in runs)
    _run(root, "-m", "evohum", "export", str(run_dir / "best.json"), str(example), "--algorithm", "ga",
         "--how", f"evolved by the GA, not by hand: study C (docs/research/results.md), {task} defaults, seed {median_seed}, "
                  f"the median GA best of seeds {seeds} (F = {median_fitness:.2f})",
         "--command", f"python -m evohum.study studies/{spec.name}.toml --out runs/{spec.name}",
         "--budget", "population 100, 50 generations (5,100 evaluations), the paper's Table 3")
    replay_dir = study / f"replay-median-seed{median_seed}"
    _run(root, "-m", "evohum.replay", str(example), "--out", str(replay_dir), "--video",
         str(root / "docs" / "media" / f"{task}.gif"), "--fps", "8", "--size", "400x300")
    shutil.copy2(replay_dir / "filmstrip.png", docs / f"filmstrip-ga-seed{median_seed}-median.png")
    shutil.copy2(replay_dir / "filmstrip.png", root / "docs" / "media" / f"{task}-filmstrip.png")  # the README's
    return {"study": spec.name, "task": task, "seeds": [s for s, _, _ in runs], "median_seed": median_seed,
            "ga_best_median": float(np.median(fitness)), "claims": json.loads((study / "claims.json").read_text())}
