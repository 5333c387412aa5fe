"""Next-ascent hill climbing, the paper's baseline (section 5), ask/tell style.

From a random genome, its single-gene neighbours are tried in a random order and
the first one that is strictly better becomes the current genome; when every
neighbour has been tried without improvement the climber restarts from a new
random genome.  A neighbour changes one gene of one chromosome: its time moved by
a non-zero offset in ``[mutation_lower, mutation_upper]`` (mod ``n_slots``) onto a
free slot, or its type flipped; then post-processed.  Moves that post-processing
would undo are left out, so every neighbour differs from the current genome.

Batching: evaluation is batched, so :meth:`NextAscentHillClimber.ask` returns the
next ``batch_size`` candidates of the sequential algorithm *assuming none of them
improves*: the untried neighbours in order, and, if they run out, a restart genome
and its neighbours.  :meth:`~NextAscentHillClimber.tell` replays them in order
exactly as the sequential climber would; the first strict improvement is
accepted and every candidate after it in the batch is discarded, still counted
as an evaluation (and still a candidate for best-so-far, since it was
evaluated).  So the search path is the sequential one; batching only costs the
discarded evaluations.  With the default ``batch_size = population`` each batch
is one GA generation's worth of evaluations, and the budget,
``population * (generations + 1)``, is the GA's.

>>> import numpy as np
>>> hc = NextAscentHillClimber({"population": 8, "generations": 2, "chromosome_length": 3},
...                            n_groups=1, n_slots=10, rng=np.random.default_rng(0))
>>> while not hc.done:
...     genomes = hc.ask()
...     summary = hc.tell([float(g[..., 0].sum()) for g in genomes], [False] * len(genomes))
>>> summary.evaluations, len(hc.history)
(24, 3)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from evohum.search.genome import (
    TIME,
    TYPE,
    genome_key,
    initial_genome,
    postprocess,
    speed_rows,
    to_json,
)
from evohum.search.operators import nonzero_offsets
from evohum.search.options import HillClimbOptions
from evohum.search.record import (
    SearchRecord,
    Summary,
    check_results,
)

__all__ = ["NextAscentHillClimber", "apply_move", "neighbour_moves"]


def neighbour_moves(genome: np.ndarray, n_slots: int, lower: int, upper: int, speed_levels: int = 0) -> np.ndarray:
    """All single-gene moves of ``genome``, int64 ``(M, 3)`` rows ``(group, gene, new_time)``.

    ``new_time = -1`` means "flip the type".  Time moves land on free slots only
    (times stay distinct).  Each neighbour genome appears once and differs from
    ``genome``: offsets landing on one slot count once; the gene at time 0 may
    only move past the next-earliest time (else post-processing puts it back at
    0); and when moving it equals moving the next-earliest gene (same type, which
    post-processing pulls to 0) only the first move in order is kept.  A speed gene
    (``speed_levels`` K > 0) moves to the level one up or down within ``[0, K)``
    (``new_time`` is the new level) and is never flipped.  Ordered by group, then gene.
    """
    genome = np.asarray(genome, dtype=np.int64)
    offsets = nonzero_offsets(lower, upper, n_slots)
    n_groups, length, _ = genome.shape
    rows = []
    for g in range(n_groups):
        speed = speed_rows(genome[g])
        times = genome[g, :, TIME]
        transition_times = times[~speed]
        for k in range(length):
            if speed[k]:
                new = np.array([lv for lv in (times[k] - 1, times[k] + 1) if 0 <= lv < speed_levels], dtype=np.int64)
            else:
                new = np.unique((times[k] + offsets) % n_slots)
                new = new[~np.isin(new, transition_times)]
                if times[k] == 0:
                    others = transition_times[transition_times != 0]
                    new = new[new > others.min()] if others.size else new[:0]
            rows.append(np.column_stack([np.full(new.size, g), np.full(new.size, k), new]))
        flips = np.flatnonzero(~speed)
        rows.append(np.column_stack([np.full(flips.size, g), flips, np.full(flips.size, -1)]))
    moves = np.concatenate(rows).astype(np.int64)
    # drop moves giving a genome already listed (order-free identity)
    seen: set[tuple[int, bytes]] = set()
    keep = []
    for i, m in enumerate(moves):
        key = (int(m[0]), genome_key(postprocess(_moved(genome[m[0]], m), n_slots)[None]))
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return moves[keep]


def _moved(chromosome: np.ndarray, move) -> np.ndarray:
    out = chromosome.copy()
    if move[2] < 0:
        out[move[1], TYPE] ^= 1
    else:
        out[move[1], TIME] = move[2]
    return out


def apply_move(genome: np.ndarray, move, n_slots: int) -> np.ndarray:
    """The post-processed neighbour of ``genome`` that ``move`` (a row of
    :func:`neighbour_moves`) gives; a new int64 array."""
    out = np.array(genome, dtype=np.int64, copy=True)
    g = int(move[0])
    out[g] = postprocess(_moved(out[g], move), n_slots)
    return out


class _Frame:
    """One climb position: a genome, its fitness (None = not evaluated yet), its
    neighbour moves in their random order and the index of the next untried one."""

    __slots__ = ("genome", "fitness", "moves", "cursor")

    def __init__(self, genome: np.ndarray, fitness: float | None, moves: np.ndarray, cursor: int):
        self.genome, self.fitness, self.moves, self.cursor = genome, fitness, moves, cursor

    def to_json(self) -> dict[str, Any]:
        return {"genome": to_json(self.genome), "fitness": self.fitness,
                "moves": self.moves.tolist(), "cursor": self.cursor}


class NextAscentHillClimber(SearchRecord):
    """Next-ascent hill climbing with restarts, over genomes ``(n_groups, L, 2)``.

    Parameters are those of :class:`evohum.search.ga.GeneticAlgorithm`, with
    :class:`evohum.search.options.HillClimbOptions`.  ``ask()`` returns up to
    ``batch_size`` genomes (fewer only at the end of the budget), ``tell()`` takes
    their fitness and falls and returns the batch's :class:`evohum.search.record.Summary`
    (``generation`` = batch index).
    """

    name = algorithm = "hillclimb"
    Options = HillClimbOptions
    label, short, color = "next-ascent hill climbing", "HC", "#d0612a"
    track_label = "hill climbing"
    always_configured = True  # the paper's: its section stays in every config.json
    row_per_tell = False  # told in small batches; history.csv has a row per `population` evaluations
    inherits = ("chromosome_length", "mutation_lower", "mutation_upper")
    _unit = "batch"

    @classmethod
    def section_defaults(cls, own, sections):
        """The GA's chromosome length and mutation range unless set, and batches of 10:
        a batch's evaluations after an accepted move are spent without use, and 10 keeps
        that waste small and both cores busy."""
        own = dict(own)
        own.setdefault("batch_size", 10)
        return super().section_defaults(own, sections)

    def __init__(self, options: HillClimbOptions | Mapping[str, Any] | None, n_groups: int,
                 n_slots: int, rng: np.random.Generator, speed_levels: int = 0) -> None:
        self._setup(HillClimbOptions, options, n_groups, n_slots, rng, speed_levels)
        nonzero_offsets(self.options.mutation_lower, self.options.mutation_upper, n_slots)
        self.batch_size = self.options.batch_size or self.options.population
        #: index of the batch the next ask() returns
        self.generation = 0
        self.evaluations = 0
        #: restarts from a fresh random genome (the first start not counted)
        self.restarts = 0
        #: accepted improving moves
        self.accepted = 0
        self.history: list[Summary] = []
        self._current: _Frame | None = None
        # pending batch: (restart frames it relies on, entries (frame, move index or -1
        # for the frame's own genome), candidate genomes)
        self._pending: tuple[list[_Frame], list[tuple[int, int]], list[np.ndarray]] | None = None
        self._best: tuple[np.ndarray, float] | None = None

    # -- ask / tell -------------------------------------------------------------

    @property
    def done(self) -> bool:
        """True once the evaluation budget is spent."""
        return self.evaluations >= self.options.budget

    def ask(self) -> list[np.ndarray]:
        """The next batch: up to ``batch_size`` int64 genomes (copies); idempotent until tell()."""
        if self.done:
            raise RuntimeError("the hill climber is done: the evaluation budget is spent")
        if self._pending is None:
            self._pending = self._plan()
        return [g.copy() for g in self._pending[2]]

    def tell(self, fitness, fell, metrics=None) -> Summary:
        """Replay the asked batch in order; see the module docstring.

        fitness: float ``(n,)`` finite, fell: bool ``(n,)``, ``n = len(ask())``.
        """
        if self._pending is None or self.done:
            raise RuntimeError("tell() without a pending ask()")
        extra, entries, candidates = self._pending
        f, fl = check_results(fitness, fell, len(entries))
        frames = [self._current, *extra]
        active = 0
        accepted = None
        for (fi, i), y, genome in zip(entries, f, candidates):
            frame = frames[fi]
            if i < 0:  # a frame's own genome: the start, or a restart after exhaustion
                if fi != active:
                    self.restarts += 1
                    active = fi
                frame.fitness = float(y)
            elif y > frame.fitness:  # strictly better: accept, discard the rest
                accepted = _Frame(genome, float(y), self._moves(genome), 0)
                self.accepted += 1
                break
            else:
                frame.cursor = i + 1
        self._current = accepted or frames[active]
        summary = self._record(candidates, f, fl)  # best so far spans restarts
        self._pending = None if self.done else self._plan()
        return summary

    @property
    def current(self) -> tuple[np.ndarray, float | None] | None:
        """``(genome, fitness)`` of the climber's position (fitness None until evaluated)."""
        if self._current is None:
            return None
        return self._current.genome.copy(), self._current.fitness

    # -- internals ------------------------------------------------------------------

    def _moves(self, genome: np.ndarray) -> np.ndarray:
        o = self.options
        moves = neighbour_moves(genome, self.n_slots, o.mutation_lower, o.mutation_upper, self.speed_levels)
        return moves[self.rng.permutation(len(moves))]

    def _new_frame(self) -> _Frame:
        o = self.options
        genome = initial_genome(self.rng, self.n_groups, o.chromosome_length, self.n_slots, o.initial_change_prob,
                                self.speed_levels)
        return _Frame(genome, None, self._moves(genome), 0)

    def _plan(self):
        if self._current is None:
            self._current = self._new_frame()
        size = min(self.batch_size, self.options.budget - self.evaluations)
        frames = [self._current]
        entries: list[tuple[int, int]] = []
        fi, pos = 0, self._current.cursor
        if self._current.fitness is None:
            entries.append((0, -1))
        while len(entries) < size:
            if pos < len(frames[fi].moves):
                entries.append((fi, pos))
                pos += 1
            else:  # neighbourhood exhausted: the sequential climber would restart here
                frames.append(self._new_frame())
                fi, pos = fi + 1, 0
                entries.append((fi, -1))
        return frames[1:], entries, self._candidates(frames, entries)

    def _candidates(self, frames: list[_Frame], entries) -> list[np.ndarray]:
        return [
            frames[fi].genome.copy() if i < 0
            else apply_move(frames[fi].genome, frames[fi].moves[i], self.n_slots)
            for fi, i in entries
        ]

    # -- checkpoints --------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume bit-exactly, as JSON-ready Python objects:
        options, sizes, counters, the current position (genome, fitness, move order,
        cursor), the pending batch, best so far, history and the generator state."""
        pending = None
        if self._pending is not None:
            extra, entries, _ = self._pending
            pending = {"frames": [fr.to_json() for fr in extra],
                       "entries": [list(e) for e in entries]}
        return {
            **self._state_header(),
            "restarts": self.restarts,
            "accepted": self.accepted,
            "current": None if self._current is None else self._current.to_json(),
            "pending": pending,
            "best": None if self._best is None
            else {"genome": to_json(self._best[0]), "fitness": self._best[1]},
            "history": [s.to_dict() for s in self.history],
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` output (options and sizes must match)."""
        genome = self._check_state(state)

        def frame(obj):
            g = genome(obj["genome"])
            moves = np.array(obj["moves"], dtype=np.int64).reshape(-1, 3)
            # a frame's moves are its genome's neighbour moves in a shuffled order
            every = neighbour_moves(g, self.n_slots, self.options.mutation_lower, self.options.mutation_upper,
                                    self.speed_levels)
            if sorted(map(tuple, moves.tolist())) != sorted(map(tuple, every.tolist())):
                raise ValueError("state moves of a frame are not its genome's neighbour moves")
            cursor, fit = int(obj["cursor"]), obj["fitness"]
            if not 0 <= cursor <= len(moves):
                raise ValueError(f"state cursor {cursor} is outside the frame's {len(moves)} moves")
            return _Frame(g, None if fit is None else float(fit), moves, cursor)

        self._current = None if state["current"] is None else frame(state["current"])
        self._pending = None
        if state["pending"] is not None:
            extra = [frame(fr) for fr in state["pending"]["frames"]]
            entries = [(int(fi), int(i)) for fi, i in state["pending"]["entries"]]
            frames = [self._current, *extra]
            if any(not (0 <= fi < len(frames) and frames[fi] is not None and -1 <= i < len(frames[fi].moves))
                   for fi, i in entries):
                raise ValueError("state pending entries name moves the frames do not have")
            self._pending = (extra, entries, self._candidates([self._current, *extra], entries))
        best = state["best"]
        self._best = None if best is None else (genome(best["genome"]), float(best["fitness"]))
        for key in ("generation", "evaluations", "restarts", "accepted"):
            setattr(self, key, int(state[key]))
        self.history = [Summary(**s) for s in state["history"]]
        self.rng.bit_generator.state = state["rng"]
