"""Helpers the tasks share: altitudes, floor contacts and highest points."""

from __future__ import annotations

import math

import numpy as np

from evohum.physics.config import ENGINES
from evohum.physics.geometry import box_world_vertices
from evohum.physics.model import Model
from evohum.physics.perturb import ALL_KINDS
from evohum.physics.spec import BatchResult, JointGroup
from evohum.tasks.base import RobustScoring, torque_feasible

CM = 100.0  # the paper's fitness is in centimetres

#: The physics of the v2 tasks: OpenHRP's high-gain joints (the paper's simulator),
#: solved exactly by ODE's Dantzig stepper, at the step chosen with
#: ``python -m evohum.accuracy`` (docs/research/benchmark-history.md, "Choosing the step").
V2_PHYSICS = {"servo": "high_gain", "stepper": "dantzig", "dt": 0.001}

#: The physics of the v3 tasks: v2's high-gain joints, saturating at each joint's effort
#: and speed limit (the URDF ``<limit effort velocity>``), as the robot's motors do; a
#: held joint stays welded only while its weld carries no more than its effort
#: (docs/research/benchmark-history.md, "The v3 servos": v2's cost, the exact capped solution's verdicts).
V3_PHYSICS = {**V2_PHYSICS, "high_gain_effort_limit": True, "high_gain_velocity_limit": True,
              "effort_weld": "within_effort"}


def floor_contacts(result: BatchResult, episode: int, geom_names: list[str]) -> list[str]:
    """Names (``link/box``) of the boxes touching the floor at the episode's end."""
    return [geom_names[g] for g in np.flatnonzero(result.final_ground_contact[episode])]


def geom_names(model: Model) -> list[str]:
    return [f"{b.link}/{b.name}" for b in model.boxes]


def highest_point(result: BatchResult, model: Model) -> np.ndarray:
    """Highest box corner (E,) m of each episode's final pose."""
    corners = box_world_vertices(result.final_links, model.link_names, model.boxes)  # (E, n_boxes, 8, 3)
    return corners[..., 2].max(axis=(1, 2))


#: The HOAP-1's sagittal and arm joint groups a v2 task can evolve, one chromosome each,
#: the right joint driven by the chromosome and the left one mirrored. Roll and yaw
#: joints mirror with sign -1 (their ranges are mirrored, models/README.md).
HOAP1_GROUPS: dict[str, JointGroup] = {
    "arm": JointGroup("arm", ("right_shoulder_pitch", "left_shoulder_pitch")),
    "arm_roll": JointGroup("arm_roll", ("right_shoulder_roll", "left_shoulder_roll"), (1.0, -1.0)),
    "arm_yaw": JointGroup("arm_yaw", ("right_upper_arm_yaw", "left_upper_arm_yaw"), (1.0, -1.0)),
    "elbow": JointGroup("elbow", ("right_elbow", "left_elbow")),
    "waist": JointGroup("waist", ("right_hip_pitch", "left_hip_pitch")),
    "hip_roll": JointGroup("hip_roll", ("right_hip_roll", "left_hip_roll"), (1.0, -1.0)),
    "knee": JointGroup("knee", ("right_knee", "left_knee")),
    "ankle": JointGroup("ankle", ("right_ankle_pitch", "left_ankle_pitch")),
}


