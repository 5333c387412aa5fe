"""A recorded motion (``motion.csv``) in memory, and its CSV reader and writer.

Layout (docs/architecture.md, "Motion (recording) layout"): columns ``time``, then
``q_<joint>`` for each joint (rad), then ``<point>_x,<point>_y,<point>_z`` for each
reference point (m), then ``<link>_x,<link>_y,<link>_z,<link>_qw,<link>_qx,<link>_qy,
<link>_qz`` for every link (the link frame's world pose, quaternion w first), then
``prop:<prop>_x, ..., prop:<prop>_qz`` (the same seven) for every prop of the scene (a
ball: its centre's world pose). The ``prop:`` prefix keeps a prop's columns apart from
the points' and links' (no point or link name may start with it); a recording without
props has no such columns, so its file is what it was before props existed.

Pure numpy: this module must not import ``evohum._core``.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evohum.fileio import atomic_write_text
from evohum.physics.geometry import quat_normalize

__all__ = ["Motion", "read_motion_csv", "write_motion_csv", "sample_times"]

POINT_SUFFIXES = ("_x", "_y", "_z")
LINK_SUFFIXES = ("_x", "_y", "_z", "_qw", "_qx", "_qy", "_qz")
PROP_PREFIX = "prop:"  # a prop's columns: PROP_PREFIX + name + each of LINK_SUFFIXES


def sample_times(t0: float, t1: float, fps: float) -> np.ndarray:
    """Uniform sample times ``t0 + k / fps`` for ``k = 0 .. floor((t1 - t0) * fps)``.

    The viewer and the video use this grid, so a motion of duration ``D`` gives
    ``floor(D * fps) + 1`` frames (a tiny tolerance absorbs float round-off).
    """
    fps = float(fps)
    if not np.isfinite(fps) or fps <= 0:
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    n = int(np.floor((float(t1) - float(t0)) * fps + 1e-6)) + 1
    return float(t0) + np.arange(max(n, 1)) / fps


@dataclass
class Motion:
    """One episode's recording.

    ``time (F,)`` s, strictly increasing; ``joint_names`` (J names, HOAP order);
    ``q (F, J)`` rad; ``points``: reference point name -> ``(F, 3)`` world position (m);
    ``link_names`` (L names); ``link_poses (F, L, 7)``: ``[x, y, z, qw, qx, qy, qz]`` of
    each link frame in the world; ``prop_names`` (K names) and ``prop_poses (F, K, 7)``:
    the same for each prop's centre (the scene's free bodies, e.g. a ball).
    """

    time: np.ndarray
    joint_names: list[str]
    q: np.ndarray
    points: dict[str, np.ndarray] = field(default_factory=dict)
    link_names: list[str] = field(default_factory=list)
    link_poses: np.ndarray | None = None
    prop_names: list[str] = field(default_factory=list)
    prop_poses: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.time = np.array(self.time, dtype=float).reshape(-1)
        n = self.time.shape[0]
        if n == 0:
            raise ValueError("Motion: time is empty (need at least one frame)")
        if not np.all(np.isfinite(self.time)):
            raise ValueError("Motion: time has non-finite values")
        steps = np.diff(self.time)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0)) + 1
            raise ValueError(
                f"Motion: time must increase strictly, but time[{i}]={self.time[i]!r} "
                f"follows time[{i - 1}]={self.time[i - 1]!r}"
            )
        self.joint_names = _names(self.joint_names, "joint_names")
        self.q = np.array(self.q, dtype=float)
        if self.q.ndim == 1 and len(self.joint_names) == 0 and self.q.size == 0:
            self.q = self.q.reshape(n, 0)
        if self.q.shape != (n, len(self.joint_names)):
            raise ValueError(
                f"Motion: q must have shape (F, J) = ({n}, {len(self.joint_names)}), "
                f"got {self.q.shape}"
            )
        points = {}
        for name, arr in dict(self.points).items():
            if not isinstance(name, str) or not name:
                raise ValueError(f"Motion: point names must be non-empty strings, got {name!r}")
            _not_prop_like(name, "point")
            arr = np.array(arr, dtype=float)
            if arr.shape != (n, 3):
                raise ValueError(
                    f"Motion: point {name!r} must have shape ({n}, 3), got {arr.shape}"
                )
            points[name] = arr
        self.points = points
        self.link_names = _names(self.link_names, "link_names")
        for name in self.link_names:
            _not_prop_like(name, "link")
        self.link_poses = _poses(self.link_poses, n, self.link_names, "link_poses", "L")
        self.prop_names = _names(self.prop_names, "prop_names")
        self.prop_poses = _poses(self.prop_poses, n, self.prop_names, "prop_poses", "K")
        clash = set(self.points) & set(self.link_names)
        if clash:
            raise ValueError(
                f"Motion: names used both as point and as link: {sorted(clash)} "
                "(their CSV columns would collide)"
            )
        for what, arr in (("q", self.q), ("link_poses", self.link_poses), ("prop_poses", self.prop_poses)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Motion: {what} has non-finite values")
        for name, arr in self.points.items():
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Motion: point {name!r} has non-finite values")

    # -- convenience -------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return int(self.time.shape[0])

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def link_pose(self, name: str) -> np.ndarray:
        """``(F, 7)`` world poses of link ``name``."""
        try:
            i = self.link_names.index(name)
        except ValueError:
            raise KeyError(
                f"motion has no link {name!r} (links: {', '.join(self.link_names)})"
            ) from None
        return self.link_poses[:, i, :]

    def prop_pose(self, name: str) -> np.ndarray:
        """``(F, 7)`` world poses of prop ``name``'s centre."""
        try:
            i = self.prop_names.index(name)
        except ValueError:
            raise KeyError(
                f"motion has no prop {name!r} (props: {', '.join(self.prop_names) or 'none'})"
            ) from None
        return self.prop_poses[:, i, :]

    def columns(self) -> list[str]:
        """The CSV header of this motion."""
        cols = ["time"] + [f"q_{j}" for j in self.joint_names]
        for p in self.points:
            cols += [p + s for s in POINT_SUFFIXES]
        for link in self.link_names:
            cols += [link + s for s in LINK_SUFFIXES]
        for prop in self.prop_names:
            cols += [PROP_PREFIX + prop + s for s in LINK_SUFFIXES]
        return cols

    def resample(self, fps: float) -> "Motion":
        """This motion at the uniform times :func:`sample_times` ``(t0, t_end, fps)``.

        Joint angles and positions are interpolated linearly, quaternions by normalised
        linear interpolation on the shorter arc (fine at recording rates).
        """
        t = sample_times(self.time[0], self.time[-1], fps)
        if self.n_frames == 1:
            idx = np.zeros(t.shape[0], dtype=int)
            nxt, w = idx, np.zeros(t.shape[0])
        else:
            idx = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, self.n_frames - 2)
            nxt = idx + 1
            w = np.clip((t - self.time[idx]) / (self.time[nxt] - self.time[idx]), 0.0, 1.0)

        def lerp(a: np.ndarray) -> np.ndarray:
            shape = (-1,) + (1,) * (a.ndim - 1)
            ww = w.reshape(shape)
            return a[idx] * (1 - ww) + a[nxt] * ww

        def lerp_poses(a: np.ndarray) -> np.ndarray:
            poses = lerp(a)
            if a.shape[1]:
                qa, qb = a[idx, :, 3:7], a[nxt, :, 3:7]
                sign = np.where(np.sum(qa * qb, axis=-1, keepdims=True) < 0, -1.0, 1.0)
                ww = w[:, None, None]
                poses[:, :, 3:7] = quat_normalize(qa * (1 - ww) + qb * sign * ww)
            return poses

        return Motion(
            time=t,
            joint_names=list(self.joint_names),
            q=lerp(self.q),
            points={k: lerp(v) for k, v in self.points.items()},
            link_names=list(self.link_names),
            link_poses=lerp_poses(self.link_poses),
            prop_names=list(self.prop_names),
            prop_poses=lerp_poses(self.prop_poses),
        )


