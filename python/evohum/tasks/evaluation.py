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
    with ``robust = K`` the K perturbed ones (1 + K)."""
    return 1 + task.robust_scoring().worlds


def evaluate(task: Task, model: Model, sim: Simulator, genomes: Sequence[np.ndarray], *,
             seed: int = 0) -> Scores:
    """Score genomes as the task's options say: each in the nominal world, or, with
    ``robust = K > 0``, in the nominal world and K perturbed worlds (:func:`robust_worlds`
    of the run seed ``seed``), aggregated as docs/guide/robustness.md describes: the fitness is
    the mean over the K + 1 worlds, a fall in any world is a fall, and the metrics are
    the nominal world's plus a ``robust`` summary."""
    robust = task.robust_scoring()
    K, kinds, how = robust.worlds, robust.kinds, robust.draw
    genomes = [np.asarray(g) for g in genomes]
    if K == 0:
        result = sim.run_genomes(np.stack(genomes))
        return task.evaluate(result, model)
    worlds: list[World | None] = []
    batch = []
    for g in genomes:
        worlds += [None, *robust_worlds(seed, g, K, model, sim.spec, sim.physics, kinds, common=how == "run",
                                        stratified=how == "stratified")]
        batch += [g] * (K + 1)
    scores = task.evaluate(sim.run_genomes(np.stack(batch), worlds=worlds), model)
    fitness = scores.fitness.reshape(len(genomes), K + 1)
    fell = scores.fell.reshape(len(genomes), K + 1)
    metrics = []
    for i in range(len(genomes)):
        m = scores.metrics[i * (K + 1)]
        m["robust"] = {"worlds": K + 1, "fitness_nominal": float(fitness[i, 0]),
                       "fitness_mean": float(fitness[i].mean()), "fitness_min": float(fitness[i].min()),
                       "fell_worlds": int(fell[i].sum())}
        metrics.append(m)
    return Scores(fitness=fitness.mean(axis=1), fell=fell.any(axis=1), metrics=metrics)
