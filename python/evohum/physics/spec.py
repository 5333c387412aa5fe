"""What a task asks of an episode (:class:`EpisodeSpec`, its :class:`JointGroup`
chromosomes and the :class:`Prop` bodies in its scene) and what a batch of episodes gives
back (:class:`BatchResult`): the types every engine, task and search shares."""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import ClassVar, Literal, Sequence

import numpy as np

from evohum.options import Options

__all__ = ["JointGroup", "Prop", "EpisodeSpec", "BatchResult", "resolve_geoms"]


@dataclass(frozen=True)
class JointGroup:
    """One chromosome's joints: ``joints[0]`` follows the decoded trajectory q; joint k
    receives ``signs[k] * q + offsets[k]`` (rad), clamped to its own range. ``speed``
    (rad/s): this chromosome's primitive speed; None: the episode's
    (:attr:`EpisodeSpec.speed`)."""

    name: str
    joints: tuple[str, ...]
    signs: tuple[float, ...] = ()
    offsets: tuple[float, ...] = ()
    speed: float | None = None

    def __post_init__(self) -> None:
        n = len(self.joints)
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "signs", tuple(float(s) for s in self.signs) or (1.0,) * n)
        object.__setattr__(self, "offsets", tuple(float(o) for o in self.offsets) or (0.0,) * n)
        if n == 0 or len(self.signs) != n or len(self.offsets) != n:
            raise ValueError(f"joint group {self.name!r}: needs joints, with one sign and one offset each")
        if self.speed is not None and not (self.speed > 0 and math.isfinite(self.speed)):
            raise ValueError(f"joint group {self.name!r}: speed should be None or > 0 rad/s, got {self.speed}")


@dataclass(frozen=True)
class Prop(Options):
    """A free rigid body in the scene besides the robot: a ball to kick, a box.

    It rests at ``position`` (m, its centre, unrotated) as every episode starts,
    collides with the floor, the robot and other props, slides and rolls, in both
    engines. Every contact it makes uses its own surface: Coulomb ``friction``,
    ``rolling_friction`` (m: the torque resisting its rolling per newton of normal
    force; 0: it rolls on for ever) and ``restitution`` (the share of the approach speed
    a bounce returns, for approaches faster than 0.1 m/s). Its mass is spread as a
    uniform solid of its shape. Built from a table like every option table: an unknown
    key names the closest valid one.

    >>> Prop(name="ball", radius=0.0335, mass=0.058).shape
    'sphere'
    """

    section: ClassVar[str] = "prop"

    name: str = "prop"
    shape: Literal["sphere", "box"] = "sphere"
    radius: float = 0.0                                   # m, a sphere's
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)    # m, a box's full extents
    mass: float = 0.0                                     # kg
    friction: float = 0.8
    rolling_friction: float = 0.0                         # m
    restitution: float = 0.0
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m

    def check(self) -> None:
        if not self.name:
            self._fail("name", "a non-empty name")
        if self.shape == "sphere" and not (self.radius > 0 and math.isfinite(self.radius)):
            self._fail("radius", "> 0 m for a sphere")
        if self.shape == "box" and not all(x > 0 and math.isfinite(x) for x in self.size):
            self._fail("size", "three extents > 0 m for a box")
        if not (self.mass > 0 and math.isfinite(self.mass)):
            self._fail("mass", "> 0 kg")
        for key in ("friction", "rolling_friction"):
            if not (getattr(self, key) >= 0 and math.isfinite(getattr(self, key))):
                self._fail(key, "finite and >= 0")
        if not 0.0 <= self.restitution <= 1.0:
            self._fail("restitution", "in [0, 1]")
        if not all(math.isfinite(x) for x in self.position):
            self._fail("position", "finite")

    @property
    def half_height(self) -> float:
        """m: its centre's height when it rests on the floor unrotated."""
        return self.radius if self.shape == "sphere" else self.size[2] / 2

    def moved(self, dx: float = 0.0, dy: float = 0.0) -> "Prop":
        """This prop with its start moved by (dx, dy) m."""
        x, y, z = self.position
        return dataclasses.replace(self, position=(x + dx, y + dy, z))

    def to_core(self):
        """The C++ core's ``PropSpec``."""
        from evohum import _core

        p = _core.PropSpec()
        p.name, p.shape, p.radius, p.size = self.name, self.shape, self.radius, list(self.size)
        p.mass, p.friction, p.rolling_friction = self.mass, self.friction, self.rolling_friction
        p.restitution, p.position = self.restitution, list(self.position)
        return p


