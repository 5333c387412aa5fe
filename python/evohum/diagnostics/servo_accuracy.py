"""Accuracy and cost of the v3 servos (motors capped at the joints' efforts and speeds)
against their exact solution, the way ``python -m evohum.accuracy`` measures a physics
setting (docs/research/benchmark-history.md, "Choosing the step" and "The v3 servos").

    evohum servo-accuracy run LABEL [LABEL ...]   # one process, in turn
    evohum servo-accuracy report [--json FILE]

``run`` simulates the genome set of evohum.accuracy (both v2 tasks; random, quiet,
the shipped examples and their mutants, and with ``--evolved DIR`` genomes evolved by
the runs under DIR) under each named setting and stores the
episodes' outcomes in DATA/LABEL.npz (``--data``, default docs/data/servo-v3), and the
genome set itself in DATA/genomes.npz: ``run --genomes DATA/genomes.npz`` simulates that
same set again, so a setting can be added to a comparison after the runs it was drawn
from are gone. ``mujoco`` is the v3 servos in the MuJoCo engine (compliant capped position
servos with armature, docs/guide/engines.md): another engine measured against ODE's exact
solution, not an approximation of it. ``exact-reversed`` is the exact solution with each
colliding pair's contacts handed to the solver in reverse order: the same physics, a
probe of how much an outcome depends on the order the LCP meets indeterminate
contacts in. ``report`` compares every stored
setting with ``exact`` (capped motors, no welds: the full capped solution at 1 ms):
the share of the same fall verdicts and of the same behaviour verdicts (the task's
``verdicts`` metrics), the final reference-point distance of the genomes stable under
both, and the cost per step of the core's own timer.
"""
from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from evohum.analysis.stats import fisher_exact_greater
from evohum.diagnostics.accuracy import genome_set
from evohum.fileio import atomic_path
from evohum.physics.config import PhysicsConfig
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.tasks import get_task

__all__ = ["SETTINGS", "TASKS", "GENOMES_FILE", "physics_of", "genome_sets", "stored_genome_sets", "run", "report",
           "report_markdown"]

#: The genome set of a data folder, as every ``run`` into it stores it.
GENOMES_FILE = "genomes.npz"

TASKS = ("handstand-v2", "limbo-v2")
V2 = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.001)
CAPPED = V2.replace(high_gain_effort_limit=True)            # the capped mode before v3
EXACT = CAPPED.replace(high_gain_velocity_limit=True)      # v3's exact solution: no welds
WITHIN = EXACT.replace(effort_weld="within_effort")        # the lever
SETTINGS = {
    "exact": EXACT,
    "noise": EXACT.replace(gravity=9.81 * (1 + 1e-9)),    # the noise floor
    "within": WITHIN,
    "noise-within": WITHIN.replace(gravity=9.81 * (1 + 1e-9)),  # the same noise, on the lever
    "v2": V2,                                              # cost only: another physics
    "capped": CAPPED,                                      # cost only: no speed cap
    "mujoco": EXACT.replace(engine="mujoco"),              # the other engine's capped servos
    "exact-reversed": EXACT.replace(contacts_reversed=True),  # the same physics, the contact rows reordered
}
# Hysteresis variants, named within-N-R: a hinge is welded after N calm steps within
# R x its effort (the default, "within", is N = 10, R = 0.9)


def physics_of(label: str) -> PhysicsConfig:
    """The physics a label names: one of :data:`SETTINGS`, or ``within-N-R`` (v3 with a
    hinge welded again after N calm steps within R x its effort)."""
    if label.startswith("within-"):
        _, n, ratio = label.split("-")
        return WITHIN.replace(effort_weld_rejoin_steps=int(n), effort_weld_rejoin_ratio=float(ratio))
    if label not in SETTINGS:
        raise ValueError(f"unknown setting {label!r}: use {', '.join(SETTINGS)} or within-N-R")
    return SETTINGS[label]


def genome_sets(*, n_random: int = 40, n_quiet: int = 40, n_mutants: int = 70, seed: int = 0,
                evolved_from: list[Path] | None = None, n_evolved: int = 60) -> list:
    """evohum.accuracy's genome set of both v2 tasks (random, quiet, the examples and their
    mutants), plus up to ``n_evolved`` genomes per task evolved by the runs under
    ``evolved_from`` (GA populations and bests of any version of the task: v3 runs'
    genomes play on the v2 tasks' joint groups and slots)."""
    return [genome_set(get_task(t)(), n_random=n_random, n_quiet=n_quiet, n_mutants=n_mutants, seed=seed,
                       evolved_from=evolved_from, n_evolved=n_evolved)
            for t in TASKS]


