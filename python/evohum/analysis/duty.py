"""What a held pose asks of each motor, as a thermal check (the robot-ready run's "motor
duty" lines, docs/guide/robot-ready.md)."""

from __future__ import annotations

import numpy as np

__all__ = ["RATED_TORQUE", "SMOOTHING_SECONDS", "CHATTER_SHARE", "rated_torque", "motor_duty", "above_rated"]


#: The probable rated (continuous) torque of a joint by its effort (the model's limit,
#: HOAP-3's maximum torque, models/README.md): HOAP-3's table gives two values per joint,
#: "probably rated / max", 1.5 / 3 N·m and 2 / 4.5 N·m (tagged [H3], a stand-in for the
#: HOAP-1's data). Another effort: half of it.
RATED_TORQUE = {3.0: 1.5, 4.5: 2.0}


def rated_torque(effort: float) -> float:
    """The probable rated torque (N·m) of a joint of ``effort`` N·m (:data:`RATED_TORQUE`)."""
    return RATED_TORQUE.get(round(float(effort), 6), 0.5 * float(effort))


#: The window (s) over which :func:`motor_duty` smooths a torque to tell a steady load
#: from the one-step servo's chatter: the shortest of the finite servo bandwidths measured
#: (docs/research/robot-ready.md, "The servo's bandwidth").
SMOOTHING_SECONDS = 0.02

#: A held joint whose torque changes sign in more than this share of the hold's steps is
#: chattering (a steadily loaded servo's torque keeps its sign; seed 5 of H-RR15 flips in
#: 49-54 % of them), and the duty line says so.
CHATTER_SHARE = 0.2


def motor_duty(trace, hold_seconds: float, effort_scale: float = 1.0) -> dict[str, dict]:
    """What the held pose asks of each motor, as a thermal check: per joint the RMS
    torque (N·m) over the last ``hold_seconds`` of the episode and over the whole of
    it, and the probable rated torque (:func:`rated_torque`). A servo's heating goes
    with the RMS of its current, so a pose held above the rated torque for seconds may
    trip or overheat a real motor even when no step is above the effort.

    A v3 servo's torque can switch between its bounds from one step to the next (its
    chatter), which a geared servo with its rotor's inertia would not do, and which
    inflates the RMS. So each joint also has ``sign_flips_hold``, the share of the hold's
    steps whose torque changes sign, and ``rms_hold_smoothed_nm``, the RMS of the torque
    averaged over :data:`SMOOTHING_SECONDS` (the steady load under the chatter).
    ``trace``: a :class:`~evohum.physics.torques.TorqueTrace` of the best's episode;
    ``effort_scale``: the motors' strength against the HOAP-1's (its rated torques scale
    alike)."""
    dt = float(np.median(np.diff(trace.time))) if len(trace.time) > 1 else 1.0
    hold = slice(max(0, len(trace.time) - int(round(hold_seconds / dt))), None)  # the last hold_seconds' steps
    window = max(1, int(round(SMOOTHING_SECONDS / dt)))
    out = {}
    for j, name in enumerate(trace.joint_names):
        tau = trace.torque[:, j]
        held = tau[hold]
        smoothed = np.convolve(held, np.ones(window) / window, mode="valid") if len(held) >= window else held
        flips = float(np.mean(np.signbit(held[1:]) != np.signbit(held[:-1]))) if len(held) > 1 else 0.0
        out[name] = {"rms_hold_nm": round(float(np.sqrt(np.mean(held ** 2))), 3),
                     "rms_nm": round(float(np.sqrt(np.mean(tau ** 2))), 3),
                     "rated_nm": round(rated_torque(trace.effort[j]) * effort_scale, 6),
                     "rms_hold_smoothed_nm": round(float(np.sqrt(np.mean(smoothed ** 2))), 3),
                     "sign_flips_hold": round(flips, 3)}
    return out


def above_rated(duty: dict[str, dict]) -> dict[str, dict]:
    """The joints of a :func:`motor_duty` result whose RMS torque over the hold is above
    their probable rated torque (joint -> its duty)."""
    return {j: d for j, d in duty.items() if d["rms_hold_nm"] > d["rated_nm"]}
