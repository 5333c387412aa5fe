"""Robustness report: ``python -m evohum.robustness FILE``.

FILE is a run's ``best.json`` or a genome file from ``examples/``. Each genome is
replayed open loop, as its file records it (task, physics, engine), in the nominal
world, in K perturbed worlds (:mod:`evohum.physics.perturb`: link masses and centres of mass,
floor friction, servo gains in pd mode, the start pose, reference timing; seeded, so
the report is reproducible) and in the other engine (MuJoCo for ODE, ODE for MuJoCo).

In every world the final pose is held ``--hold`` seconds after the motion (a task's own
hold counts), as ``python -m evohum.replay`` checks. The report gives per genome:

- the survival rate: the share of perturbed worlds in which it stays up (stable, not
  fallen) through the episode and the hold;
- the task's success rate: the share in which each of its verdicts holds (such as
  ``handstand`` or ``clears_bar``) and the genome stays up;
- the fitness distribution and the worst case (the world and its perturbation sizes);
- the nominal and the other engine's fitness and whether they stay up;
- a verdict: ``robust`` when it stays up in the nominal world and in at least 90 % of
  the perturbed worlds, ``fragile`` otherwise.

It prints a table, and writes ``robustness.json`` and ``robustness.png`` (fitness
against each perturbation's size) into ``--out`` (default ``robustness-<file stem>``).
docs/guide/robustness.md describes the perturbations and the choices made.
"""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from evohum.fileio import atomic_write_json, csv_text
from evohum.physics.engines import EngineUnavailable, other_engine
from evohum.physics.model import Model, load_model
from evohum.physics.perturb import RANGES, UNITS, World, default_kinds, draw
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.run.replay import open_best
from evohum.run.results import versions_json
from evohum.rundir import BEST
from evohum.tasks.base import torque_feasible

__all__ = ["ROBUST_SURVIVAL", "assess_worlds", "replay_worlds", "hold_steps", "primary_verdict", "FORMAT", "robustness", "sendable", "format_report", "plot_report", "study_report_name",
           "study_robustness", "study_robustness_markdown", "study_row", "other_replayed", "report_rows_csv"]

FORMAT = "evohum-robustness-1"
#: The survival rate a genome needs (with the nominal world) to be called robust: the
#: issue's target for behaviours worth sending to a robot.
ROBUST_SURVIVAL = 0.9


def assess_worlds(sim: Simulator, hold_sim: Simulator | None, task, model: Model, genome: np.ndarray,
            worlds: list[World | None], extra_steps: int) -> list[dict]:
    """Per world: fitness, fell (in the episode), survived (stable through the episode
    and the hold) and the task's verdicts (each true only when it also survived)."""
    result = sim.run_genomes(np.stack([genome] * len(worlds)), worlds=worlds)
    scores = task.evaluate(result, model)
    survived = ~np.asarray(scores.fell, dtype=bool)
    if extra_steps > 0 and survived.any():
        idx = np.flatnonzero(survived)
        refs = sim.reference(genome)
        held = np.concatenate([refs, np.repeat(refs[-1:], extra_steps, axis=0)])
        after = hold_sim.run_references(np.stack([held] * len(idx)), worlds=[worlds[i] for i in idx])
        survived[idx] &= ~(after.fell | after.unstable)
    out = []
    for e in range(len(worlds)):
        m = scores.metrics[e]
        # A verdict counts only for a genome that also stays up through the hold.
        out.append({"fitness": float(scores.fitness[e]), "fell": bool(scores.fell[e]), "survived": bool(survived[e]),
                    **{v: bool(m.get(v, False)) and bool(survived[e]) for v in task.verdicts},
                    # the motion asked no joint for more than its effort (the model's, unperturbed)
                    "torque_feasible": torque_feasible(result.servo, m["torque"])})
    return out


def hold_steps(task, physics, hold_seconds: float) -> int:
    """Steps to hold the final pose after the motion, beyond the task's own hold, so that
    it is held ``hold_seconds`` in all (0 when the task's hold is as long)."""
    return max(0, int(round((hold_seconds - task.hold_seconds()) / physics.dt)))