def _sha256(genomes: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(genomes).tobytes()).hexdigest()


def stored_genome_sets(path: Path) -> list:
    """The genome sets a ``genomes.npz`` holds (``TASK/genomes`` (N, n_groups, L, 2) and
    ``TASK/kinds`` (N,) per task), as :func:`genome_sets` makes them."""
    from evohum.diagnostics.accuracy import GenomeSet

    path = Path(path)
    try:
        d = np.load(path)
        files = set(d.files)
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: not a genome set (.npz): {e}") from None
    sets = []
    for task_id in TASKS:
        task = get_task(task_id)()
        if f"{task.name}/genomes" not in files:
            continue
        genomes = np.asarray(d[f"{task.name}/genomes"])
        kinds = [str(k) for k in d[f"{task.name}/kinds"]] if f"{task.name}/kinds" in files else ["stored"] * len(genomes)
        n_groups = len(task.groups())
        if genomes.ndim != 4 or genomes.shape[1] != n_groups or genomes.shape[3] != 2 or len(kinds) != len(genomes):
            raise ValueError(f"{path}: {task.name}/genomes has shape {genomes.shape} and {len(kinds)} kinds; "
                             f"{task_id} needs (N, {n_groups}, L, 2) and one kind per genome")
        sets.append(GenomeSet(task, genomes, kinds))
    if not sets:
        raise ValueError(f"{path}: no genomes of {' or '.join(TASKS)} (arrays named TASK/genomes), found {sorted(files)}")
    return sets


def _store_genome_sets(sets: list, data: Path) -> None:
    """Keep the set beside its outcomes; a folder already holding another set is refused,
    since its settings could no longer be compared."""
    path = data / GENOMES_FILE
    if path.exists():
        stored = {gs.task.name: _sha256(gs.genomes) for gs in stored_genome_sets(path)}
        new = {gs.task.name: _sha256(gs.genomes) for gs in sets}
        if stored != new:
            raise ValueError(f"{data} holds another genome set ({path}); run with --genomes {path} to simulate "
                             "that one, or choose another --data")
        return
    arrays = {}
    for gs in sets:
        arrays[f"{gs.task.name}/genomes"] = np.asarray(gs.genomes)
        arrays[f"{gs.task.name}/kinds"] = np.array(gs.kinds)
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def run(label: str, sets: list, model, data: Path, echo=print, effort_scale: float = 1.0) -> Path:
    """Simulate ``sets`` under the physics ``label`` names (its efforts scaled by
    ``effort_scale``) and store the outcomes in ``data/label.npz`` and the set in
    ``data/genomes.npz``."""
    physics = physics_of(label)
    data = Path(data)
    data.mkdir(parents=True, exist_ok=True)
    _store_genome_sets(sets, data)
    if effort_scale != 1.0:
        physics = physics.replace(effort_scale=effort_scale)
    out = {}
    for gs in sets:
        scenario = Scenario.of_task(model, gs.task, physics)
        spec = scenario.spec
        with Simulator(scenario, workers=1) as sim:
            t0 = time.perf_counter()
            result = sim.run_genomes(gs.genomes)
            wall = time.perf_counter() - t0
        scores = gs.task.evaluate(result, model)
        verdict = np.array([[bool(m.get(v, False)) for v in gs.task.verdicts] for m in scores.metrics])
        name = gs.task.name
        out[f"{name}/fell"] = np.asarray(scores.fell, dtype=bool)
        out[f"{name}/verdict"] = verdict
        out[f"{name}/final_points"] = result.final_points
        out[f"{name}/steps"] = result.steps
        out[f"{name}/core_seconds"] = result.wall_seconds
        out[f"{name}/unstable"] = result.unstable
        out[f"{name}/kinds"] = np.array(gs.kinds)
        # the set is drawn from examples/ and run folders that can change between runs
        out[f"{name}/genomes_sha256"] = np.array(_sha256(gs.genomes))
        out[f"{name}/wall"] = np.array(wall)
        echo(f"  {label} {name}: {len(gs.genomes)} genomes, {int(result.steps.sum())} steps, "
              f"{result.wall_seconds.sum() / result.steps.sum() * 1e6:.1f} us/step, "
              f"{int((~scores.fell).sum())} stable, {wall:.0f} s", flush=True)
    out["physics"] = np.array(json.dumps(physics.to_dict()))
    with atomic_path(data / f"{label}.npz", suffix=".npz") as tmp:
        np.savez_compressed(tmp, **out)
    return data / f"{label}.npz"


