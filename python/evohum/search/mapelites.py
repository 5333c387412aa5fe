"""MAP-Elites over the chromosome, on a pyribs archive (``ribs``).

The archive is a :class:`ribs.archives.GridArchive` over the task's two behaviour
descriptors (:attr:`evohum.tasks.Task.descriptors`, read from each episode's task
metrics), ``bins`` cells along each; a cell keeps the fittest genome that landed in
it (the first one found, on a tie). Generation 0 is ``population`` random genomes
(the GA's generation 0); every later ask is ``population`` children, each the GA's
mutation of an elite drawn uniformly from the archive with the algorithm's own
generator. The run writes the archive (``archive.csv``) and its map (``archive.png``),
marking the cells whose elite holds the task's verdicts, and its course
(``archive-course.csv``, ``archive-course.png``: filled cells, marked cells and the
QD-score after each generation); its ``best.json`` entry is the archive's best elite.

The saved state holds the archive's elites themselves (cell, genome, fitness,
descriptors, verdict, fall, when found), so a resumed run rebuilds the same archive.

>>> import numpy as np
>>> from evohum.search.base import Descriptor
>>> me = MapElites({"population": 6, "generations": 2, "chromosome_length": 3, "bins": [4, 4]},
...                n_groups=1, n_slots=10, rng=np.random.default_rng(0),
...                descriptors=(Descriptor("a", 0, 30), Descriptor("b", 0, 2)))
>>> while not me.done:
...     genomes = me.ask()
...     metrics = [{"a": float(g[..., 0].sum()), "b": float(g[..., 1].sum())} for g in genomes]
...     summary = me.tell([m["a"] for m in metrics], [False] * len(genomes), metrics)
>>> summary.evaluations, 1 <= len(me.archive().elites) <= 16
(18, True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from evohum.search.base import Descriptor, SearchProblem
from evohum.search.genome import from_json, initial_genome, to_json, validate_genome
from evohum.search.operators import mutate_genome
from evohum.search.options import MapElitesOptions
from evohum.search.record import SearchRecord, Summary, check_results

__all__ = ["MapElites", "Archive", "Elite"]


@dataclasses.dataclass(frozen=True)
class Elite:
    """One cell's elite: its cell (one index per descriptor), genome, fitness, descriptor
    values, whether it holds the task's verdicts (``marked``) and fell, and the evaluation
    (1-based, in the run's order) that found it."""

    cell: tuple[int, int]
    genome: np.ndarray
    fitness: float
    measures: tuple[float, float]
    marked: bool
    fell: bool
    found_at: int

    def to_json(self) -> dict[str, Any]:
        return {"cell": list(self.cell), "genome": to_json(self.genome), "fitness": self.fitness,
                "measures": list(self.measures), "marked": self.marked, "fell": self.fell, "found_at": self.found_at}


@dataclasses.dataclass(frozen=True)
class Archive:
    """What a MAP-Elites run holds: the descriptors, the cells along each, and the elites
    in cell order."""

    descriptors: tuple[Descriptor, ...]
    bins: tuple[int, int]
    elites: tuple[Elite, ...]
    #: after each generation: ``generation``, ``evaluations``, ``elites`` (filled cells),
    #: ``behaviours`` (marked cells) and ``qd_score`` (the elites' fitnesses summed, the
    #: QD-score with offset 0); from the first generation, or from a resume of a
    #: checkpoint that predates it
    course: tuple[dict, ...] = ()

    def edges(self, axis: int) -> np.ndarray:
        """The cell boundaries along descriptor ``axis`` (``bins[axis] + 1`` values)."""
        d = self.descriptors[axis]
        return np.linspace(d.low, d.high, self.bins[axis] + 1)

    def grid(self) -> np.ndarray:
        """Fitness by cell, ``bins`` shaped (descriptor 0 along rows), NaN where empty."""
        out = np.full(self.bins, np.nan)
        for e in self.elites:
            out[e.cell] = e.fitness
        return out


class MapElites(SearchRecord):
    """MAP-Elites with the GA's mutation as its emitter (the module docstring says how).

    Parameters are those of :class:`~evohum.search.ga.GeneticAlgorithm` (no warm start),
    with :class:`~evohum.search.options.MapElitesOptions`, plus ``descriptors`` (two
    :class:`~evohum.search.base.Descriptor`) and ``verdicts`` (the task metrics that mark
    an elite). ``tell`` needs the evaluations' task metrics.
    """

    name = algorithm = "mapelites"
    Options = MapElitesOptions
    label, short, color = "MAP-Elites", "ME", "#8e44ad"
    keeps_archive = True
    inherits = ("chromosome_length", "p_mut", "mutation_lower", "mutation_upper", "initial_change_prob")

    @classmethod
    def create(cls, options, problem: SearchProblem, rng: np.random.Generator, start=None) -> MapElites:
        if start is not None:
            raise ValueError(f"{cls.name} takes no start genome")
        return cls(options, problem.n_groups, problem.n_slots, rng, speed_levels=problem.speed_levels,
                   descriptors=problem.descriptors, verdicts=problem.verdicts)

    def __init__(self, options: MapElitesOptions | Mapping[str, Any] | None, n_groups: int, n_slots: int,
                 rng: np.random.Generator, speed_levels: int = 0, descriptors: Sequence[Descriptor] = (),
                 verdicts: Sequence[str] = ()) -> None:
        self._setup(MapElitesOptions, options, n_groups, n_slots, rng, speed_levels)
        self.descriptors = tuple(descriptors)
        if len(self.descriptors) != 2 or not all(isinstance(d, Descriptor) for d in self.descriptors):
            raise ValueError(f"MAP-Elites needs two behaviour descriptors (the task's), got {len(self.descriptors)}; "
                             f"a task says them in its `descriptors`")
        self.verdicts = tuple(verdicts)
        self.generation = 0
        self.evaluations = 0
        self.history: list[Summary] = []
        self.course: list[dict] = []
        self._best: tuple[np.ndarray, float] | None = None
        self._pending: list[np.ndarray] | None = None
        self._archive = self._new_archive()

    def _new_archive(self):
        from ribs.archives import GridArchive  # imported here: ribs and what it brings take a while

        size = int(np.prod(self.genome_shape))
        return GridArchive(solution_dim=size, dims=list(self.options.bins),
                           ranges=[(d.low, d.high) for d in self.descriptors], seed=0,
                           extra_fields={"marked": ((), np.bool_), "fell": ((), np.bool_), "found_at": ((), np.int64)})

    @property
    def done(self) -> bool:
        return self.generation > self.options.generations

    # -- ask / tell -------------------------------------------------------------------------
    def ask(self) -> list[np.ndarray]:
        """``population`` int64 genomes (copies): random ones first, then mutants of
        uniformly drawn elites; idempotent until tell()."""
        if self.done:
            raise RuntimeError("MAP-Elites is done: all generations have been told")
        if self._pending is None:
            o = self.options
            elites = self._elites()
            if not elites:
                self._pending = [initial_genome(self.rng, self.n_groups, o.chromosome_length, self.n_slots,
                                                o.initial_change_prob, self.speed_levels) for _ in range(o.population)]
            else:
                picks = self.rng.integers(len(elites), size=o.population)
                self._pending = [mutate_genome(self.rng, elites[i].genome, o.p_mut, o.mutation_lower, o.mutation_upper,
                                               o.p_flip, self.n_slots, self.speed_levels) for i in picks]
        return [g.copy() for g in self._pending]

    def _measures(self, metrics) -> np.ndarray:
        out = np.empty((len(metrics), 2))
        for i, m in enumerate(metrics):
            for j, d in enumerate(self.descriptors):
                v = m.get(d.metric) if isinstance(m, Mapping) else None
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                    raise ValueError(f"descriptor {d.metric!r} should be a finite number in every evaluation's "
                                     f"metrics, got {v!r}")
                out[i, j] = v
        return out

    def tell(self, fitness, fell, metrics=None) -> Summary:
        """Record the asked genomes' fitness, falls and task metrics (which hold the
        descriptors and verdicts), each offered to the archive in ask() order."""
        if self._pending is None or self.done:
            raise RuntimeError("tell() without a pending ask()")
        genomes = self._pending
        f, fl = check_results(fitness, fell, len(genomes))
        if metrics is None or len(metrics) != len(genomes):
            raise ValueError(f"MAP-Elites needs the task metrics of each of the {len(genomes)} genomes")
        measures = self._measures(metrics)
        for k, (g, y, fall, m, ms) in enumerate(zip(genomes, f, fl, metrics, measures)):
            marked = bool(self.verdicts) and all(m.get(v) is True for v in self.verdicts)
            self._archive.add_single(g.reshape(-1).astype(np.float64), float(y), ms, marked=marked, fell=bool(fall),
                                     found_at=self.evaluations + k + 1)
        self._pending = None
        summary = self._record(genomes, f, fl)
        elites = self._elites()
        self.course.append({"generation": summary.generation, "evaluations": self.evaluations, "elites": len(elites),
                            "behaviours": sum(e.marked for e in elites),
                            "qd_score": float(sum(e.fitness for e in elites))})
        return summary

    # -- the archive --------------------------------------------------------------------------
    def _elites(self) -> list[Elite]:
        data = self._archive.data()
        order = np.argsort(data["index"], kind="stable")
        cells = self._archive.int_to_grid_index(data["index"][order]) if len(order) else []
        return [Elite(cell=(int(c[0]), int(c[1])), genome=data["solution"][i].astype(np.int64).reshape(self.genome_shape),
                      fitness=float(data["objective"][i]), measures=(float(data["measures"][i][0]),
                                                                     float(data["measures"][i][1])),
                      marked=bool(data["marked"][i]), fell=bool(data["fell"][i]), found_at=int(data["found_at"][i]))
                for c, i in zip(cells, order)]

    def archive(self) -> Archive:
        return Archive(descriptors=self.descriptors, bins=tuple(self.options.bins), elites=tuple(self._elites()),
                       course=tuple(dict(c) for c in self.course))

    # -- checkpoints ----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume bit-exactly, JSON-ready: the counters, the elites in
        cell order, the pending genomes, the best, the history and the generator's state."""
        return {
            **self._state_header(),
            "descriptors": [dataclasses.asdict(d) for d in self.descriptors],
            "elites": [e.to_json() for e in self._elites()],
            "pending": None if self._pending is None else [to_json(g) for g in self._pending],
            "best": None if self._best is None else {"genome": to_json(self._best[0]), "fitness": self._best[1]},
            "history": [s.to_dict() for s in self.history],
            "course": [dict(c) for c in self.course],
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` output; the descriptors must be this run's."""
        genome = self._check_state(state)
        if state["descriptors"] != [dataclasses.asdict(d) for d in self.descriptors]:
            raise ValueError("state descriptors do not match this run's task")
        archive = self._new_archive()
        for e in state["elites"]:
            g = validate_genome(from_json(e["genome"]), self.n_slots, speed_levels=self.speed_levels)
            if g.shape != self.genome_shape:
                raise ValueError(f"state elite genome should have shape {self.genome_shape}, got {g.shape}")
            status = archive.add_single(g.reshape(-1).astype(np.float64), float(e["fitness"]),
                                        [float(v) for v in e["measures"]], marked=bool(e["marked"]),
                                        fell=bool(e["fell"]), found_at=int(e["found_at"]))
            if int(status["status"]) != 2:
                raise ValueError(f"state elites: two elites share cell {e['cell']}")
        pending = state["pending"]
        self._pending = None if pending is None else [genome(g) for g in pending]
        best = state["best"]
        self._best = None if best is None else (genome(best["genome"]), float(best["fitness"]))
        self.generation = int(state["generation"])
        self.evaluations = int(state["evaluations"])
        self.history = [Summary(**s) for s in state["history"]]
        self.course = [dict(c) for c in state.get("course", [])]  # absent in checkpoints that predate it
        self._archive = archive
        self.rng.bit_generator.state = state["rng"]
