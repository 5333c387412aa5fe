"""The chromosome decoder (contract: docs/guide/decoding.md), implemented in the C++ core,
and the one genome-to-reference function every physics engine's servos are driven by."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from evohum import _core
from evohum.encoding import TIME, speed_rows

if TYPE_CHECKING:
    from evohum.physics.scenario import Scenario

__all__ = ["decode_chromosome", "GenomeDecoder"]


def _integer_array(values, name: str) -> np.ndarray:
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D sequence, got shape {arr.shape}")
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        if arr.size:
            raise ValueError(f"{name} must hold integers, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.floating):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite integers, got {arr.tolist()}")
        if not np.all(arr == np.round(arr)):
            raise ValueError(f"{name} must be integers, got non-integer values {arr[arr != np.round(arr)].tolist()}")
    return arr.astype(np.int64)


def _positive_int(value, name: str) -> int:
    if isinstance(value, bool) or not float(value).is_integer() or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def decode_chromosome(
    times,
    types,
    *,
    n_slots: int,
    steps_per_slot: int,
    dt: float,
    speed: float,
    q0: float = 0.0,
    lower: float = -math.inf,
    upper: float = math.inf,
) -> np.ndarray:
    """Reference angles (rad) of one joint for one chromosome.

    ``times``, ``types``: the L genes' transition slots (distinct, in [0, n_slots),
    smallest 0) and types (0/1). Returns a float64 array of ``n_slots *
    steps_per_slot`` angles, one per physics step of ``dt`` seconds: ``q[0] =
    clamp(q0)``, ``q[i+1] = clamp(q[i] + speed*dt*d(i // steps_per_slot))`` where the
    slot direction d is +1, -1 or 0 (still) as docs/guide/decoding.md defines.

    >>> decode_chromosome([0, 3, 6, 9], [1, 0, 1, 0], n_slots=10, steps_per_slot=1, dt=1.0, speed=1.0)
    array([0., 1., 2., 3., 2., 1., 0., 1., 2., 3.])

    Raises ValueError naming the violation (duplicate or out-of-range times, smallest
    time not 0, types other than 0/1, mismatched lengths, non-integer slot timing).
    """
    t = _integer_array(times, "times")
    p = _integer_array(types, "types")
    n_slots = _positive_int(n_slots, "n_slots")
    steps_per_slot = _positive_int(steps_per_slot, "steps_per_slot")
    for name, value in (("dt", dt), ("speed", speed), ("q0", q0)):
        if not math.isfinite(float(value)):
            raise ValueError(f"{name} must be finite, got {value!r}")
    return _core.decode_chromosome(t, p, n_slots, steps_per_slot, float(dt), float(speed), float(q0), float(lower), float(upper))


class GenomeDecoder:
    """Genomes to reference trajectories for one scenario's model, episode layout and
    step (:class:`~evohum.physics.scenario.Scenario`): the decoded
    chromosomes of the joint groups (docs/guide/decoding.md), the other joints holding the
    model's standby pose, then the last row held for the episode's ``hold_steps``.

    It needs no world, so the ODE and MuJoCo engines (and a perturbed world, which
    plays the nominal genome's references) share it: ``decoder(genome)`` is the
    ``(n_steps, n_joints)`` array (rad) a genome ``(n_groups, L, 2)`` drives the servos with.
    """

    def __init__(self, scenario: "Scenario"):
        model, spec = scenario.model, scenario.spec
        self.model, self.spec, self.dt = model, spec, float(scenario.dt)
        self.groups = [([model.joint_index(j) for j in g.joints], list(g.signs), list(g.offsets), float(g.speed or 0.0))
                       for g in spec.groups]
        self._standby = model.standby.tolist()

    def __call__(self, genome: np.ndarray) -> np.ndarray:
        s = self.spec
        genome = np.ascontiguousarray(genome, dtype=np.int64)
        groups = self.groups
        if s.speed_levels:
            genome, groups = self._apply_speed_genes(genome)
        elif genome.ndim == 3 and genome.shape[-1] == 2 and (genome[..., 1] == 2).any():
            raise ValueError("the genome carries speed genes (type 2), but this episode evolves no speed "
                             "(its spec has no speed_levels): was it evolved with another task option?")
        return np.asarray(_core.genome_to_reference(
            self.model.core, self._standby, genome, groups,
            int(s.n_slots), int(s.steps_per_slot), self.dt, float(s.speed), int(s.hold_steps)))

    def _apply_speed_genes(self, genome: np.ndarray) -> tuple[np.ndarray, list]:
        """The transitions ``(n_groups, L, 2)`` of a genome with speed genes, and the
        groups with each chromosome's speed, ``speed_levels[level]``."""
        levels = self.spec.speed_levels
        speed = speed_rows(genome) if genome.ndim == 3 else np.zeros(0, dtype=bool)
        if genome.ndim != 3 or genome.shape[1] < 2 or not (speed.sum(axis=1) == 1).all():
            raise ValueError(f"a genome of this task carries one speed gene (type 2) per chromosome "
                             f"(speed_levels {list(levels)}), got shape {genome.shape}")
        level = genome[..., TIME][speed]
        if ((level < 0) | (level >= len(levels))).any():
            raise ValueError(f"speed levels {level.tolist()} should be in [0, {len(levels)})")
        transitions = np.ascontiguousarray(genome[~speed].reshape(genome.shape[0], genome.shape[1] - 1, 2))
        groups = [(j, signs, offsets, float(levels[k])) for (j, signs, offsets, _), k in zip(self.groups, level)]
        return transitions, groups
