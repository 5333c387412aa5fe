"""Summarise a finished study into docs/ and its median seed's best into examples/.

    evohum publish runs/confirm-handstand-v2 runs/confirm-limbo-v2 [--no-robustness]
    evohum publish runs/v3-effort-handstand-x1.5 --example handstand-v3-x1.5-ga
    evohum publish runs/confirm-handstand-v3 --no-example

For each study directory (finished or not; only finished runs count):

1. the study's own outputs from its finished runs (study.csv, fig5-*.png, summary.*),
   then ``python -m evohum.claims`` (claims.md, claims.json; with ``--exact`` when the
   runs' motors are capped, v3: the bests counted again in the exact capped solution) and, unless
   ``--no-robustness``, ``python -m evohum.robustness --study --algorithm ga`` on the
   GA's bests (robustness.csv, .md);
2. those summaries copied into ``docs/studies/<study name>/`` (never the runs);
3. the GA best of the median seed (by GA best fitness, the lower median) exported to
   ``examples/<name>.json`` (``<task>-ga`` unless ``--example NAME``) with its
   provenance and replay-checked (``evohum export``), its filmstrip into the docs folder
   and ``docs/media/<name minus -ga>-filmstrip.png``, its GIF into
   ``docs/media/<name minus -ga>.gif``; ``--no-example`` skips this step (a study whose
   bests are not the behaviour, such as handstand-v3 at the real efforts, ships none);
4. a markdown table of the claims, printed for docs/research/results.md.

Run it from the repository root with evohum installed (the GIF needs the [video] extra).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from evohum.fileio import directory_holder
from evohum.rundir import BEST, read_best
from evohum.search.registry import GA

SUMMARIES = ("study.csv", "summary.md", "summary.json", "claims.md", "claims.json", "robustness.csv",
             "robustness.md")


def _run(root: Path, *args: str) -> None:
    """``python ARGS`` in ``root``, importing the evohum this process imported."""
    print("+ " + " ".join(args), flush=True)
    here = str(Path(__file__).resolve().parents[2])  # the directory evohum/ is in
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p)}
    subprocess.run([sys.executable, *args], check=True, cwd=root, env=env)


def _finished_ga(study: Path) -> list[tuple[int, float, Path]]:
    """(seed, GA best fitness, run directory) of every finished run, by seed. A study of
    one variant and one task only: the median seed of a pooled grid would mean nothing."""
    rows, groups = [], set()
    for best in sorted(study.glob(f"runs/*/*/{BEST}")):
        data = read_best(best)
        if GA in data["algorithms"]:
            task_id, seed = best.parent.name.rsplit("-seed", 1)
            groups.add((best.parent.parent.name, task_id))
            rows.append((int(seed), float(data["algorithms"][GA]["fitness"]), best.parent))
    if len(groups) > 1:
        raise ValueError(f"{study} holds {len(groups)} variant/task groups "
                         f"({', '.join('/'.join(g) for g in sorted(groups))}): publish a study of one")
    return sorted(rows)


#: An example's name: letters, digits, '.', '_' and '-', ending in "-ga" (the GA's best).
EXAMPLE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*-ga")


def check_example_name(name: str) -> str:
    """``name`` (an examples/ file's name, ``.json`` optional) without ``.json``, or ValueError."""
    stem = name.removesuffix(".json")
    if not EXAMPLE_NAME.fullmatch(stem):
        raise ValueError(f"example name {name!r}: letters, digits, '.', '_' and '-' ending in '-ga' "
                         "(the GA's best), e.g. handstand-v3-x1.5-ga")
    return stem


def _budget(budgets: dict) -> str:
    """A run's budget in words, from ``{algorithm: (population, generations)}``."""
    def words(p: int, g: int, each: str = "") -> str:
        table3 = ", the paper's Table 3" if (p, g) == (100, 50) else ""
        return f"population {p}, {g} generations ({p * (g + 1):,} evaluations{each}){table3}"

    if len(set(budgets.values())) == 1:
        (p, g), = set(budgets.values())
        return words(p, g, " per algorithm" if len(budgets) > 1 else "")
    return "; ".join(f"{alg}: {words(p, g)}" for alg, (p, g) in sorted(budgets.items()))


def report(study: Path, robustness: bool, root: Path | None = None, example: str | None = "",
           how: str = "") -> dict:
    """Publish one study into the checkout at ``root`` (default: the current directory).

    ``example``: the examples/ file's name without ``.json`` (``""``: ``<task>-ga``;
    ``None``: no example). ``how``: where the study is written up, for the example's
    provenance (default docs/research/results.md)."""
    root = Path.cwd() if root is None else Path(root)
    from evohum.analysis.study import load_study, plan_study, write_outputs

    spec = load_study(study)
    planned = plan_study(spec, study)
    if not any(r.status == "finished" for r in planned):
        raise ValueError(f"{study}: no finished run yet")
    runs = _finished_ga(study)  # a study of several groups is refused before anything is written
    if not runs:
        raise ValueError(f"{study}: no finished GA run to publish")
    example_name = check_example_name(example) if example else None
    holder = directory_holder(study)
    if holder:  # its summaries are rewritten as its runs finish
        print(f"note: {study} is running now ({holder}): this publishes its finished runs so far")
    write_outputs(study, spec, planned)
    capped = bool((read_best(runs[0][2] / BEST).get("physics") or {}).get("high_gain_effort_limit"))
    _run(root, "-m", "evohum.claims", str(study), *(["--exact"] if capped else []))
    if robustness:  # the GA's bests: what a user would send to the robot
        _run(root, "-m", "evohum.robustness", "--study", str(study), "--algorithm", GA)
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

    fitness = [f for _, f, _ in runs]
    order = sorted(runs, key=lambda r: r[1])
    median_seed, median_fitness, run_dir = order[(len(order) - 1) // 2]
    task = read_best(run_dir / BEST)["task"]
    out = {"study": spec.name, "task": task, "seeds": [s for s, _, _ in runs], "median_seed": median_seed,
           "ga_best_median": float(np.median(fitness)), "claims": json.loads((study / "claims.json").read_text())}
    if example is None:
        return out
    example_name = example_name or f"{task}-ga"
    media = example_name.removesuffix("-ga")
    target = root / "examples" / f"{example_name}.json"
    seeds = ", ".join(str(s) for s, _, _ in runs)
    # an even count has no middle run: the one taken is the lower of the two middle ones
    which = "the median GA best" if len(runs) % 2 else "the lower of the two middle GA bests"
    budget = _budget(next(r for r in planned if r.out.resolve() == run_dir.resolve()).budgets)
    _run(root, "-m", "evohum", "export", str(run_dir / BEST), str(target), "--algorithm", GA,
         "--how", f"evolved by the GA, not by hand: study {spec.name} ({how or 'docs/research/results.md'}), "
                  f"{task}, seed {median_seed}, {which} of seeds {seeds} (F = {median_fitness:.2f})",
         "--command", f"python -m evohum.study studies/{spec.name}.toml --out runs/{spec.name}",
         "--budget", budget)
    replay_dir = study / f"replay-median-seed{median_seed}"
    _run(root, "-m", "evohum.replay", str(target), "--out", str(replay_dir), "--video",
         str(root / "docs" / "media" / f"{media}.gif"), "--fps", "8", "--size", "400x300")
    shutil.copy2(replay_dir / "filmstrip.png", docs / f"filmstrip-ga-seed{median_seed}-median.png")
    shutil.copy2(replay_dir / "filmstrip.png", root / "docs" / "media" / f"{media}-filmstrip.png")  # the README's
    return {**out, "example": str(target.relative_to(root))}
