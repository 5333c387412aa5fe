"""CMA-ES over the chromosome, with pycma (``cma``, the reference implementation).

The encoding (docs/guide/search.md, "CMA-ES"): a genome of ``n_groups`` chromosomes
of ``L`` genes is a real vector of ``n_groups * (2L [+ 1])`` variables, per group
``L`` time variables, ``L`` type variables and (with speed genes) one speed variable:

- a transition time is the time variable on a circle, ``u = x mod 1``, in slots
  ``floor(u * n_slots)``; times that collide move to the nearest free slot (taken in the
  order of ``u``), and post-processing puts the earliest at 0 (the GA's own repair;
  the chromosome is circular for the GA's mutation too);
- a type is 1 where its variable is > 0, else 0;
- a speed level is ``floor(x * K)`` clipped to ``[0, K)``.

pycma samples the vectors, evohum decodes and evaluates them, and pycma is told the
vectors it sampled with the negated fitness (pycma minimises, evohum maximises).

Randomness: pycma's ``seed`` option reseeds numpy's *global* generator (and 0 means
"from the clock", pycma issues #54 and #111). Here pycma's option ``randn``, its only
source of normal numbers, is a generator of the algorithm's own, seeded from the
run's; ``seed`` is off, so no global state is read or written. The saved state holds
no pycma object: it holds each (re)start's mean, its generator's seed and the fitness
told, and resuming rebuilds pycma's state by telling it the same values again
(deterministic arithmetic, no evaluation), so a resumed run is the uninterrupted one
bit for bit.

>>> import numpy as np
>>> es = CMAES({"population": 6, "generations": 2, "chromosome_length": 3},
...            n_groups=1, n_slots=10, rng=np.random.default_rng(0))
>>> while not es.done:
...     genomes = es.ask()
...     summary = es.tell([float(g[..., 0].sum()) for g in genomes], [False] * len(genomes))
>>> summary.evaluations
18
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from evohum.search.genome import (
    SPEED_TYPE,
    TIME,
    TYPE,
    initial_genome,
    postprocess,
    speed_rows,
    to_json,
)
from evohum.search.options import CMAESOptions
from evohum.search.record import SearchRecord, Summary, check_results

__all__ = ["CMAES", "encode", "decode"]


class _Normal:
    """pycma's ``randn``: ``randn(n, dim)`` standard normals from a generator of our own."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape) -> np.ndarray:
        return self.rng.standard_normal(shape)


def encode(genome: np.ndarray, n_slots: int, speed_levels: int, type_scale: float) -> np.ndarray:
    """A genome's vector: slot centres for times, ``+-type_scale`` for types, level
    centres for speeds (the inverse of :func:`decode` on valid genomes)."""
    genome = np.asarray(genome, dtype=np.int64)
    parts = []
    for chromosome in genome:
        speed = speed_rows(chromosome)
        genes = chromosome[~speed]
        parts += [(genes[:, TIME] + 0.5) / n_slots, np.where(genes[:, TYPE] == 1, type_scale, -type_scale)]
        if speed_levels:
            parts.append((chromosome[speed, TIME] + 0.5) / speed_levels)
    return np.concatenate(parts).astype(np.float64)


def _distinct_slots(u: np.ndarray, n_slots: int) -> np.ndarray:
    """Slots ``floor(u * n_slots)``, colliding ones moved to the nearest free slot (up
    first, on the circle), genes taken in the order of ``u``."""
    want = np.minimum((u * n_slots).astype(np.int64), n_slots - 1)
    taken = np.zeros(n_slots, dtype=bool)
    out = np.empty(len(u), dtype=np.int64)
    for k in np.argsort(u, kind="stable"):
        d = int(want[k])
        for step in range(n_slots):
            for slot in ((d + step) % n_slots, (d - step) % n_slots):
                if not taken[slot]:
                    break
            else:
                continue
            break
        taken[slot] = True
        out[k] = slot
    return out


def decode(x: np.ndarray, n_groups: int, length: int, n_slots: int, speed_levels: int) -> np.ndarray:
    """The genome ``(n_groups, length [+ 1], 2)`` of vector ``x`` (module docstring)."""
    x = np.asarray(x, dtype=np.float64)
    per = 2 * length + (1 if speed_levels else 0)
    if x.shape != (n_groups * per,):
        raise ValueError(f"x.size should be {n_groups * per}, got {x.size}")
    genome = np.empty((n_groups, length + (1 if speed_levels else 0), 2), dtype=np.int64)
    for g in range(n_groups):
        v = x[g * per:(g + 1) * per]
        genome[g, :length, TIME] = _distinct_slots(np.mod(v[:length], 1.0), n_slots)
        genome[g, :length, TYPE] = v[length:2 * length] > 0
        if speed_levels:
            genome[g, length] = (min(max(int(np.floor(v[-1] * speed_levels)), 0), speed_levels - 1), SPEED_TYPE)
    return postprocess(genome, n_slots)


