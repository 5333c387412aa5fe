"""The run's fitness path: a cache over the task's evaluation, so that each distinct
genome is simulated once a run, and the racing of a raced task's batches
(``robust_race``, :func:`evohum.tasks.evaluation.race`)."""

from __future__ import annotations

import numpy as np

from evohum.physics.model import Model
from evohum.physics.simulator import Simulator
from evohum.search.genome import genome_key
from evohum.tasks import Scores, Task
from evohum.tasks.evaluation import evaluate, evaluate_nominal, race, screened

__all__ = ["Evaluator"]


class Evaluator:
    """Scores genomes, simulating each distinct genome once per run (the simulation is
    deterministic, so a cached result is exact: elites and unchanged copies are free).
    A task with ``robust = K`` scores each in K perturbed worlds too, drawn from the
    run seed and the genome (:func:`evohum.tasks.evaluation.evaluate`); with
    ``robust_race < 1`` only a batch's best by the nominal world are (racing:
    :func:`evohum.tasks.evaluation.race`). Which genomes are raced depends on the batch
    alone, never on the cache, so a resumed run races as the uninterrupted one did."""

    def __init__(self, task: Task, model: Model, sim: Simulator, seed: int = 0):
        self.task, self.model, self.sim, self.seed = task, model, sim, seed
        self.cache: dict[bytes, tuple[float, bool, dict]] = {}  # the task's scores (the ensemble's, if robust)
        self.nominal: dict[bytes, tuple[float, bool, dict]] = {}  # a raced run's screen
        robust = task.robust_scoring()
        self.raced = robust.extra > 0 and robust.race < 1
        self.simulated = 0

    def __call__(self, genomes: list[np.ndarray], race: bool = True) -> tuple[np.ndarray, np.ndarray, list[dict]]:
        """Scores of ``genomes``, one batch: ``(fitness, fell, metrics)``. ``race``: whether
        a raced task races this batch (an algorithm that
        :attr:`~evohum.search.base.SearchAlgorithm.races`); False scores
        every genome in every world."""
        keys = [genome_key(g) for g in genomes]
        distinct: dict[bytes, np.ndarray] = {}
        for k, g in zip(keys, genomes):
            distinct.setdefault(k, g)
        if self.raced and race:
            by_key = self._race(distinct)
            hits = [by_key[k] for k in keys]
        else:
            self._score(self.cache, distinct,
                        lambda todo: evaluate(self.task, self.model, self.sim, list(todo.values()), seed=self.seed))
            hits = [self.cache[k] for k in keys]
        return (np.array([h[0] for h in hits]), np.array([h[1] for h in hits], dtype=bool), [h[2] for h in hits])

    def _score(self, cache: dict, genomes: dict[bytes, np.ndarray], score, counted: bool = True) -> None:
        """Fill ``cache`` for the ``genomes`` (by key) it lacks, scored by ``score(todo)``
        (those genomes, by key, in order); ``counted``: they add to ``self.simulated``."""
        todo = {k: g for k, g in genomes.items() if k not in cache}
        if todo:
            scores = score(todo)
            for i, k in enumerate(todo):
                cache[k] = (float(scores.fitness[i]), bool(scores.fell[i]), scores.metrics[i])
            if counted:
                self.simulated += len(todo)

    @staticmethod
    def _cached(cache: dict, keys) -> Scores:
        """The cached scores of ``keys``, in order, as one :class:`~evohum.tasks.Scores`."""
        hits = [cache[k] for k in keys]
        return Scores(fitness=np.array([h[0] for h in hits]), fell=np.array([h[1] for h in hits], dtype=bool),
                      metrics=[h[2] for h in hits])

    def _race(self, distinct: dict[bytes, np.ndarray]) -> dict[bytes, tuple[float, bool, dict]]:
        """A raced batch of distinct genomes (by key, in ask order): the nominal screen for
        all, the ensemble for the screen's best, the others ranked below them."""
        self._score(self.nominal, distinct,
                    lambda todo: evaluate_nominal(self.task, self.model, self.sim, list(todo.values())))
        keys = list(distinct)
        screen = self._cached(self.nominal, keys)
        chosen = screened(self.task, screen.fitness)
        # The ensemble of the chosen, their nominal episodes reused (and counted by the screen).
        self._score(self.cache, {keys[i]: distinct[keys[i]] for i in chosen},
                    lambda todo: evaluate(self.task, self.model, self.sim, list(todo.values()), seed=self.seed,
                                          nominal=self._cached(self.nominal, todo)),
                    counted=False)
        raced = race(screen, {i: self.cache[keys[i]] for i in chosen})
        return {k: (float(raced.fitness[i]), bool(raced.fell[i]), raced.metrics[i]) for i, k in enumerate(keys)}