def select_groups(names: tuple[str, ...], task: str) -> tuple[JointGroup, ...]:
    """The joint groups named in a task's ``groups`` option, in that order."""
    import difflib

    out = []
    for name in names:
        if name not in HOAP1_GROUPS:
            close = difflib.get_close_matches(name, list(HOAP1_GROUPS), n=1)
            raise ValueError(f"{task} option 'groups' names {name!r}, which is no joint group"
                             + (f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(HOAP1_GROUPS)}"))
        out.append(HOAP1_GROUPS[name])
    if not out or len(set(names)) != len(names):
        raise ValueError(f"{task} option 'groups' should name distinct joint groups, got {list(names)}")
    return tuple(out)


def trunk_pitch_deg(result: BatchResult, model: Model) -> np.ndarray:
    """(E,) how far the torso's up axis leans back (towards -x) from vertical at the
    end, degrees; negative when it leans forward."""
    q = result.final_links[:, model.link_names.index("torso"), 3:]  # wxyz
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    up_x = 2 * (x * z + w * y)  # x component of the rotated z axis
    up_z = 1 - 2 * (x * x + y * y)
    return np.degrees(np.arctan2(-up_x, up_z))


def check_hold_and_robust_options(options) -> None:
    """The checks of ``hold_seconds``, ``robust`` and ``robust_perturb``, options every
    task from v2 on has (the v2 and v3 tasks, kick-v1)."""
    if not options.hold_seconds >= 0:
        options._fail("hold_seconds", ">= 0")
    if options.robust < 0:
        options._fail("robust", ">= 0 (perturbed worlds per genome)")
    kinds = tuple(options.robust_perturb)
    bad = [k for k in kinds if k not in ALL_KINDS]
    if not kinds or bad or len(set(kinds)) != len(kinds):
        options._fail("robust_perturb", f"distinct perturbation kinds from {', '.join(ALL_KINDS)}")
    engines = tuple(options.robust_engines)
    if any(e not in ENGINES for e in engines) or len(set(engines)) != len(engines):
        options._fail("robust_engines", f"distinct physics engines from {', '.join(ENGINES)}")
    if options.robust_score != "mean" and options.robust == 0 and not engines:
        options._fail("robust_score", "'mean' without robust worlds or engines to score over (set robust = K)")
    if not 0 < options.robust_race <= 1:
        options._fail("robust_race", "in (0, 1] (the share of a batch scored in the robust worlds)")
    if options.robust_race < 1 and options.robust == 0 and not engines:
        options._fail("robust_race", "1 without robust worlds or engines to race in (set robust = K)")


def check_v2_options(options, task: str) -> None:
    """The checks every v2 task's options share: :func:`check_hold_and_robust_options`,
    and ``groups`` among the mirrored HOAP-1 groups."""
    check_hold_and_robust_options(options)
    select_groups(options.groups, task)


class V2Task:
    """What the v2 tasks share (mix in before the v1 class): OpenHRP's high-gain
    physics, a physics failure scored 0, a robot thrown above 1 m counted as one, no
    success reached by a jump (a flight over 0.1 s), and the joint groups chosen by the
    ``groups`` option."""

    version = 2
    physics_defaults = V2_PHYSICS
    unstable_fitness = 0.0
    max_height = 1.0  # m: twice the robot's height
    # s: a flight this long is a hop of g t^2 / 8 = 1.2 cm. Evolved handstands dive onto
    # their forearms with flights of 30-50 ms; the launches the hill climber found on
    # handstand-v2 (study C) flew 0.5-0.7 s and up to 0.8 m.
    max_flight_seconds = 0.1

    def flight_failure_after(self) -> float:
        """Option ``jump = "failure"`` (H15): a flight over ``max_flight_seconds`` ends the
        episode as a physics failure (scored 0, a fall); ``"verdict"`` (the default): it
        only denies the verdicts."""
        return self.max_flight_seconds if self.options.jump == "failure" else math.inf

    def groups(self) -> tuple[JointGroup, ...]:
        return select_groups(self.options.groups, self.id)

    def robust_scoring(self) -> RobustScoring:
        """The ``robust``, ``robust_perturb``, ``robust_draw``, ``robust_engines``,
        ``robust_score`` and ``robust_race`` options."""
        o = self.options
        return RobustScoring(worlds=int(o.robust), kinds=tuple(o.robust_perturb), draw=o.robust_draw,
                             engines=tuple(o.robust_engines), score=o.robust_score, race=float(o.robust_race))


class V3Task(V2Task):
    """What the v3 tasks share (mix in before the v2 class): v2's task, on motors that
    saturate at their efforts and speed limits (:data:`V3_PHYSICS`), and a
    ``torque_feasible`` verdict: no joint asked for more than its effort at any step, by
    :func:`~evohum.tasks.base.torque_feasible`'s rule (under the capped motors only a
    range stop's force can exceed an effort, which it counts, conservatively)."""

    version = 3
    physics_defaults = V3_PHYSICS

    def evaluate(self, result: BatchResult, model: Model):
        scores = super().evaluate(result, model)
        for m in scores.metrics:
            m["torque_feasible"] = torque_feasible(result.servo, m["torque"])
        return scores
