"""Variation and selection operators (paper sections 3.2-3.3).

Mutation and crossover act on one chromosome, an int64 ``(L, 2)`` array of
``(t, p)`` genes (see :mod:`evohum.genome`), and return post-processed copies: the
times stay distinct, in ``[0, n_slots)``, with smallest 0, and ``L`` is kept.
A chromosome's speed gene, if it has one, is mutated by a level up or down and
inherited whole (:func:`range_mutation`, :func:`crossover`).
Every random draw comes from the ``numpy.random.Generator`` passed in.

>>> import numpy as np
>>> from evohum.search.genome import random_genome
>>> rng = np.random.default_rng(0)
>>> a, b = random_genome(rng, 2, 5, 20)
>>> child = range_mutation(rng, a, p_mut=0.5, lower=-3, upper=3, n_slots=20)
>>> c1, c2 = crossover(rng, a, b, n_slots=20)
>>> child.shape, c1.shape, c2.shape
((5, 2), (5, 2), (5, 2))
>>> picks = roulette_select(rng, np.array([0.0, 1.0, 3.0]), 1000)
>>> bool((picks == 0).any()), bool(600 < (picks == 2).sum() < 900)  # weights 0 : 1 : 3
(False, True)
"""

from __future__ import annotations

import numpy as np

from evohum.search.genome import TIME, TYPE, postprocess, speed_rows

__all__ = [
    "check_fitness",
    "crossover",
    "flip_mutation",
    "nonzero_offsets",
    "range_mutation",
    "mutate_genome",
    "roulette_select",
    "tournament_select",
]


def _chromosome(x, name: str = "chromosome") -> np.ndarray:
    arr = np.asarray(x)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise ValueError(f"{name} should have shape (L, 2) with L >= 1, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{name} dtype should be an integer type (int64), got {arr.dtype}")
    return arr.astype(np.int64, copy=False)


def nonzero_offsets(lower: int, upper: int, n_slots: int) -> np.ndarray:
    """The perturbations range mutation draws from, int64 ``(m,)``.

    The integers in ``[lower, upper]`` that actually move a time on a circle of
    ``n_slots`` slots, i.e. those with ``d % n_slots != 0`` (so 0, and ``+-n_slots``
    if the range is that wide, are left out).  A range holding no non-zero integer
    raises ``ValueError``; one whose offsets are all whole turns (e.g. any range
    when ``n_slots == 1``) gives an empty array: nothing can move.
    """
    if lower > upper:
        raise ValueError(f"mutation bounds need lower <= upper, got [{lower}, {upper}]")
    if lower == upper == 0:
        raise ValueError("mutation range [0, 0] holds no non-zero offset")
    offsets = np.arange(lower, upper + 1, dtype=np.int64)
    return offsets[offsets % n_slots != 0]


def range_mutation(
    rng: np.random.Generator,
    chromosome: np.ndarray,
    p_mut: float,
    lower: int,
    upper: int,
    n_slots: int,
    speed_levels: int = 0,
) -> np.ndarray:
    """Range mutation of paper section 3.2, on a copy; returns ``(L, 2)`` int64.

    Each gene, independently with probability ``p_mut``, has its time ``t`` moved to
    ``(t + d) mod n_slots`` (the chromosome is circular), ``d`` a uniformly random
    non-zero integer in ``[lower, upper]`` (see :func:`nonzero_offsets`).  Types are
    left alone.

    This follows the paper's text ("with a given probability p_mut"), not its
    pseudocode, whose test ``prob > pmut`` would perturb 90% of the genes at
    ``p_mut = 0.1``.

    Duplicates: the paper repeats the operation until the times are distinct.
    Redrawing ``d`` until ``t + d`` is free is the same as drawing ``d`` uniformly
    from the offsets that land on a free slot, which is done directly, so there is
    no retry loop to bound.  If no offset in the range lands on a free slot (the
    neighbourhood is full), the gene keeps its time.  Genes are mutated in array
    order, each against the current times of the others.

    Post-processing then resets the smallest time to 0.  As in the paper, moving
    the gene at time 0 therefore either cancels out (it is still the smallest) or
    pulls the next-earliest gene back to 0.

    A speed gene (a search with ``speed_levels`` K) mutates with the same
    probability, to the level one up or down (equally likely; at an end of
    ``[0, K)`` it stays).
    """
    chrom = _chromosome(chromosome).copy()
    if not 0.0 <= p_mut <= 1.0:
        raise ValueError(f"p_mut should be in [0, 1], got {p_mut}")
    offsets = nonzero_offsets(lower, upper, n_slots)
    times = chrom[:, TIME]
    speed = speed_rows(chrom)
    transitions = ~speed
    for i in np.flatnonzero(rng.random(len(chrom)) < p_mut):
        if speed[i]:
            times[i] = min(max(times[i] + (1 if rng.integers(2) else -1), 0), max(speed_levels - 1, 0))
            continue
        landing = (times[i] + offsets) % n_slots
        free = offsets[~np.isin(landing, times[transitions])]  # times[i] itself is never a landing slot
        if free.size:
            times[i] = (times[i] + free[rng.integers(free.size)]) % n_slots
    return postprocess(chrom, n_slots)


