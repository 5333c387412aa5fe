"""The generational genetic algorithm (paper section 3, Table 3), ask/tell style.

The algorithm never evaluates anything: an outer loop asks for genomes, simulates
them and tells the fitness back.  Its whole state, random state included, is a
JSON-ready dict, so a run resumes bit-exactly (DEAP's checkpoint recipe: store
the *next* generation to run and every random state).

>>> import numpy as np
>>> ga = GeneticAlgorithm({"population": 10, "generations": 3, "chromosome_length": 4},
...                       n_groups=2, n_slots=20, rng=np.random.default_rng(0))
>>> while not ga.done:
...     genomes = ga.ask()
...     fitness = np.array([float(g[..., 0].sum()) for g in genomes])  # a toy fitness
...     summary = ga.tell(fitness, fell=np.zeros(len(genomes), bool))
>>> summary.generation, summary.evaluations
(3, 40)
>>> ga.best[1] == max(s.best_fitness for s in ga.history)
True
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from evohum.search.genome import initial_genome, to_json, validate_genome
from evohum.search.operators import (
    crossover,
    mutate_genome,
    roulette_select,
    tournament_select,
)
from evohum.search.options import GAOptions
from evohum.search.record import (
    HISTORY_FIELDS,
    SearchRecord,
    Summary,
    check_results,
)

__all__ = ["HISTORY_FIELDS", "GeneticAlgorithm", "Summary"]

class GeneticAlgorithm(SearchRecord):
    """Generational GA over genomes of shape ``(n_groups, L, 2)``.

    Parameters
    ----------
    options : GAOptions, dict or None
        See :class:`evohum.search.options.GAOptions`; ``None`` -> the paper's settings.
    n_groups : int
        Joint groups (chromosomes) per genome.
    n_slots : int
        Transition-time slots in an episode; times are in ``[0, n_slots)``.
    rng : numpy.random.Generator
        The only source of randomness.  The GA owns it: :meth:`state_dict` saves
        and :meth:`load_state_dict` restores its state, so give each algorithm
        its own generator.
    start : int array ``(n_groups, L, 2)`` or None
        A genome to start from (a warm start, e.g. another run's best): generation 0
        is then this genome and ``population - 1`` mutants of it (the GA's own
        mutation), instead of random genomes.
    speed_levels : int
        0 (the paper's): no speed genes. K > 0: every chromosome also evolves its
        primitive speed as one of K levels, a speed gene (:mod:`evohum.search.genome`;
        genomes are then ``(n_groups, L + 1, 2)``).

    Generation 0 is ``population`` random genomes (quiet ones with the
    ``initial_change_prob`` option).  Each later generation is the
    ``elitism`` best of the previous one, unchanged, plus children: pairs of
    parents chosen by ``selection``, crossed with probability ``p_crossover``
    (time-cut crossover, each joint group on its own), then every chromosome of
    every child range-mutated (and type-flipped if ``p_flip > 0``) and
    post-processed.  An odd child count drops the last child of the last pair.
    """

    name = algorithm = "ga"
    Options = GAOptions
    label, short, color = "genetic algorithm", "GA", "#1f5fa8"
    always_configured = True  # the paper's: its section stays in every config.json
    takes_start = True
    races = True  # a generation is ranked within itself

    @classmethod
    def kept_per_tell(cls, options: GAOptions) -> int:
        return int(options.elitism)

    def __init__(self, options: GAOptions | Mapping[str, Any] | None, n_groups: int,
                 n_slots: int, rng: np.random.Generator, start: np.ndarray | None = None,
                 speed_levels: int = 0) -> None:
        self._setup(GAOptions, options, n_groups, n_slots, rng, speed_levels)
        shape = self.genome_shape
        if start is not None:
            start = np.asarray(start, dtype=np.int64)
            if start.shape != shape:
                raise ValueError(f"the start genome should have shape {shape} (groups, chromosome_length, 2), "
                                 f"got {start.shape}")
            try:
                validate_genome(start, n_slots, speed_levels=self.speed_levels)  # the decoding contract
            except ValueError as e:
                raise ValueError(f"the start genome breaks the genome contract: {e}") from None
        self.start = start
        #: index of the generation the next ask() returns
        self.generation = 0
        self.evaluations = 0
        #: one Summary per told generation
        self.history: list[Summary] = []
        self._population: list[np.ndarray] | None = None  # next generation to evaluate
        self._best: tuple[np.ndarray, float] | None = None
        self._fitness: np.ndarray | None = None  # of the last told generation

    # -- ask / tell -------------------------------------------------------------

    @property
    def done(self) -> bool:
        """True once generations ``0 .. options.generations`` are all told."""
        return self.generation > self.options.generations

    def ask(self) -> list[np.ndarray]:
        """The generation to evaluate next: ``population`` int64 genomes (copies).

        Calling it again before :meth:`tell` returns the same genomes.
        """
        if self.done:
            raise RuntimeError("the GA is done: all generations have been told")
        if self._population is None:
            o = self.options
            if self.start is not None:  # the warm start and its mutants
                self._population = [self.start.copy()] + [self._mutate(self.start) for _ in range(o.population - 1)]
            else:
                self._population = [
                    initial_genome(self.rng, self.n_groups, o.chromosome_length, self.n_slots, o.initial_change_prob,
                                   self.speed_levels)
                    for _ in range(o.population)
                ]
        return [g.copy() for g in self._population]

    def tell(self, fitness, fell, metrics=None) -> Summary:
        """Record the asked generation's results and breed the next one.

        fitness: float ``(population,)``, in ask() order, all finite (a task maps
        failures to a finite fitness; non-finite raises ``ValueError``).
        fell: bool ``(population,)``, whether each episode ended in a fall.
        metrics: the evaluations' task metrics; the GA does not read them.
        Returns this generation's :class:`Summary`.
        """
        if self._population is None or self.done:
            raise RuntimeError("tell() without a pending ask()")
        f, fl = check_results(fitness, fell, len(self._population))
        self._fitness = f
        summary = self._record(self._population, f, fl)
        self._population = None if self.done else self._breed(self._population, f)
        return summary

    # -- variation ----------------------------------------------------------------

    def _select(self, fitness: np.ndarray, k: int) -> np.ndarray:
        if self.options.selection == "roulette":
            return roulette_select(self.rng, fitness, k)
        return tournament_select(self.rng, fitness, k, self.options.tournament_size)

    def _mutate(self, genome: np.ndarray) -> np.ndarray:
        o = self.options
        return mutate_genome(self.rng, genome, o.p_mut, o.mutation_lower, o.mutation_upper, o.p_flip, self.n_slots,
                             self.speed_levels)

    def _breed(self, population: list[np.ndarray], fitness: np.ndarray) -> list[np.ndarray]:
        o, rng = self.options, self.rng
        elite = np.argsort(-fitness, kind="stable")[: o.elitism]
        n_children = o.population - o.elitism
        parents = self._select(fitness, 2 * ((n_children + 1) // 2)).reshape(-1, 2)
        children: list[np.ndarray] = []
        for ia, ib in parents:
            a, b = population[ia], population[ib]
            c1, c2 = a.copy(), b.copy()
            if rng.random() < o.p_crossover:
                for g in range(self.n_groups):
                    c1[g], c2[g] = crossover(rng, a[g], b[g], self.n_slots)
            children += [c1, c2]
        children = [self._mutate(c) for c in children[:n_children]]
        return [population[i].copy() for i in elite] + children

    # -- checkpoints --------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume bit-exactly, as JSON-ready Python objects.

        Holds the options, sizes, generation counter, evaluation count, the next
        generation to evaluate (``None`` before the first ask or once done), the
        fitness of the last told generation (its parents; kept for inspection,
        resuming does not need it), the best so far, the history and the
        generator's state.
        """
        return {
            **self._state_header(),
            "population": None if self._population is None
            else [to_json(g) for g in self._population],
            "fitness": None if self._fitness is None else self._fitness.tolist(),
            "best": None if self._best is None
            else {"genome": to_json(self._best[0]), "fitness": self._best[1]},
            "history": [s.to_dict() for s in self.history],
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` output (e.g. after a JSON round trip).

        The options and sizes must equal this instance's (``ValueError``
        otherwise); the generator passed to the constructor gets the saved state.
        """
        genome = self._check_state(state)

        pop = state["population"]
        if pop is not None and len(pop) != self.options.population:
            raise ValueError(
                f"state population has {len(pop)} genomes, expected {self.options.population}"
            )
        self._population = None if pop is None else [genome(g) for g in pop]
        best = state["best"]
        self._best = None if best is None else (genome(best["genome"]), float(best["fitness"]))
        fit = state["fitness"]
        self._fitness = None if fit is None else np.array(fit, dtype=np.float64)
        self.generation = int(state["generation"])
        self.evaluations = int(state["evaluations"])
        self.history = [Summary(**s) for s in state["history"]]
        self.rng.bit_generator.state = state["rng"]

