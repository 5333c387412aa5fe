"""Algorithms from several studies side by side on one task (``evohum compare``;
docs/research/search.md, S1 and S2).

A study answers for the algorithms it ran; a new algorithm is often run later, on the
seeds an older study already holds. This module reads the ``study.csv`` of each study
given (a study directory, or its ``study.csv`` alone, as ``docs/studies/`` keeps them),
takes one task's rows, and puts the algorithms side by side:

- per algorithm: runs, success (all the task's verdicts) with its 95 % Wilson interval,
  the best fitness and the wall time per run (median and quartiles); with ``exact``,
  success also in the exact capped solution (each best replayed with no welds within
  effort, :func:`evohum.run.replay.exact_scores`; v3 physics), where the best.json is
  at hand;
- per pair of algorithms, on their common seeds: the exact sign test of success (only
  the seeds where one succeeds and the other does not carry evidence) and the
  Wilcoxon signed-rank test of the best fitness;
- the paper's Fig. 5 against **evaluations**: best-so-far and fall rate, the mean over
  seeds with a 95 % bootstrap band, for every algorithm whose runs' ``history.csv``
  are at hand (a ``study.csv`` alone carries none: the table then still counts it).
"""

from __future__ import annotations

import csv
import itertools
import json
from pathlib import Path

import numpy as np

from evohum.analysis.stats import format_success, paired_comparison, sign_test, success_rate
from evohum.analysis.study.records import run_path
from evohum.fileio import csv_text
from evohum.rundir import BEST, HISTORY, read_history
from evohum.search.registry import labels

__all__ = ["COMPARE_COLUMNS", "compare_rows", "compare_table", "compare_markdown", "plot_compare"]

#: The columns of compare.csv: one row per algorithm.
COMPARE_COLUMNS = ("algorithm", "study", "runs", "seeds", "successes", "success_low", "success_high",
                   "best_median", "best_q25", "best_q75", "wall_median_s", "wall_q25_s", "wall_q75_s", "histories",
                   "exact_runs", "exact_successes")


def _study_csv(source: str | Path) -> Path:
    path = Path(source)
    table = path if path.suffix == ".csv" else path / "study.csv"
    if not table.exists():
        raise FileNotFoundError(f"{table} does not exist: give a study directory (python -m evohum.study --out) "
                                f"or its study.csv")
    return table


_REQUIRED = ("variant", "task", "algorithm", "seed", "best_fitness", "wall_seconds", "run_dir")


def _verdict_columns(task: str, fieldnames: list[str], rows: list[dict], table: Path) -> list[str]:
    """The study.csv columns of ``task``'s verdicts: a registered task's own (a column
    named as a CSV field takes the ``verdict_`` prefix, as study.csv writes it), else
    the columns its rows fill in."""
    from evohum.analysis.study.report import CSV_FIELDS, CSV_TAIL, verdict_column
    from evohum.tasks import get_task

    try:
        names = [verdict_column(v) for v in get_task(task).verdicts]
    except (KeyError, ValueError):  # a task from a file: the columns its rows fill in
        return [c for c in fieldnames if c not in (*CSV_FIELDS, *CSV_TAIL) and all(r.get(c) not in ("", None) for r in rows)]
    missing = [n for n in names if n not in fieldnames]
    if missing:
        raise ValueError(f"{table} lacks the verdict column(s) {', '.join(missing)} of {task}: it was written by an "
                         f"evohum whose {task} judged less; its successes do not compare with newer studies'")
    return names


def _number(text: str) -> float:
    return float(text) if text not in ("", None) else float("nan")


