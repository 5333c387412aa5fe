"""The genome's representation: what a genome array is, how it is checked, keyed and
written, shared by the search (which breeds genomes) and physics (which decodes them)
without either knowing the other (docs/architecture.md, "The genome").

A genome is an ``int64`` array of shape ``(n_groups, L, 2)``.  ``genome[g, k]`` is
gene ``k`` of joint group ``g``: column 0 (:data:`TIME`) is its transition time ``t``
in slots, ``0 <= t < n_slots``; column 1 (:data:`TYPE`) is its type ``p`` in {0, 1}.
Within a chromosome the times are distinct and the smallest is 0 (docs/guide/decoding.md,
"A chromosome").  Gene order carries no meaning (paper section 3.1), so two genomes
that differ only in gene order are the same individual: :func:`genome_key` gives
them one identity for caching.  A chromosome may end with one *speed gene*
``(level, SPEED_TYPE)`` (:mod:`evohum.search.genome`, "speed_levels").

How genomes are drawn and post-processed is the search's: :mod:`evohum.search.genome`,
which re-exports every name of this module.

>>> import numpy as np
>>> g = np.array([[[0, 1], [3, 0]], [[2, 0], [0, 1]]])
>>> validate_genome(g, n_slots=4).dtype.name
'int64'
>>> genome_key(g) == genome_key(g[:, ::-1])
True
>>> from_json(to_json(g), n_slots=4).tolist() == g.tolist()
True
"""

from __future__ import annotations

import struct

import numpy as np

TIME = 0
TYPE = 1
#: the type that marks a chromosome's speed gene (its time column holds the level)
SPEED_TYPE = 2

__all__ = ["TIME", "TYPE", "SPEED_TYPE", "speed_rows", "validate_genome", "genome_key", "to_json", "from_json"]


def speed_rows(genome: np.ndarray) -> np.ndarray:
    """Bool ``(..., L)``: which genes are speed genes (type :data:`SPEED_TYPE`)."""
    return np.asarray(genome)[..., TYPE] == SPEED_TYPE


def validate_genome(
    genome, n_slots: int, n_groups: int | None = None, length: int | None = None, speed_levels: int = 0
) -> np.ndarray:
    """Check ``genome`` against the contract; return it as an int64 array.

    Raises ``ValueError`` naming the first problem found: shape, dtype, a time out
    of ``[0, n_slots)``, duplicate times in a group, a smallest time other than 0,
    or a type other than 0/1. With ``speed_levels`` K > 0 every chromosome must carry
    exactly one speed gene ``(level, 2)`` with ``0 <= level < K`` (``length`` counts
    the transition genes, without it); with K = 0 a speed gene is refused.
    """
    arr = np.asarray(genome)
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise ValueError(f"genome should have shape (n_groups, L, 2), got shape {arr.shape}")
    if n_groups is not None and arr.shape[0] != n_groups:
        raise ValueError(f"genome should have {n_groups} groups, got {arr.shape[0]}")
    if length is not None and arr.shape[1] != length + (1 if speed_levels > 0 else 0):
        raise ValueError(f"chromosome length should be {length}" + (" transition genes and a speed gene"
                                                                    if speed_levels > 0 else "")
                         + f", got {arr.shape[1]} genes")
    if arr.dtype.kind in "iu" and speed_levels > 0 and arr.size:
        arr = arr.astype(np.int64, copy=False)
        speed = speed_rows(arr)
        counts = speed.sum(axis=1)
        if (counts != 1).any():
            g = int(np.argmax(counts != 1))
            raise ValueError(f"group {g} has {counts[g]} speed genes (type {SPEED_TYPE}), should have 1")
        levels = arr[..., TIME][speed]
        if ((levels < 0) | (levels >= speed_levels)).any():
            g = int(np.argmax((levels < 0) | (levels >= speed_levels)))
            raise ValueError(f"speed level of group {g} is {levels[g]}, should be in [0, {speed_levels})")
        if arr.shape[1] < 2:
            raise ValueError("a chromosome with a speed gene needs at least one transition gene")
        transitions = arr[~speed].reshape(arr.shape[0], arr.shape[1] - 1, 2)
        validate_genome(transitions, n_slots)
        return arr
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"genome needs at least one group and one gene, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        raise ValueError(f"genome dtype should be an integer type (int64), got {arr.dtype}")
    arr = arr.astype(np.int64, copy=False)
    times, types = arr[..., TIME], arr[..., TYPE]
    bad = np.argwhere((times < 0) | (times >= n_slots))
    if bad.size:
        g, k = bad[0]
        raise ValueError(
            f"time out of range in group {g} gene {k}: {times[g, k]} not in [0, {n_slots})"
        )
    bad = np.argwhere((types != 0) & (types != 1))
    if bad.size:
        g, k = bad[0]
        hint = " (a speed gene, but this search evolves no speed)" if types[g, k] == SPEED_TYPE else ""
        raise ValueError(f"type of group {g} gene {k} is {types[g, k]}, should be 0 or 1{hint}")
    for g in range(arr.shape[0]):
        uniq, counts = np.unique(times[g], return_counts=True)
        if (counts > 1).any():
            raise ValueError(
                f"duplicate transition times in group {g}: {uniq[counts > 1].tolist()}"
            )
        if uniq[0] != 0:
            raise ValueError(
                f"smallest transition time in group {g} is {uniq[0]}, should be 0 "
                "(postprocess the genome)"
            )
    return arr


