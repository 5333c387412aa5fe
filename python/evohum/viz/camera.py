"""The video's camera: which part of the scene each frame shows.

A :class:`Camera` is ``"auto"`` (the default: ``"follow"`` when the scene has a ball or a
block, ``"fixed"`` otherwise), ``"follow"`` or ``"fixed"``. ``"fixed"`` is the
old framing, one window for the whole clip around everywhere the robot and its props
go (a kicked ball up to 3 m beyond the robot's reach), so a ball that rolls metres away
leaves the robot small in a corner; a robot that stays in place (a handstand, a limbo)
fills most of that window. ``"follow"`` keeps the robot large: per frame, a
window centred on the robot (and on a ball or block while it is near the robot), sized so
that the robot's tallest pose fills :attr:`Camera.fill` of the frame's height, and
smoothed in time so that it neither jitters nor jumps.

The window lives in the view plane of the renderer's orthographic camera: a point ``p``
(m, world) is seen at ``(p . right, p . up)`` (m), where ``right`` and ``up`` are the
screen's unit vectors (:func:`view_basis`). :func:`follow_windows` is pure numpy and
deterministic: the same motion gives the same windows, bit for bit.

How the follow window is made, for frames ``k`` at times ``t``:

1. the followed box ``[lo_k, hi_k]``: the robot's box corners, with every ball or block
   whose centre is within ``reach`` m (on the floor) of the robot's footprint;
2. its smooth envelope: each side's running extreme over the support of a Gaussian of
   ``smooth`` s, then smoothed by that Gaussian (zero phase: a low-pass filter run over
   the whole clip at once, so the camera does not lag behind the motion). A mean of
   values that are each at least a frame's own is at least that frame's own, so the
   envelope holds the followed box at every frame;
3. the window: centred on the envelope, with the half height that holds it with
   ``margin`` of the frame left free on each side, and at least the robot's tallest
   projected height over ``2 fill``; that size is smoothed the same way (a running
   maximum, then the Gaussian), so it is smooth and never smaller than asked for at any
   frame: nothing followed is ever cut off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "view_basis", "follow_windows", "footprint_gap"]

CAMERA_MODES = ("auto", "follow", "fixed")


@dataclass(frozen=True)
class Camera:
    """How the video frames the scene.

    ``mode``: ``"follow"`` (per-frame window on the robot and a ball near it),
    ``"fixed"`` (one window over the whole motion, as before 0.5) or ``"auto"`` (follow
    when the scene has a ball or a block, fixed otherwise).
    ``fill``: the robot's tallest projected height over the clip as a share of the
    frame's height (0..1); the window is never tighter than this.
    ``margin``: share of the frame's height (and width) kept free on each side around
    what is followed (0..0.4).
    ``reach``: m; a ball or a block is followed while its centre is within this distance,
    on the floor, of the robot's footprint (a kick: the foot and the ball's first metre);
    beyond it the window returns to the robot, and the ball's path on the floor and the
    distance printed under the picture say where it went. A fixed prop (a bar, a target
    point) is framed while it is that near.
    ``smooth``: s; the standard deviation of the Gaussian that smooths the window's
    centre and size (0: no smoothing).
    """

    mode: str = "auto"
    fill: float = 0.55
    margin: float = 0.06
    reach: float = 1.0
    smooth: float = 0.25

    def __post_init__(self):
        if self.mode not in CAMERA_MODES:
            raise ValueError(f"camera must be one of {', '.join(CAMERA_MODES)}, got {self.mode!r}")
        if not 0.05 <= self.fill <= 1.0:
            raise ValueError(f"camera fill must be in 0.05..1, got {self.fill!r}")
        if not 0.0 <= self.margin < 0.4:
            raise ValueError(f"camera margin must be in 0..0.4, got {self.margin!r}")
        if not (self.reach >= 0.0 and np.isfinite(self.reach)):
            raise ValueError(f"camera reach must be a finite distance >= 0 m, got {self.reach!r}")
        if not (self.smooth >= 0.0 and np.isfinite(self.smooth)):
            raise ValueError(f"camera smooth must be a finite time >= 0 s, got {self.smooth!r}")

    @classmethod
    def of(cls, camera: "Camera | str | None") -> "Camera":
        """A Camera from a Camera, a mode's name, or None (the default)."""
        if camera is None:
            return cls()
        if isinstance(camera, Camera):
            return camera
        if isinstance(camera, str):
            return cls(mode=camera)
        raise TypeError(f"camera must be a Camera or one of {', '.join(CAMERA_MODES)}, got {camera!r}")


