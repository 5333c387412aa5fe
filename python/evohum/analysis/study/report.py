"""A study's outputs from its finished runs: study.csv, the Fig. 5 plots with bootstrap
bands, summary.md and summary.json."""


import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from evohum._version import __version__
from evohum.analysis.stats import (
    PairedComparison,
    bootstrap_band,
    format_success,
    paired_comparison,
    success_rate,
)
from evohum.analysis.study.plan import PlannedRun, history_complete
from evohum.analysis.study.spec import StudySpec
from evohum.fileio import (
    atomic_path,
    atomic_write_json,
    atomic_write_text,
    format_float,
)
from evohum.rundir import BEST, CHECKPOINT, HISTORY, read_history
from evohum.search.registry import labels

SUMMARY_FORMAT = "evohum-study-summary-1"
#: boolean metrics that are not success verdicts (when a task names no ``verdicts``)
NOT_VERDICTS = frozenset({"fell", "unstable", "waist_penalty", "jumped"})
CSV_FIELDS = ("variant", "task", "algorithm", "seed", "best_fitness", "fell")
CSV_TAIL = ("evaluations", "fall_rate", "wall_seconds", "run_dir")
LABELS = labels("label")
SHORT = labels("short")
COLORS = labels("color")

# ---------------------------------------------------------------------------------------
# Results


@dataclass
class RunResult:
    """One finished run: per algorithm its best and history."""

    run: PlannedRun
    best: dict  # algorithm -> best.json entry
    history: dict  # algorithm -> {column: array}
    seconds: dict  # algorithm -> search wall time (s), from the checkpoint


def load_result(run: PlannedRun) -> RunResult | None:
    d = run.out
    if not ((d / BEST).exists() and history_complete(d, run.budgets)):
        return None
    from evohum.run.replay import (
        current_metrics,  # replay imports the study's neighbours; import late
    )

    best = current_metrics(d / BEST)  # a verdict added since the run is read as it is now
    history = read_history(d / HISTORY)
    seconds = {}
    try:
        tracks = json.loads((d / CHECKPOINT).read_text())["tracks"]
        seconds = {a: float(t["seconds"]) for a, t in tracks.items()}
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError):
        pass
    if not all(a in best for a in run.algorithms):
        return None
    return RunResult(run, best, history, seconds)


def collect(runs: list[PlannedRun]) -> list[RunResult]:
    """The finished runs' results, in grid order."""
    return [r for r in (load_result(run) for run in runs) if r is not None]


def _mean_fall_rate(h: dict) -> float:
    """Share of a run's evaluations that fell (rows weighted by their evaluations)."""
    w = np.diff(h["evaluations"], prepend=0.0)
    return float(np.sum(h["fall_rate"] * w) / np.sum(w)) if np.sum(w) > 0 else float("nan")


def _task_verdicts(results: list[RunResult], planned: list[PlannedRun]) -> dict[str, tuple[str, ...]]:
    """task name -> its success verdicts: the class's ``verdicts``, else every boolean
    metric of its runs' bests except fell/unstable/waist_penalty (in order of appearance)."""
    out: dict[str, list[str]] = {}
    for run in planned:
        if run.verdicts is not None:
            out.setdefault(run.task_id, list(run.verdicts))
    for res in results:
        if res.run.verdicts is not None:
            continue
        names = out.setdefault(res.run.task_id, [])
        for alg in res.run.algorithms:
            for key, value in res.best[alg].get("metrics", {}).items():
                if isinstance(value, bool) and key not in NOT_VERDICTS and key not in names:
                    names.append(key)
    return {k: tuple(v) for k, v in out.items()}


def _verdict_columns(verdicts: dict[str, tuple[str, ...]]) -> list[str]:
    cols: list[str] = []
    for names in verdicts.values():
        cols += [n for n in names if n not in cols]
    return cols


def verdict_column(name: str) -> str:
    """A verdict's study.csv column: its name, or ``verdict_<name>`` where that is a CSV field's."""
    return f"verdict_{name}" if name in (*CSV_FIELDS, *CSV_TAIL) else name


def _verdict(entry: dict, name: str) -> bool | None:
    value = entry.get("metrics", {}).get(name)
    return value if isinstance(value, bool) else None


