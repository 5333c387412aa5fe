"""A MAP-Elites repertoire judged for the robot: every marked elite of a study's archives
through the robustness report (``python -m evohum.robustness --study DIR --archive``).

A MAP-Elites run keeps one elite per cell of its behaviour descriptors
(``archive.csv``); the cells whose elite holds all the task's verdicts nominally are
*marked*: the distinct behaviours the run found. This module replays each marked elite
in the report's perturbed worlds and the other engine, as the report judges a run's
best, and counts per run how many of those behaviours are sendable
(docs/research/search.md, S3). Each elite's report is kept in
``DIR/robustness/<variant>/<task>-seed<s>-archive/cell-<i>-<j>.json`` (beside the
elite as a best.json, ``best-cell-<i>-<j>.json``; ``robustness-seed<k>/`` for worlds of
another seed), so an interrupted pass resumes.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from evohum.analysis.robustness import (
    other_replayed,
    primary_verdict,
    report_rows_csv,
    robustness,
    study_report_name,
    study_row,
)
from evohum.analysis.study.records import run_path
from evohum.fileio import atomic_write_json
from evohum.run.results import ARCHIVE_FIELDS, archive_stem, best_of_cell, read_archive
from evohum.rundir import BEST

__all__ = ["ARCHIVE_COLUMNS", "archive_robustness", "archive_robustness_csv", "repertoire_markdown"]

#: The columns of a study's archive-robustness.csv: one row per marked elite, its cell,
#: descriptor values and fitness in the archive, then the report's verdict columns (those
#: of :data:`evohum.analysis.robustness.STUDY_COLUMNS` that judge the behaviour); a search
#: that saw the other engine adds :data:`~evohum.analysis.robustness.HELD_OUT_COLUMNS`.
ARCHIVE_COLUMNS = ("variant", "task", "algorithm", "seed", "cell_0", "cell_1", "measure_0", "measure_1",
                   "archive_fitness", "nominal_fitness", "nominal_verdict", "survival_rate", "success_rate",
                   "other_engine", "other_verdict", "torque_feasible", "sendable")


def _archive_runs(study_dir: Path) -> list[dict]:
    """The study's finished runs of an archive-keeping algorithm (``study.csv``'s rows)."""
    from evohum.search.registry import get_algorithm

    table = study_dir / "study.csv"
    if not table.exists():
        raise FileNotFoundError(f"{table} does not exist: is {study_dir} a study directory (python -m evohum.study)?")
    with table.open(newline="") as f:
        reader = csv.DictReader(f)
        lacking = [c for c in ("variant", "task", "algorithm", "seed", "run_dir") if c not in (reader.fieldnames or [])]
        if lacking:
            raise ValueError(f"{table} is no study.csv of python -m evohum.study: it lacks {', '.join(lacking)}")
        rows = list(reader)
    runs = [{"variant": r["variant"], "task": r["task"], "seed": int(r["seed"]), "algorithm": r["algorithm"],
             "run_dir": r["run_dir"]} for r in rows if get_algorithm(r["algorithm"]).keeps_archive]
    if not runs:
        raise ValueError(f"{table} has no run of an algorithm that keeps an archive (MAP-Elites): nothing to judge")
    return runs


def _archive_file(run_dir: Path, algorithm: str) -> Path:
    for several in (False, True):
        path = run_dir / f"{archive_stem(algorithm, several)}.csv"
        if path.exists():
            return path
    raise FileNotFoundError(f"{run_dir} has no archive of {algorithm} (archive.csv): is the run finished?")


def archive_robustness(study_dir: str | Path, *, worlds: int = 20, seed: int = 0, workers: int | None = None,
                       progress: bool = True) -> tuple[list[dict], list[dict]]:
    """Judge every marked elite of every archive-keeping run of the study in ``study_dir``.

    Returns ``(rows, runs)``: one row per marked elite (:data:`ARCHIVE_COLUMNS`), and one
    per run: ``variant``, ``task``, ``seed``, ``elites`` (filled cells), ``behaviours``
    (marked cells), ``sendable`` (sendable marked elites) and ``report_episodes`` (the
    episodes the reports simulated: the nominal world, ``worlds`` and the other engine
    per elite, the hold not counted). Sendable needs the other engine, so it is always
    replayed."""
    study_dir = Path(study_dir)
    todo = []
    for run in _archive_runs(study_dir):
        run_dir = run_path(study_dir, run["run_dir"])
        elites = read_archive(_archive_file(run_dir, run["algorithm"]))
        todo.append((run, run_dir, elites, [e for e in elites if e["marked"]]))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sum(len(marked) for *_, marked in todo), desc="elites", unit="elite")
    rows, runs = [], []
    for run, run_dir, elites, marked in todo:
        if marked and not (run_dir / BEST).exists():
            raise FileNotFoundError(f"{run_dir} has marked elites but no {BEST} to replay them from: is the run "
                                    f"finished?")
        best = json.loads((run_dir / BEST).read_text()) if marked else {}
        folder = study_dir / study_report_name(seed) / run["variant"] / f"{run['task']}-seed{run['seed']}-archive"
        # the two descriptor columns: read_archive's keys besides its fixed ones
        names = [k for k in elites[0] if k not in (*ARCHIVE_FIELDS, "cell", "genome")] if elites else []
        sendable = 0
        for e in marked:
            report = _elite_report(folder, best, elites, e, run["algorithm"], worlds=worlds, seed=seed,
                                   workers=workers)
            row = study_row(run, run["algorithm"], report["algorithms"][run["algorithm"]], primary_verdict(report))
            row.update(cell_0=e["cell"][0], cell_1=e["cell"][1], archive_fitness=e["fitness"],
                       **{f"measure_{i}": float(e[n]) for i, n in enumerate(names[:2])})
            rows.append(row)
            # a search that saw the other engine: sendable on its held-out worlds, as the study's report counts
            sendable += bool(row.get("sendable_held_out", row["sendable"]))
            if bar is not None:
                bar.update(1)
        runs.append({"variant": run["variant"], "task": run["task"], "seed": run["seed"], "elites": len(elites),
                     "behaviours": len(marked), "sendable": sendable,
                     "report_episodes": len(marked) * (worlds + 2)})
    if bar is not None:
        bar.close()
    return rows, runs


def _elite_report(folder: Path, best: dict, elites: list[dict], elite: dict, algorithm: str, *, worlds: int,
                  seed: int, workers: int | None) -> dict:
    """The robustness report of one elite, reused from ``folder`` when made alike."""
    i, j = elite["cell"]
    target, genome_file = folder / f"cell-{i}-{j}.json", folder / f"best-cell-{i}-{j}.json"
    chosen = best_of_cell(best, elites, (i, j), algorithm)
    if target.exists() and genome_file.exists():
        old = json.loads(target.read_text())
        entry = old["algorithms"].get(algorithm)
        same_elite = json.loads(genome_file.read_text())["algorithms"].get(algorithm) == chosen["algorithms"][algorithm]
        if (same_elite and old.get("worlds") == worlds and old.get("seed") == seed and entry
                and other_replayed(entry)):
            return old
    atomic_write_json(genome_file, chosen)
    report = robustness(genome_file, worlds=worlds, seed=seed, algorithms=[algorithm], workers=workers)
    for a in report["algorithms"].values():
        a.pop("worlds", None)  # the per-world list: kept in a single report, not in a study's
    atomic_write_json(target, report)
    return report


def archive_robustness_csv(rows: list[dict]) -> str:
    return report_rows_csv(ARCHIVE_COLUMNS, rows)


def repertoire_markdown(runs: list[dict], *, worlds: int, seed: int) -> str:
    """Per run: elites, behaviours and sendable behaviours; per variant and task: the runs
    that hold a sendable behaviour (95 % Wilson interval) and the episodes per run."""
    from evohum.analysis.stats import format_success, success_rate

    lines = [f"Every marked elite (all the task's verdicts nominally) of each MAP-Elites archive, judged by the "
             f"robustness report: {worlds} perturbed worlds (seed {seed}) and the other engine "
             "(`python -m evohum.robustness --study DIR --archive`); for a search that scored in the other engine, "
             "sendable on its held-out worlds.", "",
             "| variant | task | seed | elites | behaviours (marked) | sendable | report episodes |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {r['variant']} | {r['task']} | {r['seed']} | {r['elites']} | {r['behaviours']} | {r['sendable']} | "
              f"{r['report_episodes']} |" for r in runs]
    groups: dict[tuple, list[dict]] = {}
    for r in runs:
        groups.setdefault((r["variant"], r["task"]), []).append(r)
    lines += ["", "| variant | task | runs | runs holding a behaviour | runs holding a sendable behaviour | "
              "sendable behaviours a run, median |", "|---|---|---|---|---|---|"]
    for (variant, task), rs in sorted(groups.items()):
        counts = sorted(r["sendable"] for r in rs)
        median = (counts[(len(counts) - 1) // 2] + counts[len(counts) // 2]) / 2
        lines.append(f"| {variant} | {task} | {len(rs)} | {format_success(success_rate([r['behaviours'] > 0 for r in rs]))} | "
                     f"{format_success(success_rate([r['sendable'] > 0 for r in rs]))} | {median:g} |")
    return "\n".join(lines) + "\n"
