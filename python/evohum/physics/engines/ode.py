"""The ODE engine: the C++ core (evohum._core), evohum's default and reference."""

from __future__ import annotations

import math

import numpy as np

from evohum import _core
from evohum.options import env_count
from evohum.physics.scenario import Scenario
from evohum.physics.spec import BatchResult, resolve_geoms

__all__ = ["OdeEngine", "prefix_cache_entries"]


def prefix_cache_entries() -> int:
    """States each simulator's prefix cache holds: ``EVOHUM_PREFIX_CACHE`` (entries of
    about 5 kB; 0 turns it off), else the core's default. The cache changes no result
    (docs/guide/physics.md): it only spares the steps an episode shares with one before it."""
    return env_count("EVOHUM_PREFIX_CACHE", int(_core.Simulator.default_prefix_cache_entries), "entries (0 = off)")


class OdeEngine:
    """One C++ simulator: the scenario's world in ODE, settled in standby at construction
    (the core scales the efforts by the same function as the scenario)."""

    name = "ode"

    def __init__(self, scenario: Scenario):
        model, spec, physics = scenario.model, scenario.spec, scenario.physics
        self.model, self.spec, self.point_names = model, spec, list(scenario.point_names)
        self.servo = physics.servo
        self.max_flight_steps = scenario.max_flight_steps
        self.core = _core.Simulator(
            model.core, physics.to_core(model.mu), model.kp.tolist(), model.kd.tolist(),
            model.standby.tolist(), physics.settle_time, physics.seed, physics.drop_height,
        )
        self.core.prefix_cache_capacity = prefix_cache_entries()
        self.geom_names = list(self.core.geom_names)
        self.fall_geoms = resolve_geoms(spec.fall_on_contact, self.geom_names)

    def settings(self, record_every: int) -> "_core.EpisodeSettings":
        s = _core.EpisodeSettings()
        for name in self.point_names:
            p = self.model.reference_points[name]
            s.add_point(name, self.model.link_names.index(p.link), list(p.xyz))
        s.fall_geoms = self.fall_geoms
        s.max_torso_tilt = float(self.spec.max_torso_tilt)
        s.stop_at_fall = bool(self.spec.stop_at_fall)
        s.record_every = int(record_every)
        if math.isfinite(self.spec.max_height):
            s.max_height = float(self.spec.max_height)
        if self.max_flight_steps is not None:
            s.max_flight_steps = self.max_flight_steps
        s.fall_clearance = float(self.spec.fall_clearance)
        s.props = [p.to_core() for p in self.spec.props]
        return s

    def run_references(self, refs: np.ndarray, record_every: int = 0) -> BatchResult:
        """Episodes of reference trajectories ``(E, steps, n_joints)`` rad."""
        raw = self.core.run_references(np.ascontiguousarray(refs, dtype=np.float64), self.settings(record_every))
        return BatchResult(point_names=self.point_names, servo=self.servo, **raw)

    def initial_link_poses(self) -> np.ndarray:
        return np.asarray(self.core.initial_link_poses())
