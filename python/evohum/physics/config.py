"""The physics settings of a run: the ``physics`` section of a configuration.

The core's settings are declared once, in the C++ table ``EVOHUM_PHYSICS_SETTINGS``
(``cpp/world.hpp``), which makes the C++ struct, its binding and the list
:class:`PhysicsConfig` is built from here (``_core.PhysicsParams.settings()``: name,
default, choices, meaning). Python adds only what the core does not take in its
struct: the engine, the settle time, ODE's seed and the drop height
(:data:`PYTHON_SETTINGS`), each placed where a configuration's physics table has
always had it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar, Literal, NamedTuple

from evohum import _core
from evohum.options import Options

__all__ = ["PhysicsConfig", "ENGINES", "ode_info", "Setting", "SETTINGS", "PYTHON_SETTINGS"]

#: The physics engines the ``engine`` option names (docs/guide/engines.md).
ENGINES = ("ode", "mujoco")


def ode_info() -> dict:
    """ODE's version and build configuration (different builds give different bits)."""
    return {"version": _core.ode_version(), "configuration": _core.ode_configuration()}


class Setting(NamedTuple):
    """One physics setting: its name, default, choices (None: any value of the default's
    type), meaning, and whether the C++ core takes it in its ``PhysicsParams``."""

    name: str
    default: Any
    choices: tuple | None
    doc: str
    core: bool = True

    @property
    def type(self) -> Any:
        """The annotation a configuration is checked against: a Literal of the choices,
        or the default's type; an unbounded (infinite) core default is ``float | None``."""
        if self.choices:
            return Literal[tuple(self.choices)]
        if isinstance(self.default, float) and math.isinf(self.default):
            return float | None
        return type(self.default)

    @property
    def config_default(self) -> Any:
        """The default as a configuration writes it (None for "unbounded")."""
        return None if isinstance(self.default, float) and math.isinf(self.default) else self.default


#: What Python adds to the core's settings, each after the core setting named (None: first).
PYTHON_SETTINGS: tuple[tuple[str | None, Setting], ...] = (
    (None, Setting("engine", "ode", ENGINES,
                   "'ode' (the C++ core: the default and the reference) or 'mujoco' (the same URDF, references, "
                   "servo mode, dt and fall criteria in MuJoCo; pip install 'evohum[mujoco]'; docs/guide/engines.md). "
                   "The ODE-only settings (stepper, iterations, ERP/CFM, contact_max_correcting_vel, contacts per "
                   "pair, high_gain_max_torque, high_gain_time_constant, welding) do not apply to MuJoCo", core=False)),
    ("self_collision_min_hops", Setting("settle_time", 0.5, None,
                                        "s standing in standby before the state every episode starts from is taken",
                                        core=False)),
    ("settle_time", Setting("seed", 0, None, "ODE's process-wide random seed, reset before every episode",
                            core=False)),
    ("contact_max_correcting_vel", Setting("drop_height", 0.001, None,
                                           "m: the lowest box corner above the floor when the robot is set down",
                                           core=False)),
    ("effort_scale", Setting("armature", 0.01, None,
                             "kg m^2: the MuJoCo engine's joint armature under the capped servos "
                             "(high_gain_effort_limit, the v3 tasks): the reflected rotor inertia, which the "
                             "HOAP-1's data do not give (docs/guide/engines.md); ODE's joints have none",
                             core=False)),
)


def _settings() -> tuple[Setting, ...]:
    """The core's table with Python's settings placed in it: a configuration's order."""
    out = [Setting(*row) for row in _core.PhysicsParams.settings()]
    for after, setting in PYTHON_SETTINGS:
        out.insert(0 if after is None else [s.name for s in out].index(after) + 1, setting)
    return tuple(out)


#: Every physics setting, in a configuration's order.
SETTINGS = _settings()