def study_csv(results: list[RunResult], planned: list[PlannedRun]) -> str:
    """study.csv's text: one row per run and algorithm, in grid order."""
    verdicts = _task_verdicts(results, planned)
    columns = _verdict_columns(verdicts)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*CSV_FIELDS, *(verdict_column(c) for c in columns), *CSV_TAIL])
    for res in results:
        run = res.run
        for alg in run.algorithms:
            entry = res.best[alg]
            cells = []
            for c in columns:
                v = _verdict(entry, c) if c in verdicts.get(run.task_id, ()) else None
                cells.append("" if v is None else int(v))
            secs = res.seconds.get(alg)
            w.writerow([run.variant, run.task_id, alg, run.seed, format_float(entry["fitness"]), int(bool(entry["fell"])),
                        *cells, int(res.history[alg]["evaluations"][-1]), format_float(_mean_fall_rate(res.history[alg])),
                        "" if secs is None else f"{secs:.2f}", run.rel_dir])
    return buf.getvalue()


def _clean(obj: Any) -> Any:
    """JSON-ready: numpy scalars to Python, NaN and infinities to None."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _quartiles(x: np.ndarray) -> dict:
    if len(x) == 0:
        return {"n": 0, "median": None, "q1": None, "q3": None, "min": None, "max": None, "mean": None}
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return {"n": int(len(x)), "median": float(med), "q1": float(q1), "q3": float(q3), "min": float(np.min(x)),
            "max": float(np.max(x)), "mean": float(np.mean(x))}


def _group_stats(variant: str, task_id: str, results: list[RunResult], algorithms: tuple[str, ...],
                 verdicts: tuple[str, ...]) -> dict:
    by_alg: dict[str, dict] = {}
    per_seed: dict[str, dict[int, dict]] = {}
    for alg in algorithms:
        rows = {}
        for res in results:
            e = res.best[alg]
            rows[res.run.seed] = {"best": float(e["fitness"]), "fell": bool(e["fell"]),
                                  "fall_rate": _mean_fall_rate(res.history[alg]),
                                  **{f"v:{v}": _verdict(e, v) for v in verdicts}}
        per_seed[alg] = rows
        seeds = sorted(rows)
        success = {"stable": success_rate([not rows[s]["fell"] for s in seeds])}
        for v in verdicts:
            success[v] = success_rate([rows[s][f"v:{v}"] for s in seeds if rows[s][f"v:{v}"] is not None])
        by_alg[alg] = {"seeds": seeds, "best_fitness": _quartiles(np.array([rows[s]["best"] for s in seeds])),
                       "mean_fall_rate": _quartiles(np.array([rows[s]["fall_rate"] for s in seeds])),
                       "success": success}
    paired = None
    if len(algorithms) == 2:
        ga, hc = (per_seed[a] for a in algorithms)
        seeds = sorted(set(ga) & set(hc))

        def pair(key: str, **kw) -> PairedComparison:
            return paired_comparison([ga[s][key] for s in seeds], [hc[s][key] for s in seeds], **kw)

        paired = {"seeds": seeds,
                  "best_fitness": pair("best", statistic="median", test="wilcoxon").to_dict(),
                  "mean_fall_rate": pair("fall_rate", statistic="median", test="wilcoxon").to_dict(),
                  "success": {}}
        stable = paired_comparison([float(not ga[s]["fell"]) for s in seeds], [float(not hc[s]["fell"]) for s in seeds],
                                   statistic="mean", test="sign")
        paired["success"]["stable"] = stable.to_dict()
        for v in verdicts:
            both = [s for s in seeds if ga[s][f"v:{v}"] is not None and hc[s][f"v:{v}"] is not None]
            c = paired_comparison([float(ga[s][f"v:{v}"]) for s in both], [float(hc[s][f"v:{v}"]) for s in both],
                                  statistic="mean", test="sign")
            paired["success"][v] = c.to_dict()
    return {"variant": variant, "task": task_id, "algorithms": by_alg, "paired": paired}


def _figure_name(variant: str, task: str) -> str:
    return f"fig5-{variant}-{task}.png"


def course_axes():
    """A Fig. 5 figure: ``(fig, top, bottom)``, best-so-far above the fall rate, one x axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 6.4), sharex=True, height_ratios=(3, 2))
    return fig, top, bottom


