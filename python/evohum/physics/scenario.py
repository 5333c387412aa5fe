"""The scenario: one task's episodes on one robot and one physics, built once.

A :class:`Scenario` holds what every consumer of an episode needs and would otherwise
work out for itself: the robot model, the episode layout (:class:`EpisodeSpec`, in
steps), the physics (:class:`PhysicsConfig`, which alone declares the step ``dt``), the
reference points reported, and every joint's effort as the episode uses it. The
simulator, both engines, the decoder, perturbed worlds, the robustness report, replay
and the studies take a scenario, so each of these facts has one source:

- ``dt`` is the physics' (``scenario.dt``); the spec's layout is in steps, and the
  times derived from it (``seconds``, ``max_flight_steps``) are the scenario's;
- the efforts are scaled once, by the C++ core's ``scaled_efforts`` (the model's
  efforts times ``physics.effort_scale``), the function the ODE world uses too.

>>> import evohum
>>> from evohum.tasks import get_task
>>> scenario = Scenario.of_task(evohum.load_model(), get_task("handstand-v3")())
>>> scenario.dt, scenario.seconds, scenario.efforts.shape
(0.001, 25.0, (20,))
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
import numpy as np

from evohum.physics.config import PhysicsConfig
from evohum.physics.model import Model
from evohum.physics.spec import EpisodeSpec

__all__ = ["Scenario", "scaled_efforts"]


def scaled_efforts(model: Model, physics: PhysicsConfig) -> np.ndarray:
    """Every joint's effort ``(n_joints,)`` N m as an episode on ``physics`` uses it: the
    model's times ``physics.effort_scale``, computed by the C++ core (the ODE world's
    own function), read-only."""
    from evohum import _core

    efforts = np.asarray(_core.scaled_efforts(model.core, physics.to_core(model.mu)), dtype=float)
    efforts.flags.writeable = False
    return efforts


@dataclass(frozen=True, eq=False)
class Scenario:
    """A task's episodes on a robot and a physics (module docstring).

    model: the robot. spec: the episode layout, in steps. physics: the world settings,
    ``dt`` among them. point_names: the reference points the results report, in order
    (None: all the model's). efforts: ``(n_joints,)`` N m, set by the scenario.
    """

    model: Model
    spec: EpisodeSpec
    physics: PhysicsConfig = PhysicsConfig()
    point_names: tuple[str, ...] | None = None
    efforts: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names = tuple(self.model.reference_points) if self.point_names is None else tuple(self.point_names)
        for name in names:
            if name not in self.model.reference_points:
                close = difflib.get_close_matches(name, list(self.model.reference_points), n=1)
                raise ValueError(f"unknown reference point {name!r}" + (f"; did you mean {close[0]!r}?" if close else ""))
        object.__setattr__(self, "point_names", names)
        object.__setattr__(self, "efforts", scaled_efforts(self.model, self.physics))

    @classmethod
    def of_task(cls, model: Model, task, physics: PhysicsConfig | None = None) -> "Scenario":
        """The scenario of ``task`` (an :class:`evohum.tasks.Task`) on ``model``; ``physics`` None: the task's defaults
        (its ``physics_defaults``). The task lays its episode out in the physics' step."""
        if physics is None:
            physics = PhysicsConfig.from_dict(task.physics_defaults)
        return cls(model, task.episode_spec(physics.dt), physics, tuple(task.points))

    def replace(self, **changes) -> "Scenario":
        """This scenario with ``model``, ``spec``, ``physics`` or ``point_names`` changed
        (its efforts scaled anew)."""
        return dataclasses.replace(self, **changes)

    # -- times: the layout's steps in the physics' dt ------------------------------------
    @property
    def dt(self) -> float:
        """The physics step, s."""
        return self.physics.dt

    @property
    def seconds(self) -> float:
        """An episode's length, s: ``n_steps * dt``."""
        return self.spec.n_steps * self.dt

    @property
    def max_flight_steps(self) -> int | None:
        """The longest flight that does not end the episode, in steps (None: no limit)."""
        if not math.isfinite(self.spec.max_flight_seconds):
            return None
        return int(math.floor(self.spec.max_flight_seconds / self.dt + 1e-9))
