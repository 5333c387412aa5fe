"""Robot models: a URDF (parsed by urdfdom in the C++ core) plus its companion JSON.

The companion file (``models/hoap1.json`` for the packaged HOAP-1) holds what URDF has
no element for: the joint order, the standby pose, the PD servo gains, the named
reference points the tasks score, and the contact friction. See ``models/README.md``.
"""

from __future__ import annotations

import difflib
import hashlib
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from . import _core
from .geometry import Box

__all__ = ["Model", "ReferencePoint", "load_model", "default_model_path"]

_COMPANION_KEYS = {"format", "urdf", "joint_order", "standby_pose", "servo", "reference_points", "contact"}


def default_model_path() -> Path:
    """Path of the packaged HOAP-1 companion file (``hoap1.json``)."""
    return Path(str(resources.files("evohum") / "models" / "hoap1.json"))


def _suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


@dataclass(frozen=True)
class ReferencePoint:
    """A named point fixed to a link: ``xyz`` (m) in the link frame."""

    name: str
    link: str
    xyz: tuple[float, float, float]


class Model:
    """A robot ready to simulate.

    Attributes (n = number of actuated joints):
        name: the URDF robot's file stem.
        joint_names: list of n names, in the model's joint order (HOAP order for HOAP-1).
        link_names: links, root first.
        total_mass: kg.
        lower, upper: (n,) joint ranges, rad. effort: (n,) torque limits, N·m.
        velocity: (n,) speed limits from the URDF, rad/s (documented, not enforced).
        standby: (n,) standby angles, rad. kp: (n,) N·m/rad. kd: (n,) N·m·s/rad.
        reference_points: dict name -> ReferencePoint.
        boxes: list of geometry.Box (collision boxes in link frames).
        mu: floor friction coefficient.
        sha256: hash of the URDF and companion bytes (provenance in results).
    """

    def __init__(self, urdf_path: Path, companion: dict, companion_path: Path | None = None):
        self.urdf_path = Path(urdf_path)
        self.companion_path = companion_path
        unknown = set(companion) - _COMPANION_KEYS
        if unknown:
            key = sorted(unknown)[0]
            raise ValueError(
                f"{companion_path}: unknown key {key!r} in the model companion file{_suggest(key, _COMPANION_KEYS)}"
            )
        order = list(companion.get("joint_order", []))
        self.core = _core.RobotModel.from_urdf_file(str(self.urdf_path), order)
        self.name = self.urdf_path.stem
        self.joint_names: list[str] = list(self.core.joint_names)
        self.link_names: list[str] = list(self.core.link_names)
        self.total_mass = float(self.core.total_mass)
        limits = np.asarray(self.core.joint_limits)
        self.lower, self.upper, self.effort, self.velocity = (limits[:, k].copy() for k in range(4))
        n = len(self.joint_names)

        def per_joint(table: dict, what: str) -> None:
            for name in table:
                if name not in self.joint_names:
                    raise ValueError(
                        f"{companion_path}: {what} names joint {name!r}, which the model does not have"
                        f"{_suggest(name, self.joint_names)}"
                    )

        standby = companion.get("standby_pose", {})
        per_joint(standby, "standby_pose")
        self.standby = np.array([float(standby.get(j, 0.0)) for j in self.joint_names])
        outside = [j for j, q, lo, hi in zip(self.joint_names, self.standby, self.lower, self.upper) if not lo <= q <= hi]
        if outside:
            raise ValueError(f"{companion_path}: standby angle of {outside[0]!r} is outside its joint range")

        servo = companion.get("servo", {})
        default = servo.get("default", {"kp": 30.0, "kd": 0.3})
        overrides = servo.get("overrides", {})
        per_joint(overrides, "servo.overrides")
        self.kp = np.array([float(overrides.get(j, {}).get("kp", default["kp"])) for j in self.joint_names])
        self.kd = np.array([float(overrides.get(j, {}).get("kd", default["kd"])) for j in self.joint_names])
        if not (np.all(np.isfinite(self.kp)) and np.all(self.kp >= 0) and np.all(np.isfinite(self.kd)) and np.all(self.kd >= 0)):
            raise ValueError(f"{companion_path}: servo gains must be finite and >= 0")
        assert self.kp.shape == (n,)

        self.reference_points: dict[str, ReferencePoint] = {}
        for name, spec in companion.get("reference_points", {}).items():
            link = spec.get("link")
            if link not in self.link_names:
                raise ValueError(
                    f"{companion_path}: reference point {name!r} is on link {link!r}, which the model does not have"
                    f"{_suggest(str(link), self.link_names)}"
                )
            xyz = tuple(float(v) for v in spec.get("xyz", (0.0, 0.0, 0.0)))
            if len(xyz) != 3 or not np.all(np.isfinite(xyz)):
                raise ValueError(f"{companion_path}: reference point {name!r} needs xyz with 3 finite numbers")
            self.reference_points[name] = ReferencePoint(name, link, xyz)  # type: ignore[arg-type]

        self.mu = float(companion.get("contact", {}).get("mu", 0.8))
        self.boxes: list[Box] = [
            Box(link=self.link_names[link], name=name, size=tuple(size), xyz=tuple(pose[:3]), quat=tuple(pose[3:]))
            for link, name, size, pose in self.core.boxes()
        ]
        digest = hashlib.sha256(self.urdf_path.read_bytes())
        if companion_path is not None:
            digest.update(Path(companion_path).read_bytes())
        self.sha256 = digest.hexdigest()

    def joint_index(self, name: str) -> int:
        """Index of a joint by name; ValueError with a close match if unknown."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ValueError(f"unknown joint {name!r}{_suggest(name, self.joint_names)}") from None

    def forward_kinematics(self, q: np.ndarray, root_pose=(0, 0, 0, 1, 0, 0, 0)) -> np.ndarray:
        """Link-frame world poses ``(n_links, 7)`` for joint angles ``q (n,)`` rad."""
        q = np.asarray(q, dtype=float)
        if q.shape != (len(self.joint_names),):
            raise ValueError(f"q.shape should be ({len(self.joint_names)},), got {q.shape}")
        return np.asarray(self.core.forward_kinematics(np.asarray(root_pose, dtype=float), q))

    def __repr__(self) -> str:
        return f"Model({self.name!r}, {len(self.joint_names)} joints, {self.total_mass:.3f} kg)"


def load_model(path: str | Path | None = None) -> Model:
    """Load a robot model.

    ``path``: a companion ``.json`` (which names its URDF), or a ``.urdf`` (its
    same-stem ``.json`` beside it is used when present; otherwise the joint order is
    the tree's depth-first order, the standby pose all zeros and the gains defaults).
    Default: the packaged HOAP-1.

    >>> model = load_model()
    >>> len(model.joint_names), round(model.total_mass, 1)
    (20, 6.0)
    """
    path = default_model_path() if path is None else Path(path)
    if not path.exists():
        raise FileNotFoundError(f"model file not found: {path}")
    if path.suffix == ".json":
        try:
            companion = json.loads(path.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not valid JSON: {e}") from None
        if not isinstance(companion, dict) or "urdf" not in companion:
            raise ValueError(f"{path}: a model companion file needs a 'urdf' key naming the URDF file")
        return Model(path.parent / companion["urdf"], companion, path)
    sibling = path.with_suffix(".json")
    if sibling.exists():
        companion = json.loads(sibling.read_text())
        return Model(path, companion, sibling)
    return Model(path, {}, None)
