"""Robot models: a URDF (parsed by urdfdom in the C++ core) plus its companion JSON.

The companion file (``models/hoap1.json`` for the packaged HOAP-1) holds what URDF has
no element for: the joint order, the standby pose, the PD servo gains, the named
reference points the tasks score, and the contact friction. See ``models/README.md``.

A :class:`Model` is immutable and carries its own content: the URDF text and the
companion dict. It pickles as that content plus its hash, so a worker process (or a
machine) that receives it rebuilds exactly the parent's robot and checks the hash.
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from evohum import _core
from evohum.options import suggest
from evohum.physics.geometry import Box

__all__ = ["Model", "ReferencePoint", "load_model", "default_model_path", "check_companion"]

_COMPANION_KEYS = {"format", "urdf", "joint_order", "standby_pose", "servo", "reference_points", "contact"}


def default_model_path() -> Path:
    """Path of the packaged HOAP-1 companion file (``hoap1.json``)."""
    return Path(str(resources.files("evohum") / "models" / "hoap1.json"))


def _companion_bytes(companion: dict, source: bytes | None) -> bytes:
    """The bytes a model's hash covers for its companion: the file it was read from
    when the dict is still that file's content (so a file's hash is its bytes' hash),
    otherwise the dict as canonical JSON (sorted keys, no spaces). Empty: no bytes."""
    if source is not None:
        try:
            if json.loads(source) == companion:
                return source
        except (ValueError, UnicodeDecodeError):
            pass
    if not companion:
        return b""
    return json.dumps(companion, sort_keys=True, separators=(",", ":"), ensure_ascii=False).encode("utf-8")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def _table(value: Any, where: str, what: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{where}: {what} should be a table ({{...}}), got {type(value).__name__}")
    return value


def _gains(value: Any, where: str, what: str) -> dict:
    table = _table(value, where, what)
    for key, gain in table.items():
        if key not in ("kp", "kd"):
            raise ValueError(f"{where}: unknown key {key!r} in {what}{suggest(key, ('kp', 'kd'))}")
        if not _is_number(gain) or gain < 0:
            raise ValueError(f"{where}: {what}.{key} should be a finite number >= 0, got {gain!r}")
    return table


def check_companion(companion: dict, where: str) -> None:
    """The companion's sections have the shapes the model reads (a ValueError naming
    ``where``, the key and the value otherwise): a list of joint names, tables of
    finite numbers, reference points with a link and three coordinates."""
    for key in ("format", "urdf"):
        if key in companion and not isinstance(companion[key], str):
            raise ValueError(f"{where}: {key} should be text, got {companion[key]!r:.60}")
    order = companion.get("joint_order", [])
    if not isinstance(order, list) or not all(isinstance(j, str) for j in order):
        raise ValueError(f"{where}: joint_order should be a list of joint names")
    for joint, q in _table(companion.get("standby_pose", {}), where, "standby_pose").items():
        if not _is_number(q):
            raise ValueError(f"{where}: standby_pose of {joint!r} should be a finite number (rad), got {q!r:.60}")
    servo = _table(companion.get("servo", {}), where, "servo")
    for key in servo:
        if key not in ("default", "overrides"):
            raise ValueError(f"{where}: unknown key {key!r} in servo{suggest(key, ('default', 'overrides'))}")
    _gains(servo.get("default", {}), where, "servo.default")
    for joint, gains in _table(servo.get("overrides", {}), where, "servo.overrides").items():
        _gains(gains, where, f"servo.overrides.{joint}")
    for point, spec in _table(companion.get("reference_points", {}), where, "reference_points").items():
        spec = _table(spec, where, f"reference point {point!r}")
        xyz = spec.get("xyz", [0.0, 0.0, 0.0])
        if not isinstance(spec.get("link"), str) or set(spec) - {"link", "xyz"} or not isinstance(xyz, list) \
                or len(xyz) != 3 or not all(map(_is_number, xyz)):
            raise ValueError(f"{where}: reference point {point!r} needs a link (text) and xyz with 3 finite numbers, "
                             f"got {spec!r:.80}")
    contact = _table(companion.get("contact", {}), where, "contact")
    for key, value in contact.items():
        if key != "mu":
            raise ValueError(f"{where}: unknown key {key!r} in contact{suggest(key, ('mu',))}")
        if not _is_number(value) or value < 0:
            raise ValueError(f"{where}: contact.mu should be a finite number >= 0, got {value!r:.60}")


def _jsonable(value: Any) -> Any:
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not a JSON value")


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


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
        joint_links: list of n link names, the link each joint moves (its child).
        total_mass: kg.
        lower, upper: (n,) joint ranges, rad. effort: (n,) torque limits, N·m.
        velocity: (n,) speed limits from the URDF, rad/s (documented, not enforced).
        standby: (n,) standby angles, rad. kp: (n,) N·m/rad. kd: (n,) N·m·s/rad.
        reference_points: dict name -> ReferencePoint.
        boxes: list of geometry.Box (collision boxes in link frames).
        mu: floor friction coefficient.
        urdf_text: the URDF. companion: a copy of the companion dict.
        urdf_path, companion_path: the files it was read from (None for content given
            in memory).
        sha256: hash of the URDF bytes and the companion (its file's bytes, or the
            canonical JSON of a companion given in memory): provenance in results.

    A model is immutable (its arrays are read-only). To change gains, the standby pose
    or anything else of the companion, build a new one::

        companion = model.companion
        companion["servo"]["default"]["kp"] = 40.0
        stiffer = model.with_companion(companion)
    """

    def __init__(self, urdf_path: str | Path | None, companion: dict, companion_path: str | Path | None = None, *,
                 urdf_text: str | None = None, name: str | None = None, _companion_source: bytes | None = None):
        """``urdf_path``: the URDF file (read unless ``urdf_text`` is given, then only
        named). ``companion``: the companion dict. ``companion_path``: the file it was
        read from, if any (named in errors; its bytes are hashed when they still hold
        ``companion``).

        One function because each check reports against the same parsed files, in the order a reader fixes them."""
        if urdf_text is None:
            if urdf_path is None:
                raise ValueError("Model needs a URDF: urdf_path or urdf_text")
            urdf_bytes = Path(urdf_path).read_bytes()
            try:
                urdf_text = urdf_bytes.decode("utf-8")
            except UnicodeDecodeError as e:
                raise ValueError(f"{urdf_path}: a URDF must be UTF-8 text: {e}") from None
        else:
            urdf_bytes = urdf_text.encode("utf-8")
        if not isinstance(companion, dict):
            raise ValueError(f"{companion_path or 'the model companion'}: must be a JSON object (a dict)")
        try:  # a pure-JSON copy: what a file would hold, and what the hash covers
            companion = json.loads(json.dumps(companion, default=_jsonable))
        except (TypeError, ValueError) as e:
            raise ValueError(f"{companion_path or 'the model companion'}: must hold JSON values only: {e}") from None
        if _companion_source is None and companion_path is not None and Path(companion_path).exists():
            _companion_source = Path(companion_path).read_bytes()
        where = companion_path or "the model companion"
        state = {
            "urdf_path": None if urdf_path is None else Path(urdf_path),
            "companion_path": None if companion_path is None else Path(companion_path),
            "urdf_text": urdf_text,
            "_companion": companion,
            "_companion_bytes": _companion_bytes(companion, _companion_source),
        }
        unknown = set(companion) - _COMPANION_KEYS
        if unknown:
            key = sorted(unknown)[0]
            raise ValueError(
                f"{where}: unknown key {key!r} in the model companion file{suggest(key, _COMPANION_KEYS, valid=None)}"
            )
        check_companion(companion, str(where))
        order = list(companion.get("joint_order", []))
        source = str(urdf_path) if urdf_path is not None else f"<{name or 'robot'} URDF text>"
        core = _core.RobotModel.from_urdf_string(urdf_text, order, source)
        joint_names: list[str] = list(core.joint_names)
        link_names: list[str] = list(core.link_names)
        limits = np.asarray(core.joint_limits)
        lower, upper, effort, velocity = (_frozen(limits[:, k]) for k in range(4))

        def per_joint(table: dict, what: str) -> None:
            for joint in table:
                if joint not in joint_names:
                    raise ValueError(
                        f"{where}: {what} names joint {joint!r}, which the model does not have"
                        f"{suggest(joint, joint_names, valid=None)}"
                    )

        standby_table = companion.get("standby_pose", {})
        per_joint(standby_table, "standby_pose")
        standby = _frozen([float(standby_table.get(j, 0.0)) for j in joint_names])
        outside = [j for j, q, lo, hi in zip(joint_names, standby, lower, upper) if not lo <= q <= hi]
        if outside:
            raise ValueError(f"{where}: standby angle of {outside[0]!r} is outside its joint range")

        servo = companion.get("servo", {})
        default = {"kp": 30.0, "kd": 0.3, **servo.get("default", {})}
        overrides = servo.get("overrides", {})
        per_joint(overrides, "servo.overrides")
        kp = _frozen([float(overrides.get(j, {}).get("kp", default["kp"])) for j in joint_names])
        kd = _frozen([float(overrides.get(j, {}).get("kd", default["kd"])) for j in joint_names])

        reference_points: dict[str, ReferencePoint] = {}
        for point, spec in companion.get("reference_points", {}).items():
            link = spec.get("link")
            if link not in link_names:
                raise ValueError(
                    f"{where}: reference point {point!r} is on link {link!r}, which the model does not have"
                    f"{suggest(str(link), link_names, valid=None)}"
                )
            xyz = tuple(float(v) for v in spec.get("xyz", (0.0, 0.0, 0.0)))
            reference_points[point] = ReferencePoint(point, link, xyz)  # type: ignore[arg-type]

        state.update(
            core=core, name=name or (Path(urdf_path).stem if urdf_path is not None else "robot"),
            joint_names=joint_names, link_names=link_names, total_mass=float(core.total_mass),
            joint_links=[link_names[int(i)] for i in core.joint_child_links],
            lower=lower, upper=upper, effort=effort, velocity=velocity, standby=standby, kp=kp, kd=kd,
            reference_points=reference_points, mu=float(companion.get("contact", {}).get("mu", 0.8)),
            boxes=[Box(link=link_names[link], name=box, size=tuple(size), xyz=tuple(pose[:3]), quat=tuple(pose[3:]))
                   for link, box, size, pose in core.boxes()],
        )
        state["sha256"] = hashlib.sha256(urdf_bytes + state["_companion_bytes"]).hexdigest()
        self.__dict__.update(state)

    # -- immutability and content --------------------------------------------------------
    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError(f"a Model is immutable (cannot set {key!r}); build a new one, e.g. with "
                             f"model.with_companion(changed)")

    def __delattr__(self, key: str) -> None:
        raise AttributeError(f"a Model is immutable (cannot delete {key!r})")

    @property
    def companion(self) -> dict:
        """A copy of the companion dict (change it and pass it to :meth:`with_companion`)."""
        return copy.deepcopy(self._companion)

    def with_companion(self, companion: dict) -> "Model":
        """The same URDF with another companion dict (gains, standby pose, points...).
        Its :attr:`sha256` covers the new companion (an unchanged one keeps the hash)."""
        return Model(self.urdf_path, companion, urdf_text=self.urdf_text, name=self.name,
                     _companion_source=self._companion_bytes)

    def __reduce__(self):
        # The content, not the file paths: a worker rebuilds exactly this robot.
        return (_rebuild, (self.urdf_text, self._companion, self._companion_bytes, self.name,
                           None if self.urdf_path is None else str(self.urdf_path),
                           None if self.companion_path is None else str(self.companion_path), self.sha256))

    def __deepcopy__(self, memo) -> "Model":
        return self  # immutable

    def __copy__(self) -> "Model":
        return self

    # -- queries -------------------------------------------------------------------------
    def joint_index(self, name: str) -> int:
        """Index of a joint by name; ValueError with a close match if unknown."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ValueError(f"unknown joint {name!r}{suggest(name, self.joint_names, valid=None)}") from None

    def forward_kinematics(self, q: np.ndarray, root_pose=(0, 0, 0, 1, 0, 0, 0)) -> np.ndarray:
        """Link-frame world poses ``(n_links, 7)`` for joint angles ``q (n,)`` rad."""
        q = np.asarray(q, dtype=float)
        if q.shape != (len(self.joint_names),):
            raise ValueError(f"q.shape should be ({len(self.joint_names)},), got {q.shape}")
        return np.asarray(self.core.forward_kinematics(np.asarray(root_pose, dtype=float), q))

    def __repr__(self) -> str:
        return f"Model({self.name!r}, {len(self.joint_names)} joints, {self.total_mass:.3f} kg)"


def _rebuild(urdf_text: str, companion: dict, companion_bytes: bytes, name: str, urdf_path: str | None,
             companion_path: str | None, sha256: str) -> Model:
    """Unpickle a :class:`Model` from its content, and check that it hashes the same."""
    model = Model(urdf_path, companion, companion_path, urdf_text=urdf_text, name=name,
                  _companion_source=companion_bytes)
    if model.sha256 != sha256:
        raise ValueError(f"the robot model {name!r} received does not match its hash "
                         f"({model.sha256[:12]}... here, {sha256[:12]}... sent): it was changed on the way")
    return model


def _read_companion(path: Path, source: bytes) -> dict:
    try:
        companion = json.loads(source)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None
    except RecursionError:
        raise ValueError(f"{path}: not valid JSON: nested too deeply") from None
    if not isinstance(companion, dict):
        raise ValueError(f"{path}: a model companion file holds a JSON object ({{...}}), got {type(companion).__name__}")
    return companion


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
        source = path.read_bytes()
        companion = _read_companion(path, source)
        if "urdf" not in companion or not isinstance(companion["urdf"], str) or not companion["urdf"]:
            raise ValueError(f"{path}: a model companion file needs a 'urdf' key naming the URDF file")
        urdf = path.parent / companion["urdf"]
        if not urdf.exists():
            raise FileNotFoundError(f"{path}: names the URDF {companion['urdf']!r}, which is not at {urdf}")
        return Model(urdf, companion, path, _companion_source=source)
    sibling = path.with_suffix(".json")
    if sibling.exists():
        source = sibling.read_bytes()
        return Model(path, _read_companion(sibling, source), sibling, _companion_source=source)
    return Model(path, {}, None)