def _names(names, what: str) -> list[str]:
    names = list(names)
    for n in names:
        if not isinstance(n, str) or not n or "," in n:
            raise ValueError(f"Motion: {what} must be non-empty strings without commas, got {n!r}")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"Motion: duplicate {what}: {dup}")
    return names


def _not_prop_like(name: str, what: str) -> None:
    if name.startswith(PROP_PREFIX):
        raise ValueError(
            f"Motion: {what} name {name!r} starts with {PROP_PREFIX!r}, which marks a prop's "
            "CSV columns"
        )


def _poses(poses, n: int, names: list[str], what: str, letter: str) -> np.ndarray:
    """``poses`` as an ``(n, len(names), 7)`` float array (None: identity poses at 0)."""
    if poses is None:
        poses = np.zeros((n, len(names), 7))
        poses[:, :, 3] = 1.0
    poses = np.array(poses, dtype=float)
    if poses.size == 0 and len(names) == 0:
        poses = poses.reshape(n, 0, 7)
    if poses.shape != (n, len(names), 7):
        raise ValueError(
            f"Motion: {what} must have shape (F, {letter}, 7) = ({n}, {len(names)}, 7), "
            f"got {poses.shape}"
        )
    return poses


# ---------------------------------------------------------------------------------
# CSV
# ---------------------------------------------------------------------------------
def write_motion_csv(path, motion: Motion) -> Path:
    """Write ``motion`` to ``path`` atomically (temporary file + ``os.replace``).

    Numbers are written in Python's shortest round-trip form, so reading the file back
    gives the same float64 values.
    """
    path = Path(path)
    cols = motion.columns()
    data = np.concatenate(
        [motion.time[:, None], motion.q]
        + [motion.points[p] for p in motion.points]
        + [motion.link_poses.reshape(motion.n_frames, -1)]
        + [motion.prop_poses.reshape(motion.n_frames, -1)],
        axis=1,
    )
    assert data.shape[1] == len(cols)
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    for row in data.tolist():
        buf.write(",".join(map(repr, row)) + "\n")
    atomic_write_text(path, buf.getvalue())
    return path


