"""The physics settings of a run: the ``physics`` section of a configuration."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import ClassVar, Literal

from evohum import _core
from evohum.options import Options

__all__ = ["PhysicsConfig", "ENGINES", "ode_info"]

#: The physics engines the ``engine`` option names (docs/guide/engines.md).
ENGINES = ("ode", "mujoco")


def ode_info() -> dict:
    """ODE's version and build configuration (different builds give different bits)."""
    return {"version": _core.ode_version(), "configuration": _core.ode_configuration()}


@dataclass(frozen=True)
class PhysicsConfig(Options):
    """World settings (the ``physics`` section of a configuration).

    engine: ``"ode"`` (the C++ core: the default and the reference) or ``"mujoco"``
        (the same URDF, references, servo mode, dt and fall criteria in MuJoCo; needs
        ``pip install 'evohum[mujoco]'``). See docs/guide/engines.md. The ODE-only settings
        (stepper, iterations, ERP/CFM, contact_max_correcting_vel, contacts per pair,
        high_gain_max_torque, welding) do not apply to MuJoCo.
    servo: ``"pd"`` (explicit PD torques with the model's gains, clamped to the joint
        efforts: OpenHRP's torque mode) or ``"high_gain"`` (every joint follows its
        reference angle exactly, as an implicit constraint; torques are outputs:
        OpenHRP's high-gain mode). See docs/guide/physics.md.
    dt (s): the physics step. iterations: QuickStep solver iterations. gravity (m/s²),
    contact softness, self-collision between links at least ``self_collision_min_hops``
    joints apart, ``settle_time`` (s) standing in standby before the state every
    episode starts from is taken, from ``drop_height`` (m: the lowest box corner above
    the floor; 1 mm), ``seed`` for ODE's process-wide random generator (reset before
    every episode), ``high_gain_max_torque`` (N m), the force cap of the high-gain
    joint motors, large enough never to bind, ``high_gain_effort_limit``, which caps
    each high-gain motor at its joint's effort limit (the model's ``<limit effort>``)
    instead, a stiff position servo that saturates like the robot's motors (held
    joints are then not welded; ODE only), and ``contact_max_correcting_vel`` (m/s,
    None: unbounded, ODE's default), the fastest a contact pushes penetrating bodies
    apart.

    The defaults are the v1 tasks' physics (pd, 1 ms); a task version may set others
    (``Task.physics_defaults``)."""

    section: ClassVar[str] = "physics"
    # Added later: files written before them keep their physics table and hashes.
    omit_at_default: ClassVar[tuple[str, ...]] = ("engine", "drop_height", "high_gain_effort_limit")

    engine: Literal["ode", "mujoco"] = "ode"
    servo: Literal["pd", "high_gain"] = "pd"
    stepper: Literal["quickstep", "dantzig"] = "quickstep"
    dt: float = 0.001
    iterations: int = 20
    gravity: float = 9.81
    contact_erp: float = 0.2
    contact_cfm: float = 1e-5
    world_erp: float = 0.2
    world_cfm: float = 1e-9
    max_contacts: int = 8
    self_collision_min_hops: int = 3
    settle_time: float = 0.5
    seed: int = 0
    high_gain_max_torque: float = 1000.0
    high_gain_effort_limit: bool = False
    weld_held_joints: bool = True
    contact_max_correcting_vel: float | None = None
    drop_height: float = 0.001

    def check(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            self._fail("dt", "finite and > 0 (seconds)")
        if self.iterations < 1:
            self._fail("iterations", ">= 1")
        if not (self.settle_time >= 0 and math.isfinite(self.settle_time)):
            self._fail("settle_time", "finite and >= 0")
        if not self.high_gain_max_torque > 0:
            self._fail("high_gain_max_torque", "> 0")
        if self.high_gain_effort_limit and self.servo != "high_gain":
            raise ValueError("physics high_gain_effort_limit applies to servo 'high_gain' (pd servos are clamped to "
                             f"the joint efforts already), got servo {self.servo!r}")
        if self.contact_max_correcting_vel is not None and not self.contact_max_correcting_vel > 0:
            self._fail("contact_max_correcting_vel", "> 0 m/s or None")
        if self.max_contacts < 1:
            self._fail("max_contacts", ">= 1")
        if not (self.drop_height >= 0 and math.isfinite(self.drop_height)):
            self._fail("drop_height", "finite and >= 0 (m)")

    def to_core(self, mu: float) -> "_core.PhysicsParams":
        p = _core.PhysicsParams()
        for key, value in asdict(self).items():
            if key not in ("settle_time", "seed", "engine", "drop_height") and value is not None:
                setattr(p, key, value)
        p.mu = mu
        return p