def replay_worlds(scenario: Scenario, task, model: Model, genomes: dict[str, np.ndarray],
                  worlds: list[World | None], extra_steps: int, workers: int | None = None) -> dict[str, list[dict]]:
    """Each genome of ``genomes`` (by name) in every world of ``worlds`` of ``scenario``'s
    engine (None: its nominal world), the final pose then held ``extra_steps`` more:
    :func:`assess_worlds`' entries per genome."""
    holding = scenario.replace(spec=replace(scenario.spec, stop_at_fall=True))
    with Simulator(scenario, workers=workers) as sim, \
            Simulator(holding, workers=1 if extra_steps == 0 else workers) as hold_sim:
        return {name: assess_worlds(sim, hold_sim, task, model, genome, worlds, extra_steps)
                for name, genome in genomes.items()}


def _stored_nominal(best: dict, name: str) -> float | None:
    """The fitness the file holds for the nominal world (a robust run stores the mean
    over its worlds as the fitness, and the nominal one in its metrics)."""
    entry = best["algorithms"][name]
    if best.get("robust"):
        return (entry.get("metrics") or {}).get("robust", {}).get("fitness_nominal")
    return entry.get("fitness")


def _stats(values: np.ndarray) -> dict:
    q = np.percentile(values, [5, 25, 50, 75, 95])
    return {"mean": float(values.mean()), "min": float(values.min()), "p5": float(q[0]), "p25": float(q[1]),
            "median": float(q[2]), "p75": float(q[3]), "p95": float(q[4]), "max": float(values.max())}


def robustness(path: str | Path, *, worlds: int = 20, seed: int = 0, kinds=None, full_range: bool = False,
               hold_seconds: float = 5.0, other: bool = True, algorithms: list[str] | None = None,
               workers: int | None = None, model: Model | str | Path | None = None,
               task_file: str | Path | None = None, other_worlds: bool = False) -> dict:
    """The robustness report of the genomes of a best.json (the content of
    robustness.json). ``worlds``: perturbed worlds per genome, world k drawn from
    ``[seed, k]`` (the same worlds for every genome of the file). ``kinds``: what is
    perturbed (None: :func:`evohum.physics.perturb.default_kinds`, the props too for a
    task that has them). ``full_range``: every world at the full range of every kind (default:
    a size in [0, 1] of the range per world and kind). ``hold_seconds``: how long the
    final pose must hold after the motion. ``other``: also replay in the other engine;
    when the search scored in that engine's nominal world (task option ``robust_engines``),
    that replay is no longer held out, so the perturbed worlds are run in it too and
    each genome gets ``other_engine_worlds`` and ``sendable_held_out`` (sendable, and the
    behaviour in at least 90 % of those worlds). ``other_worlds``: run them there in any
    case (a stricter check, for a best chosen in that engine's validation worlds)."""
    if worlds < 1:
        raise ValueError(f"worlds should be >= 1, got {worlds}")
    if hold_seconds < 0:
        raise ValueError(f"hold_seconds should be >= 0, got {hold_seconds}")
    opened = open_best(path, task_file, algorithms)
    # judged by the task's own rule, without the search's margins (Task.judged)
    task, physics = opened.task.judged(), opened.physics
    model = model if isinstance(model, Model) else load_model(model)
    scenario = Scenario.of_task(model, task, physics)
    spec = scenario.spec
    extra = hold_steps(task, physics, hold_seconds)
    names = algorithms or opened.algorithms
    kinds = default_kinds(spec) if kinds is None else kinds
    drawn = [draw([seed, k], model, spec, physics, kinds, full_range=full_range) for k in range(worlds)]
    used = list(drawn[0].kinds)
    report = {
        "format": FORMAT, "file": str(path), "task": task.id, "physics": physics.to_dict(),
        "engine": physics.engine, "versions": versions_json(physics),
        "worlds": worlds, "seed": seed, "kinds": used, "full_range": full_range,
        "ranges": {k: RANGES[k] for k in used}, "hold_seconds": hold_seconds,
        "robust_survival": ROBUST_SURVIVAL, "algorithms": {},
    }
    genomes = {name: opened.genome(name) for name in names}
    runs: dict[str, dict] = {}
    for name, assessed in replay_worlds(scenario, task, model, genomes, [None, *drawn], extra, workers).items():
        runs[name] = {"worlds": assessed}
    if other:
        other_physics = replace(physics, engine=other_engine(physics.engine))
        seen = other_physics.engine in opened.task.robust_scoring().engines
        if seen:
            report["other_engine_seen_by_search"] = True
        seen = seen or other_worlds
        try:
            # a search that scored in the other engine has seen its nominal world:
            # the report's perturbed worlds are then run there too, held out
            replayed = replay_worlds(scenario.replace(physics=other_physics), task, model, genomes,
                                     [None, *drawn] if seen else [None], extra, workers=1)
            for name, assessed in replayed.items():
                runs[name]["other"] = {"engine": other_physics.engine, **assessed[0]}
                if seen:
                    runs[name]["other_worlds"] = assessed[1:]
            report["versions"].update(versions_json(other_physics))
        except EngineUnavailable as e:
            for name in genomes:
                runs[name]["other"] = {"engine": other_physics.engine, "skipped": str(e)}
    primary = task.verdicts[0] if task.verdicts else "survived"
    for name, run in runs.items():
        report["algorithms"][name] = _summary(run, drawn, primary, task.verdicts, _stored_nominal(opened.best, name))
    return report


