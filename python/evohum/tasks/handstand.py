"""handstand-v1: raise the legs while balancing on the hands (paper section 4.2).

Joint groups ("waist, arm and knees"; HOAP-1 has no trunk joint, so the waist is the
hip pitch): shoulder pitch, hip pitch and knee, each one chromosome mirrored onto both
sides. Fitness, eq. (1)-(2) in cm at the end of the episode:

    F = waist_alt + chest_alt + ankle_alt;   F -= waist_alt  if waist_alt > ankle_alt

waist: the midpoint between the hip joints (torso frame origin); chest: the front of
the chest at shoulder height; ankle: the mean of the two ankle-axis points.

A fall is the trunk lying on the floor: the torso's body box or its battery pack
touching it. Hands, forearms, head, knees and feet may touch the floor (a handstand
rests on the hands and optionally the forehead). The paper gives the handstand no fall
term; evohum ends the episode at a fall (a robot lying on its back could otherwise
score by raising its legs) and scales the fitness at the fall by the share of the
episode survived, F * elapsed / duration, so that surviving longer always pays, as
the limbo's eq. (5) does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from evohum.options import Options  # noqa: F401  (re-exported for task authors copying this file)
from evohum.physics.model import Model
from evohum.physics.perturb import KINDS as ROBUST_KINDS  # the robust_perturb default
from evohum.physics.spec import BatchResult, JointGroup
from evohum.search.base import Descriptor
from evohum.tasks.base import Scores, Task, TaskOptions, mirrored
from evohum.tasks.common import (
    CM,
    V2Task,
    V3Task,
    check_v2_options,
    floor_contacts,
    geom_names,
)

_SUPPORT = ("right_forearm", "left_forearm", "torso/head")


@dataclass(frozen=True)
class HandstandOptions(TaskOptions):
    """handstand settings: the paper's 20 s at 0.27 rad/s; 0.2 s slots (our choice:
    "a coarse granularity", 100 slots for 30 genes)."""

    section: ClassVar[str] = "task"


class Handstand(Task):
    """handstand-v1: the paper's literal reading (pd servos at 1 ms)."""

    name = "handstand"
    version = 1
    verdicts = ("handstand",)
    #: MAP-Elites' map: hip (waist) height against foot (ankle) height at the end, cm; a
    #: handstand is the corner of high feet over a low waist, a crouch both low, a stand a
    #: high waist over low feet
    descriptors = (Descriptor("waist_alt_cm", 0.0, 50.0, "waist height at the end (cm)"),
                   Descriptor("ankle_alt_cm", 0.0, 50.0, "ankle height at the end (cm)"))
    Options = HandstandOptions
    points = ("waist", "chest", "right_ankle", "left_ankle", "right_hand", "left_hand")
    stop_at_fall = True

    def groups(self) -> tuple[JointGroup, ...]:
        return (
            mirrored("arm", "right_shoulder_pitch", "left_shoulder_pitch"),
            mirrored("waist", "right_hip_pitch", "left_hip_pitch"),
            mirrored("knee", "right_knee", "left_knee"),
        )

    def fall_on_contact(self) -> tuple[str, ...]:
        return ("torso/body", "torso/backpack")

    def survival_factor(self, result: BatchResult) -> np.ndarray:
        """(E,) what the fitness is scaled by: the share of the episode survived."""
        return np.where(result.fell, result.elapsed / self.episode_seconds, 1.0)

    def score(self, result: BatchResult, model: Model) -> Scores:
        waist = result.point("waist")[:, 2] * CM
        chest = result.point("chest")[:, 2] * CM
        ankle = 0.5 * (result.point("right_ankle")[:, 2] + result.point("left_ankle")[:, 2]) * CM
        penalised = waist > ankle
        fitness = waist + chest + ankle - np.where(penalised, waist, 0.0)
        survived = self.survival_factor(result)
        fitness = fitness * survived
        names = geom_names(model)
        metrics = []
        for e in range(len(result)):
            contacts = floor_contacts(result, e, names)
            on_support = bool(contacts) and all(c.split("/")[0] in _SUPPORT or c in _SUPPORT for c in contacts)
            metrics.append({
                "waist_alt_cm": float(waist[e]),
                "chest_alt_cm": float(chest[e]),
                "ankle_alt_cm": float(ankle[e]),
                "waist_penalty": bool(penalised[e]),
                "survival_factor": float(survived[e]),
                "fell": bool(result.fell[e]),
                "elapsed_s": float(result.elapsed[e]),
                "floor_contacts": contacts,
                # The paper's goal: ankles above the waist, resting on hands (and head) only.
                "handstand": bool(ankle[e] > waist[e] and on_support and not result.fell[e]),
            })
        return Scores(fitness=fitness, fell=result.fell.copy(), metrics=metrics)

    def props(self) -> list[dict]:
        return super().props() + [{"kind": "trace", "point": p} for p in ("waist", "chest", "right_ankle", "left_ankle")]


