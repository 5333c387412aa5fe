"""Genomes as a search makes them: how it draws (:func:`random_genome`,
:func:`quiet_genome`) and post-processes them.

What a genome is (an ``int64`` array ``(n_groups, L, 2)`` of (time, type) genes), its
checks, key and JSON form (:data:`TIME`, :data:`TYPE`, :data:`SPEED_TYPE`,
:func:`validate_genome`, :func:`genome_key`) are :mod:`evohum.encoding`'s, which physics
shares; this module re-exports them.

A search with ``speed_levels`` K > 0 evolves each chromosome's primitive speed too:
every chromosome then carries one more gene, its *speed gene* ``(level, 2)``, with
type :data:`SPEED_TYPE` (2) and a level in ``[0, K)`` that the task maps to a speed
(``EpisodeSpec.speed_levels``); the array is ``(n_groups, L + 1, 2)``. It is no
transition: post-processing, the time rules and the decoder's transitions leave it
out (docs/guide/decoding.md, "The speed gene").

>>> import numpy as np
>>> g = random_genome(np.random.default_rng(1), n_groups=2, length=4, n_slots=10)
>>> g.shape, g.dtype.name
((2, 4, 2), 'int64')
>>> validate_genome(g, n_slots=10) is not None
True
>>> from_json(to_json(g)).tolist() == g.tolist()
True
"""

from __future__ import annotations

import numpy as np

# The representation (what a genome is, its checks, key and JSON) sits below search and
# physics, which both use it; it is re-exported here, where a search's genomes are made.
from evohum.encoding import SPEED_TYPE, TIME, TYPE, from_json, genome_key, speed_rows, to_json, validate_genome

__all__ = [
    "TIME",
    "TYPE",
    "SPEED_TYPE",
    "speed_rows",
    "from_json",
    "genome_key",
    "postprocess",
    "random_genome",
    "quiet_genome",
    "initial_genome",
    "to_json",
    "validate_genome",
]


def _check_sizes(n_groups: int, length: int, n_slots: int) -> None:
    for name, value in (("n_groups", n_groups), ("length", length), ("n_slots", n_slots)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name} should be an int, got {type(value).__name__}")
        if value < 1:
            raise ValueError(f"{name} should be >= 1, got {value}")
    if length > n_slots:
        # L distinct times need at least L slots.
        raise ValueError(f"length should be <= n_slots ({n_slots}), got {length}")


def _with_speed_genes(rng: np.random.Generator, genome: np.ndarray, speed_levels: int) -> np.ndarray:
    """``genome`` with a uniformly random speed gene appended to each chromosome
    (drawn after everything else, so a genome without them draws as before)."""
    if speed_levels <= 0:
        return genome
    levels = rng.integers(0, speed_levels, size=len(genome))
    speed = np.stack([levels, np.full(len(genome), SPEED_TYPE)], axis=1)[:, None, :]
    return np.concatenate([genome, speed.astype(np.int64)], axis=1)


def random_genome(
    rng: np.random.Generator, n_groups: int, length: int, n_slots: int, speed_levels: int = 0
) -> np.ndarray:
    """A uniformly random valid genome, shape ``(n_groups, length, 2)``, int64
    (``(n_groups, length + 1, 2)`` with ``speed_levels`` > 0: a speed gene each).

    Per chromosome: time 0 plus ``length - 1`` distinct times drawn without
    replacement from ``1 .. n_slots - 1``, in random gene order; types uniform in
    {0, 1}; a speed level uniform in ``[0, speed_levels)``.
    """
    _check_sizes(n_groups, length, n_slots)
    genome = np.empty((n_groups, length, 2), dtype=np.int64)
    for g in range(n_groups):
        times = np.concatenate(
            ([0], 1 + rng.choice(n_slots - 1, size=length - 1, replace=False))
        )
        # Shuffled so that nothing downstream can rely on gene 0 holding time 0.
        genome[g, :, TIME] = rng.permutation(times)
        genome[g, :, TYPE] = rng.integers(0, 2, size=length)
    return _with_speed_genes(rng, genome, speed_levels)


def quiet_genome(
    rng: np.random.Generator, n_groups: int, length: int, n_slots: int, p_change: float, speed_levels: int = 0
) -> np.ndarray:
    """A random valid genome whose joints move little, shape ``(n_groups, length, 2)``.

    The times are drawn as in :func:`random_genome`; the types, taken in time order,
    repeat the previous one (a "still" gene) except with probability ``p_change``. The
    first gene still moves, as every chromosome's does (decoding contract), until the
    first change or the second gene.
    """
    _check_sizes(n_groups, length, n_slots)
    if not 0.0 <= p_change <= 1.0:
        raise ValueError(f"p_change should be in [0, 1], got {p_change}")
    genome = random_genome(rng, n_groups, length, n_slots)
    for g in range(n_groups):
        order = np.argsort(genome[g, :, TIME])
        types = np.empty(length, dtype=np.int64)
        types[0] = rng.integers(0, 2)
        for k in range(1, length):
            types[k] = 1 - types[k - 1] if rng.random() < p_change else types[k - 1]
        genome[g, order, TYPE] = types
    return _with_speed_genes(rng, genome, speed_levels)


def initial_genome(rng: np.random.Generator, n_groups: int, length: int, n_slots: int,
                   change_prob: float | None, speed_levels: int = 0) -> np.ndarray:
    """A search's starting genome: :func:`random_genome` when ``change_prob`` is None
    (the paper's reading), else :func:`quiet_genome` with that change probability;
    with a speed gene per chromosome when ``speed_levels`` > 0."""
    if change_prob is None:
        return random_genome(rng, n_groups, length, n_slots, speed_levels)
    return quiet_genome(rng, n_groups, length, n_slots, change_prob, speed_levels)


def postprocess(genome: np.ndarray, n_slots: int) -> np.ndarray:
    """Post-processing of paper section 3.3, on a copy.

    Times are first wrapped into ``[0, n_slots)`` (the chromosome is circular),
    then the gene with the smallest time in each chromosome gets time 0, so every
    joint has a first primitive action.  Works on one chromosome ``(L, 2)`` or a
    genome ``(n_groups, L, 2)``; returns a new int64 array of the same shape.
    Duplicate times are not repaired here: the operators never create them.
    Speed genes (type :data:`SPEED_TYPE`) are left as they are.
    """
    out = np.array(genome, dtype=np.int64, copy=True)
    if out.ndim < 2 or out.shape[-1] != 2 or out.shape[-2] < 1:
        raise ValueError(f"expected shape (..., L, 2) with L >= 1, got shape {out.shape}")
    speed = speed_rows(out)
    if speed.any():
        wrapped = np.where(speed, out[..., TIME], out[..., TIME] % n_slots)
        first = np.argmin(np.where(speed, np.iinfo(np.int64).max, wrapped), axis=-1)[..., None]
        np.put_along_axis(wrapped, first, 0, axis=-1)
        out[..., TIME] = wrapped
        return out
    times = out[..., TIME] % n_slots
    first = np.argmin(times, axis=-1)[..., None]
    np.put_along_axis(times, first, 0, axis=-1)
    out[..., TIME] = times
    return out