def _parse_header(cols: list[str], where: str):
    """-> (joint_names, [(point, first_col)], [(link, first_col)], [(prop, first_col)])."""
    if not cols or cols[0] != "time":
        raise ValueError(
            f"{where}: line 1: the first column must be 'time', got {cols[0]!r} "
            "(is this a motion.csv? see docs/architecture.md, 'Motion (recording) layout')"
        )
    seen: dict[str, int] = {}
    for i, c in enumerate(cols):
        if not c:
            raise ValueError(f"{where}: line 1: column {i + 1} has an empty name")
        if c in seen:
            raise ValueError(
                f"{where}: line 1: column {i + 1} {c!r} repeats column {seen[c] + 1}"
            )
        seen[c] = i
    n = len(cols)
    i = 1
    joints: list[str] = []
    while i < n and cols[i].startswith("q_"):
        if len(cols[i]) == 2:
            raise ValueError(f"{where}: line 1: column {i + 1} 'q_' has no joint name")
        joints.append(cols[i][2:])
        i += 1
    points: list[tuple[str, int]] = []
    links: list[tuple[str, int]] = []
    props: list[tuple[str, int]] = []
    while i < n:
        c = cols[i]
        if c.startswith(PROP_PREFIX):
            name = c[len(PROP_PREFIX) : -2]
            if not c.endswith("_x") or not name:
                raise ValueError(
                    f"{where}: line 1: bad column {i + 1} {c!r}: expected "
                    f"'{PROP_PREFIX}<name>_x' starting a prop group (_x,_y,_z,_qw,_qx,_qy,_qz)"
                )
            _check_group(cols, i, PROP_PREFIX + name, LINK_SUFFIXES, "prop", name, where)
            props.append((name, i))
            i += len(LINK_SUFFIXES)
            continue
        if props:  # the writer puts the props last; anything else after them is damage
            raise ValueError(
                f"{where}: line 1: bad column {i + 1} {c!r}: expected "
                f"'{PROP_PREFIX}<name>_x' (the props' columns come last, after the links')"
            )
        if not c.endswith("_x") or len(c) <= 2:
            hint = (
                " (joint columns q_<joint> must come right after 'time')"
                if c.startswith("q_")
                else ""
            )
            raise ValueError(
                f"{where}: line 1: bad column {i + 1} {c!r}: expected '<name>_x' starting "
                "a point group (_x,_y,_z) or a link group (_x,_y,_z,_qw,_qx,_qy,_qz)" + hint
            )
        name = c[:-2]
        is_link = i + 3 < n and cols[i + 3] == name + "_qw"
        suffixes = LINK_SUFFIXES if is_link else POINT_SUFFIXES
        _check_group(cols, i, name, suffixes, "link" if is_link else "point", name, where)
        (links if is_link else points).append((name, i))
        i += len(suffixes)
    return joints, points, links, props


