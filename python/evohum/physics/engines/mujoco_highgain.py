"""MuJoCo's high-gain counterpart of evohum's episode for the step benchmark
(``python -m evohum.bench``): the same model and start, timed beside evohum."""

from __future__ import annotations

import numpy as np

from evohum.physics.config import PhysicsConfig
from evohum.physics.engines.mujoco import import_mujoco, mujoco_model
from evohum.physics.model import Model

__all__ = ["MujocoHighGain"]


class MujocoHighGain:
    """The bench's MuJoCo high-gain counterpart (:func:`mujoco_model`) started from
    evohum's settled start pose (the root's pose and the standby angles, at rest), to
    time MuJoCo beside evohum on the same start.

    As in evohum's high-gain mode, step i ends at the reference of step i + 1: that is
    the control of step i, and the tracking error compares the angles after step i
    with it."""

    def __init__(self, model: Model, physics: PhysicsConfig, initial_links: np.ndarray):
        mj = import_mujoco(physics.servo)
        if physics.servo != "high_gain":
            raise ValueError(f"MujocoHighGain needs servo 'high_gain', got {physics.servo!r}")
        self.model = model
        self.m, _ = mujoco_model(model, physics)
        self.d = mj.MjData(self.m)
        self.d.qpos[:7] = np.asarray(initial_links)[0]
        self.qpos = np.array([self.m.jnt_qposadr[self.m.joint(name).id] for name in model.joint_names])
        self.d.qpos[self.qpos] = model.standby
        mj.mj_forward(self.m, self.d)
        kind = mj.mjtState.mjSTATE_FULLPHYSICS
        self.initial = np.empty(mj.mj_stateSize(self.m, kind))
        mj.mj_getState(self.m, self.d, self.initial, kind)
        self.ctrl = np.array([self.m.actuator_ctrladr[self.m.actuator(name).id] for name in model.joint_names])

    @staticmethod
    def targets(ref: np.ndarray) -> np.ndarray:
        """The angles each step ends at: ``ref[i + 1]`` (the last step holds the last)."""
        return ref[np.minimum(np.arange(len(ref)) + 1, len(ref) - 1)]

    def run(self, ref: np.ndarray) -> np.ndarray:
        """Roll out references ``(steps, n_joints)``; the states ``(steps, nstate)`` after
        each step (time, qpos, qvel, ...)."""
        from mujoco import rollout

        control = np.zeros((1, len(ref), self.m.nu))
        control[0][:, self.ctrl] = self.targets(ref)
        state, _ = rollout.rollout(self.m, self.d, self.initial[None], control)
        return state[0]

    def joint_angles(self, state: np.ndarray) -> np.ndarray:
        return state[:, 1 + self.qpos]

    def tracking_error(self, state: np.ndarray, ref: np.ndarray) -> float:
        """The worst |q - q_ref| (rad) over the steps and joints (inf if the state is not finite)."""
        q = self.joint_angles(state)
        return float(np.max(np.abs(q - self.targets(ref)))) if np.all(np.isfinite(state)) else float("inf")