@dataclass(frozen=True)
class EpisodeSpec:
    """What a task asks of every episode.

    groups: the joint groups, one chromosome each; other joints hold standby.
    n_slots, steps_per_slot: episode = n_slots * steps_per_slot physics steps.
    speed: primitive speed, rad/s.
    fall_on_contact: geoms whose touching the floor is a fall: ``"link"`` (all its
        boxes), ``"link/box"``, ``"*"`` (all), ``"!link"`` (except), applied in order.
    max_torso_tilt: torso z-axis angle from vertical (rad) beyond which it is a fall.
    stop_at_fall: end the episode at the fall (saves time; the task must score it so).
    hold_steps: steps appended after the decoded motion, holding its last reference
        (a task that scores a held final pose); ``n_steps`` counts them.
    max_height: a body's centre of mass above this (m) makes the episode unstable: a
        robot thrown into the air is a physics failure, not a behaviour.
    max_flight_seconds: a flight (no geom on the floor) longer than this (s) ends the
        episode as unstable, a jump that only unbounded servo torques allow; infinite:
        flights are only reported (``BatchResult.longest_flight_steps``).
    fall_clearance: a ``fall_on_contact`` geom whose lowest point comes within this
        distance (m) of the floor counts as touching it (0: only a contact does),
        checked from the geom's pose after each step, in both engines.
    speed_levels: the primitive speeds (rad/s) a chromosome's speed gene chooses from,
        level k meaning ``speed_levels[k]``; empty (the paper's): no speed genes, every
        chromosome moves at its group's ``speed`` or the episode's. With levels, every
        chromosome carries one speed gene (:mod:`evohum.encoding`), which sets its
        speed whatever its group's.
    props: the free bodies in the scene (:class:`Prop`), each at rest at its position as
        the episode starts; the results report each one's course (``BatchResult``'s
        prop fields, recordings' ``"props"``). Their names must differ.
    The layout is in physics steps; the step itself is the physics' ``dt``, and the times
    it makes (an episode's seconds, ``max_flight_seconds`` in steps) are the
    :class:`~evohum.physics.scenario.Scenario`'s, which holds both.
    """

    groups: tuple[JointGroup, ...]
    n_slots: int
    steps_per_slot: int
    speed: float
    fall_on_contact: tuple[str, ...] = ()
    max_torso_tilt: float = math.inf
    stop_at_fall: bool = False
    hold_steps: int = 0
    max_height: float = math.inf
    max_flight_seconds: float = math.inf
    fall_clearance: float = 0.0
    props: tuple[Prop, ...] = ()
    speed_levels: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "props", tuple(Prop.coerce(p) for p in self.props))
        names = [p.name for p in self.props]
        if len(set(names)) != len(names):
            raise ValueError(f"the props' names should differ, got {names}")
        object.__setattr__(self, "speed_levels", tuple(float(v) for v in self.speed_levels))
        if not all(v > 0 and math.isfinite(v) for v in self.speed_levels):
            raise ValueError(f"EpisodeSpec speed_levels should be speeds > 0 rad/s, got {list(self.speed_levels)}")

    @property
    def prop_names(self) -> list[str]:
        return [p.name for p in self.props]

    @property
    def n_steps(self) -> int:
        """Physics steps of an episode: the decoded motion, then the hold."""
        return self.n_slots * self.steps_per_slot + self.hold_steps


