"""How strong must the motors be? A behaviour's success rate against the motors' effort
scale, over several studies (study V3-E): ``evohum effort-scales STUDY... --out DIR``.

Each study directory (``python -m evohum.study``, finished or not: finished runs count)
contributes one row per variant and task: the effort scale its runs' physics record
(``physics.effort_scale`` as the run resolved it; 1, the HOAP-1's own motors, unless set), and for the chosen
algorithm (the GA by default) over its seeds the task's behaviour verdict (the
handstand's ``handstand``, the limbo's ``limbo_posture``, the kick's ``kick``; a best that
fell never counts) with its 95 % Wilson interval, the torque-feasible share, and the
median best fitness with its bootstrap interval. Rows are sorted by scale.

The rule of study V3-E (docs/research/reproduction.md): the answer is the smallest scale
whose verdict holds in at least ``--at-least`` (8) of 10 seeds. A row of other than 10
seeds needs the same share (``at_least / 10``). Only rows whose study has finished every
seed it plans count towards the answer (the others are shown as provisional), and a
scale measured more than once (in several studies or variants) counts only if every
measurement meets the rule.

With ``--exact`` each best is also replayed in the exact capped solution (the same
scaled motors, no welds: ``effort_weld = "never"``) and the verdict counted there too: the
v3 servos' welds within effort flip a few verdicts of evolved genomes (BENCHMARKS.md,
"The lever on genomes evolved under v3"), and the amendment to V3-E asks whether a
scale's answer rests on them. A scale whose rule holds only with the welds is named.

Writes ``effort.csv`` (one row per study, variant and task), ``effort.md`` (the table and
the answer) and ``effort.png`` (success rate with its interval against the scale, and
the median best fitness) into ``--out``.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from evohum.analysis.claims import BEHAVIOUR_VERDICTS, exact_replay, held
from evohum.analysis.stats import bootstrap_ci, format_success, success_rate
from evohum.fileio import atomic_path, atomic_write_text
from evohum.run.experiment import saved_config
from evohum.rundir import BEST
from evohum.search.registry import GA, HC, labels
from evohum.tasks import parse_task_id

__all__ = ["rows", "smallest_sufficient", "markdown", "write"]


def _effort_scale(run_dir: Path) -> float:
    """The effort scale of a run's physics: its config.json resolved as the run was
    (:func:`evohum.run.experiment.saved_config`: a scale left out is its task's)."""
    return float(saved_config(run_dir)["physics"].effort_scale)


def rows(studies: list[str | Path], algorithm: str = GA, exact: bool = False, echo=None) -> list[dict]:
    """One dict per (study, variant, task) with finished runs of ``algorithm``, sorted
    by effort scale: ``study``, ``variant``, ``task``, ``effort_scale``, ``seeds``,
    ``verdict`` (its name), ``success`` and ``torque_feasible`` (:func:`success_rate`
    dicts), ``fitness_median`` and ``fitness_ci95``; with ``exact``, also ``exact``
    (the verdict's :func:`success_rate` in the exact capped solution, :func:`exact_replay`).
    ``echo``: a progress line per exact replay."""
    from evohum.analysis.study import collect, load_study, plan_study

    out = []
    for study in map(Path, studies):
        spec = load_study(study)
        groups: dict[tuple[str, str], list] = {}
        for r in collect(plan_study(spec, study)):
            if algorithm in r.best:
                groups.setdefault((r.run.job.variant, r.run.task_id), []).append(r)
        for (variant, task_id), results in groups.items():
            results.sort(key=lambda r: r.run.job.seed)
            scales = {_effort_scale(r.run.out) for r in results}
            if len(scales) != 1:
                raise ValueError(f"{study}: the runs of {variant}/{task_id} have different effort scales {sorted(scales)}")
            verdict = BEHAVIOUR_VERDICTS.get(parse_task_id(task_id)[0])
            if verdict is None:
                raise ValueError(f"{study}: {task_id} has no behaviour verdict to count (known: {', '.join(BEHAVIOUR_VERDICTS)})")
            bests = [r.best[algorithm] for r in results]
            fitness = [float(b["fitness"]) for b in bests]
            out.append({
                "study": spec.name, "variant": variant, "task": task_id, "effort_scale": scales.pop(),
                "seeds": [r.run.job.seed for r in results], "planned_seeds": len(spec.seeds), "verdict": verdict,
                "success": success_rate(held(b, verdict) for b in bests),
                "torque_feasible": success_rate(bool(b["metrics"].get("torque_feasible")) for b in bests),
                "fitness_median": float(np.median(fitness)),
                "fitness_ci95": [float(x) for x in bootstrap_ci(fitness, np.median)],
            })
            if exact:
                replays = []
                for r in results:
                    replays.append(exact_replay(r.run.out / BEST, algorithm, verdict))
                    if echo:
                        echo(f"  exact solution: {variant}/{task_id} seed {r.run.job.seed}: "
                             f"{verdict} {replays[-1]['verdict']}, F = {replays[-1]['fitness']:.2f}")
                out[-1]["exact"] = success_rate(x["verdict"] for x in replays)
    return sorted(out, key=lambda r: (r["task"], r["effort_scale"], r["study"], r["variant"]))


def _complete(row: dict) -> bool:
    return len(row["seeds"]) >= row.get("planned_seeds", len(row["seeds"]))


def _meets(s: dict, at_least: int) -> bool:
    """Does a :func:`success_rate` reach ``at_least`` of 10 (as a share)?"""
    return bool(s["n"]) and s["k"] * 10 >= at_least * s["n"]


def smallest_sufficient(table: list[dict], at_least: int = 8) -> dict | None:
    """The row of the smallest scale whose verdict holds in at least ``at_least`` of 10
    seeds (the share ``at_least / 10`` for another number of seeds) in every finished
    measurement at that scale; rows of unfinished studies do not count. None if no
    scale does."""
    done = [r for r in table if _complete(r)]
    for scale in sorted({r["effort_scale"] for r in done}):
        at_scale = [r for r in done if r["effort_scale"] == scale]
        if all(_meets(r["success"], at_least) for r in at_scale):
            return at_scale[0]
    return None


def markdown(table: list[dict], algorithm: str = GA, at_least: int = 8) -> str:
    """The table and, per task, the smallest sufficient scale, as markdown."""
    exact = any("exact" in r for r in table)
    lines = [f"# Success against the motors' effort scale ({algorithm})", "",
             "| task | effort scale | study / variant | seeds | verdict, 95 % Wilson | torque feasible | "
             + ("verdict in the exact capped solution | " if exact else "")
             + "best fitness, median [95 % bootstrap] |", "|---|---|---|---|---|---|---|" + ("---|" if exact else "")]
    for r in table:
        seeds = str(len(r["seeds"])) if _complete(r) else f"{len(r['seeds'])} of {r['planned_seeds']} (provisional)"
        exact_cell = (f"{format_success(r['exact'])} | " if "exact" in r else "- | ") if exact else ""
        lines.append(f"| {r['task']} | x{r['effort_scale']:g} | {r['study']} / {r['variant']} | {seeds} | "
                     f"{r['verdict']} {format_success(r['success'])} | {format_success(r['torque_feasible'])} | "
                     f"{exact_cell}{r['fitness_median']:.2f} [{r['fitness_ci95'][0]:.2f}, {r['fitness_ci95'][1]:.2f}] |")
    lines.append("")
    for task in sorted({r["task"] for r in table}):
        of_task = [r for r in table if r["task"] == task]
        answer = smallest_sufficient(of_task, at_least)
        scales = ", ".join(f"x{r['effort_scale']:g}" + ("" if _complete(r) else " (provisional)") for r in of_task)
        if answer is None:
            lines.append(f"- {task}: no scale measured to the end ({scales}) gives the verdict in at least "
                         f"{at_least} of 10 seeds.")
        else:
            lines.append(f"- {task}: the smallest measured scale with the verdict in at least {at_least} of 10 seeds is "
                         f"**x{answer['effort_scale']:g}** ({format_success(answer['success'])}; measured: {scales}).")
            at_scale = [r for r in of_task if _complete(r) and r["effort_scale"] == answer["effort_scale"]]
            if any("exact" in r for r in at_scale):
                if all("exact" in r and _meets(r["exact"], at_least) for r in at_scale):
                    lines.append(f"  It holds in the exact capped solution too "
                                 f"({', '.join(format_success(r['exact']) for r in at_scale if 'exact' in r)}).")
                else:
                    lines.append(f"  **It rests on the welds within effort**: replayed in the exact capped solution, "
                                 f"{', '.join(format_success(r['exact']) for r in at_scale if 'exact' in r)} "
                                 f"(fewer than {at_least} of 10, or not replayed).")
    return "\n".join(lines) + "\n"


def _csv(table: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["task", "effort_scale", "study", "variant", "seeds", "verdict", "k", "n", "wilson_lo", "wilson_hi",
                "torque_feasible_k", "exact_k", "fitness_median", "fitness_ci_lo", "fitness_ci_hi"])
    for r in table:
        s = r["success"]
        w.writerow([r["task"], f"{r['effort_scale']:g}", r["study"], r["variant"], " ".join(map(str, r["seeds"])),
                    r["verdict"], s["k"], s["n"], f"{s['wilson95'][0]:.4f}", f"{s['wilson95'][1]:.4f}",
                    r["torque_feasible"]["k"], r["exact"]["k"] if "exact" in r else "", f"{r['fitness_median']:.4f}", f"{r['fitness_ci95'][0]:.4f}",
                    f"{r['fitness_ci95'][1]:.4f}"])
    return buf.getvalue()


def _plot(table: list[dict], path: Path, algorithm: str, at_least: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for task in sorted({r["task"] for r in table}):
        of_task = [r for r in table if r["task"] == task]
        x = np.array([r["effort_scale"] for r in of_task])
        rate = np.array([r["success"]["rate"] for r in of_task])
        lo = np.array([r["success"]["wilson95"][0] for r in of_task])
        hi = np.array([r["success"]["wilson95"][1] for r in of_task])
        line = ax.errorbar(x, 100 * rate, yerr=[100 * (rate - lo), 100 * (hi - rate)], marker="o", capsize=4,
                           label=task)
        with_exact = [r for r in of_task if "exact" in r]
        if with_exact:  # the same bests replayed with no welds: hollow markers beside the dots
            ax.plot([r["effort_scale"] + 0.04 for r in with_exact], [100 * r["exact"]["rate"] for r in with_exact],
                    linestyle="none", marker="o", markerfacecolor="none", color=line[0].get_color(),
                    label=f"{task}, exact capped solution")
        med = np.array([r["fitness_median"] for r in of_task])
        ci = np.array([r["fitness_ci95"] for r in of_task])
        bx.errorbar(x, med, yerr=[med - ci[:, 0], ci[:, 1] - med], marker="o", capsize=4, label=task)
    ax.axhline(10 * at_least, color="grey", linestyle="--", linewidth=1, label=f"{at_least} of 10")
    label = {HC: "hill-climbing"}.get(algorithm, labels("short").get(algorithm, algorithm))
    ax.set(xlabel="effort scale (x the HOAP-1's motors)", ylabel=f"{label} bests with the verdict (%)",
           ylim=(-5, 105), title="success, 95 % Wilson")
    top = max(r["fitness_ci95"][1] for r in table)
    bx.set(xlabel="effort scale (x the HOAP-1's motors)", ylabel="best fitness", ylim=(0, 1.15 * top if top > 0 else 1),
           title="median best, 95 % bootstrap")
    scales = sorted({r["effort_scale"] for r in table})
    for a in (ax, bx):
        a.set_xticks(scales, [f"x{x:g}" for x in scales])
        a.set_xlim(min(scales) - 0.25, max(scales) + 0.25)
        a.ticklabel_format(axis="y", useOffset=False)
        a.legend(loc="best", fontsize=8)
        a.grid(alpha=0.3)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def write(studies: list[str | Path], out: str | Path, algorithm: str = GA, at_least: int = 8,
          exact: bool = False, echo=None) -> dict:
    """Write effort.csv, effort.md and effort.png into ``out``; returns the rows and the
    answer per task. ``exact``: also replay every best in the exact capped solution."""
    table = rows(studies, algorithm, exact=exact, echo=echo)
    if not table:
        raise ValueError(f"no finished {algorithm} run in {', '.join(map(str, studies))}")
    out = Path(out)
    atomic_write_text(out / "effort.csv", _csv(table))
    atomic_write_text(out / "effort.md", markdown(table, algorithm, at_least))
    _plot(table, out / "effort.png", algorithm, at_least)
    answers = {task: smallest_sufficient([r for r in table if r["task"] == task], at_least)
               for task in sorted({r["task"] for r in table})}
    return {"rows": table, "smallest_sufficient": {t: (a["effort_scale"] if a else None) for t, a in answers.items()}}