def _summary(run: dict, drawn: list, primary: str, verdicts, stored) -> dict:
    """One genome's entry of a report from its assessed worlds (``run``: ``worlds``, the
    nominal first, ``other``, and ``other_worlds`` when the search saw that engine)."""
    nominal, perturbed = run["worlds"][0], run["worlds"][1:]
    fitness = np.array([w["fitness"] for w in perturbed])
    survived = np.array([w["survived"] for w in perturbed])
    worst = int(np.argmin(fitness))
    survival = float(survived.mean())
    a = {
        "stored_fitness": stored,
        "nominal": nominal,
        "survival_rate": survival,
        "success_rates": {v: float(np.mean([w[v] for w in perturbed])) for v in verdicts},
        "fitness": _stats(fitness),
        "worst": {"world": worst, **perturbed[worst], **drawn[worst].to_json()},
        "other_engine": run.get("other"),
        "verdict": "robust" if nominal["survived"] and survival >= ROBUST_SURVIVAL else "fragile",
        "worlds": [{**w, **d.to_json()} for w, d in zip(perturbed, drawn)],
    }
    a["sendable"] = sendable(*_behaviour(a, primary), torque_feasible=nominal["torque_feasible"])
    if "other_worlds" in run:  # the other engine's held-out worlds, and sendable counted on them
        held = float(np.mean([w[primary] for w in run["other_worlds"]]))  # primary: a verdict, or "survived"
        a["other_engine_worlds"] = {"success_rate": held,
                                    "survival_rate": float(np.mean([w["survived"] for w in run["other_worlds"]]))}
        a["sendable_held_out"] = bool(a["sendable"] and held >= ROBUST_SURVIVAL)
    return a


def _behaviour(entry: dict, verdict: str) -> tuple[bool, bool | None, float]:
    """Whether one genome's behaviour (``verdict``, or ``"survived"``) holds: in the
    nominal world, in the other engine (None when it was not replayed), and the share
    of the perturbed worlds in which it does."""
    nominal, other = entry["nominal"], entry.get("other_engine")
    in_other = None if other is None or "skipped" in other else bool(other.get(verdict, other.get("survived", False)))
    return (bool(nominal.get(verdict, nominal["survived"])), in_other,
            entry["success_rates"].get(verdict, entry["survival_rate"]))


