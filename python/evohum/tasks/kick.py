"""kick-v1: kick a ball forward and stay standing (the paper's Fig. 1c, which it
motivates but does not evolve).

A tennis ball (:data:`TENNIS_BALL`: 6.7 cm, 58 g, the ITF's rebound) rests on the floor
1 cm in front of the kicking foot's toe. Each leg joint is a chromosome of its own (the
legs are not mirrored: a kick needs them to act differently). Every joint's primitive
action is the paper's 0.27 rad/s, chosen by study K0 over faster ones for the kicking
hip (``kick_speed``) and an evolved speed (``speed_gene``): on the torque-limited motors
a loaded hip lags its reference and catches up at up to its 5 rad/s speed limit when
the load goes, which is the kick (docs/research/reproduction.md, "Study K"). The motion
lasts ``duration`` (4 s), then its last reference is held ``hold_seconds`` (5 s); the
ball rolls on the floor until the episode's end.

Fitness, distances in cm at the episode's end, elapsed in s:

    stable:  F = k2 + max(0, forward - miss_weight * |sideways|)
    fallen:  F = elapsed * k3            (a fall ends the episode)

forward and sideways: the ball's travel from its start along x (the robot's front) and
y. ``k2 > (duration + hold_seconds) * k3``, so any robot that stays standing beats any
that falls, as the limbo's eq. (3)-(5) have it. A fall is any link but the feet touching
the floor. The ``kick`` verdict: stable to the end (the final pose held 5 s), the ball at
least ``success_distance`` (1 m) forward, within ``success_angle_deg`` (20 deg) of
straight ahead.

On the v3 physics (the HOAP-1's own torque- and speed-limited motors, a jump a physics
failure), so the kick is one the robot could perform (``torque_feasible``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from evohum.options import Options
from evohum.physics.model import Model
from evohum.physics.perturb import KINDS as ROBUST_KINDS
from evohum.physics.spec import BatchResult, JointGroup, Prop
from evohum.search.base import Descriptor
from evohum.search.registry import paper_defaults
from evohum.tasks.base import Scores, Task, TaskOptions
from evohum.tasks.common import CM, V3Task, check_hold_and_robust_options, floor_contacts, geom_names

__all__ = ["TENNIS_BALL", "KICK_LEG_JOINTS", "KICK_SWING_JOINTS", "SPEED_LEVELS", "KickOptions", "Kick", "BallOptions"]

#: A tennis ball (ITF rules: 6.54-6.86 cm across, 56.0-59.4 g, dropped from 254 cm it
#: rebounds 135-147 cm, so its restitution is sqrt(141 / 254) = 0.745), about the size
#: of the HOAP-1's foot's width (6.2 cm): a ball a 48 cm robot can kick. Friction and
#: rolling resistance are estimates of felt on a hard floor: a rolling resistance
#: coefficient of 0.03 (1 mm at the ball's radius) stops a ball rolling at 0.65 m/s
#: within about 1 m. ODE and MuJoCo model it as a solid sphere (its moment of inertia
#: 0.4 m r^2; a real ball's shell has about 0.55 m r^2).
TENNIS_BALL = {"radius": 0.0335, "mass": 0.058, "friction": 0.6, "rolling_friction": 0.001, "restitution": 0.745}

#: Each leg's joints a kick may evolve, hip to ankle (the hip yaw turns the leg about
#: its own axis, which a kick forward does not need).
KICK_LEG_JOINTS = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
#: rad/s: the primitive speeds a chromosome's evolved speed gene chooses from
#: (``speed_gene = true``): the paper's 0.27 up to 4 rad/s, within the joints' 5.
SPEED_LEVELS = (0.27, 0.5, 1.0, 2.0, 4.0)

#: The kicking leg's joints ``kick_speed`` drives (option ``swing_joints``): the hip
#: pitch, which swings the leg. Its knee and ankle at 1 rad/s topple the robot in their
#: first moves (3 of 30 quiet genomes stand, against 16 of 30 with the hip alone:
#: docs/research/reproduction.md, "Study K").
KICK_SWING_JOINTS = ("hip_pitch",)

_FOOT_TOE_X = 0.0565   # m: the foot box's front edge ahead of the ankle axis (models/hoap1.urdf)
_FOOT_Y = 0.039        # m: each ankle's distance from the mid-plane


@dataclass(frozen=True)
class BallOptions(Options):
    """The ball: a :class:`~evohum.physics.Prop` sphere; ``gap`` (m) between the
    kicking foot's toe and the ball, ``offset_y`` (m) its sideways shift from the foot's
    centre line (+ towards the robot's left)."""

    section: ClassVar[str] = "task.ball"

    radius: float = TENNIS_BALL["radius"]
    mass: float = TENNIS_BALL["mass"]
    friction: float = TENNIS_BALL["friction"]
    rolling_friction: float = TENNIS_BALL["rolling_friction"]
    restitution: float = TENNIS_BALL["restitution"]
    gap: float = 0.01
    offset_y: float = 0.0

    def check(self) -> None:
        if not 0 <= self.gap < 0.5:
            self._fail("gap", "in [0, 0.5) m")
        if not abs(self.offset_y) < 0.2:
            self._fail("offset_y", "within 0.2 m of the foot's centre line")
        self.prop("right")  # the Prop's own checks (radius, mass, friction, ...)

    def prop(self, leg: str) -> Prop:
        """The ball in front of ``leg``'s foot, resting on the floor."""
        y = (-_FOOT_Y if leg == "right" else _FOOT_Y) + self.offset_y
        return Prop(name="ball", shape="sphere", radius=self.radius, mass=self.mass, friction=self.friction,
                    rolling_friction=self.rolling_friction, restitution=self.restitution,
                    position=(_FOOT_TOE_X + self.gap + self.radius, y, self.radius))


@dataclass(frozen=True)
class KickOptions(TaskOptions):
    """kick-v1 settings.

    ``groups``: the evolved joints, one chromosome each, named as in the model (default:
    hip roll and pitch, knee, ankle pitch and roll of both legs, 10 chromosomes; add
    e.g. ``"right_shoulder_pitch"`` for the arms). ``kicking_leg``: the foot the ball
    lies before. ``kick_speed`` (rad/s, default the paper's 0.27, study K0's choice):
    the primitive speed of the kicking leg's ``swing_joints`` (default its hip pitch,
    :data:`KICK_SWING_JOINTS`; names without the side, from :data:`KICK_LEG_JOINTS`);
    the other joints move at ``speed``, the paper's 0.27. ``speed_gene``: instead, every chromosome evolves its own primitive
    speed, one of ``speed_levels`` (rad/s; a speed gene, docs/guide/decoding.md), and
    ``kick_speed`` and ``swing_joints`` are not used. ``ball``: the ball
    (:class:`BallOptions`). ``k2``, ``k3`` as the limbo's; ``miss_weight``: cm of
    forward travel a cm of sideways miss costs. ``success_distance`` (m) and
    ``success_angle_deg``: the kick verdict. ``ball_reward_cap`` (m, default 0: none; a
    search margin, H-RR10): the ball's reward stops growing at this distance, so a kick
    that reaches it in every world outscores a longer one that misses in some; the
    verdict and the report (:meth:`Task.judged`) do not use it. ``robust``, ``robust_perturb``,
    ``robust_draw``, ``robust_engines``, ``robust_score``, ``robust_race`` and ``jump`` as handstand-v3's (``robust_perturb`` also perturbs the
    ball by default: kind ``"prop"``)."""

    omit_at_default: ClassVar[tuple[str, ...]] = ("robust", "robust_perturb", "robust_draw", "robust_engines",
                                                  "robust_score", "robust_race", "ball_reward_cap")
    task_id: ClassVar[str] = "kick-v1"

    duration: float = 4.0
    hold_seconds: float = 5.0
    groups: tuple[str, ...] = tuple(f"{side}_{j}" for side in ("right", "left") for j in KICK_LEG_JOINTS)
    kicking_leg: Literal["right", "left"] = "right"
    kick_speed: float = 0.27
    swing_joints: tuple[str, ...] = KICK_SWING_JOINTS
    speed_gene: bool = False
    speed_levels: tuple[float, ...] = SPEED_LEVELS
    ball: BallOptions = BallOptions()
    k2: float = 20.0
    k3: float = 1.0
    miss_weight: float = 1.0
    success_distance: float = 1.0
    success_angle_deg: float = 20.0
    ball_reward_cap: float = 0.0
    robust: int = 0
    robust_perturb: tuple[str, ...] = ROBUST_KINDS + ("prop",)
    robust_draw: Literal["genome", "run", "stratified"] = "genome"
    robust_engines: tuple[str, ...] = ()
    robust_score: Literal["mean", "min"] = "mean"
    robust_race: float = 1.0
    jump: Literal["verdict", "failure"] = "failure"

    def to_dict(self) -> dict:
        """The table, without ``speed_gene`` and ``speed_levels`` while there is no speed
        gene (they came after the first kick-v1 runs, whose tables read the same)."""
        out = super().to_dict()
        if not self.speed_gene:
            out.pop("speed_gene")
            out.pop("speed_levels")
        return out

    def check(self) -> None:
        super().check()
        check_hold_and_robust_options(self)
        if not 0 < self.kick_speed <= 5.0:
            self._fail("kick_speed", "in (0, 5] rad/s (the joints' speed limit)")
        survived = (self.duration + self.hold_seconds) * self.k3
        if not self.k2 > survived:
            self._fail("k2", f"> (duration + hold_seconds) * k3 = {survived} (so any standing robot beats any fallen one)")
        if not self.miss_weight >= 0:
            self._fail("miss_weight", ">= 0")
        if not self.success_distance > 0:
            self._fail("success_distance", "> 0 m")
        if not 0 < self.success_angle_deg < 90:
            self._fail("success_angle_deg", "in (0, 90) degrees")
        if self.ball_reward_cap and not self.ball_reward_cap >= self.success_distance:
            self._fail("ball_reward_cap", f"0 (no cap) or >= success_distance = {self.success_distance} m "
                                          "(a cap below the verdict's distance would not pay for a kick)")
        if not self.groups or len(set(self.groups)) != len(self.groups):
            self._fail("groups", "distinct joint names")
        if not self.speed_levels or not all(0 < v <= 5.0 for v in self.speed_levels):
            self._fail("speed_levels", "speeds in (0, 5] rad/s (the joints' speed limit)")
        bad = [j for j in self.swing_joints if j not in KICK_LEG_JOINTS]
        if bad or len(set(self.swing_joints)) != len(self.swing_joints):
            self._fail("swing_joints", f"distinct leg joints from {', '.join(KICK_LEG_JOINTS)}")


class Kick(V3Task, Task):
    """kick-v1: kick the ball forward at least 1 m, within 20 degrees of straight ahead,
    and stay standing, holding the final pose 5 s; on the v3 physics."""

    name = "kick"
    version = 1
    Options = KickOptions
    verdicts = ("kick", "torque_feasible")
    points = ("waist", "chest", "right_ankle", "left_ankle")
    stop_at_fall = True
    search_only_options = ("robust", "robust_perturb", "robust_draw", "robust_engines", "robust_score", "robust_race",
                           "ball_reward_cap")
    # The motion has 20 slots of 0.2 s: 8 transitions per chromosome (the paper's 30
    # genes need at least 30 slots), and quiet initial genomes as the v2 limbo's (a
    # random 10-joint genome falls at once).
    search_defaults = paper_defaults({"chromosome_length": 8, "initial_change_prob": 0.1})
    #: MAP-Elites' map: how far the ball went forward (cm) and in which direction (deg off
    #: straight ahead, 0-180)
    descriptors = (Descriptor("ball_forward_cm", -50.0, 200.0, "ball forward (cm)"),
                   Descriptor("ball_angle_deg", 0.0, 180.0, "ball direction off straight ahead (deg)"))

    def groups(self) -> tuple[JointGroup, ...]:
        o = self.options
        swing = set() if o.speed_gene else {f"{o.kicking_leg}_{j}" for j in o.swing_joints}
        return tuple(JointGroup(name, (name,), speed=o.kick_speed if name in swing else None) for name in o.groups)

    def fall_on_contact(self) -> tuple[str, ...]:
        return ("*", "!right_foot", "!left_foot")

    def episode_spec(self, dt: float):
        spec = super().episode_spec(dt)
        if self.options.speed_gene:
            return dataclasses.replace(spec, speed_levels=tuple(self.options.speed_levels))
        return spec

    def scene_props(self) -> tuple[Prop, ...]:
        return (self.options.ball.prop(self.options.kicking_leg),)

    def score(self, result: BatchResult, model: Model) -> Scores:
        o = self.options
        start = np.asarray(self.scene_props()[0].position)
        ball = result.final_props[:, 0, :3]
        forward = (ball[:, 0] - start[0]) * CM
        sideways = (ball[:, 1] - start[1]) * CM
        angle = np.degrees(np.arctan2(np.abs(sideways), forward))  # 0: straight ahead; > 90: backwards
        fell = result.fell.copy()
        reward = np.maximum(0.0, forward - o.miss_weight * np.abs(sideways))
        if o.ball_reward_cap:  # a search margin: a kick past the cap earns no more (H-RR10)
            reward = np.minimum(reward, o.ball_reward_cap * CM)
        fitness = np.where(fell, result.elapsed * o.k3, o.k2 + reward)
        names = geom_names(model)
        dt = result.elapsed / np.maximum(result.steps, 1)
        metrics = []
        for e in range(len(result)):
            link = int(result.prop_first_contact_link[e, 0])
            touched = int(result.prop_first_contact_step[e, 0])
            metrics.append({
                "ball_forward_cm": float(forward[e]),
                "ball_sideways_cm": float(sideways[e]),
                "ball_angle_deg": float(angle[e]),
                "ball_peak_speed_m_s": float(result.prop_peak_speed[e, 0]),
                "ball_first_touch_link": model.link_names[link] if link >= 0 else None,
                "ball_first_touch_s": float(touched * dt[e]) if touched >= 0 else None,
                "fell": bool(fell[e]),
                "elapsed_s": float(result.elapsed[e]),
                "floor_contacts": floor_contacts(result, e, names),
                "kick": bool(not fell[e] and forward[e] >= o.success_distance * CM
                             and angle[e] <= o.success_angle_deg),
            })
        return Scores(fitness=fitness, fell=fell, metrics=metrics)

