"""limbo-v1: lean the body back far enough to pass under a bar (paper section 4.3).

Joint groups ("knee, ankle and waist"): knee, ankle pitch and hip pitch, each one
chromosome mirrored onto both sides. A target point sits just behind the robot; the
hand point ("the arm ankle", the wrist end of the forearm) is the midpoint of the two
hands. Fitness, eq. (3)-(5), distances in cm, elapsed in s:

    stable:  F = (k1 - |hand - target|) + k2
    fallen:  F = elapsed * k3           (a fall ends the episode)

with k2 > duration * k3, so any stable robot beats any fallen one. A fall is any
link other than the feet touching the floor. The highest point of the robot at the
end is reported against ``bar_height``: a robot under it would pass the bar.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from evohum.physics.model import Model
from evohum.physics.perturb import KINDS as ROBUST_KINDS  # the robust_perturb default
from evohum.physics.spec import BatchResult, JointGroup
from evohum.search.base import Descriptor
from evohum.search.registry import paper_defaults
from evohum.tasks.base import Scores, Task, TaskOptions, mirrored
from evohum.tasks.common import (
    CM,
    V2Task,
    V3Task,
    check_v2_options,
    floor_contacts,
    geom_names,
    highest_point,
    trunk_pitch_deg,
)


@dataclass(frozen=True)
class LimboOptions(TaskOptions):
    """limbo settings. target (m, world frame; x forward): just behind the robot, at
    the height the hands reach when the body leans back. k1, k2 in cm, k3 in 1/s
    (fitness units per second survived). bar_height (m): the bar to pass under."""

    section: ClassVar[str] = "task"

    target: tuple[float, float, float] = (-0.15, 0.0, 0.15)
    k1: float = 100.0
    k2: float = 100.0
    k3: float = 1.0
    bar_height: float = 0.40

    def check(self) -> None:
        super().check()
        if not self.k2 > self.duration * self.k3:
            self._fail("k2", f"> duration * k3 = {self.duration * self.k3} (so any stable robot beats any fallen one)")


class Limbo(Task):
    """limbo-v1: the paper's literal reading (pd servos at 1 ms)."""

    name = "limbo"
    version = 1
    verdicts = ("clears_bar",)
    #: MAP-Elites' map: the body's highest point (under the bar or not) and how far the
    #: hands end from their target, cm
    descriptors = (Descriptor("highest_point_cm", 0.0, 50.0, "highest point at the end (cm)"),
                   Descriptor("hand_target_distance_cm", 0.0, 50.0, "hands' distance to the target (cm)"))
    Options = LimboOptions
    points = ("waist", "chest", "right_ankle", "left_ankle", "right_hand", "left_hand")
    stop_at_fall = True

    def groups(self) -> tuple[JointGroup, ...]:
        return (
            mirrored("knee", "right_knee", "left_knee"),
            mirrored("ankle", "right_ankle_pitch", "left_ankle_pitch"),
            mirrored("waist", "right_hip_pitch", "left_hip_pitch"),
        )

    def fall_on_contact(self) -> tuple[str, ...]:
        return ("*", "!right_foot", "!left_foot")

    def score(self, result: BatchResult, model: Model) -> Scores:
        o = self.options
        hand = 0.5 * (result.point("right_hand") + result.point("left_hand"))
        distance = np.linalg.norm(hand - np.asarray(o.target), axis=1) * CM
        fell = result.fell.copy()
        fitness = np.where(fell, result.elapsed * o.k3, (o.k1 - distance) + o.k2)
        top = highest_point(result, model)
        names = geom_names(model)
        metrics = [{
            "hand_target_distance_cm": float(distance[e]),
            "hand_position_m": [float(v) for v in hand[e]],
            "fell": bool(fell[e]),
            "elapsed_s": float(result.elapsed[e]),
            "highest_point_cm": float(top[e] * CM),
            "bar_height_cm": o.bar_height * CM,
            "clears_bar": bool(top[e] < o.bar_height and not fell[e]),
            "floor_contacts": floor_contacts(result, e, names),
        } for e in range(len(result))]
        return Scores(fitness=fitness, fell=fell, metrics=metrics)

    def props(self) -> list[dict]:
        o = self.options
        return super().props() + [
            {"kind": "bar", "height": o.bar_height, "x": 0.0, "width": 0.6},
            {"kind": "point", "name": "target", "xyz": list(o.target)},
            {"kind": "trace", "point": "right_hand"},
            {"kind": "trace", "point": "left_hand"},
        ]


