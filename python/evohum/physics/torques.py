"""A replayed episode's joint torques (``torques.csv``) in memory, its CSV reader and
writer, and the steps at which a motor was at (or, under unbounded servos, over) its
effort.

Layout (docs/guide/run-directory.md): columns ``time`` (s, the end of each physics
step), then ``tau_<joint>`` for each joint (N·m, the torque the joint's motor applied
in that step; a welded joint's is the torque its weld carried).

Pure numpy: this module must not import ``evohum._core``.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evohum.fileio import atomic_write_text

__all__ = ["TorqueTrace", "SATURATION", "STOP_TOLERANCE", "at_range_stop", "any_since_previous", "read_torques_csv",
           "write_torques_csv"]

#: a torque within this share of its joint's effort is at the effort: a capped motor's
#: torque is the effort to round-off, which the (1 + 1e-9) of the over-effort count allows
SATURATION = 1.0 - 1e-6
#: rad: a joint this close to a range limit (or beyond it) rests on its stop, whose force
#: the joint's torque then includes (the stop is the robot's structure, not its motor)
STOP_TOLERANCE = 1e-3


@dataclass
class TorqueTrace:
    """One episode's joint torques, every physics step.

    ``time (S,)`` s, the end of each step; ``joint_names`` (J names); ``torque (S, J)``
    N·m; ``effort (J,)`` N·m, each joint's limit (the model's ``effort``); ``at_stop``
    (S, J) bool or None: the joint at a range limit after the step (within
    :data:`STOP_TOLERANCE`), when the angles were recorded.
    """

    time: np.ndarray
    joint_names: list[str]
    torque: np.ndarray
    effort: np.ndarray
    at_stop: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float).reshape(-1)
        self.torque = np.asarray(self.torque, dtype=float)
        self.effort = np.asarray(self.effort, dtype=float).reshape(-1)
        self.joint_names = list(self.joint_names)
        n, j = len(self.time), len(self.joint_names)
        if self.torque.shape != (n, j):
            raise ValueError(f"torque should be (steps, joints) = ({n}, {j}), got {self.torque.shape}")
        if self.effort.shape != (j,):
            raise ValueError(f"effort should have one value per joint ({j}), got {self.effort.shape}")
        if self.at_stop is not None:
            self.at_stop = np.asarray(self.at_stop, dtype=bool)
            if self.at_stop.shape != (n, j):
                raise ValueError(f"at_stop should be (steps, joints) = ({n}, {j}), got {self.at_stop.shape}")

    @property
    def saturated(self) -> np.ndarray:
        """(S, J) bool: the joint's |torque| is at its effort (a capped motor saturated) or
        above it (a servo without a cap asked for more than the motor has)."""
        return np.abs(self.torque) >= self.effort * SATURATION

    @property
    def over_effort(self) -> np.ndarray:
        """(S, J) bool: above the effort, beyond round-off: what a real motor cannot give."""
        return np.abs(self.torque) > self.effort * (1.0 + 1e-9)

    def over_effort_at_stop(self) -> dict[str, dict[str, int]]:
        """Per joint with a step above its effort: ``{"steps": n, "at_stop": m}``, m of
        the n with the joint at a range limit (its stop's force, counted in the joint's
        torque; needs ``at_stop``, else m is None)."""
        over = self.over_effort
        out = {}
        for k, name in enumerate(self.joint_names):
            if over[:, k].any():
                out[name] = {"steps": int(over[:, k].sum()),
                             "at_stop": None if self.at_stop is None else int((over[:, k] & self.at_stop[:, k]).sum())}
        return out

    def peak(self) -> np.ndarray:
        """(J,) the largest |torque| of each joint, N·m."""
        return np.abs(self.torque).max(axis=0) if len(self.time) else np.zeros(len(self.joint_names))


def at_range_stop(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(S, J) bool: each joint angle of ``q`` (S, J) rad within :data:`STOP_TOLERANCE` of
    its range limit ``lower`` or ``upper`` (J,) rad, or beyond it."""
    q = np.asarray(q, float)
    return (q <= np.asarray(lower, float) + STOP_TOLERANCE) | (q >= np.asarray(upper, float) - STOP_TOLERANCE)


def any_since_previous(time: np.ndarray, flags: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(T, K) bool: for each of ``times`` (s, increasing), whether ``flags`` ((S, K) bool
    at the increasing ``time`` (S,)) held at any step after the sample before and up to
    this one (at least the step at or before it), so that a sampled view (the web
    replay's frames) misses no flagged step."""
    time, flags, times = np.asarray(time, float), np.asarray(flags, bool), np.asarray(times, float)
    counts = np.vstack([np.zeros((1, flags.shape[1]), dtype=np.int64), np.cumsum(flags, axis=0)])
    ends = np.searchsorted(time, times + 1e-9, side="right")
    starts = np.concatenate([[0], ends[:-1]]) if len(ends) else ends
    starts = np.minimum(starts, np.maximum(ends - 1, 0))
    return (counts[ends] - counts[starts]) > 0


def write_torques_csv(path: str | Path, trace: TorqueTrace) -> Path:
    """Write ``torques.csv`` atomically (4 significant digits beyond the point: 0.1 mN·m)."""
    buf = io.StringIO()
    buf.write(",".join(["time"] + [f"tau_{j}" for j in trace.joint_names]) + "\n")
    data = np.column_stack([trace.time, trace.torque])
    np.savetxt(buf, data, delimiter=",", fmt=["%.4f"] + ["%.4f"] * len(trace.joint_names))
    return atomic_write_text(path, buf.getvalue())


def read_torques_csv(path: str | Path, effort: np.ndarray) -> TorqueTrace:
    """Read a ``torques.csv``; ``effort`` (J,) N·m: the joints' limits (the model's)."""
    path = Path(path)
    with path.open() as f:
        header = f.readline().strip().split(",")
    if not header or header[0] != "time" or not all(h.startswith("tau_") for h in header[1:]):
        raise ValueError(f"{path}: not a torques.csv (expected columns time, tau_<joint>...; got {header[:3]}...)")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} columns of numbers under {len(header)} headers")
    return TorqueTrace(time=data[:, 0], joint_names=[h[4:] for h in header[1:]], torque=data[:, 1:], effort=effort)