class _PhysicsChecks(Options):
    """The rules between settings and their ranges (the fields come from :data:`SETTINGS`)."""

    section: ClassVar[str] = "physics"
    # Added later: files written before them keep their physics table and hashes.
    omit_at_default: ClassVar[tuple[str, ...]] = ("engine", "drop_height", "high_gain_effort_limit",
                                                  "high_gain_velocity_limit", "high_gain_time_constant",
                                                  "effort_weld", "effort_weld_rejoin_steps",
                                                  "effort_weld_rejoin_ratio", "effort_weld_rejoin_tolerance",
                                                  "effort_scale", "armature", "contacts_reversed")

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
        if self.high_gain_velocity_limit and self.servo != "high_gain":
            self._fail("high_gain_velocity_limit", "used with servo 'high_gain' only")
        if not (self.high_gain_time_constant >= 0 and math.isfinite(self.high_gain_time_constant)):
            self._fail("high_gain_time_constant", "finite and >= 0 s")
        if self.high_gain_time_constant > 0 and self.servo != "high_gain":
            self._fail("high_gain_time_constant", "used with servo 'high_gain' only")
        if self.high_gain_time_constant > self.dt and self.weld_held_joints and not self.high_gain_effort_limit:
            # uncapped welds form at the reference angle and would snap a joint that still lags it
            self._fail("high_gain_time_constant", "at most dt with weld_held_joints on the uncapped high-gain servo "
                                                  "(set weld_held_joints = false, or cap the motors)")
        if self.effort_weld != "never" and not self.high_gain_effort_limit:
            self._fail("effort_weld", "'never' unless high_gain_effort_limit is true")
        if self.effort_weld_rejoin_steps < 1:
            self._fail("effort_weld_rejoin_steps", ">= 1")
        if not 0 < self.effort_weld_rejoin_ratio <= 1:
            self._fail("effort_weld_rejoin_ratio", "in (0, 1]")
        if not self.effort_weld_rejoin_tolerance > 0:
            self._fail("effort_weld_rejoin_tolerance", "> 0 rad")
        if self.contact_max_correcting_vel is not None and not self.contact_max_correcting_vel > 0:
            self._fail("contact_max_correcting_vel", "> 0 m/s or None")
        if self.max_contacts < 1:
            self._fail("max_contacts", ">= 1")
        if not (self.effort_scale > 0 and math.isfinite(self.effort_scale)):
            self._fail("effort_scale", "finite and > 0 (times every joint's effort)")
        if not (self.drop_height >= 0 and math.isfinite(self.drop_height)):
            self._fail("drop_height", "finite and >= 0 (m)")
        if not (self.armature >= 0 and math.isfinite(self.armature)):
            self._fail("armature", "finite and >= 0 (kg m^2)")

    def to_core(self, mu: float) -> "_core.PhysicsParams":
        """The core's settings of this configuration, with the model's friction ``mu``."""
        p = _core.PhysicsParams()
        for s in SETTINGS:
            value = getattr(self, s.name)
            if s.core and value is not None:  # None: the core's unbounded default
                setattr(p, s.name, value)
        p.mu = mu
        return p


def _docstring() -> str:
    lines = ["World settings (the ``physics`` section of a configuration).", "",
             "The defaults are the v1 tasks' physics (pd, 1 ms); a task version may set others "
             "(``Task.physics_defaults``). Built from the core's table of settings "
             "(:mod:`evohum.physics.config`):", ""]
    lines += [f"{s.name} (default {s.config_default!r}): {s.doc}." for s in SETTINGS]
    return "\n".join(lines)


PhysicsConfig = dataclasses.make_dataclass(
    "PhysicsConfig", [(s.name, s.type, dataclasses.field(default=s.config_default)) for s in SETTINGS],
    bases=(_PhysicsChecks,), frozen=True, namespace={"__doc__": _docstring()})
PhysicsConfig.__module__ = __name__  # so that it pickles (make_dataclass takes module= from Python 3.12)