@dataclass(frozen=True)
class LimboV2Options(LimboOptions):
    """limbo-v2 settings: v1's, plus ``hold_seconds`` (held final reference, as in
    handstand-v2), ``groups`` (the evolved joint groups), ``min_lean_deg``: how far
    the trunk must lean back for a limbo posture (a forward bow does not count), and
    ``robust`` (K, default 0): score each genome in K perturbed worlds besides the
    nominal one (docs/guide/robustness.md); ``robust_perturb``: what those worlds perturb
    (default the six kinds of the report; ``"contact"`` may be added);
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

    ``reward``: what a stable robot earns besides ``k1 - distance``.
    ``"limbo"`` (the default, a deviation chosen by study R2, docs/research/reproduction.md):
    ``k2 * (1 + g) / 2``, where g in [0, 1] is the progress towards the limbo posture,
    the mean of ``lean / min_lean_deg`` and of the drop of the highest point from
    ``standing_top`` (m) towards ``bar_height``, each capped at 1. A limbo posture
    earns the paper's k2; standing still earns k2 / 2, still above any fall
    (k2 / 2 > (duration + hold) * k3 is checked). ``"paper"``: ``k2``, eq. (4) as
    written, for any stable pose (with a target behind the robot it rewards a forward
    bow). ``progress``: how g combines the two shares, ``"mean"`` (the default) or
    ``"min"`` (H14, docs/research/reproduction.md: a bow that drops without leaning back earns
    no progress, so nothing over standing). ``jump``: as handstand-v2's.
    ``bar_margin`` (m) and ``lean_margin_deg`` (default 0; H17, docs/guide/robustness.md):
    margins for the search: the progress counts the drop towards ``bar_height -
    bar_margin`` and the lean towards ``min_lean_deg + lean_margin_deg``, so the search
    keeps paying for a posture until it clears the verdict's bar and lean by these
    margins (a posture 2 mm under the bar is under it in few perturbed worlds). The
    verdict, and the robustness report (:meth:`Task.judged`), use neither."""

    # reward is always written out: it changed default before limbo-v2 was first
    # shipped, and a configuration without it is refused on resume rather than read
    # with the new default.
    omit_at_default: ClassVar[tuple[str, ...]] = ("robust", "robust_perturb", "robust_draw", "robust_engines",
                                                  "robust_score", "robust_race", "jump",
                                                  "progress", "bar_margin", "lean_margin_deg")
    task_id: ClassVar[str] = "limbo-v2"  # named in option errors

    hold_seconds: float = 5.0
    groups: tuple[str, ...] = ("knee", "ankle", "waist")
    min_lean_deg: float = 20.0
    robust: int = 0
    robust_perturb: tuple[str, ...] = ROBUST_KINDS
    robust_draw: Literal["genome", "run", "stratified"] = "genome"
    robust_engines: tuple[str, ...] = ()
    robust_score: Literal["mean", "min"] = "mean"
    robust_race: float = 1.0
    jump: Literal["verdict", "failure"] = "verdict"
    reward: Literal["paper", "limbo"] = "limbo"
    progress: Literal["mean", "min"] = "mean"
    standing_top: float = 0.47  # m: the settled standby pose's highest point
    bar_margin: float = 0.0
    lean_margin_deg: float = 0.0

    def check(self) -> None:
        super().check()
        check_v2_options(self, self.task_id)
        survived = (self.duration + self.hold_seconds) * self.k3
        if not self.k2 > survived:
            self._fail("k2", f"> (duration + hold_seconds) * k3 = {survived}")
        if self.reward == "limbo" and not self.k2 / 2 > survived:
            self._fail("k2", f"> 2 * (duration + hold_seconds) * k3 = {2 * survived} with reward = 'limbo'")
        if not self.standing_top > self.bar_height:
            self._fail("standing_top", f"> bar_height = {self.bar_height} m")
        if not 0 <= self.bar_margin < self.bar_height:
            self._fail("bar_margin", f"in [0, bar_height = {self.bar_height}) m")
        if not 0 <= self.lean_margin_deg < 90 - self.min_lean_deg:
            self._fail("lean_margin_deg", f"in [0, 90 - min_lean_deg = {90 - self.min_lean_deg}) degrees")


