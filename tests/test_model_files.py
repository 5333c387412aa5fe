"""Checks of the robot model files (models/hoap1.urdf, models/hoap1.json).

These tests read the files only (the evohum package need not be built): the URDF is
parsed with xml.etree for the test-side checks, checked with urdfdom's `check_urdf`
and loaded with MuJoCo as two independent URDF readers.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_model_files")

MODELS = Path(__file__).resolve().parents[1] / "models"
URDF = MODELS / "hoap1.urdf"
JSON = MODELS / "hoap1.json"

TOTAL_MASS = 6.0  # kg [O]
HEIGHT = 0.483  # m [O], top of the head above the sole
HIP_HEIGHT = 0.237  # m [M], torso origin above the sole in the zero pose
MAX_MASS_RATIO = 20.0  # design.md: QuickStep and jointed bodies
CLEARANCE = 0.002  # m; non-jointed boxes must be at least this far apart

JOINT_BASES = [
    "hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll",
    "shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow",
]
EXPECTED_ORDER = [f"{side}_{b}" for side in ("right", "left") for b in JOINT_BASES]
LINK_BASES = [
    "hip_yaw_link", "hip_roll_link", "thigh", "shank", "ankle_link", "foot",
    "shoulder_link", "shoulder_roll_link", "upper_arm", "forearm",
]
EXPECTED_LINKS = {"torso"} | {f"{side}_{b}" for side in ("right", "left") for b in LINK_BASES}
# docs/architecture.md + spec section 2, in degrees, for the right side (left mirrored
# where the anatomy is: roll and yaw joints and the shoulder roll)
RANGES_DEG = {
    "right_hip_yaw": (-90, 30), "left_hip_yaw": (-30, 90),
    "right_hip_roll": (-30, 20), "left_hip_roll": (-20, 30),
    "hip_pitch": (-115, 70), "knee": (0, 120), "ankle_pitch": (-60, 60), "ankle_roll": (-18, 18),
    "shoulder_pitch": (-90, 150),
    "right_shoulder_roll": (-95, 0), "left_shoulder_roll": (0, 95),
    "upper_arm_yaw": (-90, 90), "elbow": (-90, 1),
}
AXES = {
    "hip_yaw": (0, 0, 1), "hip_roll": (1, 0, 0), "hip_pitch": (0, 1, 0), "knee": (0, 1, 0),
    "ankle_pitch": (0, 1, 0), "ankle_roll": (1, 0, 0), "shoulder_pitch": (0, 1, 0),
    "shoulder_roll": (0, 0, 1), "upper_arm_yaw": (1, 0, 0), "elbow": (0, 1, 0),
}
EFFORT = {"hip_roll": 4.5, "knee": 4.5, "ankle_pitch": 4.5}  # N m; 3.0 for the others


# --------------------------------------------------------------------------- parsing
def _floats(text: str | None, n: int = 3, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    values = np.array([float(t) for t in text.split()])
    assert values.shape == (n,), f"expected {n} numbers, got {text!r}"
    return values


def _rpy(rpy: np.ndarray) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _origin(elem: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    o = None if elem is None else elem.find("origin")
    if o is None:
        return np.zeros(3), np.eye(3)
    return _floats(o.get("xyz")), _rpy(_floats(o.get("rpy")))


class Urdf:
    def __init__(self, path: Path):
        self.root = ET.parse(path).getroot()
        self.links = {link.get("name"): link for link in self.root.findall("link")}
        self.joints = {j.get("name"): j for j in self.root.findall("joint")}
        self.child_joint = {j.find("child").get("link"): j for j in self.joints.values()}

    def mass(self, link: str) -> float:
        return float(self.links[link].find("inertial/mass").get("value"))

    def parent(self, link: str) -> str | None:
        j = self.child_joint.get(link)
        return None if j is None else j.find("parent").get("link")

    def limits(self, joint: str) -> tuple[float, float]:
        lim = self.joints[joint].find("limit")
        return float(lim.get("lower")), float(lim.get("upper"))

    def link_poses(self, q: dict[str, float], root_xyz=(0.0, 0.0, HIP_HEIGHT)):
        """World (position, rotation) of every link frame for joint angles q."""
        poses = {"torso": (np.array(root_xyz, float), np.eye(3))}

        def pose(link):
            if link not in poses:
                j = self.child_joint[link]
                p_pos, p_rot = pose(j.find("parent").get("link"))
                xyz, rot = _origin(j)
                if j.get("type") in ("revolute", "continuous"):
                    axis = _floats(j.find("axis").get("xyz"))
                    rot = rot @ _axis_angle(axis, q.get(j.get("name"), 0.0))
                poses[link] = (p_pos + p_rot @ xyz, p_rot @ rot)
            return poses[link]

        for name in self.links:
            pose(name)
        return poses

    def boxes(self, q: dict[str, float], root_xyz=(0.0, 0.0, HIP_HEIGHT)):
        """(link, collision name, centre, rotation, half extents) of every collision box."""
        out = []
        for link, (pos, rot) in self.link_poses(q, root_xyz).items():
            for col in self.links[link].findall("collision"):
                box = col.find("geometry/box")
                assert box is not None, f"{link}: only box collisions are supported"
                xyz, r = _origin(col)
                out.append((link, col.get("name"), pos + rot @ xyz, rot @ r,
                            _floats(box.get("size")) / 2))
        return out


def _boxes_overlap(c1, r1, e1, c2, r2, e2, margin: float) -> bool:
    """Separating-axis test for two oriented boxes grown by margin/2 on every face."""
    e1 = e1 + margin / 2
    e2 = e2 + margin / 2
    t = c2 - c1
    axes = [r1[:, i] for i in range(3)] + [r2[:, i] for i in range(3)]
    for i in range(3):
        for k in range(3):
            c = np.cross(r1[:, i], r2[:, k])
            n = np.linalg.norm(c)
            if n > 1e-9:
                axes.append(c / n)
    for a in axes:
        ra = np.sum(e1 * np.abs(r1.T @ a))
        rb = np.sum(e2 * np.abs(r2.T @ a))
        if abs(t @ a) > ra + rb:
            return False
    return True


@pytest.fixture(scope="module")
def urdf() -> Urdf:
    return Urdf(URDF)


@pytest.fixture(scope="module")
def model_json() -> dict:
    with open(JSON, encoding="utf-8") as fh:
        return json.load(fh)


def _standby(model_json) -> dict[str, float]:
    return {k: float(v) for k, v in model_json["standby_pose"].items()}


# --------------------------------------------------------------------------- urdfdom
def test_check_urdf_accepts_the_file():
    exe = shutil.which("check_urdf")
    if exe is None:
        pytest.skip("check_urdf (liburdfdom-tools) is not installed")
    res = subprocess.run([exe, str(URDF)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Successfully Parsed XML" in res.stdout
    assert "root Link: torso has 4 child(ren)" in res.stdout


# --------------------------------------------------------------------------- structure
def test_links_and_joints(urdf):
    assert set(urdf.links) == EXPECTED_LINKS
    revolute = {n for n, j in urdf.joints.items() if j.get("type") == "revolute"}
    assert revolute == set(EXPECTED_ORDER)
    assert set(urdf.joints) == revolute, "no other (fixed/floating) joints expected"
    assert urdf.parent("torso") is None
    for side in ("right", "left"):
        chain = [f"{side}_{b}" for b in LINK_BASES]
        # hip yaw -> roll -> pitch -> knee -> ankle pitch -> roll; shoulder pitch -> roll -> yaw -> elbow
        expected_parents = ["torso"] + chain[0:5] + ["torso"] + chain[6:9]
        assert [urdf.parent(link) for link in chain] == expected_parents
        for b in JOINT_BASES:
            j = urdf.joints[f"{side}_{b}"]
            assert tuple(_floats(j.find("axis").get("xyz"))) == AXES[b], j.get("name")
            assert np.allclose(_floats(j.find("origin").get("rpy")), 0.0)


def test_joint_limits_effort_velocity(urdf):
    for name in EXPECTED_ORDER:
        base = name.split("_", 1)[1]
        lo_deg, hi_deg = RANGES_DEG.get(name, RANGES_DEG.get(base))
        lo, hi = urdf.limits(name)
        assert lo == pytest.approx(math.radians(lo_deg), abs=1e-5), name
        assert hi == pytest.approx(math.radians(hi_deg), abs=1e-5), name
        lim = urdf.joints[name].find("limit")
        assert float(lim.get("effort")) == EFFORT.get(base, 3.0), name
        assert float(lim.get("velocity")) == 5.0, name


def test_every_link_has_inertial_and_named_boxes(urdf):
    names = []
    for link, elem in urdf.links.items():
        inertial = elem.find("inertial")
        assert inertial is not None, link
        m = urdf.mass(link)
        assert m > 0, link
        i = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        inertia = np.array([[i["ixx"], i["ixy"], i["ixz"]],
                            [i["ixy"], i["iyy"], i["iyz"]],
                            [i["ixz"], i["iyz"], i["izz"]]])
        ev = np.linalg.eigvalsh(inertia)
        assert ev.min() > 0, f"{link}: inertia not positive definite"
        assert 2 * ev.max() <= ev.sum() * (1 + 1e-9), f"{link}: triangle inequality"
        # plausible, not a 1e-6 placeholder: at least a 30 mm box of that mass
        assert ev.min() >= m * (0.03**2 + 0.02**2) / 12 * 0.5, f"{link}: inertia implausibly small"
        cols = elem.findall("collision")
        assert cols, f"{link} has no collision box"
        assert len(elem.findall("visual")) == len(cols), link
        for col in cols:
            assert col.get("name"), f"{link}: unnamed collision"
            assert col.find("geometry/box") is not None, link
            names.append(col.get("name"))
    assert len(names) == len(set(names)), "collision names must be unique"
    torso_cols = {c.get("name") for c in urdf.links["torso"].findall("collision")}
    assert {"body", "head", "backpack"} <= torso_cols


def test_total_mass(urdf):
    total = sum(urdf.mass(link) for link in urdf.links)
    assert total == pytest.approx(TOTAL_MASS, rel=0.02)


def test_limb_masses_keep_the_spec_segment_totals(urdf):
    # spec 3a [M]: leg = thigh 0.717 + shank 0.286 + foot 0.321, arm = 0.314 + 0.121
    for side in ("right", "left"):
        leg = sum(urdf.mass(f"{side}_{b}") for b in LINK_BASES[:6])
        arm = sum(urdf.mass(f"{side}_{b}") for b in LINK_BASES[6:])
        assert leg == pytest.approx(0.717 + 0.286 + 0.321, abs=1e-9)
        assert arm == pytest.approx(0.314 + 0.121, abs=1e-9)


def test_jointed_mass_ratios(urdf):
    for j in urdf.joints.values():
        a = urdf.mass(j.find("parent").get("link"))
        b = urdf.mass(j.find("child").get("link"))
        assert max(a, b) / min(a, b) <= MAX_MASS_RATIO, j.get("name")


def test_zero_pose_height_and_sole(urdf):
    boxes = urdf.boxes({})
    tops = [c[2] + np.sum(np.abs(r[2]) * e) for _, _, c, r, e in boxes]
    bottoms = [c[2] - np.sum(np.abs(r[2]) * e) for _, _, c, r, e in boxes]
    assert max(tops) - min(bottoms) == pytest.approx(HEIGHT, abs=0.010)
    assert min(bottoms) == pytest.approx(0.0, abs=1e-9), "sole at z = 0 with the torso at 237 mm"
    for side in ("right", "left"):
        foot = [b for b in boxes if b[0] == f"{side}_foot"]
        assert all(c[2] - e[2] == pytest.approx(0.0, abs=1e-9) for _, _, c, _, e in foot)
        sx, sy = 2 * foot[0][4][:2]
        assert (sx, sy) == pytest.approx((0.095, 0.062)), "sole 95 x 62 mm [H2]"
        ankle, _ = urdf.link_poses({})[f"{side}_ankle_link"]
        assert ankle[2] == pytest.approx(0.040), "sole 40 mm below the ankle axis"


# --------------------------------------------------------------------------- companion JSON
def test_json_shape(model_json, urdf):
    assert model_json["format"] == "evohum-model-1"
    assert (MODELS / model_json["urdf"]).resolve() == URDF.resolve()
    order = model_json["joint_order"]
    assert order == EXPECTED_ORDER
    assert len(order) == 20 and len(set(order)) == 20
    for name in order:
        assert urdf.joints[name].get("type") == "revolute"
    assert set(model_json["standby_pose"]) == set(order)
    servo = model_json["servo"]
    assert servo["default"]["kp"] > 0 and servo["default"]["kd"] >= 0
    for name, g in servo["overrides"].items():
        assert name in order, name
        assert set(g) <= {"kp", "kd"} and all(v >= 0 for v in g.values()), name
    assert 0 < model_json["contact"]["mu"]


def test_standby_pose_inside_limits(model_json, urdf):
    for name, q in _standby(model_json).items():
        lo, hi = urdf.limits(name)
        assert lo <= q <= hi, f"{name}: standby {q} outside [{lo}, {hi}]"


def test_standby_pose_follows_the_sign_convention(model_json, urdf):
    q = _standby(model_json)
    poses = urdf.link_poses(q)
    for side in ("right", "left"):
        s = 1 if side == "left" else -1
        hip = poses[f"{side}_thigh"][0]
        knee = poses[f"{side}_shank"][0]
        ankle = poses[f"{side}_ankle_link"][0]
        assert knee[0] > hip[0] + 0.02 and knee[0] > ankle[0] + 0.02, "knees bend forward"
        assert np.allclose(poses[f"{side}_foot"][1], np.eye(3), atol=1e-5), "feet flat"
        shoulder = poses[f"{side}_shoulder_link"][0]
        elbow = poses[f"{side}_forearm"][0]
        assert elbow[2] < shoulder[2] - 0.1, "arms hang down at shoulder pitch +90 deg"
        assert s * (elbow[1] - shoulder[1]) > 0.01, "shoulder roll abducts outward"
        pos, rot = poses[f"{side}_forearm"]
        hand = pos + rot @ np.array(model_json["reference_points"][f"{side}_hand"]["xyz"])
        assert hand[0] > elbow[0], "elbow -25 deg bends the forearm forward"


def test_reference_points(model_json, urdf):
    points = model_json["reference_points"]
    assert set(points) >= {"waist", "chest", "right_ankle", "left_ankle", "right_hand", "left_hand"}
    for name, p in points.items():
        assert p["link"] in urdf.links, name
        assert len(p["xyz"]) == 3, name
    assert points["waist"] == {"link": "torso", "xyz": [0, 0, 0]}
    poses = urdf.link_poses({})
    chest = poses["torso"][0] + np.array(points["chest"]["xyz"])
    assert chest[0] > 0.03 and 0.30 < chest[2] < 0.40, "chest: in front, at chest height"
    for side in ("right", "left"):
        pos, rot = poses[f"{side}_forearm"]
        hand = pos + rot @ np.array(points[f"{side}_hand"]["xyz"])
        tip = max(c[0] + np.sum(np.abs(r[0]) * e) for link, _, c, r, e in urdf.boxes({})
                  if link == f"{side}_forearm")
        assert hand[0] == pytest.approx(tip), "hand point = tip of the forearm+hand box"


@pytest.mark.parametrize("pose", ["zero", "standby"])
def test_no_self_collision(pose, model_json, urdf):
    """Boxes of links that are not directly jointed keep CLEARANCE apart."""
    q = {} if pose == "zero" else _standby(model_json)
    boxes = urdf.boxes(q)
    touching = []
    for i, (l1, n1, c1, r1, e1) in enumerate(boxes):
        for l2, n2, c2, r2, e2 in boxes[i + 1:]:
            if l1 == l2 or urdf.parent(l1) == l2 or urdf.parent(l2) == l1:
                continue
            if _boxes_overlap(c1, r1, e1, c2, r2, e2, CLEARANCE):
                touching.append(f"{l1}/{n1} - {l2}/{n2}")
    assert not touching, f"{pose} pose: boxes within {CLEARANCE} m: {touching}"


# --------------------------------------------------------------------------- MuJoCo
def _geom_extent_z(m, d):
    tops, bottoms = [], []
    for g in range(m.ngeom):
        h = np.abs(d.geom_xmat[g].reshape(3, 3)[2]) @ m.geom_size[g]
        tops.append(d.geom_xpos[g][2] + h)
        bottoms.append(d.geom_xpos[g][2] - h)
    return max(tops), min(bottoms)


def test_mujoco_loads_mass_height_joints(urdf, model_json):
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_path(str(URDF))  # the URDF import fixes the root link
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # qpos0 = the zero pose
    assert m.nbody == 22 and m.njnt == 20 and m.ngeom == 23
    assert float(m.body_mass.sum()) == pytest.approx(TOTAL_MASS, rel=0.02)
    assert float(m.body_subtreemass[0]) == pytest.approx(TOTAL_MASS, rel=0.02)
    top, bottom = _geom_extent_z(m, d)
    assert top - bottom == pytest.approx(HEIGHT, abs=0.010)
    assert bottom == pytest.approx(-HIP_HEIGHT, abs=1e-9)  # the torso origin sits at z = 0
    names = [m.joint(j).name for j in range(m.njnt)]
    assert sorted(names) == sorted(model_json["joint_order"])
    for j, name in enumerate(names):
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        assert m.jnt_range[j] == pytest.approx(urdf.limits(name), abs=1e-6)
    for b in range(1, m.nbody):
        assert m.body_mass[b] == pytest.approx(urdf.mass(m.body(b).name))

    # floating copy (the simulator's view): same mass, no self-contact in the standby pose
    spec = mujoco.MjSpec.from_file(str(URDF))
    spec.worldbody.first_body().add_freejoint()
    mf = spec.compile()
    df = mujoco.MjData(mf)
    assert float(mf.body_mass.sum()) == pytest.approx(TOTAL_MASS, rel=0.02)
    for name, q in model_json["standby_pose"].items():
        df.qpos[mf.jnt_qposadr[mf.joint(name).id]] = q
    mujoco.mj_forward(mf, df)
    assert df.ncon == 0, "self-contacts in the standby pose"
