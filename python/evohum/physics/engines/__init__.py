"""Physics engines behind one interface (docs/guide/engines.md).

An engine simulates one world, a :class:`~evohum.physics.scenario.Scenario`: a robot
model (its URDF, masses, friction, gains and standby pose), an
:class:`~evohum.physics.spec.EpisodeSpec` (fall criteria, props), a
:class:`~evohum.physics.config.PhysicsConfig` (servo mode, dt), the reference points and
the efforts as scaled. It starts every episode
from the state the robot settles into standing in its standby pose, and turns
reference trajectories into a :class:`~evohum.physics.spec.BatchResult`:

    engine.geom_names                      "link/box" per collision box, the model's order
    engine.run_references(refs, every)     refs (E, steps, n_joints) rad -> BatchResult
    engine.initial_link_poses()            (n_links, 7): the settled start

Genomes are decoded before an engine sees them (:class:`evohum.physics.decoding.GenomeDecoder`),
so every engine is driven by the same references. ``"ode"`` is the C++ core, the
default and the reference; ``"mujoco"`` needs ``pip install 'evohum[mujoco]'``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from evohum.physics.engines.errors import EngineUnavailable

if TYPE_CHECKING:
    from evohum.physics.config import PhysicsConfig
    from evohum.physics.scenario import Scenario

__all__ = ["EngineUnavailable", "make_engine", "engine_versions", "other_engine"]


def make_engine(scenario: "Scenario"):
    """The engine ``scenario.physics.engine`` names, for this scenario."""
    engine = scenario.physics.engine
    if engine == "ode":
        from evohum.physics.engines.ode import OdeEngine

        return OdeEngine(scenario)
    if engine == "mujoco":
        from evohum.physics.engines.mujoco import MujocoEngine

        return MujocoEngine(scenario)
    raise ValueError(f"unknown physics engine {engine!r}")  # PhysicsConfig refuses it first


def engine_versions(physics: "PhysicsConfig") -> dict:
    """What, besides ODE's version and build, decides a result's bits: the MuJoCo
    version when the engine is MuJoCo (empty for ODE)."""
    if physics.engine == "mujoco":
        from evohum.physics.engines.mujoco import import_mujoco

        return {"mujoco": import_mujoco().__version__}
    return {}


def other_engine(name: str) -> str:
    """The engine to cross-check a result with: MuJoCo for ODE and ODE for MuJoCo."""
    return {"ode": "mujoco", "mujoco": "ode"}[name]
