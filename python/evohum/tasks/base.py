"""The Task base class."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from evohum.options import Options
from evohum.physics.model import Model
from evohum.search.base import Descriptor
from evohum.physics.perturb import KINDS
from evohum.physics.spec import BatchResult, EpisodeSpec, JointGroup, Prop

__all__ = ["Task", "TaskOptions", "Scores", "RobustScoring", "mirrored", "torque_metrics", "torque_feasible"]


@dataclass(frozen=True)
class RobustScoring:
    """How a task scores a genome: in the nominal world only (``worlds`` 0), or also in
    ``worlds`` perturbed ones perturbing ``kinds``, drawn per genome, per run or
    stratified (``draw``), and in the nominal world of each of ``engines`` (the other
    physics engines; docs/guide/robustness.md); the genome's fitness is the ``score``
    over those worlds: their ``"mean"`` or their ``"min"`` (the worst world's). ``race``
    (0, 1]: the share of a batch, best by the nominal world, that pays for the other
    worlds (1: every genome; :func:`evohum.tasks.evaluation.race`)."""

    worlds: int = 0
    kinds: tuple[str, ...] = KINDS
    draw: str = "genome"
    engines: tuple[str, ...] = ()
    score: str = "mean"
    race: float = 1.0

    @property
    def extra(self) -> int:
        """Episodes a genome costs besides the nominal one: the perturbed worlds and the engines'."""
        return self.worlds + len(self.engines)


@dataclass(frozen=True)
class TaskOptions(Options):
    """Settings every task has. duration (s) = n_slots * slot_seconds; speed (rad/s)
    is the primitive action's angular speed (the paper's 0.27, open loop)."""

    section: ClassVar[str] = "task"

    duration: float = 20.0
    slot_seconds: float = 0.2
    speed: float = 0.27

    def check(self) -> None:
        if not self.duration > 0:
            self._fail("duration", "> 0")
        if not self.slot_seconds > 0:
            self._fail("slot_seconds", "> 0")
        n = self.duration / self.slot_seconds
        if abs(n - round(n)) > 1e-9:
            self._fail("duration", f"a whole number of slots of {self.slot_seconds} s")


@dataclass
class Scores:
    """A batch's fitness (E,) (finite, higher is better), whether each episode fell
    (E,) bool, and per-episode task metrics (JSON-ready dicts)."""

    fitness: np.ndarray
    fell: np.ndarray
    metrics: list[dict[str, Any]]


def mirrored(name: str, right: str, left: str) -> JointGroup:
    """A joint group driving a right joint and its left mirror with the same angle
    (the HOAP-1 pitch joints share one axis direction on both sides)."""
    return JointGroup(name, (right, left))


class Task:
    """One behaviour. Subclasses set ``name``, ``version``, ``Options`` and implement
    :meth:`groups`, :meth:`fall_on_contact` and :meth:`score`."""

    name: ClassVar[str] = "task"
    version: ClassVar[int] = 1
    Options: ClassVar[type[TaskOptions]] = TaskOptions
    #: reference points of the model the task reads
    points: ClassVar[tuple[str, ...]] = ()
    #: end the episode at a fall (the score must then be defined at the fall)
    stop_at_fall: ClassVar[bool] = True
    #: physics options this task version runs with unless a configuration says
    #: otherwise (keys of :class:`evohum.physics.config.PhysicsConfig`); empty: its defaults
    physics_defaults: ClassVar[dict[str, Any]] = {}
    #: search options this task version runs with unless a configuration says otherwise:
    #: {section: {...}} (the paper's two: :func:`evohum.search.registry.paper_defaults`);
    #: the other algorithms take the GA's genes from it; empty: their defaults (Table 3)
    search_defaults: ClassVar[dict[str, dict[str, Any]]] = {}
    #: boolean metrics that say the behaviour succeeded (the study tool counts them)
    verdicts: ClassVar[tuple[str, ...]] = ()
    #: two behaviour descriptors (task metrics and the ranges an archive spans) for a
    #: quality-diversity search (MAP-Elites); empty: the task has none
    descriptors: ClassVar[tuple[Descriptor, ...]] = ()
    #: the fitness of an episode whose physics failed (None: the score of its last sane
    #: state, as v1 has it); a failure is never a behaviour worth selecting
    unstable_fitness: ClassVar[float | None] = None
    #: a body above this (m) is a robot thrown into the air: the episode is unstable
    max_height: ClassVar[float] = float("inf")
    #: the longest flight (s, no geom touching the floor) a success may include; longer
    #: is a jump, which the high-gain servos' unbounded torques allow and the real robot's
    #: servos cannot make, so no verdict holds (the fitness is unchanged). None: not
    #: checked and not reported (v1)
    max_flight_seconds: ClassVar[float | None] = None

    def __init__(self, options: TaskOptions | dict | None = None):
        self.options = self.Options.coerce(options)

    @property
    def id(self) -> str:
        return f"{self.name}-v{self.version}"

    # -- what a subclass defines ---------------------------------------------------------
    def groups(self) -> tuple[JointGroup, ...]:
        raise NotImplementedError

    def fall_on_contact(self) -> tuple[str, ...]:
        """Links (or ``link/box``) whose touching the floor counts as a fall."""
        return ()

    def max_torso_tilt(self) -> float:
        return float("inf")

    def fall_clearance(self) -> float:
        """m: a ``fall_on_contact`` geom this close to the floor counts as a fall (0: a
        contact only). See handstand-v2's ``trunk_clearance``."""
        return 0.0

    #: options that shape the search only (a training margin, robust evaluation), not
    #: what the behaviour must do: :meth:`judged` resets them for the robustness report
    search_only_options: ClassVar[tuple[str, ...]] = ()

    def judged(self) -> Task:
        """This task with its :attr:`search_only_options` at their defaults: the rule a
        behaviour is judged by outside the search (the robustness report's worlds and
        the other engine). ``self`` when there are none, or all are at their defaults."""
        defaults = self.Options()
        changed = {k: getattr(defaults, k) for k in self.search_only_options
                   if getattr(self.options, k) != getattr(defaults, k)}
        return self.with_options(**changed) if changed else self

    def score(self, result: BatchResult, model: Model) -> Scores:
        raise NotImplementedError

    def props(self) -> list[dict]:
        """What the viewers draw besides the robot (docs: :mod:`evohum.viz.viewer`): a bar, a
        target point, a point's trace, a physical prop and its path. Default: each of
        :meth:`scene_props` (a sphere as a ``"ball"``, a box as a ``"block"``) and its path;
        a task that overrides this and keeps its scene props drawn extends ``super().props()``."""
        out: list[dict] = []
        for p in self.scene_props():
            body = ({"kind": "ball", "radius": p.radius} if p.shape == "sphere"
                    else {"kind": "block", "size": list(p.size)})
            out += [{**body, "prop": p.name}, {"kind": "prop_trace", "prop": p.name}]
        return out

    def scene_props(self) -> tuple[Prop, ...]:
        """The free bodies in the task's scene (a ball to kick), each at rest at its
        position as every episode starts (:class:`~evohum.physics.Prop`). Default: none."""
        return ()

    def hold_seconds(self) -> float:
        """Seconds the final reference is held after the motion (0: none). A task that
        sets it scores the pose at the end of the hold and counts a fall in it."""
        return float(getattr(self.options, "hold_seconds", 0.0))

    @property
    def episode_seconds(self) -> float:
        """Simulated length of a whole episode: the motion plus the hold, s."""
        return self.options.duration + self.hold_seconds()

    # -- derived -------------------------------------------------------------------------
    def episode_spec(self, dt: float) -> EpisodeSpec:
        """The episode layout in steps of ``dt`` (s), the physics' step."""
        o = self.options
        steps_per_slot = o.slot_seconds / dt
        if abs(steps_per_slot - round(steps_per_slot)) > 1e-9:
            raise ValueError(f"task option slot_seconds ({o.slot_seconds} s) must be a whole number of physics steps of {dt} s")
        hold = self.hold_seconds() / dt
        if abs(hold - round(hold)) > 1e-9:
            raise ValueError(f"task option hold_seconds ({self.hold_seconds()} s) must be a whole number of physics steps of {dt} s")
        return EpisodeSpec(
            groups=self.groups(),
            n_slots=int(round(o.duration / o.slot_seconds)),
            steps_per_slot=int(round(steps_per_slot)),
            speed=o.speed,
            fall_on_contact=self.fall_on_contact(),
            max_torso_tilt=self.max_torso_tilt(),
            stop_at_fall=self.stop_at_fall,
            hold_steps=int(round(hold)),
            max_height=float(self.max_height),
            max_flight_seconds=float(self.flight_failure_after()),
            fall_clearance=float(self.fall_clearance()),
            props=tuple(self.scene_props()),
        )

    def robust_scoring(self) -> RobustScoring:
        """How this task scores a genome (a v1 task: the nominal world only)."""
        return RobustScoring()

    def flight_failure_after(self) -> float:
        """Seconds of flight after which the episode ends as a physics failure (inf: never)."""
        return math.inf

    def evaluate(self, result: BatchResult, model: Model) -> Scores:
        """:meth:`score`, with the guarantees the search relies on: an episode that
        became unstable counts as fallen, and no fitness is ever NaN or infinite."""
        scores = self.score(result, model)
        fell = np.asarray(scores.fell, dtype=bool) | np.asarray(result.unstable, dtype=bool)
        fitness = np.asarray(scores.fitness, dtype=float)
        if self.unstable_fitness is not None:
            fitness = np.where(np.asarray(result.unstable, dtype=bool), float(self.unstable_fitness), fitness)
        if fitness.shape != (len(result),) or not np.all(np.isfinite(fitness)):
            bad = int(np.flatnonzero(~np.isfinite(fitness))[0]) if fitness.shape == (len(result),) else -1
            raise ValueError(f"task {self.id} produced a non-finite fitness (episode {bad}); this is a bug in its score()")
        for e, (m, unstable, reason) in enumerate(zip(scores.metrics, result.unstable, result.unstable_reason)):
            m["unstable"] = bool(unstable)
            if unstable:
                m["unstable_reason"] = reason
            m["torque"] = torque_metrics(result, model, e)
            jumped = False
            if self.max_flight_seconds is not None:
                steps = int(result.steps[e])  # elapsed = steps * dt
                flight = float(result.longest_flight_steps[e]) * float(result.elapsed[e]) / steps if steps else 0.0
                m["longest_flight_s"] = round(flight, 6)
                jumped = m["jumped"] = bool(flight > self.max_flight_seconds)
            # A physics failure is no success, whatever its last sane state shows; nor is a
            # behaviour reached by a jump that the real robot's servos cannot make.
            if unstable or jumped:
                for v in self.verdicts:
                    if v in m:
                        m[v] = False
        return Scores(fitness=fitness, fell=fell, metrics=scores.metrics)

    def to_dict(self) -> dict:
        return {"id": self.id, **self.options.to_dict()}

    def with_options(self, **changes) -> "Task":
        return type(self)(dataclasses.replace(self.options, **changes))


def torque_metrics(result: BatchResult, model: Model, episode: int) -> dict[str, Any]:
    """What the episode asked of the motors: per joint the peak |torque| (N m) and the
    share of steps whose torque demand exceeded the joint's effort limit in the model
    (the HOAP-1 table, models/README.md); ``within_limits`` when no step did."""
    steps = max(1, int(result.steps[episode]))
    peak = result.peak_torque[episode]
    over = result.over_effort_steps[episode]
    return {
        "peak_nm": {j: round(float(peak[i]), 4) for i, j in enumerate(model.joint_names)},
        "over_effort_share": {j: round(float(over[i]) / steps, 4) for i, j in enumerate(model.joint_names) if over[i]},
        "within_limits": bool(not over.any()),
    }


def torque_feasible(servo: str, torque: dict[str, Any]) -> bool:
    """The one rule for ``torque_feasible``: the motion asks no motor for more than its
    effort. pd servos are feasible by construction (the engine clamps their torque at
    the efforts, so a demand above one is a saturation the robot's servo has too); any
    other servo is judged by its steps above an effort (``torque``: :func:`torque_metrics`;
    a high-gain servo's range-stop forces count, conservatively)."""
    if servo not in ("pd", "high_gain"):
        raise ValueError(f"torque_feasible: servo {servo!r} is none of 'pd', 'high_gain' (BatchResult.servo)")
    return servo == "pd" or bool(torque["within_limits"])