class LimboV2(V2Task, Limbo):
    """limbo-v2: OpenHRP's high-gain joints, a held final pose, and a limbo posture
    verdict: stable, the trunk leaning back at least ``min_lean_deg``, under the bar.
    Two deviations from the paper, chosen by study R2 (docs/research/reproduction.md): the
    ``"limbo"`` reward, and quiet initial genomes for both searches (with high-gain
    joints almost every random genome falls within a second)."""

    Options = LimboV2Options
    search_only_options = ("robust", "robust_perturb", "robust_draw", "robust_engines", "robust_score", "robust_race",
                           "bar_margin", "lean_margin_deg")
    verdicts = ("limbo_posture", "clears_bar")
    #: MAP-Elites' map: the trunk's lean back against the highest point (bar clearance)
    descriptors = (Descriptor("trunk_lean_back_deg", -30.0, 90.0, "trunk lean back (deg)"),
                   Descriptor("highest_point_cm", 0.0, 50.0, "highest point at the end (cm)"))
    search_defaults = paper_defaults({"initial_change_prob": 0.02})

    def limbo_progress(self, lean_deg: np.ndarray, top_m: np.ndarray) -> np.ndarray:
        """(E,) g in [0, 1]: the mean (``progress = "min"``: the smaller) of the lean
        back's share of ``min_lean_deg`` and of the highest point's drop from
        ``standing_top`` towards ``bar_height``, each capped at 1 (1: a limbo posture's
        lean, at or under the bar; with the search margins, that far past them)."""
        o = self.options
        lean = np.clip(lean_deg / (o.min_lean_deg + o.lean_margin_deg), 0.0, 1.0)
        drop = np.clip((o.standing_top - top_m) / (o.standing_top - (o.bar_height - o.bar_margin)), 0.0, 1.0)
        return np.minimum(lean, drop) if o.progress == "min" else 0.5 * (lean + drop)

    def score(self, result: BatchResult, model: Model) -> Scores:
        scores = super().score(result, model)
        o = self.options
        lean = trunk_pitch_deg(result, model)
        top = np.array([m["highest_point_cm"] for m in scores.metrics]) / CM
        progress = self.limbo_progress(lean, top)
        fitness = scores.fitness
        if o.reward == "limbo":  # the deviation: k2 in proportion to the limbo posture reached
            fitness = np.where(scores.fell, fitness, fitness - o.k2 + o.k2 * 0.5 * (1.0 + progress))
        for e, m in enumerate(scores.metrics):
            m["trunk_lean_back_deg"] = float(lean[e])
            m["limbo_progress"] = float(progress[e])
            m["limbo_posture"] = bool(m["clears_bar"] and lean[e] >= o.min_lean_deg)
        return Scores(fitness=fitness, fell=scores.fell, metrics=scores.metrics)


@dataclass(frozen=True)
class LimboV3Options(LimboV2Options):
    """limbo-v3 settings: v2's, with ``jump = "failure"`` the default, as handstand-v3's."""

    task_id: ClassVar[str] = "limbo-v3"
    jump: Literal["verdict", "failure"] = "failure"


class LimboV3(V3Task, LimboV2):
    """limbo-v3: limbo-v2 on the HOAP-1's own motors, which saturate at their efforts
    and speed limits, with a jump a physics failure. Verdicts: ``limbo_posture``,
    ``clears_bar`` and ``torque_feasible``."""

    Options = LimboV3Options
    verdicts = ("limbo_posture", "clears_bar", "torque_feasible")