def compare_rows(sources: list[str | Path], task: str, variants: dict[str, str] | None = None, *,
                 exact: bool = False) -> list[dict]:
    """The rows of ``task`` from every source's study.csv, each with ``study`` (the source),
    ``success`` (every verdict of the task 1), ``history`` (the run's history.csv path,
    or None when the run directory is not at hand) and, with ``exact``, ``success_exact``
    (every verdict, not fallen, in the exact capped solution; None without the run's
    best.json). An algorithm must come from one source and one variant only
    (``variants`` picks one by algorithm where a study has several), once per seed."""
    variants = dict(variants or {})
    rows: list[dict] = []
    seen: dict[str, str] = {}
    tables: dict[Path, Path] = {}  # each study once, named as given
    for source in sources:
        tables.setdefault(_study_csv(source).resolve(), _study_csv(source))
    for table in tables.values():
        with table.open(newline="") as f:
            reader = csv.DictReader(f)
            fieldnames = list(reader.fieldnames or [])
            lacking = [c for c in _REQUIRED if c not in fieldnames]
            if lacking:
                raise ValueError(f"{table} is no study.csv of python -m evohum.study: it lacks the column(s) "
                                 f"{', '.join(lacking)}")
            these = [r for r in reader if r["task"] == task]
        if not these:
            continue
        verdicts = _verdict_columns(task, fieldnames, these, table)
        for r in these:
            if r["algorithm"] in variants and r["variant"] != variants[r["algorithm"]]:
                continue
            key = f"{table.parent} (variant {r['variant']})"
            if seen.setdefault(r["algorithm"], key) != key:
                raise ValueError(f"{r['algorithm']} on {task} is in both {seen[r['algorithm']]} and {key}: pass one "
                                 f"of the studies, or pick a variant with --variant {r['algorithm']}=VARIANT")
            run = run_path(table.parent, r["run_dir"])
            history = run / HISTORY
            rows.append({**r, "study": str(table.parent), "seed": int(r["seed"]),
                         "best_fitness": float(r["best_fitness"]), "wall_seconds": _number(r["wall_seconds"]),
                         "success": bool(verdicts) and all(r[v] == "1" for v in verdicts),
                         "history": history if history.exists() else None})
            if exact:
                rows[-1]["success_exact"] = _exact_success(run / BEST, r["algorithm"], verdicts)
    unused = [f"{a}={v}" for a, v in variants.items() if a not in seen]
    if unused:
        raise ValueError(f"--variant {', '.join(unused)}: no run of {task} of that algorithm and variant in "
                         f"{', '.join(map(str, sources))}")
    pairs = [(r["algorithm"], r["seed"]) for r in rows]
    twice = sorted({p for p in pairs if pairs.count(p) > 1})
    if twice:
        raise ValueError(f"{task}: {twice[0][0]} has seed {twice[0][1]} twice (two variants of one study?): pick one "
                         f"with --variant {twice[0][0]}=VARIANT")
    if not rows:
        raise ValueError(f"no run of task {task!r} in {', '.join(map(str, sources))}")
    return rows


def _exact_success(best: Path, algorithm: str, verdicts: list[str]) -> bool | None:
    """Every verdict held, and no fall, by ``algorithm``'s best replayed in the exact
    capped solution; None when the best.json is not at hand."""
    from evohum.run.replay import exact_scores

    if not best.exists():
        return None
    got = exact_scores(best, algorithm)
    return bool(verdicts) and not got["fell"] and all(bool(got["metrics"].get(v)) for v in verdicts)