def flip_mutation(rng: np.random.Generator, chromosome: np.ndarray, p_flip: float) -> np.ndarray:
    """Flip each gene's type with probability ``p_flip``; a copy, ``(L, 2)`` int64.

    Not in the paper (its mutation only moves times); the GA uses it only when
    ``GAOptions.p_flip > 0``.
    """
    chrom = _chromosome(chromosome).copy()
    if not 0.0 <= p_flip <= 1.0:
        raise ValueError(f"p_flip should be in [0, 1], got {p_flip}")
    chrom[(rng.random(len(chrom)) < p_flip) & ~speed_rows(chrom), TYPE] ^= 1  # a speed gene is not a type
    return chrom


def mutate_genome(rng: np.random.Generator, genome: np.ndarray, p_mut: float, lower: int, upper: int,
                  p_flip: float, n_slots: int, speed_levels: int = 0) -> np.ndarray:
    """The GA's mutation of a whole genome, on a copy: every chromosome range-mutated
    (:func:`range_mutation`), then type-flipped (:func:`flip_mutation`) if ``p_flip > 0``
    (no draws at 0, so the paper's setting is unaffected)."""
    out = np.array(genome, dtype=np.int64, copy=True)
    for g in range(len(out)):
        out[g] = range_mutation(rng, out[g], p_mut, lower, upper, n_slots, speed_levels)
        if p_flip > 0:
            out[g] = flip_mutation(rng, out[g], p_flip)
    return out


def _cut_child(
    rng: np.random.Generator, head: np.ndarray, tail: np.ndarray, cut: int
) -> np.ndarray:
    length = len(head)
    child = np.concatenate([head[head[:, TIME] < cut], tail[tail[:, TIME] >= cut]])
    if len(child) > length:
        # Drop surplus genes at random, never the one at time 0 (head's, since cut >= 1),
        # so the start of the motion is kept.
        droppable = np.flatnonzero(child[:, TIME] != 0)
        drop = rng.choice(droppable, size=len(child) - length, replace=False)
        child = np.delete(child, drop, axis=0)
    elif len(child) < length:
        # Fill from the genes the child did not take, skipping times it already has.
        # head's genes at t >= cut alone always provide enough (at least L - n free).
        pool = np.concatenate([head[head[:, TIME] >= cut], tail[tail[:, TIME] < cut]])
        pool = pool[~np.isin(pool[:, TIME], child[:, TIME])]
        take = rng.choice(len(pool), size=length - len(child), replace=False)
        child = np.concatenate([child, pool[np.sort(take)]])
    return child[np.argsort(child[:, TIME], kind="stable")]