def report(data: Path) -> dict:
    """Every stored setting against ``exact``; and the noise floor of the lever itself,
    ``noise-within`` against ``within``."""
    DATA = Path(data)
    # a setting's file records its physics; other .npz files (the genome set) are not settings
    loaded = {p.stem: np.load(p) for p in sorted(DATA.glob("*.npz"))}
    loaded = {label: d for label, d in loaded.items() if "physics" in d.files}
    pairs = [(label, "exact") for label in loaded]
    if "exact" not in loaded:
        raise FileNotFoundError(f"{DATA}: no exact.npz to compare with: run `evohum servo-accuracy run exact ...` first")
    if "noise-within" in loaded and "within" in loaded:
        pairs.append(("noise-within", "within"))
    rows = {}
    for label, against in pairs:
        ref, d = loaded[against], loaded[label]
        if against != "exact":
            label = f"{label} against {against}"
        n = same_fall = same_verdict = stable = 0
        errors, steps, core = [], 0, 0.0
        for task in ("handstand", "limbo"):
            if f"{task}/fell" not in d:
                continue
            rf, cf = ref[f"{task}/fell"], d[f"{task}/fell"]
            key = f"{task}/genomes_sha256"
            if len(rf) != len(cf) or (key in ref and key in d and str(ref[key]) != str(d[key])):
                raise ValueError(f"{DATA}: {label} and {against} ran different {task} genome sets "
                                 f"({len(cf)} and {len(rf)} genomes{', other genomes' if len(rf) == len(cf) else ''}): "
                                 "the set is drawn from examples/ and the --evolved folders, so run every "
                                 "setting of a comparison from the same checkout and folders")
            n += len(rf)
            same_fall += int((rf == cf).sum())
            same_verdict += int((ref[f"{task}/verdict"] == d[f"{task}/verdict"]).all(axis=1).sum())
            stable += int((~cf).sum())
            both = ~rf & ~cf
            if both.any():
                dist = np.linalg.norm(d[f"{task}/final_points"][both] - ref[f"{task}/final_points"][both], axis=2).max(axis=1)
                errors.extend((dist * 100).tolist())
            steps += int(d[f"{task}/steps"].sum())
            core += float(d[f"{task}/core_seconds"].sum())
        e = np.array(errors) if errors else np.array([np.nan])
        rows[label] = {"episodes": n, "same_fall": same_fall / n, "same_verdict": same_verdict / n,
                       "fall_flips": n - same_fall, "verdict_flips": n - same_verdict,
                       "stable": stable, "compared_stable": len(errors),
                       "error_cm": {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)),
                                    "max": float(np.max(e))},
                       "us_per_step": core / steps * 1e6, "physics": json.loads(str(d["physics"]))}
    floor = rows.get("noise")
    if floor is not None:  # the rule of BENCHMARKS.md: more flips than the noise floor's, one-sided Fisher p
        for label, r in rows.items():
            if label in ("exact", "noise") or " against " in label or r["episodes"] != floor["episodes"]:
                continue
            r["fisher_p_vs_noise"] = {k: fisher_exact_greater(r[k], r["episodes"], floor[k], floor["episodes"])
                                      for k in ("fall_flips", "verdict_flips")}
    return rows


def report_markdown(rows: dict) -> str:
    """The table of :func:`report`'s rows; with a noise floor, the flips and the one-sided
    Fisher p of more flips than the noise floor's (fall / behaviour)."""
    fisher = any("fisher_p_vs_noise" in r for r in rows.values())
    lines = ["| setting | same fall verdict | same behaviour verdict | stable | final-point distance of stable ones, cm "
             "(median / p95 / max) | µs/step |" + (" flips fall / behaviour | more than the noise floor's: "
                                                  "Fisher p, fall / behaviour |" if fisher else ""),
             "|---|---|---|---|---|---|" + ("---|---|" if fisher else "")]
    for label, r in rows.items():
        e = r["error_cm"]
        extra = ""
        if fisher:
            flips = f" {r.get('fall_flips', '-')} / {r.get('verdict_flips', '-')} |"
            p = r.get("fisher_p_vs_noise")
            extra = flips + (f" {p['fall_flips']:.3f} / {p['verdict_flips']:.3f} |" if p else " - |")
        lines.append(f"| {label} | {100 * r['same_fall']:.1f} % | {100 * r['same_verdict']:.1f} % | "
                     f"{r['stable']}/{r['episodes']} | {e['median']:.3f} / {e['p95']:.3f} / {e['max']:.3f} | "
                     f"{r['us_per_step']:.1f} |{extra}")
    return "\n".join(lines)
