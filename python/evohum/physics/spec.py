"""What a task asks of an episode (:class:`EpisodeSpec`, its :class:`JointGroup`
chromosomes) and what a batch of episodes gives back (:class:`BatchResult`): the types
every engine, task and search shares."""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

__all__ = ["JointGroup", "EpisodeSpec", "BatchResult", "resolve_geoms"]


@dataclass(frozen=True)
class JointGroup:
    """One chromosome's joints: ``joints[0]`` follows the decoded trajectory q; joint k
    receives ``signs[k] * q + offsets[k]`` (rad), clamped to its own range."""

    name: str
    joints: tuple[str, ...]
    signs: tuple[float, ...] = ()
    offsets: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.joints)
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "signs", tuple(float(s) for s in self.signs) or (1.0,) * n)
        object.__setattr__(self, "offsets", tuple(float(o) for o in self.offsets) or (0.0,) * n)
        if n == 0 or len(self.signs) != n or len(self.offsets) != n:
            raise ValueError(f"joint group {self.name!r}: needs joints, with one sign and one offset each")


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
    dt (s): the physics step the episode is laid out in (``steps_per_slot`` steps of
        ``dt`` per slot); a :class:`~evohum.physics.Simulator` refuses a spec whose dt
        is not its physics'. ``Task.episode_spec(physics.dt)`` sets it.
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
    dt: float = 0.001

    def __post_init__(self) -> None:
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"EpisodeSpec dt should be finite and > 0 s, got {self.dt}")

    @property
    def n_steps(self) -> int:
        """Physics steps of an episode: the decoded motion, then the hold."""
        return self.n_slots * self.steps_per_slot + self.hold_steps

    @property
    def seconds(self) -> float:
        """An episode's length (s): ``n_steps * dt``."""
        return self.n_steps * self.dt

    @property
    def max_flight_steps(self) -> int | None:
        """The longest flight that does not end the episode, in steps of ``dt`` (None: no limit)."""
        if not math.isfinite(self.max_flight_seconds):
            return None
        return int(math.floor(self.max_flight_seconds / self.dt + 1e-9))


@dataclass
class BatchResult:
    """Per-episode results of a batch of E episodes (P reference points, B links,
    n joints, G geoms). Positions m, angles rad, times s. No field is ever NaN."""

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
    recordings: list = field(default_factory=list)  # per episode: dict(time, q, points, links, torque) or None

    def __len__(self) -> int:
        return len(self.steps)

    def point(self, name: str) -> np.ndarray:
        """Final world position ``(E, 3)`` of a reference point."""
        return self.final_points[:, self.point_names.index(name)]

    @staticmethod
    def concatenate(parts: Sequence["BatchResult"]) -> "BatchResult":
        first = parts[0]
        out = {}
        for key in first.__dataclass_fields__:
            values = [getattr(p, key) for p in parts]
            if key == "point_names":
                out[key] = first.point_names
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