class CMAES(SearchRecord):
    """CMA-ES (pycma) over genomes ``(n_groups, L, 2)``: the module docstring says how.

    Parameters are those of :class:`~evohum.search.ga.GeneticAlgorithm` (no warm start),
    with :class:`~evohum.search.options.CMAESOptions`. Each ``ask()`` is one generation of
    ``population`` samples; history.csv has a row per generation.
    """

    name = algorithm = "cmaes"
    races = True  # a population is ranked within itself (its weights)
    Options = CMAESOptions
    label, short, color = "CMA-ES", "CMA-ES", "#2a9d55"
    inherits = ("chromosome_length", "initial_change_prob")

    def __init__(self, options: CMAESOptions | Mapping[str, Any] | None, n_groups: int, n_slots: int,
                 rng: np.random.Generator, speed_levels: int = 0) -> None:
        self._setup(CMAESOptions, options, n_groups, n_slots, rng, speed_levels)
        self.generation = 0
        self.evaluations = 0
        self.history: list[Summary] = []
        self._best: tuple[np.ndarray, float] | None = None
        #: the (re)starts: {"mean": [...], "seed": int, "fitness": [[...] per generation]}
        self._starts: list[dict[str, Any]] = []
        self._es = None
        self._pending: tuple[np.ndarray, list[np.ndarray]] | None = None

    @property
    def done(self) -> bool:
        return self.generation > self.options.generations

    @property
    def restarts(self) -> int:
        """How many times the search started again (0: one run of pycma)."""
        return max(len(self._starts) - 1, 0)

    # -- pycma ----------------------------------------------------------------------------
    def _new_es(self, mean: np.ndarray, seed: int):
        import cma

        o = self.options
        opts = {"popsize": o.population, "randn": _Normal(seed), "seed": float("nan"), "CMA_diagonal": o.diagonal,
                "verbose": -9, "verb_log": 0, "verb_disp": 0, "maxiter": np.inf, "maxfevals": np.inf}
        with warnings.catch_warnings():  # pycma's notes (flat fitness, ...) are not this run's errors
            warnings.simplefilter("ignore")
            return cma.CMAEvolutionStrategy(mean, o.sigma0, opts)

    def _start(self) -> None:
        """A (re)start: a new random mean (as the GA's generation 0) and generator seed."""
        o = self.options
        genome = initial_genome(self.rng, self.n_groups, o.chromosome_length, self.n_slots, o.initial_change_prob,
                                self.speed_levels)
        mean = encode(genome, self.n_slots, self.speed_levels, o.sigma0)
        seed = int(self.rng.integers(2**63))
        self._starts.append({"mean": mean.tolist(), "seed": seed, "fitness": []})
        self._es = self._new_es(mean, seed)

    def _decode(self, x: np.ndarray) -> np.ndarray:
        return decode(x, self.n_groups, self.options.chromosome_length, self.n_slots, self.speed_levels)

    @staticmethod
    def _tell_es(es, xs: np.ndarray, fitness: np.ndarray) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            es.tell(list(xs), (-fitness).tolist())  # pycma minimises

    @staticmethod
    def _ask_es(es) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return np.array(es.ask(), dtype=np.float64)

    def _stopped(self) -> bool:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return bool(self._es.stop())

    # -- ask / tell -------------------------------------------------------------------------
    def ask(self) -> list[np.ndarray]:
        """One generation: ``population`` int64 genomes (copies); idempotent until tell()."""
        if self.done:
            raise RuntimeError("CMA-ES is done: all generations have been told")
        if self._pending is None:
            if self._es is None:
                self._start()
            xs = self._ask_es(self._es)
            self._pending = (xs, [self._decode(x) for x in xs])
        return [g.copy() for g in self._pending[1]]

    def tell(self, fitness, fell, metrics=None) -> Summary:
        """Record the asked generation's fitness (finite, ask() order) and falls, and update
        the distribution; returns the generation's :class:`Summary`."""
        if self._pending is None or self.done:
            raise RuntimeError("tell() without a pending ask()")
        xs, genomes = self._pending
        f, fl = check_results(fitness, fell, len(genomes))
        summary = self._record(genomes, f, fl)
        self._tell_es(self._es, xs, f)
        self._starts[-1]["fitness"].append(f.tolist())
        self._pending = None
        if not self.done and self.options.restart and self._stopped():
            self._start()
        return summary

    # -- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume bit-exactly, JSON-ready: the counters, the best, the
        history, each (re)start's mean, seed and told fitness, and the generator's state.
        The pending generation is not saved: it is asked again from the rebuilt state."""
        return {
            **self._state_header(),
            "starts": self._starts,
            "best": None if self._best is None else {"genome": to_json(self._best[0]), "fitness": self._best[1]},
            "history": [s.to_dict() for s in self.history],
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` output: pycma's state is rebuilt by telling each
        (re)start's ES the saved fitness of its generations again, in order."""
        genome = self._check_state(state)
        starts = state["starts"]
        if not isinstance(starts, list):
            raise TypeError("state starts should be a list")
        n = 2 * self.options.chromosome_length + (1 if self.speed_levels else 0)
        es = None
        for start in starts:
            mean = np.array(start["mean"], dtype=np.float64)
            if mean.shape != (self.n_groups * n,):
                raise ValueError(f"state mean should have {self.n_groups * n} values, got {mean.size}")
            es = self._new_es(mean, int(start["seed"]))
            for f in start["fitness"]:
                f = np.array(f, dtype=np.float64)
                if f.shape != (self.options.population,) or not np.isfinite(f).all():
                    raise ValueError("state fitness should be finite, population values per generation")
                self._tell_es(es, self._ask_es(es), f)
                if self.options.restart:  # as tell() asks it, in case asking changes pycma's state
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        es.stop()
        told = sum(len(s["fitness"]) for s in starts)
        if told != int(state["generation"]):
            raise ValueError(f"state holds {told} told generations, its counter says {state['generation']}")
        best = state["best"]
        self._best = None if best is None else (genome(best["genome"]), float(best["fitness"]))
        self.generation = int(state["generation"])
        self.evaluations = int(state["evaluations"])
        self.history = [Summary(**s) for s in state["history"]]
        self._starts = [{"mean": list(s["mean"]), "seed": int(s["seed"]), "fitness": [list(f) for f in s["fitness"]]}
                        for s in starts]
        self._es = es
        self._pending = None
        self.rng.bit_generator.state = state["rng"]
