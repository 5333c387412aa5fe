"""reach-up-v1: an example of a task of your own (copy this file to start one).

Raise the right hand as high as possible and hold it there, standing on both feet.
Run it with:

    python -m evohum.experiment examples/tasks/reach_up.py --population 20 --generations 10

A task names its joint groups (one chromosome each; a group may mirror a joint onto
the other side), what counts as a fall, and a fitness computed from the episode's
results (evohum.BatchResult: final positions of the model's reference points, floor
contacts, whether and when it fell). Nothing in evohum's core changes.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from evohum import JointGroup
from evohum.tasks import Scores, Task, TaskOptions


@dataclass(frozen=True)
class ReachUpOptions(TaskOptions):
    """duration 10 s in 0.25 s slots; the primitive speed is faster than the paper's."""

    section: ClassVar[str] = "task"
    duration: float = 10.0
    slot_seconds: float = 0.25
    speed: float = 0.5


class ReachUp(Task):
    name = "reach-up"
    version = 1
    Options = ReachUpOptions
    points = ("right_hand", "waist")
    stop_at_fall = True

    def groups(self):
        return (
            JointGroup("shoulder pitch", ("right_shoulder_pitch",)),
            JointGroup("shoulder roll", ("right_shoulder_roll",)),
            JointGroup("elbow", ("right_elbow",)),
        )

    def fall_on_contact(self):
        return ("*", "!right_foot", "!left_foot")  # anything but the feet

    def score(self, result, model):
        hand_cm = result.point("right_hand")[:, 2] * 100
        fitness = np.where(result.fell, 0.0, hand_cm)
        metrics = [{"hand_alt_cm": float(h), "fell": bool(f)} for h, f in zip(hand_cm, result.fell)]
        return Scores(fitness=fitness, fell=result.fell.copy(), metrics=metrics)


TASK = ReachUp
