"""What the genetic algorithm and the hill climber share: the per-tell
:class:`Summary` (a row of ``history.csv``), the record of the best so far
(:class:`SearchRecord`), and the checks of told results and saved states.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, Callable

import numpy as np

from evohum.rundir import HISTORY_FIELDS  # re-exported: the columns of history.csv
from evohum.search.base import SearchAlgorithm
from evohum.search.genome import from_json, validate_genome
from evohum.search.operators import check_fitness

__all__ = ["HISTORY_FIELDS", "STATE_VERSION", "Summary", "SearchRecord", "check_results", "check_state"]

#: Version of the saved search states (state_dict) both searches write.
STATE_VERSION = 1


@dataclasses.dataclass(frozen=True)
class Summary:
    """What one told generation (GA) or batch (hill climbing) looked like.

    generation: index of the generation/batch, 0 = the first.
    evaluations: evaluations told so far, this one included.
    best_fitness, mean_fitness: over this generation's evaluations.
    best_so_far: best fitness over all evaluations so far.
    fall_rate: share of this generation's evaluations that fell, in [0, 1].
    """

    generation: int
    evaluations: int
    best_fitness: float
    best_so_far: float
    mean_fitness: float
    fall_rate: float

    @classmethod
    def of(cls, generation: int, evaluations: int, fitness: np.ndarray, fell: np.ndarray,
           best_so_far: float) -> Summary:
        return cls(
            generation=int(generation),
            evaluations=int(evaluations),
            best_fitness=float(fitness.max()),
            best_so_far=float(best_so_far),
            mean_fitness=float(fitness.mean()),
            fall_rate=float(fell.mean()),
        )

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def as_row(self, algorithm: str) -> tuple:
        """The ``history.csv`` row, in :data:`HISTORY_FIELDS` order."""
        return (algorithm, *(getattr(self, name) for name in HISTORY_FIELDS[1:]))


def check_results(fitness, fell, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``fitness`` float64 ``(n,)`` all finite, ``fell`` bool ``(n,)``; else ValueError."""
    f = check_fitness(fitness)
    if f.shape != (n,):
        raise ValueError(f"fitness.size should be {n} (the genomes asked), got {f.size}")
    fl = np.asarray(fell)
    if fl.shape != (n,):
        raise ValueError(f"fell should have shape ({n},), got shape {fl.shape}")
    if fl.dtype != bool:
        if fl.dtype.kind not in "iu" or not np.isin(fl, (0, 1)).all():
            raise ValueError(f"fell should be booleans (or 0/1), got dtype {fl.dtype}")
        fl = fl.astype(bool)
    return f, fl


def check_state(state: Mapping[str, Any], algorithm: str, expected: dict[str, Any],
                 rng: np.random.Generator) -> None:
    if state.get("algorithm") != algorithm:
        raise ValueError(f"state is for algorithm {state.get('algorithm')!r}, not {algorithm!r}")
    if state.get("version") != STATE_VERSION:
        raise ValueError(f"state version should be {STATE_VERSION}, got {state.get('version')!r}")
    for key, value in expected.items():
        if state.get(key) != value:
            raise ValueError(f"state {key} {state.get(key)!r} does not match this run's {value!r}")
    name = type(rng.bit_generator).__name__
    if state["rng"].get("bit_generator") != name:
        raise ValueError(f"state rng is {state['rng'].get('bit_generator')}, this run's is {name}")


class SearchRecord(SearchAlgorithm):
    """Best-so-far and the per-tell history, shared by the GA and the hill climber.
    The subclass sets ``generation``, ``evaluations``, ``history``, ``_best`` and
    ``_unit`` (what one tell is called, for messages)."""

    _unit = "generation"

    def _state_header(self) -> dict[str, Any]:
        """What every saved state starts with: the algorithm, the state version, the
        options, the sizes and the counters (:func:`check_state` checks the first five)."""
        header = {"algorithm": self.algorithm, "version": STATE_VERSION, "options": self.options.to_dict(),
                  "n_groups": self.n_groups, "n_slots": self.n_slots, "generation": self.generation,
                  "evaluations": self.evaluations}
        if self.speed_levels:  # only then, so that a state without speed genes reads as before
            header["speed_levels"] = self.speed_levels
        return header

    def _check_state(self, state: Mapping[str, Any]) -> Callable[[Any], np.ndarray]:
        """Check a saved state against this search (:func:`check_state`: algorithm,
        version, options, sizes, generator); returns the reader of its genomes, which
        refuses one of another shape."""
        check_state(state, self.algorithm, {
            "options": self.options.to_dict(), "n_groups": self.n_groups, "n_slots": self.n_slots,
            "speed_levels": self.speed_levels or None,
        }, self.rng)
        shape = self.genome_shape

        def genome(obj) -> np.ndarray:
            g = from_json(obj)
            if g.shape != shape:
                raise ValueError(f"state genome should have shape {shape}, got {g.shape}")
            return validate_genome(g, self.n_slots, speed_levels=self.speed_levels)

        return genome

    def _setup(self, options_type, options, n_groups: int, n_slots: int, rng: np.random.Generator,
               speed_levels: int = 0) -> None:
        """The constructor checks both searches share: the generator, the options table,
        that a chromosome's distinct times fit in the slots, and the speed levels (0: no
        speed genes; K: every chromosome carries one, :mod:`evohum.search.genome`)."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng should be a numpy.random.Generator, got {type(rng).__name__}")
        self.options = options_type.coerce(options)
        if self.options.chromosome_length > n_slots:
            raise ValueError(
                f"chromosome_length ({self.options.chromosome_length}) should be <= n_slots "
                f"({n_slots}): the times of a chromosome are distinct"
            )
        self.n_groups = int(n_groups)
        self.n_slots = int(n_slots)
        if isinstance(speed_levels, bool) or not isinstance(speed_levels, (int, np.integer)) or speed_levels < 0:
            raise ValueError(f"speed_levels should be an int >= 0 (0: no speed genes), got {speed_levels!r}")
        self.speed_levels = int(speed_levels)
        self.rng = rng

    @property
    def genome_shape(self) -> tuple[int, int, int]:
        """``(n_groups, L, 2)``, ``L`` the chromosome length plus its speed gene if any."""
        return (self.n_groups, self.options.chromosome_length + (1 if self.speed_levels else 0), 2)

    def _record(self, genomes, f: np.ndarray, fl: np.ndarray) -> Summary:
        """Count a told batch: best so far (first found wins ties), summary, history."""
        j = int(np.argmax(f))
        if self._best is None or f[j] > self._best[1]:
            self._best = (genomes[j].copy(), float(f[j]))
        self.evaluations += len(f)
        summary = Summary.of(self.generation, self.evaluations, f, fl, self._best[1])
        self.history.append(summary)
        self.generation += 1
        return summary

    @property
    def summary(self) -> Summary | None:
        """The last told summary (None before the first tell)."""
        return self.history[-1] if self.history else None

    @property
    def best(self) -> tuple[np.ndarray, float]:
        """``(genome, fitness)`` of the best evaluated genome so far (first found wins ties)."""
        if self._best is None:
            raise RuntimeError(f"no {self._unit} has been told yet")
        return self._best[0].copy(), self._best[1]