def _by_algorithm(rows: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(r["algorithm"], []).append(r)
    return {a: sorted(rs, key=lambda r: r["seed"]) for a, rs in out.items()}


def compare_table(rows: list[dict]) -> list[dict]:
    """One row per algorithm (:data:`COMPARE_COLUMNS`)."""
    out = []
    for alg, rs in _by_algorithm(rows).items():
        s = success_rate([r["success"] for r in rs])
        best = np.percentile([r["best_fitness"] for r in rs], [25, 50, 75])
        walls = [r["wall_seconds"] for r in rs if np.isfinite(r["wall_seconds"])]
        wall = np.percentile(walls, [25, 50, 75]) if walls else np.full(3, np.nan)
        out.append({"algorithm": alg, "study": rs[0]["study"], "runs": len(rs),
                    "seeds": ",".join(str(r["seed"]) for r in rs), "successes": s["k"],
                    "success_low": s["wilson95"][0], "success_high": s["wilson95"][1],
                    "best_median": best[1], "best_q25": best[0], "best_q75": best[2],
                    "wall_median_s": wall[1], "wall_q25_s": wall[0], "wall_q75_s": wall[2],
                    "histories": sum(r["history"] is not None for r in rs),
                    "exact_runs": sum(r.get("success_exact") is not None for r in rs),
                    "exact_successes": sum(bool(r.get("success_exact")) for r in rs)})
    return out


def _pairs(rows: list[dict]) -> list[dict]:
    groups = _by_algorithm(rows)
    out = []
    for a, b in itertools.combinations(groups, 2):
        ra, rb = ({r["seed"]: r for r in groups[x]} for x in (a, b))
        common = sorted(set(ra) & set(rb))
        sa = [float(ra[s]["success"]) for s in common]
        sb = [float(rb[s]["success"]) for s in common]
        fitness = paired_comparison([ra[s]["best_fitness"] for s in common],
                                    [rb[s]["best_fitness"] for s in common], n_boot=2000)
        out.append({"a": a, "b": b, "n": len(common),
                    "only_a": int(sum(x > y for x, y in zip(sa, sb))), "only_b": int(sum(y > x for x, y in zip(sa, sb))),
                    "sign_p": sign_test(sa, sb) if common else float("nan"),
                    "fitness_effect": fitness.effect, "fitness_p": fitness.p_value})
    return out


def compare_markdown(rows: list[dict], task: str) -> str:
    """The table, the paired tests, and a note on the algorithms without histories."""
    names = labels("label")
    lines = [f"{task}: each algorithm's runs from its study (`evohum compare`). Success: every verdict of the "
             "task by the run's best, nominally.", "",
             "| algorithm | study | runs | success | success, exact capped solution | best fitness, median [IQR] "
             "| wall per run, median [IQR] |", "|---|---|---|---|---|---|---|"]
    table = compare_table(rows)
    for t in table:
        s = {"k": t["successes"], "n": t["runs"], "wilson95": [t["success_low"], t["success_high"]]}
        exact = (format_success(success_rate([True] * t["exact_successes"]
                                             + [False] * (t["exact_runs"] - t["exact_successes"])))
                 if t["exact_runs"] else "not replayed")
        lines.append(f"| {names.get(t['algorithm'], t['algorithm'])} | {t['study']} | {t['runs']} | "
                     f"{format_success(s)} | {exact} | {t['best_median']:.2f} [{t['best_q25']:.2f}, "
                     f"{t['best_q75']:.2f}] | {t['wall_median_s'] / 60:.1f} [{t['wall_q25_s'] / 60:.1f}, "
                     f"{t['wall_q75_s'] / 60:.1f}] min |")
    lines += ["", "Paired on common seeds: success by the exact sign test, best fitness by the Wilcoxon "
              "signed-rank test (median difference a - b).", "",
              "| a | b | pairs | a only | b only | sign test p | best fitness, a - b | Wilcoxon p |",
              "|---|---|---|---|---|---|---|---|"]
    for p in _pairs(rows):
        lines.append(f"| {names.get(p['a'], p['a'])} | {names.get(p['b'], p['b'])} | {p['n']} | {p['only_a']} | "
                     f"{p['only_b']} | {p['sign_p']:.3f} | {p['fitness_effect']:+.2f} | {p['fitness_p']:.3f} |")
    none = [names.get(t["algorithm"], t["algorithm"]) for t in table if t["histories"] == 0]
    some = [f"{names.get(t['algorithm'], t['algorithm'])} ({t['histories']} of {t['runs']})" for t in table
            if 0 < t["histories"] < t["runs"]]
    if none:
        lines += ["", f"No history.csv at hand, so the figure shows their final bests only: {', '.join(none)}."]
    if some:
        lines += ["", f"The figure's bands are over the runs whose history.csv is at hand: {', '.join(some)}."]
    lines += _scoring_note(rows)
    return "\n".join(lines) + "\n"


def _scoring_note(rows: list[dict]) -> list[str]:
    """A warning when the runs at hand were scored under different task options or
    physics (their fitnesses then do not compare), and which algorithms were not checked."""
    from evohum.rundir import read_config

    names = labels("label")
    scored: dict[str, set[str]] = {}
    unchecked = set()
    for r in rows:
        run_dir = run_path(r["study"], r["run_dir"])
        try:
            config = read_config(run_dir)["config"]
        except (FileNotFoundError, ValueError):
            unchecked.add(names.get(r["algorithm"], r["algorithm"]))
            continue
        scoring = {k: config.get(k, {}) for k in ("task", "physics")}
        scored.setdefault(names.get(r["algorithm"], r["algorithm"]), set()).add(json.dumps(scoring, sort_keys=True))
    out = []
    if len(set().union(*scored.values())) > 1 if scored else False:
        kinds = "; ".join(f"{a}: " + " | ".join(sorted(v)) for a, v in sorted(scored.items()))
        out += ["", f"**The runs were scored under different task options or physics, so their best fitnesses do "
                f"not compare** ({kinds})."]
    if unchecked:
        out += ["", f"Task options and physics not checked (no config.json at hand): {', '.join(sorted(unchecked))}."]
    return out


def plot_compare(rows: list[dict], path: str | Path, title: str) -> Path | None:
    """Best-so-far (top) and fall rate (bottom) against evaluations: per algorithm the mean
    over its seeds with a 95 % bootstrap band, each seed faintly
    (:func:`evohum.analysis.study.report.draw_course_bands`, as a study's Fig. 5); an
    algorithm whose runs' histories are not at hand is drawn as its final bests at the
    budget (median and quartiles). None when there is nothing to draw."""
    import matplotlib.pyplot as plt

    from evohum.analysis.study.report import course_axes, draw_course_bands, save_course_figure

    names, colors = labels("label"), labels("color")
    fig, top, bottom = course_axes()
    drawn = False
    markers = 0  # algorithms drawn as final bests only: side by side at the budget
    for alg, rs in _by_algorithm(rows).items():
        hs = [read_history(r["history"])[alg] for r in rs if r["history"] is not None]
        if hs:
            draw_course_bands(top, bottom, "evaluations", alg, hs)
        else:  # only the study.csv: the final bests at the budget, median and quartiles
            q = np.percentile([r["best_fitness"] for r in rs], [25, 50, 75])
            at = max(float(r["evaluations"]) for r in rs) * (1 + 0.015 * markers)
            markers += 1
            top.errorbar([at], [q[1]], yerr=[[q[1] - q[0]], [q[2] - q[1]]], fmt="s", color=colors.get(alg),
                         capsize=4, label=f"{names.get(alg, alg)} (final best of {len(rs)} seeds: median, IQR)")
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    return save_course_figure(fig, top, bottom, Path(path), title, "evaluations")


def compare_csv(rows: list[dict]) -> str:
    def cell(v):
        return f"{v:.6g}" if isinstance(v, float) else v

    return csv_text(COMPARE_COLUMNS, ({k: cell(t[k]) for k in COMPARE_COLUMNS} for t in compare_table(rows)))