def sendable(nominal_verdict: bool, other_verdict: bool | None, success_rate: float, *,
             torque_feasible: bool | None) -> bool:
    """Whether one genome can be sent to the robot: its behaviour (the task's first
    verdict, or staying up for a task without one) holds nominally, in the other engine
    and in at least 90 % of the perturbed worlds, and its nominal motion asks no joint
    for more than its effort at any step (``torque_feasible``). Without the other
    engine's replay (``other_verdict`` None) or the torque check (None: a report made
    before evohum 0.3.0) it is not shown, so not sendable."""
    return bool(nominal_verdict and other_verdict and success_rate >= ROBUST_SURVIVAL and torque_feasible)


def _describe_kinds(report: dict) -> str:
    parts = []
    for k in report["kinds"]:
        label, unit, factor = UNITS[k]
        if k == "friction":
            lo, hi = report["ranges"][k]
            parts.append(f"{label} {lo:g}-{hi:g}")
        else:
            parts.append(f"{label} {unit.split(' ')[0]}{factor:g} {' '.join(unit.split(' ')[1:])}".rstrip())
    return ", ".join(parts)


def format_report(report: dict) -> str:
    """The report as the terminal shows it."""
    physics = report["physics"]
    lines = [f"robustness of {report['file']}: {report['task']}, {physics['servo']} servos, "
             f"{report['engine']} engine, dt {physics['dt'] * 1e3:g} ms",
             f"{report['worlds']} perturbed worlds (seed {report['seed']}; "
             f"{'every kind at its full range' if report['full_range'] else 'sizes spread over the ranges'}): "
             f"{_describe_kinds(report)}; the final pose held {report['hold_seconds']:g} s after the motion"]
    verdicts = list(next(iter(report["algorithms"].values()))["success_rates"])
    other = next(iter(report["algorithms"].values()))["other_engine"]
    head = ["algorithm", "verdict", "nominal", "survival"] + verdicts + ["fitness median [min, max]", "worst world"]
    if other is not None:
        head.append(f"in {other['engine']}")
    head += ["torques", "sendable"]
    rows = [head]
    for name, a in report["algorithms"].items():
        n, f, w = a["nominal"], a["fitness"], a["worst"]
        stays = "stays up" if n["survived"] else ("fell" if n["fell"] else "not held")
        row = [name, a["verdict"], f"{n['fitness']:.2f} {stays}", f"{100 * a['survival_rate']:.0f} %"]
        row += [f"{100 * a['success_rates'][v]:.0f} %" for v in verdicts]
        row += [f"{f['median']:.2f} [{f['min']:.2f}, {f['max']:.2f}]",
                f"#{w['world']}: {w['fitness']:.2f}{'' if w['survived'] else (' fell' if w['fell'] else ' not held')}"]
        o = a["other_engine"]
        if o is not None:
            row.append("skipped" if "skipped" in o else
                       f"{o['fitness']:.2f} {'stays up' if o['survived'] else ('fell' if o['fell'] else 'not held')}"
                       + (f", {verdicts[0]}" if verdicts and "skipped" not in o and o.get(verdicts[0]) else ""))
        row.append({True: "within efforts", False: "over efforts"}.get(n.get("torque_feasible"), "not checked"))
        row.append("yes" if a.get("sendable") else "no")
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines += ["  ".join(c.ljust(wd) for c, wd in zip(r, widths)).rstrip() for r in rows]
    if other is not None and "skipped" in other:
        lines.append(f"(the {other['engine']} replay was skipped: {other['skipped']})")
    if report.get("other_engine_seen_by_search"):
        lines.append(f"the search scored in {other['engine']}'s nominal world, so its replay there is not held out; "
                     f"in the {report['worlds']} perturbed worlds run in {other['engine']} too:")
    elif any("other_engine_worlds" in a for a in report["algorithms"].values()):
        lines.append(f"in the {report['worlds']} perturbed worlds run in {other['engine']} too:")
    if any("other_engine_worlds" in a for a in report["algorithms"].values()):
        for name, a in report["algorithms"].items():
            held = a.get("other_engine_worlds")
            if held is not None:
                lines.append(f"  {name}: the behaviour in {100 * held['success_rate']:.0f} % of them; sendable on "
                             f"held-out worlds: {'yes' if a['sendable_held_out'] else 'no'}")
    for name, a in report["algorithms"].items():
        if a["stored_fitness"] is not None and a["stored_fitness"] != a["nominal"]["fitness"]:
            lines.append(f"note: {name}'s nominal fitness {a['nominal']['fitness']!r} is not the stored "
                         f"{a['stored_fitness']!r} (python -m evohum.replay names what differs)")
    return "\n".join(lines)