def draw_course_bands(top, bottom, x_key: str, alg: str, hs: list[dict]) -> None:
    """One algorithm's histories ``hs`` (history.csv columns) against ``x_key``
    (``generation`` or ``evaluations``): each seed faintly, the mean over seeds with its
    95 % bootstrap band, best-so-far on ``top`` and fall rate (%) on ``bottom``."""
    length = min(len(h[x_key]) for h in hs)
    x = hs[0][x_key][:length]
    c = COLORS.get(alg)
    for ax, key, scale in ((top, "best_so_far", 1.0), (bottom, "fall_rate", 100.0)):
        m = np.stack([h[key][:length] for h in hs]) * scale
        band = bootstrap_band(m)
        for row in m:
            ax.plot(x, row, color=c, lw=0.7, alpha=0.3)
        ax.fill_between(x, band.low, band.high, color=c, alpha=0.22, lw=0)
        label = f"{LABELS.get(alg, alg)} (mean of {len(hs)} seeds, 95 % band)" if ax is top else LABELS.get(alg, alg)
        ax.plot(x, band.center, color=c, lw=2.0, label=label)


def save_course_figure(fig, top, bottom, path: Path, title: str, xlabel: str) -> Path:
    """Label a :func:`course_axes` figure and write it atomically to ``path``."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    top.set_ylabel("best fitness so far")
    top.set_title(title, fontsize=10)
    top.grid(alpha=0.3)
    top.legend(fontsize=7, loc="best")
    bottom.set_ylabel("fall rate (%)")
    bottom.set_ylim(-2, 102)
    bottom.set_xlabel(xlabel)
    bottom.grid(alpha=0.3)
    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return path


def plot_group(path: Path, title: str, histories: dict[str, list[dict]]) -> Path | None:
    """The paper's Fig. 5 over seeds: best-so-far (top) and fall rate (bottom) per
    generation, the mean over seeds with its 95 % bootstrap band and each seed faintly."""
    import matplotlib.pyplot as plt

    fig, top, bottom = course_axes()
    drawn = False
    for alg, hs in histories.items():
        if hs:
            draw_course_bands(top, bottom, "generation", alg, hs)
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    return save_course_figure(fig, top, bottom, path, title,
                              "generation (hill climbing: block of population-size evaluations)")


def _p(p: float | None) -> str:
    if p is None:
        return "–"
    return f"{p:.2g}" if p < 0.001 else f"{p:.3f}"


def _iqr(q: dict, digits: int = 2, scale: float = 1.0) -> str:
    if not q["n"]:
        return "–"
    return f"{q['median'] * scale:.{digits}f} [{q['q1'] * scale:.{digits}f}, {q['q3'] * scale:.{digits}f}]"


def _paired_row(what: str, c: dict, digits: int = 2, scale: float = 1.0, unit: str = "") -> str:
    if not c["n"]:
        return f"| {what} | – | – | {c['test']} | – | 0 |"
    lo, hi = c["ci"]
    return (f"| {what} | {c['effect'] * scale:+.{digits}f}{unit} | [{lo * scale:+.{digits}f}, {hi * scale:+.{digits}f}]{unit} "
            f"| {c['test']} | {_p(c['p_value'])} | {c['n']} |")


def summary_markdown(summary: dict) -> str:
    spec = summary["spec"]
    runs = summary["runs"]
    lines = [f"# Study: {spec['name']}", ""]
    if spec.get("description"):
        lines += [spec["description"], ""]
    budget = []
    for key in ("population", "generations"):
        budget.append(f"{key} {spec[key]}" if key in spec else f"{key}: the configuration's")
    lines += [
        f"Tasks {', '.join(summary['task_ids'])}; algorithms {', '.join(LABELS[a] for a in spec['algorithms'])}; "
        f"seeds {_seed_text(spec['seeds'])}; {', '.join(budget)}; variants {', '.join(spec['variants'])}.",
        f"{runs['finished']} of {runs['planned']} runs finished" + (f"; failed: {', '.join(runs['failed'])}" if runs["failed"] else "")
        + (f"; not finished: {', '.join(runs['missing'])}" if runs["missing"] else "") + ".",
        "Written by `python -m evohum.study` (evohum " + summary["evohum"] + "); the statistics are described in "
        "docs/study.md. Runs are in `runs/<variant>/<task id>-seed<seed>/`, one row per run and algorithm in `study.csv`.",
        "",
    ]
    both = len(spec["algorithms"]) == 2
    lines += ["## Overview", ""]
    head = ["variant", "task"]
    for a in spec["algorithms"]:
        head += [f"{SHORT[a]} best fitness, median [IQR]", f"{SHORT[a]} success"]
    if both:
        head += ["GA − HC best fitness (median diff.)", "p"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in summary["groups"]:
        row = [g["variant"], g["task"]]
        verdicts = g["verdicts"]
        for a in spec["algorithms"]:
            s = g["algorithms"][a]
            row.append(_iqr(s["best_fitness"]))
            row.append("; ".join(f"{v} {format_success(s['success'][v])}" for v in verdicts) or
                       f"stable {format_success(s['success']['stable'])}")
        if both:
            c = g["paired"]["best_fitness"]
            row += [f"{c['effect']:+.2f}" if c["n"] else "–", _p(c["p_value"])]
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    for g in summary["groups"]:
        lines += [f"## {g['variant']} / {g['task']}", ""]
        if g.get("figure"):
            lines += [f"![Fig. 5 of {g['variant']} / {g['task']}]({g['figure']})", ""]
        cols = ["algorithm", "seeds", "best fitness, median [IQR]", "mean fall rate, median [IQR]",
                "best is stable (95 % Wilson)", *[f"{v} (95 % Wilson)" for v in g["verdicts"]]]
        lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for a in spec["algorithms"]:
            s = g["algorithms"][a]
            cells = [LABELS[a], str(s["best_fitness"]["n"]), _iqr(s["best_fitness"]),
                     (_iqr(s["mean_fall_rate"], 0, 100.0) + " %") if s["mean_fall_rate"]["n"] else "–",
                     format_success(s["success"]["stable"]), *[format_success(s["success"][v]) for v in g["verdicts"]]]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        if g["paired"] is not None:
            p = g["paired"]
            lines += [f"Paired, GA − hill climbing over the {len(p['seeds'])} seeds both finished "
                      f"(effect: median of the paired differences for scores, difference of the success rates for "
                      f"verdicts; 95 % bootstrap interval):", "",
                      "| quantity | effect | 95 % CI | test | p | pairs |", "|---|---|---|---|---|---|",
                      _paired_row("best fitness", p["best_fitness"]),
                      _paired_row("mean fall rate", p["mean_fall_rate"], 1, 100.0, " pp"),
                      _paired_row("best is stable", p["success"]["stable"], 0, 100.0, " pp")]
            lines += [_paired_row(v, p["success"][v], 0, 100.0, " pp") for v in g["verdicts"]]
            lines.append("")
    lines += ["## Spec", "", "```json", json.dumps(spec, indent=2), "```", ""]
    return "\n".join(lines)


def _seed_text(seeds: list[int]) -> str:
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 2:
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def summarise(spec: StudySpec, planned: list[PlannedRun], results: list[RunResult],
              failures: dict[str, str] | None = None) -> dict:
    """summary.json's content (and what summary.md shows)."""
    failures = failures or {}
    verdicts = _task_verdicts(results, planned)
    finished = {r.run.rel_dir for r in results}
    groups = []
    order = []
    for run in planned:
        key = (run.variant, run.task_id)
        if key not in order:
            order.append(key)
    for variant, task in order:
        rs = [r for r in results if r.run.variant == variant and r.run.task_id == task]
        g = _group_stats(variant, task, rs, spec.algorithms, verdicts.get(task, ()))
        g["verdicts"] = list(verdicts.get(task, ()))
        g["figure"] = _figure_name(variant, task) if rs else None
        groups.append(g)
    task_ids = []
    for run in planned:
        if run.task_id not in task_ids:
            task_ids.append(run.task_id)
    return _clean({
        "format": SUMMARY_FORMAT, "evohum": __version__, "spec": spec.to_dict(), "task_ids": task_ids,
        "runs": {"planned": len(planned), "finished": len(results), "failed": sorted(failures),
                 "missing": [r.rel_dir for r in planned if r.rel_dir not in finished and r.rel_dir not in failures]},
        "groups": groups,
    })


def write_outputs(out: str | Path, spec: StudySpec, planned: list[PlannedRun],
                  failures: dict[str, str] | None = None) -> list[str]:
    """study.csv, the Fig. 5 plots, summary.json and summary.md from the finished runs."""
    out = Path(out)
    results = collect(planned)
    atomic_write_text(out / "study.csv", study_csv(results, planned))
    summary = summarise(spec, planned, results, failures)
    written = ["study.csv"]
    for g in summary["groups"]:
        rs = [r for r in results if r.run.variant == g["variant"] and r.run.task_id == g["task"]]
        if not rs:
            continue
        title = f"{g['task']}, variant {g['variant']}: mean over seeds, 95 % bootstrap band"
        histories = {a: [r.history[a] for r in rs] for a in spec.algorithms}
        if plot_group(out / g["figure"], title, histories) is None:
            g["figure"] = None
        else:
            written.append(g["figure"])
    atomic_write_json(out / "summary.json", summary)
    atomic_write_text(out / "summary.md", summary_markdown(summary))
    return [*written, "summary.json", "summary.md"]