def genome_key(genome) -> bytes:
    """Canonical identity of a genome (bytes), for caching evaluations.

    Genes are sorted by (time, type) in each chromosome, so genomes equal up to
    gene order share a key; the shape is part of the key.
    """
    arr = np.asarray(genome, dtype=np.int64)
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise ValueError(f"genome should have shape (n_groups, L, 2), got shape {arr.shape}")
    order = np.lexsort((arr[..., TYPE], arr[..., TIME]), axis=-1)
    canon = np.take_along_axis(arr, order[..., None], axis=1)
    header = struct.pack("<qq", arr.shape[0], arr.shape[1])
    return header + np.ascontiguousarray(canon, dtype="<i8").tobytes()


def to_json(genome) -> list[list[list[int]]]:
    """Per joint group a list of ``[t, p]`` pairs, in stored gene order."""
    arr = np.asarray(genome, dtype=np.int64)
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise ValueError(f"genome should have shape (n_groups, L, 2), got shape {arr.shape}")
    return arr.tolist()


def from_json(obj, n_slots: int | None = None) -> np.ndarray:
    """Inverse of :func:`to_json`: an int64 ``(n_groups, L, 2)`` array.

    Values must be JSON integers (no floats, no booleans).  With ``n_slots`` the
    result is also checked by :func:`validate_genome`.
    """

    def check(x, depth):
        if depth == 3:
            if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
                raise ValueError(f"genome values should be integers, got {x!r}")
            if not -(2**63) <= int(x) < 2**63:
                raise ValueError(f"genome values should be 64-bit integers, got {x!r:.40}")
            return
        if not isinstance(x, (list, tuple)):
            raise ValueError(
                "genome JSON should be per group a list of [t, p] pairs, "
                f"got {type(x).__name__} at depth {depth}"
            )
        for item in x:
            check(item, depth + 1)

    check(obj, 0)
    try:
        arr = np.array(obj, dtype=np.int64)
    except ValueError as exc:  # ragged nesting
        raise ValueError(f"genome JSON is not rectangular: {exc}") from None
    if arr.ndim != 3 or arr.shape[2] != 2:
        raise ValueError(f"genome should have shape (n_groups, L, 2), got shape {arr.shape}")
    if n_slots is not None:
        validate_genome(arr, n_slots)
    return arr