def crossover(
    rng: np.random.Generator, a: np.ndarray, b: np.ndarray, n_slots: int
) -> tuple[np.ndarray, np.ndarray]:
    """Time-cut crossover of two chromosomes; two post-processed ``(L, 2)`` children.

    The paper does not name its crossover.  Genes carry absolute times and no
    locus, so a cut by position would splice unrelated transitions; the cut is
    made in time instead.  A cut slot ``c`` is drawn uniformly in
    ``[1, n_slots - 1]``; child 1 takes ``a``'s genes with ``t < c`` and ``b``'s
    with ``t >= c`` (child 2 the reverse), i.e. the first parent's transitions up
    to ``c`` and the second's after.  The two halves lie in disjoint time windows,
    so this crossover never creates duplicate times (the paper's "repeat until
    distinct" is never needed) and keeps the gene at time 0.

    Length rule: a child with more than ``L`` genes loses the surplus, chosen at
    random among its genes with ``t > 0``; one with fewer is filled with randomly
    chosen genes it did not take (``a``'s ``t >= c`` and ``b``'s ``t < c`` for
    child 1) whose times it does not already hold, which always suffices.
    Children are returned sorted by time.  Across the cut the decoded direction of
    the first later gene is relative to the new predecessor's type
    (docs/guide/decoding.md, "Decoding"), so the motion is spliced, not copied, at ``c``.

    Speed genes: each child keeps the speed of the parent its motion starts with
    (child 1 ``a``'s, child 2 ``b``'s), after its transitions.
    """
    a = _chromosome(a, "a")
    b = _chromosome(b, "b")
    if a.shape != b.shape:
        raise ValueError(f"parents should have the same shape, got {a.shape} and {b.shape}")
    if n_slots < 2:
        return postprocess(a, n_slots), postprocess(b, n_slots)
    cut = int(rng.integers(1, n_slots))
    sa, sb = speed_rows(a), speed_rows(b)
    if sa.any() or sb.any():
        ta, tb = a[~sa], b[~sb]
        return (
            postprocess(np.concatenate([_cut_child(rng, ta, tb, cut), a[sa]]), n_slots),
            postprocess(np.concatenate([_cut_child(rng, tb, ta, cut), b[sb]]), n_slots),
        )
    return (
        postprocess(_cut_child(rng, a, b, cut), n_slots),
        postprocess(_cut_child(rng, b, a, cut), n_slots),
    )


def check_fitness(fitness) -> np.ndarray:
    """``fitness`` as float64 ``(n,)``, n >= 1, every value finite; else ValueError."""
    f = np.asarray(fitness, dtype=np.float64)
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"fitness should have shape (n,) with n >= 1, got shape {f.shape}")
    bad = np.flatnonzero(~np.isfinite(f))
    if bad.size:
        raise ValueError(f"fitness[{bad[0]}] is {f[bad[0]]}; fitness must be finite")
    return f


def roulette_select(rng: np.random.Generator, fitness, k: int) -> np.ndarray:
    """Fitness-proportional selection of ``k`` indices, with replacement; int64 ``(k,)``.

    Weights are the fitness values when all are >= 0 (classic roulette; the
    paper's fitnesses are altitudes and distances, so positive).  If any is
    negative, all are shifted by the minimum, so the worst gets weight 0 and the
    order is kept.  If every weight is 0 (e.g. all fitnesses equal and negative,
    or all 0) the choice is uniform.  Non-finite fitness raises ``ValueError``.
    """
    f = check_fitness(fitness)
    weights = f - f.min() if f.min() < 0 else f
    total = weights.sum()
    if total <= 0:
        return rng.integers(0, f.size, size=k)
    return rng.choice(f.size, size=k, p=weights / total)


def tournament_select(rng: np.random.Generator, fitness, k: int, size: int = 2) -> np.ndarray:
    """``k`` winners of ``size``-way tournaments (with replacement); int64 ``(k,)``.

    Ties go to the lower index.  Not the paper's (which uses roulette); offered as
    a scale-free alternative.
    """
    f = check_fitness(fitness)
    if size < 1:
        raise ValueError(f"tournament size should be >= 1, got {size}")
    entrants = rng.integers(0, f.size, size=(k, size))
    scores = f[entrants]
    best = scores.max(axis=1, keepdims=True)
    # lowest index among the tied best of each tournament
    candidates = np.where(scores == best, entrants, f.size)
    return candidates.min(axis=1)
