"""The one interface every search algorithm has (docs/guide/search.md).

A search is asked for genomes and told their fitness; it never evaluates anything.
Its whole state, every random state included, is a JSON-ready dict, so a run resumes
to the same bytes. What differs between algorithms, and that the run loop needs to
know, is a class attribute here, never a test of the algorithm's name elsewhere:

``name``               registry key, options section and ``history.csv``'s first column
``Options``            its options table (:class:`evohum.options.Options`, ``section = name``)
``label``, ``short``, ``color``, ``track_label``   how the figures, reports and the
                       viewer name and draw it
``row_per_tell``       a ``history.csv`` row per tell (the GA's generations), or False: a
                       row per block of ``population`` evaluations (the hill climber,
                       told in small batches)
``always_configured``  its options section is in every run's configuration, run or not
                       (the paper's two, whose config.json must stay as it was)
``takes_start``        it accepts a warm start genome (``run.start_from``)
``keeps_archive``      it keeps an archive of behaviours (:meth:`SearchAlgorithm.archive`), which a run
                       writes (``archive.csv``) and replay reads by cell
``inherits``           keys its section takes from the GA's section when it does not set
                       them itself (the chromosome length, a task's initial genomes)
``races``              under a raced task (``robust_race < 1``) its batches are raced (a
                       GA generation, a CMA-ES population: ranked within the batch); False:
                       every genome it asks is scored in every world (the hill climber
                       compares a genome with one from an earlier batch, an archive keeps
                       genomes of many batches)

>>> from evohum.search import get_algorithm
>>> ga = get_algorithm("ga")
>>> ga.Options.section, ga.row_per_tell, ga.takes_start
('ga', True, True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from evohum.options import Options

__all__ = ["Descriptor", "SearchProblem", "SearchAlgorithm"]


@dataclasses.dataclass(frozen=True)
class Descriptor:
    """A behaviour descriptor for a quality-diversity archive: the task metric it is
    read from, the range the archive's cells span (values outside land in the edge
    cells), and a label for figures."""

    metric: str
    low: float
    high: float
    label: str = ""

    def __post_init__(self) -> None:
        if not self.low < self.high:
            raise ValueError(f"descriptor {self.metric!r}: low ({self.low}) should be < high ({self.high})")


@dataclasses.dataclass(frozen=True)
class SearchProblem:
    """What a search is told of the problem: the genome's sizes and, for algorithms that
    keep an archive of behaviours, the task's descriptors and verdicts (boolean metrics
    that say the behaviour succeeded)."""

    n_groups: int
    n_slots: int
    speed_levels: int = 0
    descriptors: tuple[Descriptor, ...] = ()
    verdicts: tuple[str, ...] = ()


class SearchAlgorithm:
    """Base of the registered search algorithms (the protocol, with the defaults most
    algorithms share). A subclass implements ``ask()``, ``tell(fitness, fell, metrics=None)``,
    ``done``, ``best``, ``state_dict()`` and ``load_state_dict(state)``; ``metrics`` are the
    evaluations' task metrics (dicts), which only an archive needs."""

    name: ClassVar[str] = ""
    Options: ClassVar[type[Options]]
    label: ClassVar[str] = ""
    short: ClassVar[str] = ""
    color: ClassVar[str | None] = None
    #: its name on a replay's tracks (viewer, filmstrip, video); "": its label
    track_label: ClassVar[str] = ""
    row_per_tell: ClassVar[bool] = True
    always_configured: ClassVar[bool] = False
    takes_start: ClassVar[bool] = False
    keeps_archive: ClassVar[bool] = False
    inherits: ClassVar[tuple[str, ...]] = ()
    races: ClassVar[bool] = False

    @classmethod
    def kept_per_tell(cls, options: Options) -> int:
        """Genomes of a told batch it carries unchanged into the next batch, ranked by
        their fitness in the batch (the GA's elitism): in a raced run each must be a raced
        genome, so at most the raced count. Default 0."""
        return 0

    @classmethod
    def budget(cls, options: Options) -> int:
        """Evaluations a run of ``options`` spends: ``population * (generations + 1)``, the
        paper GA's budget, so every algorithm compares at the same cost."""
        return options.population * (options.generations + 1)

    @classmethod
    def section_defaults(cls, own: dict[str, Any], sections: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
        """This algorithm's raw options section, completed from the other raw sections of
        the configuration (``sections``, by name): by default the :attr:`inherits` keys of the
        GA's section it does not set itself."""
        out = dict(own)
        source = sections.get("ga", {})
        for key in cls.inherits:
            if key in source:
                out.setdefault(key, source[key])
        return out

    @classmethod
    def create(cls, options: Options, problem: SearchProblem, rng: np.random.Generator,
               start: np.ndarray | None = None) -> SearchAlgorithm:
        """An instance for ``problem``, drawing from ``rng`` only (``start``: a warm start
        genome, for an algorithm that :attr:`takes_start`)."""
        if start is not None and not cls.takes_start:
            raise ValueError(f"{cls.name} takes no start genome")
        kwargs = {"start": start} if cls.takes_start else {}
        return cls(options, problem.n_groups, problem.n_slots, rng, speed_levels=problem.speed_levels, **kwargs)

    def archive(self):
        """The archive of behaviours (an :class:`evohum.search.mapelites.Archive`), for an
        algorithm that keeps one; None otherwise."""
        return None

    # The subclass's part of the protocol, for the documentation and type checkers.
    def ask(self) -> list[np.ndarray]:  # pragma: no cover - every subclass overrides it
        raise NotImplementedError

    def tell(self, fitness, fell, metrics: Sequence[Mapping[str, Any]] | None = None):  # pragma: no cover
        raise NotImplementedError