@dataclass
class BatchResult:
    """Per-episode results of a batch of E episodes (P reference points, B links,
    n joints, G geoms, K props). Positions m, angles rad, times s. No field is ever NaN."""

    point_names: list[str]
    steps: np.ndarray            # (E,) int, physics steps simulated
    elapsed: np.ndarray          # (E,) s simulated
    fell: np.ndarray             # (E,) bool
    fall_step: np.ndarray        # (E,) int, -1 if it did not fall
    unstable: np.ndarray         # (E,) bool: the state blew up; results are the last sane state
    unstable_reason: list[str]
    max_torso_tilt: np.ndarray   # (E,) rad
    final_points: np.ndarray     # (E, P, 3)
    min_point_z: np.ndarray      # (E, P)
    max_point_z: np.ndarray      # (E, P)
    final_links: np.ndarray      # (E, B, 7) link-frame poses xyz + wxyz
    final_q: np.ndarray          # (E, n)
    final_ground_contact: np.ndarray  # (E, G) bool
    wall_seconds: np.ndarray     # (E,) wall-clock s per episode (timing only, not a result)
    peak_torque: np.ndarray      # (E, n) max |torque| each joint applied over the episode, N m
    over_effort_steps: np.ndarray  # (E, n) int, steps whose torque demand exceeded the joint's effort
    longest_flight_steps: np.ndarray  # (E,) int, the longest run of steps with no geom touching the floor
    final_props: np.ndarray      # (E, K, 7) each prop's final centre pose xyz + wxyz
    prop_peak_speed: np.ndarray  # (E, K) m/s, each prop's fastest centre speed after a step
    prop_first_contact_step: np.ndarray  # (E, K) int, the step after which the robot first touched it, -1: never
    prop_first_contact_link: np.ndarray  # (E, K) int, the link (index) that touched it then, -1: never
    recordings: list = field(default_factory=list)  # per episode: dict(time, q, points, links, torque, props) or None
    servo: str = ""              # the physics' servo ("pd", "high_gain"): what a torque above an effort means

    def __len__(self) -> int:
        return len(self.steps)

    def point(self, name: str) -> np.ndarray:
        """Final world position ``(E, 3)`` of a reference point."""
        return self.final_points[:, self.point_names.index(name)]

    def first_difference(self, other: "BatchResult") -> str:
        """The first field in which ``other`` differs from this batch bit for bit (its
        name; "" when every result is the same bits). ``wall_seconds`` is timing, not a
        result, and is left out; a recording is compared array by array."""
        def bits(x):
            x = np.asarray(x)
            return x.view(np.uint64) if x.dtype == np.float64 else x

        for key in self.__dataclass_fields__:
            if key == "wall_seconds":
                continue
            a, b = getattr(self, key), getattr(other, key)
            if key == "recordings":
                if len(a) != len(b) or any((x is None) != (y is None) or (x is not None and (
                        x.keys() != y.keys() or any(not np.array_equal(bits(x[k]), bits(y[k])) for k in x)))
                        for x, y in zip(a, b)):
                    return key
            elif isinstance(a, np.ndarray):
                if a.shape != np.shape(b) or not np.array_equal(bits(a), bits(b)):
                    return key
            elif a != b:
                return key
        return ""

    @staticmethod
    def concatenate(parts: Sequence["BatchResult"]) -> "BatchResult":
        first = parts[0]
        out = {}
        for key in first.__dataclass_fields__:
            values = [getattr(p, key) for p in parts]
            if key in ("point_names", "servo"):  # the batch's, the same in every part
                if any(v != values[0] for v in values):
                    raise ValueError(f"BatchResult.concatenate: the parts differ in {key}")
                out[key] = getattr(first, key)
            elif isinstance(values[0], list):
                out[key] = [v for part in values for v in part]
            else:
                out[key] = np.concatenate(values)
        return BatchResult(**out)



def resolve_geoms(patterns: Sequence[str], geom_names: list[str]) -> list[bool]:
    """Flags per geom from patterns: ``"link"`` (its boxes), ``"link/box"``, ``"*"``
    (every box), and ``"!pattern"`` to take boxes out again (applied in order)."""
    links = sorted({g.split("/", 1)[0] for g in geom_names})
    flags = [False] * len(geom_names)
    for pattern in patterns:
        value = not pattern.startswith("!")
        name = pattern.lstrip("!")
        hits = [i for i, g in enumerate(geom_names) if name == "*" or g == name or g.split("/", 1)[0] == name]
        if not hits:
            close = difflib.get_close_matches(name, geom_names + links, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"fall_on_contact names {name!r}, which is no link or 'link/box' of the model{hint}")
        for i in hits:
            flags[i] = value
    return flags