def view_basis(elev_deg: float, azim_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(right, up, towards)``: the screen's right and up unit vectors and the unit
    vector from the scene towards the camera, for matplotlib's ``view_init(elev, azim)``."""
    az, el = np.radians(azim_deg), np.radians(elev_deg)
    towards = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    up = np.array([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)])
    return right, up, towards


def _gaussian(n_frames: int, sigma_frames: float) -> np.ndarray:
    w = int(np.ceil(2.5 * sigma_frames))
    w = min(w, max(n_frames - 1, 0))
    if sigma_frames <= 0 or w == 0:
        return np.ones(1)
    x = np.arange(-w, w + 1, dtype=float)
    g = np.exp(-0.5 * (x / sigma_frames) ** 2)
    return g / g.sum()


def _smooth(a: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """``a`` (F, ...) convolved along axis 0 with ``kernel`` (odd length), its ends held."""
    w = len(kernel) // 2
    if w == 0:
        return a.copy()
    padded = np.concatenate([np.repeat(a[:1], w, axis=0), a, np.repeat(a[-1:], w, axis=0)])
    return sum(kernel[i] * padded[i : i + len(a)] for i in range(len(kernel)))


def _running_max(a: np.ndarray, w: int) -> np.ndarray:
    if w == 0:
        return a.copy()
    padded = np.concatenate([np.full(w, a[0]), a, np.full(w, a[-1])])
    return np.max(np.stack([padded[i : i + len(a)] for i in range(2 * w + 1)]), axis=0)


def footprint_gap(foot_lo: np.ndarray, foot_hi: np.ndarray, at: np.ndarray) -> np.ndarray:
    """How far (m, on the floor) each point ``at (F, 2)`` lies outside the robot's
    footprint, the box ``foot_lo .. foot_hi (F, 2)`` of its links' x, y; 0 inside it."""
    return np.linalg.norm(np.maximum(0.0, np.maximum(foot_lo - at, at - foot_hi)), axis=1)


def follow_windows(robot: np.ndarray, bodies, times: np.ndarray, aspect: float,
                   camera: Camera, elev_deg: float, azim_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """The follow camera's window per frame: ``(centre (F, 2), half_height (F,))``, m in
    the view plane (:func:`view_basis`); the window is ``centre +- (half_height * aspect,
    half_height)``.

    ``robot``: ``(F, n, 3)`` world points that must stay in view (the box corners);
    ``bodies``: ``[(centres (F, 3), radius m)]`` of the balls, blocks and fixed props (a box's
    radius: half its diagonal); ``times``: ``(F,)`` s, evenly spaced; ``aspect``: the
    frame's width over its height."""
    right, up, _ = view_basis(elev_deg, azim_deg)
    basis = np.stack([right, up], axis=1)  # (3, 2)
    robot = np.asarray(robot, float)
    n = robot.shape[0]
    flat = robot @ basis  # (F, n, 2)
    lo, hi = flat.min(axis=1), flat.max(axis=1)
    foot_lo, foot_hi = robot[..., :2].min(axis=1), robot[..., :2].max(axis=1)
    tallest = float(np.max(hi[:, 1] - lo[:, 1]))
    for centres, radius in bodies:
        centres = np.asarray(centres, float)
        near = footprint_gap(foot_lo, foot_hi, centres[:, :2]) <= camera.reach
        seen = centres @ basis
        lo[near] = np.minimum(lo[near], seen[near] - radius)
        hi[near] = np.maximum(hi[near], seen[near] + radius)
    dt = float(np.median(np.diff(times))) if n > 1 else 1.0
    kernel = _gaussian(n, camera.smooth / dt if dt > 0 else 0.0)
    w = len(kernel) // 2
    # smooth envelopes of the followed box: at every frame outside what it holds then
    lo = -_smooth(np.stack([_running_max(-lo[:, i], w) for i in range(2)], axis=1), kernel)
    hi = _smooth(np.stack([_running_max(hi[:, i], w) for i in range(2)], axis=1), kernel)
    centre = 0.5 * (lo + hi)
    inner = 1.0 - 2.0 * camera.margin
    need = 0.5 * (hi - lo) / inner  # (F, 2): half width, half height
    need = np.maximum(need[:, 1], need[:, 0] / aspect)
    half = np.maximum(need, tallest / (2.0 * camera.fill))
    half = _smooth(_running_max(half, w), kernel)
    half = np.maximum(half, need)  # the smoothed maxima are never below it; round-off may be
    return centre, half