def _check_group(cols: list[str], i: int, stem: str, suffixes, kind: str, name: str,
                 where: str) -> None:
    """The columns from ``i`` on are ``stem + s`` for each of ``suffixes``, or ValueError."""
    n = len(cols)
    for k, s in enumerate(suffixes):
        expected = stem + s
        if i + k >= n:
            raise ValueError(
                f"{where}: line 1: missing column {expected!r} after column {i + k} "
                f"{cols[i + k - 1]!r} (header truncated?)"
            )
        if cols[i + k] != expected:
            raise ValueError(
                f"{where}: line 1: bad column {i + k + 1} {cols[i + k]!r}: expected "
                f"{expected!r} in the {kind} group {name!r}"
            )


def read_motion_csv(path) -> Motion:
    """Read a ``motion.csv``.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` naming the file,
    the line and the column for an empty, wrongly-headed, truncated or non-numeric file.
    """
    path = Path(path)
    where = str(path)
    if not path.exists():
        raise FileNotFoundError(f"motion file not found: {where}")
    if path.is_dir():
        raise IsADirectoryError(f"motion file is a directory: {where}")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise ValueError(f"{where}: not a text CSV file ({e})") from None
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise ValueError(f"{where}: empty file, expected a header line starting with 'time'")
    cols = [c.strip() for c in lines[0].split(",")]
    joints, points, links, props = _parse_header(cols, where)
    body = lines[1:]
    if not body:
        raise ValueError(f"{where}: no data rows after the header (truncated file?)")
    ncol = len(cols)

    data = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", dtype=float, ndmin=2)
    except ValueError:
        data = None
    if data is None or data.shape != (len(body), ncol):
        _diagnose_rows(body, cols, where)
        raise ValueError(f"{where}: could not parse the data rows")  # pragma: no cover

    finite = np.isfinite(data)
    if not finite.all():
        r, c = np.argwhere(~finite)[0]
        raise ValueError(
            f"{where}: line {r + 2}, column {cols[c]!r}: non-finite value "
            f"{body[r].split(',')[c].strip()!r}"
        )
    t = data[:, 0]
    steps = np.diff(t)
    if np.any(steps <= 0):
        r = int(np.argmax(steps <= 0)) + 1
        raise ValueError(
            f"{where}: line {r + 2}, column 'time': {float(t[r])!r} does not increase "
            f"(previous row {float(t[r - 1])!r})"
        )
    nj = len(joints)
    def poses(groups) -> np.ndarray:
        if not groups:
            return np.zeros((len(t), 0, 7))
        return np.stack([data[:, c : c + 7] for _, c in groups], axis=1)

    return Motion(
        time=t,
        joint_names=joints,
        q=data[:, 1 : 1 + nj],
        points={name: data[:, c : c + 3].copy() for name, c in points},
        link_names=[name for name, _ in links],
        link_poses=poses(links),
        prop_names=[name for name, _ in props],
        prop_poses=poses(props),
    )


def _diagnose_rows(body: list[str], cols: list[str], where: str) -> None:
    """Raise a ``ValueError`` that names the first bad row and column."""
    ncol = len(cols)
    for r, line in enumerate(body):
        lineno = r + 2
        cells = line.split(",")
        if not line.strip():
            raise ValueError(f"{where}: line {lineno}: empty row")
        if len(cells) != ncol:
            what = "truncated row?" if len(cells) < ncol else "too many values"
            raise ValueError(
                f"{where}: line {lineno}: expected {ncol} values, got {len(cells)} ({what})"
            )
        for c, cell in enumerate(cells):
            try:
                float(cell)
            except ValueError:
                raise ValueError(
                    f"{where}: line {lineno}, column {cols[c]!r}: non-numeric value "
                    f"{cell.strip()!r}"
                ) from None
    raise ValueError(f"{where}: could not parse the data rows")
