"""The search's option tables: the ``ga``, ``hillclimb``, ``cmaes`` and ``mapelites`` sections
of a configuration.

>>> GAOptions.from_dict({"population": 20}).population
20
>>> GAOptions.from_dict({"poplation": 20})
Traceback (most recent call last):
...
ValueError: unknown key 'poplation' in ga options; did you mean 'population'?
>>> GAOptions(p_mut=1)  # ints are accepted where floats are expected
GAOptions(population=100, generations=50, chromosome_length=30, p_mut=1.0, mutation_lower=-5, mutation_upper=5, p_crossover=0.9, selection='roulette', tournament_size=2, elitism=1, p_flip=0.0, initial_change_prob=None)
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal

from evohum.options import Options

__all__ = ["GAOptions", "HillClimbOptions", "CMAESOptions", "MapElitesOptions"]


@dataclasses.dataclass(frozen=True)
class GAOptions(Options):
    """Generational GA settings; defaults are the paper's Table 3 where it gives them.

    population (100), generations (50):
        Table 3.  ``generations`` counts the bred generations after the initial
        population (generation 0), so ``population * (generations + 1)`` genomes are
        evaluated.
    chromosome_length (30):
        genes per joint group, Table 3.
    p_mut (0.1):
        per-gene probability of range mutation, Table 3 (read as in the paper's
        text; see :func:`evohum.search.operators.range_mutation`).
    mutation_lower (-5), mutation_upper (5):
        range of the time perturbation in slots.  The paper does not give the
        bounds; +-5 slots is our choice (a local move, a few primitive actions).
    p_crossover (0.9):
        probability that a selected pair is crossed (per joint group, time-cut
        crossover), Table 3.
    selection ('roulette'):
        'roulette' (Table 3) or 'tournament' (of ``tournament_size``).
    elitism (1):
        best individuals copied unchanged into the next generation.  The paper
        does not say; one elite keeps the best-so-far monotone and costs nothing,
        since an unchanged genome is not simulated again (the run caches results
        by :func:`evohum.genome.genome_key`).
    p_flip (0.0):
        per-gene probability of flipping a type after range mutation.  Not in the
        paper (0 keeps its operator set); types then change only by crossover.
    initial_change_prob (None):
        None: generation 0 is uniformly random genomes (the paper's reading). A
        probability p: "quiet" genomes instead, whose types in time order change with
        probability p, so that most genes are "still" and the joints move little
        (:func:`evohum.genome.quiet_genome`). Not in the paper: a deviation, named
        where a task version uses it.
    """

    section: ClassVar[str] = "ga"

    population: int = 100
    generations: int = 50
    chromosome_length: int = 30
    p_mut: float = 0.1
    mutation_lower: int = -5
    mutation_upper: int = 5
    p_crossover: float = 0.9
    selection: Literal["roulette", "tournament"] = "roulette"
    tournament_size: int = 2
    elitism: int = 1
    p_flip: float = 0.0
    initial_change_prob: float | None = None

    omit_at_default: ClassVar[tuple[str, ...]] = ("initial_change_prob",)

    def check(self) -> None:
        _check_sizes(self, min_population=2)
        for name in ("p_mut", "p_crossover", "p_flip"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                self._fail(name, "in [0, 1]")
        _check_change_prob(self)
        _check_bounds(self)
        if self.tournament_size < 1:
            self._fail("tournament_size", ">= 1")
        if not 0 <= self.elitism < self.population:
            self._fail("elitism", f"in [0, population) = [0, {self.population})")


@dataclasses.dataclass(frozen=True)
class HillClimbOptions(Options):
    """Next-ascent hill climbing settings.

    population (100), generations (50):
        size only the evaluation budget, ``population * (generations + 1)``, the
        GA's, so the two compare at equal cost.
    chromosome_length (30):
        genes per joint group, as the GA.
    mutation_lower (-5), mutation_upper (5):
        a neighbour moves one time by a non-zero offset in this range (mod
        ``n_slots``), the GA's mutation range; or flips one type.
    batch_size (None = population):
        candidates per ask(); with the default one batch is one GA generation's
        worth of evaluations, so history rows line up.
    initial_change_prob (None):
        each climb's (and restart's) starting genome, as the GA's generation 0:
        None uniformly random, a probability p a quiet genome.
    """

    section: ClassVar[str] = "hillclimb"

    population: int = 100
    generations: int = 50
    chromosome_length: int = 30
    mutation_lower: int = -5
    mutation_upper: int = 5
    batch_size: int | None = None
    initial_change_prob: float | None = None

    omit_at_default: ClassVar[tuple[str, ...]] = ("initial_change_prob",)

    @property
    def budget(self) -> int:
        """Total evaluations: ``population * (generations + 1)``."""
        return self.population * (self.generations + 1)

    def check(self) -> None:
        _check_sizes(self, min_population=1)
        _check_change_prob(self)
        _check_bounds(self)
        if self.batch_size is not None and self.batch_size < 1:
            self._fail("batch_size", ">= 1 or None")


@dataclasses.dataclass(frozen=True)
class CMAESOptions(Options):
    """CMA-ES settings (pycma, :mod:`evohum.search.cmaes`; docs/guide/search.md).

    population (100), generations (50):
        lambda, the samples per generation, and the generations after the first, so a run
        spends ``population * (generations + 1)`` evaluations, the GA's budget.
    chromosome_length (30):
        genes per joint group; unset, the GA section's (a task's default).
    sigma0 (0.1):
        the initial step size, in units of the whole episode for a transition time (0.1
        of the episode) and of the type variables, which start at +-sigma0 (so a type flips
        at a one-sigma step).
    diagonal (False):
        pycma's ``CMA_diagonal``: a diagonal covariance (linear cost in the dimension)
        instead of the full one.
    restart (True):
        when pycma's own termination criteria hold (a flat or converged distribution),
        start again from a new random mean, with the budget left.
    initial_change_prob (None):
        the mean's starting genome (and each restart's), as the GA's generation 0; unset,
        the GA section's.
    """

    section: ClassVar[str] = "cmaes"

    population: int = 100
    generations: int = 50
    chromosome_length: int = 30
    sigma0: float = 0.1
    diagonal: bool = False
    restart: bool = True
    initial_change_prob: float | None = None

    def check(self) -> None:
        _check_sizes(self, min_population=2)
        if not 0.0 < self.sigma0 <= 1.0:
            self._fail("sigma0", "in (0, 1]")
        _check_change_prob(self)


@dataclasses.dataclass(frozen=True)
class MapElitesOptions(Options):
    """MAP-Elites settings (an archive of pyribs, :mod:`evohum.search.mapelites`).

    population (100), generations (50):
        genomes per ask, and the asks after the first (random genomes), so a run spends
        ``population * (generations + 1)`` evaluations, the GA's budget.
    bins ([10, 10]):
        cells of the archive along each of the task's two behaviour descriptors.
    chromosome_length, p_mut, mutation_lower, mutation_upper, initial_change_prob:
        the GA's genes and range mutation (the emitter is the GA's mutation of an elite
        drawn uniformly from the archive); unset, the GA section's.
    p_flip (0.05):
        per-gene probability of flipping a type after range mutation. The GA's is 0 (the
        paper's operator set), where crossover mixes types; MAP-Elites has no crossover, so
        without a flip its types would never change from generation 0's.
    """

    section: ClassVar[str] = "mapelites"

    population: int = 100
    generations: int = 50
    bins: tuple[int, int] = (10, 10)
    chromosome_length: int = 30
    p_mut: float = 0.1
    mutation_lower: int = -5
    mutation_upper: int = 5
    p_flip: float = 0.05
    initial_change_prob: float | None = None

    def check(self) -> None:
        _check_sizes(self, min_population=1)
        if min(self.bins) < 1:
            self._fail("bins", "two whole numbers >= 1")
        for name in ("p_mut", "p_flip"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                self._fail(name, "in [0, 1]")
        _check_change_prob(self)
        _check_bounds(self)


def _check_sizes(opts: Options, min_population: int) -> None:
    """The sizes every search's options have: population, generations, chromosome_length."""
    if opts.population < min_population:
        opts._fail("population", f">= {min_population}")
    if opts.generations < 0:
        opts._fail("generations", ">= 0")
    if opts.chromosome_length < 1:
        opts._fail("chromosome_length", ">= 1")


def _check_change_prob(opts: Options) -> None:
    p = opts.initial_change_prob
    if p is not None and not (isinstance(p, (int, float)) and 0.0 <= p <= 1.0):
        opts._fail("initial_change_prob", "None or in [0, 1]")


def _check_bounds(opts: Options) -> None:
    if opts.mutation_lower > opts.mutation_upper:
        raise ValueError(
            f"{opts.section} options need mutation_lower <= mutation_upper, "
            f"got [{opts.mutation_lower}, {opts.mutation_upper}]"
        )
    if opts.mutation_lower == opts.mutation_upper == 0:
        raise ValueError(f"{opts.section} mutation range [0, 0] holds no non-zero offset")
