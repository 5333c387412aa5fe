"""A task's fitness path: genomes in, scores out, in the nominal world and, for a task
scored in perturbed worlds (``robust = K``), in K more (docs/guide/robustness.md).

With ``robust_race = q < 1`` a batch is **raced**: every genome is scored in the nominal
world, and only the ``ceil(q * n)`` best of its ``n`` distinct genomes by that screen pay
for the other worlds (:func:`race`). A genome the screen leaves out ranks below every
raced genome of its batch, so the best a search keeps, and its elites, carry the
ensemble's fitness."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from evohum.physics.model import Model
from evohum.physics.perturb import World, robust_worlds
from evohum.physics.simulator import Simulator
from evohum.tasks.base import Scores, Task

__all__ = ["evaluate", "evaluate_nominal", "race", "raced_count", "screened", "worlds_per_genome"]


def worlds_per_genome(task: Task) -> int | float:
    """Episodes one new genome costs under the task's options: the nominal world, and
    with ``robust = K`` the K perturbed ones, and one per ``robust_engines`` entry (1 + K + E,
    an int); raced (``robust_race = q < 1``), about 1 + q (K + E) (a batch's raced count is
    rounded up, :func:`raced_count`)."""
    robust = task.robust_scoring()
    if robust.race >= 1:
        return 1 + robust.extra
    return 1 + robust.race * robust.extra


def raced_count(race: float, n: int) -> int:
    """How many of a batch of ``n`` distinct genomes a screen of ``race`` (0, 1] sends to
    the other worlds: ``ceil(race * n)``, at least one."""
    return min(n, max(1, math.ceil(race * n - 1e-9)))


def evaluate_nominal(task: Task, model: Model, sim: Simulator, genomes: Sequence[np.ndarray]) -> Scores:
    """Score genomes in the nominal world alone (the screen of a raced batch)."""
    return task.evaluate(sim.run_genomes(np.stack([np.asarray(g) for g in genomes])), model)


def evaluate(task: Task, model: Model, sim: Simulator, genomes: Sequence[np.ndarray], *,
             seed: int = 0, nominal: Scores | None = None) -> Scores:
    """Score genomes as the task's options say: each in the nominal world, or, with
    ``robust = K > 0``, in the nominal world and K perturbed worlds (:func:`robust_worlds`
    of the run seed ``seed``) and, with ``robust_engines``, the nominal world in each of
    those engines, aggregated as docs/guide/robustness.md describes: the fitness is the
    mean over the 1 + K + E worlds (or, with ``robust_score = "min"``, the worst world's),
    a fall in any world is a fall, and the metrics are the nominal world's plus a
    ``robust`` summary. Every genome is scored in every world (``robust_race`` is the run's
    business: :func:`race`). ``nominal``: these genomes' nominal scores, already simulated
    (a raced batch's screen), so that only the other worlds are simulated; the result is
    the same."""
    robust = task.robust_scoring()
    K, kinds, how = robust.worlds, robust.kinds, robust.draw
    in_engines = [World.in_engine(e) for e in robust.engines]
    genomes = [np.asarray(g) for g in genomes]
    if robust.extra == 0:
        return nominal if nominal is not None else evaluate_nominal(task, model, sim, genomes)
    first = 0 if nominal is None else 1  # the worlds simulated here start with the nominal one or not
    n = 1 + robust.extra
    worlds: list[World | None] = []
    batch = []
    for g in genomes:
        drawn = robust_worlds(seed, g, K, model, sim.spec, sim.physics, kinds, common=how == "run",
                              stratified=how == "stratified") if K else []
        worlds += [None, *drawn, *in_engines][first:]
        batch += [g] * (n - first)
    scores = task.evaluate(sim.run_genomes(np.stack(batch), worlds=worlds), model)
    fitness = scores.fitness.reshape(len(genomes), n - first)
    fell = scores.fell.reshape(len(genomes), n - first)
    if nominal is None:
        nominal_metrics = scores.metrics[::n]
    else:
        fitness = np.column_stack([nominal.fitness, fitness])
        fell = np.column_stack([nominal.fell, fell])
        nominal_metrics = [dict(m) for m in nominal.metrics]
    metrics = []
    for i in range(len(genomes)):
        m = nominal_metrics[i]
        m["robust"] = {"worlds": n, "fitness_nominal": float(fitness[i, 0]),
                       "fitness_mean": float(fitness[i].mean()), "fitness_min": float(fitness[i].min()),
                       "fell_worlds": int(fell[i].sum())}
        metrics.append(m)
    score = fitness.min(axis=1) if robust.score == "min" else fitness.mean(axis=1)
    return Scores(fitness=score, fell=fell.any(axis=1), metrics=metrics)


def race(nominal: Scores, ensemble: dict[int, tuple[float, bool, dict]]) -> Scores:
    """A raced batch's scores: ``nominal`` is every genome's screen (nominal world),
    ``ensemble`` the ensemble's ``(fitness, fell, metrics)`` of the raced ones, by index
    into the batch (those :func:`screened` chose). A raced genome gets the ensemble's
    score; the others keep their nominal falls, and their nominal fitnesses shifted down
    by one amount, just enough that the best of them ranks below the lowest raced fitness
    of the batch: a screened-out genome never ranks above a raced one (a search's elites
    and best are raced genomes), and among themselves they keep the screen's order and
    spacing (a roulette or a rank weight still tells them apart). Their ``robust`` summary
    says they were screened out."""
    if not ensemble:
        raise ValueError("a raced batch needs at least one raced genome")
    floor = np.nextafter(min(f for f, _, _ in ensemble.values()), -np.inf)
    out = np.asarray(nominal.fitness, dtype=np.float64)
    others = [i for i in range(len(out)) if i not in ensemble]
    fitness = out.copy()
    if others:
        shift = max(0.0, float(out[others].max()) - floor)
        fitness[others] = np.minimum(out[others] - shift, floor)
    fell = nominal.fell.astype(bool).copy()
    metrics = []
    for i, m in enumerate(nominal.metrics):
        if i in ensemble:
            fitness[i], fell[i], m = ensemble[i]
            m = {**m, "robust": {**m["robust"], "raced": True}}
        else:
            m = {**m, "robust": {"worlds": 1, "raced": False, "fitness_nominal": float(nominal.fitness[i])}}
        metrics.append(m)
    return Scores(fitness=fitness, fell=fell, metrics=metrics)


def screened(task: Task, nominal_fitness: np.ndarray) -> list[int]:
    """Indices (into a batch of distinct genomes) of the ones a raced batch sends to the
    other worlds: the :func:`raced_count` best by nominal fitness, the earlier genome
    first on a tie (a pure function of the batch, so a resumed run races alike)."""
    order = np.argsort(-np.asarray(nominal_fitness, dtype=np.float64), kind="stable")
    return sorted(int(i) for i in order[: raced_count(task.robust_scoring().race, len(order))])
