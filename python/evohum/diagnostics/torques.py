"""Does a stored behaviour survive the robot's torque limits? Each genome replayed with
its own physics and again with servos that cannot exceed the joints' efforts.

    evohum torques examples/handstand-v2-sendable.json examples/limbo-v2-ga.json

A high-gain joint follows its reference exactly, whatever torque that takes (a v2
task's physics: OpenHRP's high-gain mode), so a behaviour can rest on torques no motor
has. For each file (its GA genome, or --algorithm), the genome is replayed in the
nominal world, with the final pose held --hold seconds, three ways:

- ``as evolved``: the file's own physics;
- ``capped``: the v3 tasks' motors, high-gain motors capped at each joint's effort
  limit and speed limit (the model's ``<limit effort velocity>``; physics options
  ``high_gain_effort_limit``, ``high_gain_velocity_limit`` and ``effort_weld =
  "within_effort"``): a stiff position servo that saturates. With ``--cap N``, every
  motor is capped at N N m instead
  (``high_gain_max_torque``, held joints unwelded), to ask how strong the motors
  would have to be;
- ``pd``: the model's PD servos (gains kp, kd), clamped to the same efforts.

For each it prints whether the task's first verdict (``handstand``, ``limbo_posture``)
holds and the robot stays up through the hold, when it falls, and the largest ratio of a
joint's peak torque to its effort. Run it with evohum installed (docs/guide/robustness.md).
"""

from __future__ import annotations

from dataclasses import replace

from evohum.physics.config import PhysicsConfig
from evohum.physics.model import load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.run.replay import hold_check, open_best
from evohum.search.registry import GA
from evohum.tasks.evaluation import evaluate

#: The servo variants replayed, by name: the changes to the file's physics.
VARIANTS = {"as evolved": {}, "capped": {"servo": "high_gain", "stepper": "dantzig", "high_gain_effort_limit": True,
                                         "high_gain_velocity_limit": True, "effort_weld": "within_effort"},
            "pd": {"servo": "pd", "high_gain_effort_limit": False, "high_gain_velocity_limit": False,
                   "effort_weld": "never"}}


def replay_variants(path: str, algorithm: str = GA, hold: float = 5.0, model=None,
                    cap: float | None = None) -> dict[str, dict]:
    """{variant: {"verdict": bool, "stays_up": bool, "fall_s": s or None, "peak_over_effort": ratio}}
    of one file's genome under each of :data:`VARIANTS`; ``cap`` (N m): the ``capped``
    variant caps every motor at this torque instead of its joint's effort."""
    model = model or load_model()
    opened = open_best(path, algorithms=[algorithm])
    task = opened.task.judged()  # its own verdicts, without search-only options
    verdict = task.verdicts[0] if task.verdicts else None
    genome = opened.genome(algorithm)
    out = {}
    for name, changes in VARIANTS.items():
        if name == "capped" and cap is not None:
            changes = {"servo": "high_gain", "stepper": "dantzig", "high_gain_effort_limit": False,
                       "high_gain_velocity_limit": False, "effort_weld": "never",
                       "high_gain_max_torque": cap, "weld_held_joints": False}
        physics = PhysicsConfig.from_dict({**opened.physics.to_dict(), **changes}) if changes else opened.physics
        if physics.servo == "pd":
            physics = replace(physics, stepper="quickstep")  # the v1 tasks' pd physics
        with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
            metrics = evaluate(task, model, sim, [genome]).metrics[0]
            held = hold_check(sim, genome, hold)
        peak = metrics["torque"]["peak_nm"]
        out[name] = {"verdict": bool(metrics.get(verdict, True)) and held["stays_up"],
                     "stays_up": held["stays_up"], "fall_s": held["fall_time_s"],
                     "peak_over_effort": max(peak[j] / model.effort[model.joint_index(j)] for j in peak)}
    return out