def plot_report(report: dict, path: str | Path) -> Path:
    """robustness.png: per perturbation kind, each world's fitness against its size;
    a filled marker stays up, a cross falls or does not hold; dashed: the nominal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = report["kinds"]
    cols = min(3, len(kinds))
    rows = (len(kinds) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows), squeeze=False, sharey=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, kind in enumerate(kinds):
        ax = axes[i // cols][i % cols]
        label, unit, _ = UNITS[kind]
        for c, (name, a) in enumerate(report["algorithms"].items()):
            colour = colours[c % len(colours)]
            x = np.array([w["sizes"][kind] for w in a["worlds"]])
            y = np.array([w["fitness"] for w in a["worlds"]])
            up = np.array([w["survived"] for w in a["worlds"]])
            ax.scatter(x[up], y[up], color=colour, s=18, label=f"{name}: stays up" if i == 0 else None)
            ax.scatter(x[~up], y[~up], color=colour, marker="x", s=22,
                       label=f"{name}: falls or not held" if i == 0 else None)
            ax.axhline(a["nominal"]["fitness"], color=colour, ls="--", lw=0.8)
        ax.set_xlabel(f"{label} ({unit})")
        if i % cols == 0:
            ax.set_ylabel("fitness")
        ax.grid(alpha=0.3)
    for j in range(len(kinds), rows * cols):
        axes[j // cols][j % cols].axis("off")
    fig.legend(loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(f"{report['task']} ({Path(report['file']).name}): fitness in {report['worlds']} perturbed worlds "
                 f"(dashed: nominal)", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- a whole study --------------------------------------------------------------------

#: The columns of a study's robustness.csv, one row per run and algorithm.
STUDY_COLUMNS = ("variant", "task", "algorithm", "seed", "nominal_fitness", "nominal_verdict", "nominal_survived",
                 "survival_rate", "success_rate", "other_engine", "other_survived", "other_verdict", "robust",
                 "stays_up", "torque_feasible", "sendable")


#: The columns added when a run's search scored in the other engine (``robust_engines``):
#: the behaviour's share of the perturbed worlds run in that engine, and sendable on them.
HELD_OUT_COLUMNS = ("other_worlds_success_rate", "sendable_held_out")


def study_report_name(seed: int) -> str:
    """The stem of a study's robustness files for worlds of ``seed``: ``robustness``
    (the report's default worlds, seed 0) or ``robustness-seed<seed>``, so that a
    second held-out set of worlds is kept beside the first."""
    return "robustness" if seed == 0 else f"robustness-seed{seed}"


def study_robustness(study_dir: str | Path, *, worlds: int = 20, seed: int = 0, algorithms: list[str] | None = None,
                     other: bool = True, workers: int | None = None, progress: bool = True) -> list[dict]:
    """The robustness report of every finished run of a study (``study.csv``'s rows),
    one ``robustness/<variant>/<task>-seed<s>.json`` per run (``robustness-seed<seed>/``
    for worlds of another seed than 0: :func:`study_report_name`), kept and reused when
    it was made with the same worlds, seed and engines (so an interrupted pass
    resumes). Returns one row per run and algorithm (:data:`STUDY_COLUMNS`):

    - ``nominal_verdict``: the task's first verdict (``handstand``, ``limbo_posture``)
      in the nominal world, held;
    - ``survival_rate``, ``success_rate`` (of that verdict) over the perturbed worlds;
    - ``other_survived``, ``other_verdict``: the same genome in the other engine;
    - ``robust``: the report's verdict (nominal held, survival >= 90 %);
    - ``stays_up``: the verdict holds nominally, and the robot stays up (in whatever
      pose) in the other engine and in >= 90 % of the perturbed worlds;
    - ``torque_feasible``: the nominal motion asks no joint for more than its effort;
    - ``sendable``: the behaviour itself surviving on the robot's motors: the verdict
      holds nominally, in the other engine, and in >= 90 % of the perturbed worlds (a
      handstand that ends lying down does not count), and it is torque feasible."""
    study_dir = Path(study_dir)
    table = study_dir / "study.csv"
    if not table.exists():
        raise FileNotFoundError(f"{table} does not exist: is {study_dir} a study directory (python -m evohum.study)?")
    with table.open(newline="") as f:
        rows = list(csv.DictReader(f))
    runs: dict[str, dict] = {}
    for r in rows:
        if algorithms and r["algorithm"] not in algorithms:
            continue
        runs.setdefault(r["run_dir"], {"variant": r["variant"], "task": r["task"], "seed": int(r["seed"]),
                                       "algorithms": []})["algorithms"].append(r["algorithm"])
    out_rows = []
    todo = list(runs.items())
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="robustness", unit="run")
    for run_dir, run in todo:
        target = study_dir / study_report_name(seed) / run["variant"] / f"{run['task']}-seed{run['seed']}.json"
        report = None
        if target.exists():
            old = json.loads(target.read_text())
            # Reused when made alike: the same worlds, genomes, and the other engine
            # replayed (not skipped, say for a missing MuJoCo) exactly when asked for now.
            if (old.get("worlds") == worlds and old.get("seed") == seed and sorted(old["algorithms"]) == sorted(run["algorithms"])
                    and all(other_replayed(a) == other and "torque_feasible" in a["nominal"]
                            for a in old["algorithms"].values())):
                report = old
        if report is None:
            report = robustness(study_dir / run_dir / BEST, worlds=worlds, seed=seed, other=other,
                                algorithms=run["algorithms"], workers=workers)
            for a in report["algorithms"].values():
                a.pop("worlds", None)  # the per-world list: kept in a single report, not in a study's
            target.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_json(target, report)
        verdict = primary_verdict(report)
        out_rows += [study_row(run, name, report["algorithms"][name], verdict) for name in run["algorithms"]]
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return out_rows


def study_row(run: dict, name: str, a: dict, verdict: str) -> dict:
    """One row of :func:`study_robustness` (:data:`STUDY_COLUMNS`) from a report's entry ``a``."""
    o = a.get("other_engine") or {"skipped": "not asked for"}
    held, held_other, success = _behaviour(a, verdict)
    row = {"variant": run["variant"], "task": run["task"], "algorithm": name, "seed": run["seed"],
           "nominal_fitness": a["nominal"]["fitness"],
           "nominal_verdict": held,
           "nominal_survived": bool(a["nominal"]["survived"]),
           "survival_rate": a["survival_rate"],
           "success_rate": success,
           "other_engine": o.get("engine", "") if "skipped" not in o else "",
           "other_survived": bool(o.get("survived", False)) if "skipped" not in o else None,
           "other_verdict": held_other,
           "robust": a["verdict"] == "robust"}
    row["stays_up"] = bool(row["nominal_verdict"] and row["other_survived"] and a["survival_rate"] >= ROBUST_SURVIVAL)
    row["torque_feasible"] = bool(a["nominal"]["torque_feasible"])
    row["sendable"] = sendable(held, held_other, success, torque_feasible=row["torque_feasible"])
    if "sendable_held_out" in a:  # the search saw the other engine: R1 counts on its held-out worlds
        row["other_worlds_success_rate"] = a["other_engine_worlds"]["success_rate"]
        row["sendable_held_out"] = a["sendable_held_out"]
    return row


def other_replayed(entry: dict) -> bool:
    """Whether a report's entry was replayed in the other engine (not skipped)."""
    other = entry.get("other_engine")
    return other is not None and "skipped" not in other


def primary_verdict(report: dict) -> str:
    """The first verdict of the task ``report["task"]`` names (a report's or a robot-ready
    summary's): ``handstand``, ``limbo_posture``; ``survived`` for a task without verdicts
    or one not in the registry (a task file)."""
    from evohum.tasks import get_task

    try:
        verdicts = get_task(report["task"]).verdicts
    except (KeyError, ValueError):
        return "survived"
    return verdicts[0] if verdicts else "survived"


def report_rows_csv(columns: tuple[str, ...], rows: list[dict]) -> str:
    """Rows of report verdicts as CSV under ``columns``, and :data:`HELD_OUT_COLUMNS` when a
    row has them: floats to 6 digits, flags as 0/1, a missing value empty."""
    def cell(v):
        return f"{v:.6g}" if isinstance(v, float) else "" if v is None else int(v) if isinstance(v, bool) else v

    columns = columns + (HELD_OUT_COLUMNS if any("sendable_held_out" in r for r in rows) else ())
    return csv_text(columns, ({k: cell(r.get(k)) for k in columns} for r in rows))


def study_robustness_csv(rows: list[dict]) -> str:
    return report_rows_csv(STUDY_COLUMNS, rows)


def study_robustness_markdown(rows: list[dict], *, worlds: int, seed: int) -> str:
    """Per variant, task and algorithm: survival over the seeds, and the counts (with
    95 % Wilson intervals) of bests that are robust, stay up in the other engine, and
    meet the robustness issue's target."""
    from evohum.analysis.stats import format_success, success_rate

    def rate(flags: list) -> str:  # None: not measured (the other engine skipped)
        known = [bool(f) for f in flags if f is not None]
        return format_success(success_rate(known)) if known else "n/a"

    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["variant"], r["task"], r["algorithm"]), []).append(r)
    lines = [f"Each run's best, replayed open loop in {worlds} perturbed worlds (seed {seed}, sizes spread over the "
             "ranges of docs/guide/robustness.md) and in the other engine (`python -m evohum.robustness --study DIR`).",
             "", "| variant | task | algorithm | seeds | verdict held (nominal) | survival, median [IQR] | robust (>= 90 %) "
             "| other engine: stays up | verdict, then stays up in >= 90 % and the other engine "
             "| torque feasible (no joint above its effort) "
             "| **sendable**: the verdict in >= 90 % and in the other engine, torque feasible |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (variant, task, alg), rs in sorted(groups.items()):
        surv = np.array([r["survival_rate"] for r in rs])
        q = np.percentile(surv, [25, 50, 75])
        lines.append(f"| {variant} | {task} | {alg} | {len(rs)} | {rate([r['nominal_verdict'] for r in rs])} | "
                     f"{100 * q[1]:.0f} [{100 * q[0]:.0f}, {100 * q[2]:.0f}] % | {rate([r['robust'] for r in rs])} | "
                     f"{rate([r['other_survived'] for r in rs])} | {rate([r['stays_up'] for r in rs])} | "
                     f"{rate([r['torque_feasible'] for r in rs])} | {rate([r['sendable'] for r in rs])} |")
    for (variant, task, alg), rs in sorted(groups.items()):
        held = [r["sendable_held_out"] for r in rs if "sendable_held_out" in r]
        if held:  # the search scored in the other engine's nominal world: count on its held-out worlds
            lines += ["", f"{variant} / {task} / {alg}: the search scored in the other engine's nominal world, so "
                      f"its replay there is not held out; sendable with the perturbed worlds run in that engine too "
                      f"(the behaviour in >= 90 % of them): **{rate(held)}**."]
    return "\n".join(lines) + "\n"
