"""A task's fitness path: genomes in, scores out, in the nominal world and, for a task
scored in perturbed worlds (``robust = K``), in K more (docs/guide/robustness.md)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from evohum.physics.model import Model
from evohum.physics.perturb import World, robust_worlds
from evohum.physics.simulator import Simulator
from evohum.tasks.base import Scores, Task

__all__ = ["evaluate", "worlds_per_genome"]


def worlds_per_genome(task: Task) -> int:
    """Episodes one new genome costs under the task's options: the nominal world, and
    with ``robust = K`` the K perturbed ones, and one per ``robust_engines`` entry (1 + K + E)."""
    return 1 + task.robust_scoring().extra


def evaluate(task: Task, model: Model, sim: Simulator, genomes: Sequence[np.ndarray], *,
             seed: int = 0) -> Scores:
    """Score genomes as the task's options say: each in the nominal world, or, with
    ``robust = K > 0``, in the nominal world and K perturbed worlds (:func:`robust_worlds`
    of the run seed ``seed``) and, with ``robust_engines``, the nominal world in each of
    those engines, aggregated as docs/guide/robustness.md describes: the fitness is the
    mean over the 1 + K + E worlds (or, with ``robust_score = "min"``, the worst world's),
    a fall in any world is a fall, and the metrics are the nominal world's plus a
    ``robust`` summary."""
    robust = task.robust_scoring()
    K, kinds, how = robust.worlds, robust.kinds, robust.draw
    in_engines = [World.in_engine(e) for e in robust.engines]
    genomes = [np.asarray(g) for g in genomes]
    if robust.extra == 0:
        result = sim.run_genomes(np.stack(genomes))
        return task.evaluate(result, model)
    n = 1 + robust.extra
    worlds: list[World | None] = []
    batch = []
    for g in genomes:
        drawn = robust_worlds(seed, g, K, model, sim.spec, sim.physics, kinds, common=how == "run",
                              stratified=how == "stratified") if K else []
        worlds += [None, *drawn, *in_engines]
        batch += [g] * n
    scores = task.evaluate(sim.run_genomes(np.stack(batch), worlds=worlds), model)
    fitness = scores.fitness.reshape(len(genomes), n)
    fell = scores.fell.reshape(len(genomes), n)
    metrics = []
    for i in range(len(genomes)):
        m = scores.metrics[i * n]
        m["robust"] = {"worlds": n, "fitness_nominal": float(fitness[i, 0]),
                       "fitness_mean": float(fitness[i].mean()), "fitness_min": float(fitness[i].min()),
                       "fell_worlds": int(fell[i].sum())}
        metrics.append(m)
    score = fitness.min(axis=1) if robust.score == "min" else fitness.mean(axis=1)
    return Scores(fitness=score, fell=fell.any(axis=1), metrics=metrics)
