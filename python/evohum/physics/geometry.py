"""Small geometry helpers shared by the replay viewer and the video renderer.

Conventions (docs/architecture.md): SI units, world frame x forward, y left, z up;
quaternions are ``[qw, qx, qy, qz]`` (w first); a pose is ``[x, y, z, qw, qx, qy, qz]``.

This module is pure numpy: it must not import ``evohum._core``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Box",
    "check_boxes",
    "box_side",
    "quat_normalize",
    "quat_to_matrix",
    "box_corners",
    "box_world_vertices",
    "BOX_FACES",
]

# The 8 corners of a unit box (half extents 1), and its 6 quads (outward normals,
# counter-clockwise seen from outside).
_UNIT_CORNERS = np.array(
    [
        [-1, -1, -1],
        [+1, -1, -1],
        [+1, +1, -1],
        [-1, +1, -1],
        [-1, -1, +1],
        [+1, -1, +1],
        [+1, +1, +1],
        [-1, +1, +1],
    ],
    dtype=float,
)
BOX_FACES = np.array(
    [
        [0, 3, 2, 1],  # -z
        [4, 5, 6, 7],  # +z
        [0, 1, 5, 4],  # -y
        [2, 3, 7, 6],  # +y
        [1, 2, 6, 5],  # +x
        [0, 4, 7, 3],  # -x
    ],
    dtype=int,
)


def _vec(value, n: int, what: str) -> tuple[float, ...]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{what} must have {n} numbers, got {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr.tolist()}")
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Box:
    """One collision box attached to a link.

    ``size``: full extents (m) along the box's own x, y, z; ``xyz``: the box centre in
    the link frame (m); ``quat``: the box orientation in the link frame, ``wxyz``.
    """

    link: str
    name: str
    size: tuple[float, float, float]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = field(default=(1.0, 0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        if not isinstance(self.link, str) or not self.link:
            raise ValueError(f"Box.link must be a non-empty string, got {self.link!r}")
        size = _vec(self.size, 3, f"Box {self.name!r}: size")
        if min(size) <= 0:
            raise ValueError(f"Box {self.name!r}: size must be positive, got {list(size)}")
        xyz = _vec(self.xyz, 3, f"Box {self.name!r}: xyz")
        quat = np.array(_vec(self.quat, 4, f"Box {self.name!r}: quat"))
        norm = float(np.linalg.norm(quat))
        if norm < 1e-9:
            raise ValueError(f"Box {self.name!r}: quat must not be zero")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "xyz", xyz)
        object.__setattr__(self, "quat", tuple(float(v) for v in quat / norm))


def check_boxes(boxes, what: str = "boxes") -> list[Box]:
    """The boxes as a list of :class:`Box` (dicts of Box fields are accepted); ValueError
    for anything else, or for none (``what`` names the caller in the message)."""
    out = []
    for b in boxes:
        if isinstance(b, dict):
            b = Box(**b)
        if not isinstance(b, Box):
            raise ValueError(f"boxes must be Box instances, got {type(b).__name__}")
        out.append(b)
    if not out:
        raise ValueError(f"{what}: no boxes given (nothing to draw)")
    return out


def box_side(box: Box) -> int:
    """+1 for a left-side box, -1 for a right-side one, 0 otherwise (from the link and
    box names): the viewer and the video tint the two sides apart."""
    words = set(re.split(r"[^a-z]+", f"{box.link} {box.name}".lower()))
    if words & {"left", "l"}:
        return 1
    if words & {"right", "r"}:
        return -1
    return 0


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Normalise quaternions along the last axis (zero quaternions become identity)."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    ok = n > 1e-12
    identity = np.zeros_like(q)
    identity[..., 0] = 1.0
    return np.where(ok, q / np.where(ok, n, 1.0), identity)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of ``wxyz`` quaternions ``(..., 4)``."""
    q = quat_normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def box_corners(box: Box) -> np.ndarray:
    """The 8 corners ``(8, 3)`` of ``box`` in its link frame (order of ``BOX_FACES``)."""
    half = 0.5 * np.asarray(box.size)
    rot = quat_to_matrix(np.asarray(box.quat))
    return (_UNIT_CORNERS * half) @ rot.T + np.asarray(box.xyz)


def box_world_vertices(link_poses: np.ndarray, link_names, boxes) -> np.ndarray:
    """World corners ``(F, n_boxes, 8, 3)`` of ``boxes`` for link poses ``(F, n_links, 7)``.

    Raises ``ValueError`` naming a box whose link is not among ``link_names``.
    """
    link_poses = np.asarray(link_poses, dtype=float)
    index = {name: i for i, name in enumerate(link_names)}
    out = np.empty((link_poses.shape[0], len(boxes), 8, 3))
    for b, box in enumerate(boxes):
        if box.link not in index:
            raise ValueError(
                f"box {box.name!r} is attached to link {box.link!r}, which the motion does "
                f"not have (links: {', '.join(link_names)})"
            )
        pose = link_poses[:, index[box.link], :]
        rot = quat_to_matrix(pose[:, 3:7])  # (F, 3, 3)
        local = box_corners(box)  # (8, 3)
        out[:, b] = np.einsum("fij,kj->fki", rot, local) + pose[:, None, 0:3]
    return out
