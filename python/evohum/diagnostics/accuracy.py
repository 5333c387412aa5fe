"""How much a physics setting changes results: ``python -m evohum.accuracy``.

Runs one fixed set of genomes of both tasks under a reference physics (high-gain, 1 ms,
the exact Dantzig stepper) and under each candidate setting (a larger step, fewer
contact points, another stepper...), and reports per candidate:

- ``verdict_agreement``: the share of genomes with the same fall verdict as under the
  reference (the task's own fall rule, stopping at the fall as a run does);
- for the genomes stable under both, the final reference-point error: the largest
  distance (cm) between a reference point's final position under the candidate and
  under the reference, as median, 95th percentile and maximum;
- the cost: µs of wall time per physics step and the real-time factor on one core.

The genome set mixes what a run meets: uniformly random genomes (they fall within
seconds), "quiet" ones whose types mostly repeat (joints move little; many stand),
the shipped examples, mutants of them (the paper's range mutation, p_mut 0.1), and,
with ``--evolved DIR``, genomes evolved by real runs (GA populations and bests).

evohum's default step for a task version was chosen with this tool (BENCHMARKS.md):
the largest dt with at least 98 % of the verdicts of the reference and the stable
genomes' final points within 1 cm of it.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evohum.diagnostics.bench import examples_dir
from evohum.physics.config import PhysicsConfig
from evohum.physics.model import Model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.rundir import BEST, CHECKPOINT, read_best, read_config
from evohum.search.genome import quiet_genome, random_genome
from evohum.search.operators import range_mutation
from evohum.search.registry import GA, HC
from evohum.tasks import Task, parse_task_id

__all__ = ["GenomeSet", "genome_set", "compare"]

EXAMPLES = examples_dir()
CM = 100.0


@dataclass
class GenomeSet:
    """Genomes of one task: ``genomes`` (N, n_groups, L, 2) with a ``kind`` label each."""

    task: Task
    genomes: np.ndarray
    kinds: list[str]


def _task_name(task_id) -> str | None:
    """The name of a task id read from a file (``"limbo-v2"`` -> ``"limbo"``), None if it is none."""
    try:
        return parse_task_id(str(task_id))[0]
    except ValueError:
        return None


def _example_genomes(task: Task) -> list[np.ndarray]:
    """The genomes of examples/*.json made for this task's name (any version)."""
    from evohum.search.genome import from_json

    out = []
    for path in sorted(EXAMPLES.glob("*.json")):
        data = json.loads(path.read_text())
        if _task_name(data.get("task")) != task.name:
            continue
        names = [g.name for g in task.groups()]
        for entry in data.get("algorithms", {}).values():
            table = entry["genome"]
            if all(n in table for n in names):
                out.append(from_json([table[n] for n in names]))
    return out


def evolved_genomes(task: Task, roots: list[Path], limit: int, seed: int = 0) -> list[np.ndarray]:
    """Up to ``limit`` evolved genomes of this task found under ``roots``: the GA's last
    population and both bests of every run directory (checkpoint.json, best.json; a
    run still under way has its checkpoint's population and bests so far) whose task
    has this name and whose joint groups and slots match this task's. Drawn without
    replacement with ``seed`` when there are more."""
    from evohum.search.genome import from_json

    names = [g.name for g in task.groups()]
    n_slots = int(round(task.options.duration / task.options.slot_seconds))
    found: dict[bytes, np.ndarray] = {}
    runs = sorted({p.parent for root in roots for name in (BEST, CHECKPOINT)
                   for p in Path(root).rglob(name)})
    for run in runs:
        best_path = run / BEST
        meta = read_best(best_path) if best_path.exists() else read_config(run)
        episode = meta.get("episode", {})
        if (_task_name(meta.get("task")) != task.name or episode.get("n_slots") != n_slots
                or [g["name"] for g in episode.get("groups", [])] != names):
            continue
        candidates = ([from_json([e["genome"][n] for n in names]) for e in meta["algorithms"].values()]
                      if best_path.exists() else [])
        ckpt = run / CHECKPOINT
        if ckpt.exists():
            tracks = json.loads(ckpt.read_text())["tracks"]
            ga, hc = tracks.get(GA), tracks.get(HC)
            # A finished GA keeps no population; the climber's current genome stays.
            if ga and ga["search"].get("population"):
                candidates += [from_json(g) for g in ga["search"]["population"]]
            if hc and hc["search"].get("current"):
                candidates.append(from_json(hc["search"]["current"]["genome"]))
        for g in candidates:
            found.setdefault(g.tobytes(), g)
    genomes = list(found.values())
    if len(genomes) > limit:
        pick = np.random.default_rng(seed).choice(len(genomes), size=limit, replace=False)
        genomes = [genomes[i] for i in sorted(pick)]
    return genomes


def genome_set(task: Task, *, n_random: int = 30, n_quiet: int = 30, n_mutants: int = 60,
               seed: int = 0, length: int = 30, evolved_from: list[Path] | None = None,
               n_evolved: int = 60) -> GenomeSet:
    """The study's genomes for one task (deterministic in ``seed`` and the run
    directories under ``evolved_from``)."""
    rng = np.random.default_rng(seed)
    n_groups = len(task.groups())
    n_slots = int(round(task.options.duration / task.options.slot_seconds))
    genomes, kinds = [], []
    for _ in range(n_random):
        genomes.append(random_genome(rng, n_groups, length, n_slots))
        kinds.append("random")
    for _ in range(n_quiet):
        genomes.append(quiet_genome(rng, n_groups, length, n_slots, p_change=0.1))
        kinds.append("quiet")
    examples = [g for g in _example_genomes(task) if g.shape[1] == length]
    for g in examples:
        genomes.append(g)
        kinds.append("example")
    for i in range(n_mutants if examples else 0):
        parent = examples[i % len(examples)]
        child = np.stack([range_mutation(rng, parent[c], 0.1, -5, 5, n_slots) for c in range(n_groups)])
        genomes.append(child)
        kinds.append("mutant")
    for g in evolved_genomes(task, evolved_from or [], n_evolved, seed):
        if g.shape == genomes[0].shape:
            genomes.append(g)
            kinds.append("evolved")
    return GenomeSet(task=task, genomes=np.stack(genomes), kinds=kinds)


def _run(model: Model, gs: GenomeSet, physics: PhysicsConfig, workers: int):
    scenario = Scenario.of_task(model, gs.task, physics)
    spec = scenario.spec
    with Simulator(scenario, workers=workers) as sim:
        sim.run_genomes(gs.genomes[:workers])  # start the workers before timing
        t0 = time.perf_counter()
        result = sim.run_genomes(gs.genomes)
        wall = time.perf_counter() - t0
    scores = gs.task.evaluate(result, model)
    return result, scores, wall


def compare(model: Model, sets: list[GenomeSet], reference: PhysicsConfig,
            candidates: dict[str, PhysicsConfig], workers: int = 2, log=print) -> dict:
    """Run every set under ``reference`` and each candidate; returns the report dict."""
    runs = {"reference": reference, **candidates}
    raw = {}
    for label, physics in runs.items():
        for gs in sets:
            raw[label, gs.task.name] = _run(model, gs, physics, workers)
        if log:
            log(f"  ran {label}")
    report = {"reference": reference.to_dict(), "genomes": {gs.task.name: len(gs.genomes) for gs in sets},
              "kinds": {gs.task.name: {k: gs.kinds.count(k) for k in sorted(set(gs.kinds))} for gs in sets},
              "settings": {}}
    for label, physics in runs.items():
        agree, errors, steps, wall, core, stable = 0, [], 0, 0.0, 0.0, 0
        n = 0
        for gs in sets:
            ref_result, ref_scores, _ = raw["reference", gs.task.name]
            result, scores, w = raw[label, gs.task.name]
            same = scores.fell == ref_scores.fell
            agree += int(same.sum())
            n += len(same)
            both = ~scores.fell & ~ref_scores.fell
            stable += int((~scores.fell).sum())
            if both.any():
                d = np.linalg.norm(result.final_points[both] - ref_result.final_points[both], axis=2).max(axis=1)
                errors.extend((d * CM).tolist())
            steps += int(result.steps.sum())
            wall += w
            core += float(result.wall_seconds.sum())
        e = np.array(errors) if errors else np.array([np.nan])
        report["settings"][label] = {
            "physics": physics.to_dict(),
            "verdict_agreement": agree / n, "stable": stable, "episodes": n,
            "compared_stable": len(errors),
            "final_point_error_cm": {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)),
                                     "max": float(np.max(e))},
            "us_per_step": core / steps * 1e6,
            "real_time_factor_per_core": steps * physics.dt / core,
            "wall_s": wall,
        }
    return report


def table(report: dict) -> str:
    """The report as a Markdown table."""
    lines = ["| setting | dt (ms) | same verdict | stable | final-point error of stable ones, cm (median / p95 / max) | µs/step | real-time factor per core |",
             "|---|---|---|---|---|---|---|"]
    for label, s in report["settings"].items():
        e = s["final_point_error_cm"]
        lines.append(f"| {label} | {s['physics']['dt'] * 1e3:g} | {100 * s['verdict_agreement']:.1f} % | "
                     f"{s['stable']}/{s['episodes']} | {e['median']:.3f} / {e['p95']:.3f} / {e['max']:.3f} | "
                     f"{s['us_per_step']:.1f} | {s['real_time_factor_per_core']:.0f} |")
    return "\n".join(lines)