@dataclass(frozen=True)
class HandstandV2Options(HandstandOptions):
    """handstand-v2 settings: v1's, plus ``hold_seconds`` (the final reference is held
    this long after the motion; the pose is scored at the end of the hold and a fall
    during it is a fall) and ``groups`` (the evolved joint groups, from
    :data:`evohum.tasks.common.HOAP1_GROUPS`) and ``fall_handling``: ``"stop_scaled"``
    (v1's: a fall ends the episode and the fitness there is scaled by the share of the
    episode survived) or ``"continue"`` (eq. (1)-(2) alone, as the paper writes them:
    the episode runs on after a fall, which is only reported; a fallen robot is never
    a handstand). ``robust`` (K, default 0): score each genome in K perturbed worlds
    besides the nominal one (docs/guide/robustness.md); ``robust_perturb``: what those
    worlds perturb (default the six kinds of the report; ``"contact"`` may be added);
    ``robust_draw``: ``"genome"`` (each genome its own worlds, drawn from the run seed
    and the genome) or ``"run"`` (the same worlds for every genome of the run, H18) or
    ``"stratified"`` (common worlds whose sizes and friction cover their ranges, one
    world per stratum: Latin hypercube sampling, H21).
    ``robust_engines`` (default none): also score each genome in the nominal world of
    these physics engines (``["mujoco"]``: a behaviour that needs one engine's contacts
    or servos scores low; the robustness report's nominal check in that engine is then
    no longer held out).
    ``robust_score`` (default ``"mean"``): a genome's fitness over its worlds, their
    mean or their ``"min"`` (the worst world's: a miss in one world is not averaged
    away, H-RR6, docs/research/robot-ready.md).
    ``robust_race`` (default 1): the share of each batch, best by the nominal world, that
    is scored in the other worlds too (racing, H-RR8: 0.1 sends a generation's best tenth;
    the others rank below them), so robust scoring costs 1 + q (K + E) episodes a genome.
    ``jump``: what a flight over ``max_flight_seconds`` (a jump) does: ``"verdict"``
    (the default) denies the handstand verdict only; ``"failure"`` (H15) ends the
    episode there as a physics failure, scored 0 like one. ``trunk_clearance`` (m,
    default 0; H16, docs/guide/robustness.md): the trunk (the torso's body box and backpack)
    coming this close to the floor is a fall, a margin for the search: a handstand
    whose chest skims the floor in ODE's nearly rigid contacts touches it under a
    softer one (MuJoCo's head contact sinks 4-11 mm deeper at the dive). The
    robustness report judges without it (:meth:`Task.judged`)."""

    omit_at_default: ClassVar[tuple[str, ...]] = ("robust", "robust_perturb", "robust_draw", "robust_engines",
                                                  "robust_score", "robust_race", "jump",
                                                  "trunk_clearance")
    task_id: ClassVar[str] = "handstand-v2"  # named in option errors

    hold_seconds: float = 5.0
    groups: tuple[str, ...] = ("arm", "waist", "knee")
    fall_handling: Literal["stop_scaled", "continue"] = "stop_scaled"
    robust: int = 0
    robust_perturb: tuple[str, ...] = ROBUST_KINDS
    robust_draw: Literal["genome", "run", "stratified"] = "genome"
    robust_engines: tuple[str, ...] = ()
    robust_score: Literal["mean", "min"] = "mean"
    robust_race: float = 1.0
    jump: Literal["verdict", "failure"] = "verdict"
    trunk_clearance: float = 0.0

    def check(self) -> None:
        super().check()
        check_v2_options(self, self.task_id)
        if not 0 <= self.trunk_clearance < 0.1:
            self._fail("trunk_clearance", "in [0, 0.1) m")


class HandstandV2(V2Task, Handstand):
    """handstand-v2: OpenHRP's high-gain joints, and a handstand must hold its final
    pose (docs/guide/tasks.md lists every difference from v1 and from the paper)."""

    Options = HandstandV2Options
    search_only_options = ("robust", "robust_perturb", "robust_draw", "robust_engines", "robust_score", "robust_race",
                           "trunk_clearance")

    def fall_clearance(self) -> float:
        return float(self.options.trunk_clearance)

    @property
    def stop_at_fall(self) -> bool:  # type: ignore[override]
        return self.options.fall_handling == "stop_scaled"

    def survival_factor(self, result: BatchResult) -> np.ndarray:
        if self.options.fall_handling == "continue":
            return np.ones(len(result))  # eq. (1)-(2) at the end, fallen or not
        return super().survival_factor(result)


@dataclass(frozen=True)
class HandstandV3Options(HandstandV2Options):
    """handstand-v3 settings: v2's, with ``jump = "failure"`` the default (a flight over
    0.1 s ends the episode as a physics failure, so the GA and the hill climber are
    judged by one rule)."""

    task_id: ClassVar[str] = "handstand-v3"
    jump: Literal["verdict", "failure"] = "failure"


class HandstandV3(V3Task, HandstandV2):
    """handstand-v3: handstand-v2 on the HOAP-1's own motors, which saturate at their
    efforts and speed limits, with a jump a physics failure. Verdicts: ``handstand``
    and ``torque_feasible``."""

    Options = HandstandV3Options
    verdicts = ("handstand", "torque_feasible")
