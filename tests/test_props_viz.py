"""Props (a ball) are seen, not only scored: in motion.csv, the filmstrip, replay.html and
the video. The motions are synthetic (test_viewer.py's stick humanoid) with a ball that
rolls forward in front of it; the physics core is not needed."""

from __future__ import annotations

import base64
import importlib.util
import json
import re
from pathlib import Path

import numpy as np
import pytest

from evohum.physics.motion import Motion, read_motion_csv, write_motion_csv
from evohum.viz.viewer import BALL_COLOR, check_prop_refs, check_props, write_replay_html

_spec = importlib.util.spec_from_file_location(
    "_evohum_test_viewer_fixture", Path(__file__).with_name("test_viewer.py"))
_tv = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tv)
stick_humanoid = _tv.stick_humanoid

RADIUS = 0.0335
BALL_PROPS = [{"kind": "ball", "prop": "ball", "radius": RADIUS}, {"kind": "prop_trace", "prop": "ball"}]


def rolling_ball(time: np.ndarray, x0: float = 0.15, x1: float = 0.55) -> np.ndarray:
    """``(F, 1, 7)``: a ball resting at ``x0`` until a third of the way, then rolling
    (without slipping, about +y) to ``x1`` by the end."""
    s = np.clip((time - time[-1] / 3) / (time[-1] * 2 / 3), 0, 1)
    x = x0 + (x1 - x0) * s
    angle = (x - x0) / RADIUS
    pose = np.zeros((len(time), 1, 7))
    pose[:, 0, 0], pose[:, 0, 1], pose[:, 0, 2] = x, -0.04, RADIUS
    pose[:, 0, 3], pose[:, 0, 5] = np.cos(angle / 2), np.sin(angle / 2)
    return pose


def kick_motion(duration: float = 2.0, rate: float = 100.0):
    """(Motion with a prop "ball", boxes)."""
    m, boxes = stick_humanoid(duration=duration, rate=rate)
    m = Motion(time=m.time, joint_names=m.joint_names, q=m.q, points=m.points, link_names=m.link_names,
               link_poses=m.link_poses, prop_names=["ball"], prop_poses=rolling_ball(m.time))
    return m, boxes


def _embedded(text: str) -> dict:
    found = re.search(r'<script type="application/json" id="evohum-data">(.*?)</script>', text, re.S)
    return json.loads(found.group(1).replace("<\\/", "</"))


def _decode_vec3(enc: dict) -> np.ndarray:
    q = np.frombuffer(base64.b64decode(enc["b64"]), "<i2").reshape(-1, 3).astype(float)
    return np.asarray(enc["lo"]) + (q + 32767) * np.asarray(enc["scale"])


def _ball_pixels(img: np.ndarray) -> np.ndarray:
    """Where an RGB image ``(H, W, 3)`` uint8 shows the ball's yellow-green (lit or in
    shade): red and green well above blue, green at least red. Neither robot colour
    (blue, orange), nor the floor, the bar or the green target point passes."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (g > 90) & (r > 0.55 * g) & (g >= r - 10) & (b < 0.45 * g)


# ---------------------------------------------------------------------------------
# motion.csv
# ---------------------------------------------------------------------------------
def test_motion_csv_round_trip_with_a_prop(tmp_path):
    m, _ = kick_motion(duration=0.5)
    p = write_motion_csv(tmp_path / "motion.csv", m)
    header = p.read_text().splitlines()[0].split(",")
    assert header[-14:-7] == [f"left_hand_link_{s}" for s in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    assert header[-7:] == [f"prop:ball_{s}" for s in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    r = read_motion_csv(p)
    assert r.prop_names == ["ball"] and r.link_names == m.link_names and list(r.points) == list(m.points)
    np.testing.assert_array_equal(r.prop_poses, m.prop_poses)
    np.testing.assert_array_equal(r.link_poses, m.link_poses)
    np.testing.assert_array_equal(r.prop_pose("ball"), m.prop_poses[:, 0])
    assert write_motion_csv(tmp_path / "again.csv", r).read_bytes() == p.read_bytes()
    # resampling carries the props, quaternions kept unit
    s = r.resample(20)
    assert s.prop_names == ["ball"] and s.prop_poses.shape == (s.n_frames, 1, 7)
    np.testing.assert_allclose(np.linalg.norm(s.prop_poses[:, 0, 3:], axis=1), 1, atol=1e-12)
    np.testing.assert_allclose(s.prop_poses[-1], m.prop_poses[-1], atol=1e-12)
    with pytest.raises(KeyError, match="no prop 'cube'.*ball"):
        r.prop_pose("cube")


def test_a_motion_without_props_writes_the_same_file_as_before(tmp_path):
    m = Motion(time=[0.0, 0.5], joint_names=["knee"], q=[[0.0], [0.25]],
               points={"waist": [[0.0, 0.0, 0.2], [0.1, 0.0, 0.2]]},
               link_names=["body"], link_poses=[[[0, 0, 0.25, 1, 0, 0, 0]], [[0.1, 0, 0.25, 1, 0, 0, 0]]])
    p = write_motion_csv(tmp_path / "motion.csv", m)
    assert p.read_text() == (
        "time,q_knee,waist_x,waist_y,waist_z,body_x,body_y,body_z,body_qw,body_qx,body_qy,body_qz\n"
        "0.0,0.0,0.0,0.0,0.2,0.0,0.0,0.25,1.0,0.0,0.0,0.0\n"
        "0.5,0.25,0.1,0.0,0.2,0.1,0.0,0.25,1.0,0.0,0.0,0.0\n")
    r = read_motion_csv(p)
    assert r.prop_names == [] and r.prop_poses.shape == (2, 0, 7)
    assert write_motion_csv(tmp_path / "again.csv", r).read_bytes() == p.read_bytes()
    big, _ = stick_humanoid(duration=0.2)
    text = write_motion_csv(tmp_path / "big.csv", big).read_text()
    assert "prop:" not in text and len(text.splitlines()[0].split(",")) == 177


def test_motion_refuses_names_that_would_read_back_as_a_prop():
    t, q = [0.0, 0.1], [[0.0], [0.0]]
    with pytest.raises(ValueError, match="point name 'prop:ball' starts with 'prop:'"):
        Motion(time=t, joint_names=["a"], q=q, points={"prop:ball": np.zeros((2, 3))})
    with pytest.raises(ValueError, match="link name 'prop:x' starts with 'prop:'"):
        Motion(time=t, joint_names=["a"], q=q, link_names=["prop:x"])
    with pytest.raises(ValueError, match=r"prop_poses must have shape \(F, K, 7\) = \(2, 1, 7\)"):
        Motion(time=t, joint_names=["a"], q=q, prop_names=["ball"], prop_poses=np.zeros((2, 2, 7)))
    with pytest.raises(ValueError, match="duplicate prop_names"):
        Motion(time=t, joint_names=["a"], q=q, prop_names=["ball", "ball"])
    bad = np.zeros((2, 1, 7))
    bad[1, 0, 0] = np.inf
    with pytest.raises(ValueError, match="prop_poses has non-finite values"):
        Motion(time=t, joint_names=["a"], q=q, prop_names=["ball"], prop_poses=bad)


PROP_CASES = {
    "prop group cut": (lambda h, rows: (h.rsplit(",", 2)[0], [r.rsplit(",", 2)[0] for r in rows]),
                       r"line 1: missing column 'prop:ball_qy' after column \d+ 'prop:ball_qx' \(header truncated"),
    "prop suffix": (lambda h, rows: (h.replace("prop:ball_qw", "prop:ball_w"), rows),
                    r"bad column \d+ 'prop:ball_w': expected 'prop:ball_qw' in the prop group 'ball'"),
    "prop without name": (lambda h, rows: (h.replace("prop:ball_", "prop:_"), rows),
                          r"bad column \d+ 'prop:_x': expected 'prop:<name>_x' starting a prop group"),
    "prop not starting with _x": (lambda h, rows: (h.replace("prop:ball_x", "prop:ball_a"), rows),
                                  r"bad column \d+ 'prop:ball_a': expected 'prop:<name>_x'"),
    "link after the props": (lambda h, rows: (h + ",tail_x,tail_y,tail_z",
                                              [r + ",0.0,0.0,0.0" for r in rows]),
                             r"bad column \d+ 'tail_x': expected 'prop:<name>_x' \(the props' columns come last"),
    "a prop's non-finite value": (lambda h, rows: (h, rows[:1] + [rows[1].rsplit(",", 5)[0] + ",inf,1,0,0,0"]
                                                   + rows[2:]),
                                  r"line 3, column 'prop:ball_z': non-finite value 'inf'"),
    "a prop's row cut": (lambda h, rows: (h, rows[:-1] + [rows[-1].rsplit(",", 3)[0]]),
                         r"line 7: expected \d+ values, got \d+ \(truncated row\?\)"),
}


@pytest.mark.parametrize("case", list(PROP_CASES))
def test_read_motion_csv_refuses_broken_prop_columns_clearly(tmp_path, case):
    m, _ = kick_motion(duration=0.05)  # 6 rows
    p = write_motion_csv(tmp_path / "motion.csv", m)
    lines = p.read_text().splitlines()
    header, rows = PROP_CASES[case][0](lines[0], lines[1:])
    p.write_text("\n".join([header] + rows) + "\n")
    with pytest.raises(ValueError) as e:
        read_motion_csv(p)
    msg = str(e.value)
    assert msg.startswith(str(p)), msg
    assert re.search(PROP_CASES[case][1], msg), msg


# ---------------------------------------------------------------------------------
# replay.html
# ---------------------------------------------------------------------------------
def test_the_replay_page_carries_the_ball_and_its_recorded_poses(tmp_path):
    m, boxes = kick_motion(duration=2.0)
    page = write_replay_html(tmp_path / "replay.html", [("GA", m)], boxes, BALL_PROPS + _tv.PROPS[:1], fps=50)
    data = _embedded(page.read_text(encoding="utf-8"))
    ball, trace = data["props"][0], data["props"][1]
    assert ball == {"kind": "ball", "prop": "ball", "name": "ball", "color": BALL_COLOR, "radius": RADIUS}
    assert trace["kind"] == "prop_trace" and trace["prop"] == "ball"
    tr = data["tracks"][0]
    assert tr["prop_names"] == ["ball"]
    ref = m.resample(50)
    pos = _decode_vec3(tr["prop_pos"]).reshape(tr["n"], 1, 3)
    np.testing.assert_allclose(pos, ref.prop_poses[:, :, :3], atol=2e-5)
    quat = np.frombuffer(base64.b64decode(tr["prop_quat"]), "<i2").reshape(tr["n"], 1, 4) / 32767
    np.testing.assert_allclose(np.abs(np.sum(quat * ref.prop_poses[:, :, 3:], axis=-1)), 1, atol=1e-4)
    assert pos[-1, 0, 0] > pos[0, 0, 0] + 0.3  # it rolled forward
    # the floor reaches where it rolled
    f = data["floor"]
    assert f["cx"] + f["size"] / 2 > 0.55 + RADIUS
    # a page without balls carries no prop poses
    plain = _embedded(write_replay_html(tmp_path / "plain.html", [("GA", m)], boxes, _tv.PROPS)
                      .read_text(encoding="utf-8"))
    assert plain["tracks"][0]["prop_names"] == [] and plain["tracks"][0]["prop_pos"]["b64"] == ""


def test_ball_and_prop_trace_keys_are_checked_like_the_other_kinds(tmp_path):
    with pytest.raises(ValueError, match=r"prop 0 \(ball\): unknown key 'raduis'; did you mean 'radius'\?"):
        check_props([{"kind": "ball", "prop": "ball", "raduis": 0.03}])
    with pytest.raises(ValueError, match=r"prop 1 \(prop_trace\): unknown key 'porp'; did you mean 'prop'\?"):
        check_props([BALL_PROPS[0], {"kind": "prop_trace", "porp": "ball"}])
    with pytest.raises(ValueError, match=r"prop 0 \(ball\): missing 'radius'"):
        check_props([{"kind": "ball", "prop": "ball"}])
    with pytest.raises(ValueError, match="radius must be positive"):
        check_props([{"kind": "ball", "prop": "ball", "radius": 0}])
    with pytest.raises(ValueError, match="'prop' must name one of the scene's props"):
        check_props([{"kind": "ball", "radius": 0.03}])
    with pytest.raises(ValueError, match=r"color must look like '#rrggbb'"):
        check_props([{"kind": "prop_trace", "prop": "ball", "color": "yellow"}])
    with pytest.raises(ValueError, match=r"unknown kind 'bal' \(did you mean 'ball'\?\)"):
        check_props([{"kind": "bal"}])
    # a ball the motion has no pose for
    plain, boxes = stick_humanoid(duration=0.5)
    with pytest.raises(ValueError, match=r"track 'GA': a ball of prop 'ball', but the motion has no props"):
        write_replay_html(tmp_path / "a.html", [("GA", plain)], boxes, BALL_PROPS)
    m, _ = kick_motion(duration=0.5)
    with pytest.raises(ValueError, match=r"the path of prop 'cube', but the motion has only \['ball'\]"):
        write_replay_html(tmp_path / "a.html", [("GA", m)], boxes, [{"kind": "prop_trace", "prop": "cube"}])
    assert not (tmp_path / "a.html").exists()


def test_kick_v1_s_props_are_accepted():
    from evohum.tasks import get_task

    props = check_props(get_task("kick")().props())
    assert [p["kind"] for p in props] == ["ball", "prop_trace"]
    assert props[0]["radius"] == pytest.approx(RADIUS)


# ---------------------------------------------------------------------------------
# filmstrip.png
# ---------------------------------------------------------------------------------
def test_the_filmstrip_draws_the_ball_at_each_snapshot(tmp_path, monkeypatch):
    from PIL import Image

    from evohum.viz import plots

    m, boxes = kick_motion(duration=2.0)
    times = [0.0, 1.0, 2.0]
    drawn = []
    real = plots.ball_faces

    def spy(pose, radius, rgb):
        drawn.append((np.array(pose), radius))
        return real(pose, radius, rgb)

    monkeypatch.setattr(plots, "ball_faces", spy)
    with_ball = plots.plot_filmstrip([("ga", m)], boxes, tmp_path / "ball.png", times=times, props=BALL_PROPS)
    frames = [int(np.argmin(np.abs(m.time - t))) for t in times]
    assert len(drawn) == 3
    for (pose, radius), k in zip(drawn, frames):
        np.testing.assert_array_equal(pose, m.prop_poses[k, 0])
        assert radius == RADIUS
    without = plots.plot_filmstrip([("ga", m)], boxes, tmp_path / "plain.png", times=times, props=[])
    img = np.asarray(Image.open(with_ball).convert("RGB"))
    plain = np.asarray(Image.open(without).convert("RGB"))
    yellow = _ball_pixels(img)
    assert _ball_pixels(plain).sum() == 0
    assert yellow.sum() > 3 * 30, yellow.sum()  # a ball of some pixels in every panel
    # in every third of the strip (a panel each), further right of the robot as it rolls
    # (the camera looks from the robot's right side: +x is to the right; each panel is
    # framed on the robot and the ball near it, so the ball moves away from the robot)
    r, g, b = (img[..., i].astype(int) for i in range(3))
    blue = (b > r + 60) & (b > g + 20)  # the GA's robot
    thirds = np.array_split(np.arange(img.shape[1]), 3)
    cols = [np.nonzero(yellow[:, c].any(axis=0))[0] for c in thirds]
    robot = [np.nonzero(blue[:, c].any(axis=0))[0] for c in thirds]
    assert all(len(c) for c in cols) and all(len(c) for c in robot)
    right_edge = [(c.max() - np.median(rb)) / len(t) for c, rb, t in zip(cols, robot, thirds)]
    assert right_edge[2] > max(right_edge[:2]) + 0.08, right_edge


# ---------------------------------------------------------------------------------
# the video
# ---------------------------------------------------------------------------------
def test_the_video_draws_the_ball_where_it_rolls(tmp_path):
    import imageio.v3 as iio

    from evohum.viz.video import write_video

    m, boxes = kick_motion(duration=2.0)
    n = write_video(tmp_path / "ball.gif", m, boxes, BALL_PROPS, fps=5, size=(320, 240), progress=False)
    frames = iio.imread(tmp_path / "ball.gif", index=None, plugin="pillow")[..., :3]
    assert frames.shape[0] == n == 11
    plain = iio.imread(_plain_video(tmp_path, m, boxes), index=None, plugin="pillow")[..., :3]
    assert _ball_pixels(plain).sum() == 0
    first, last = _ball_pixels(frames[0]), _ball_pixels(frames[-1])
    assert first.sum() > 40 and last.sum() > 40, (first.sum(), last.sum())
    # it moved (+x points to the lower left from the video's front-left camera)
    c0 = np.argwhere(first).mean(axis=0)
    c1 = np.argwhere(last).mean(axis=0)
    assert np.hypot(*(c1 - c0)) > 20, (c0, c1)
    with pytest.raises(ValueError, match="a ball of prop 'ball', but the motion has no props"):
        write_video(tmp_path / "x.gif", stick_humanoid(duration=0.2)[0], boxes, BALL_PROPS, progress=False)


def _plain_video(tmp_path, m, boxes) -> Path:
    from evohum.viz.video import write_video

    write_video(tmp_path / "plain.gif", m, boxes, [], fps=5, size=(320, 240), progress=False)
    return tmp_path / "plain.gif"


# ---------------------------------------------------------------------------------
# a box prop ("block")
# ---------------------------------------------------------------------------------
CRATE = (0.08, 0.06, 0.05)  # m, full extents
BLOCK_PROPS = [{"kind": "block", "prop": "crate", "size": list(CRATE)}, {"kind": "prop_trace", "prop": "crate"}]


def sliding_crate(time: np.ndarray, x0: float = 0.15, x1: float = 0.55) -> np.ndarray:
    """``(F, 1, 7)``: a crate resting on the floor at ``x0``, then sliding (turning a
    quarter about z) to ``x1``."""
    s = np.clip((time - time[-1] / 3) / (time[-1] * 2 / 3), 0, 1)
    pose = np.zeros((len(time), 1, 7))
    pose[:, 0, 0], pose[:, 0, 1], pose[:, 0, 2] = x0 + (x1 - x0) * s, -0.04, CRATE[2] / 2
    yaw = 0.5 * np.pi * s
    pose[:, 0, 3], pose[:, 0, 6] = np.cos(yaw / 2), np.sin(yaw / 2)
    return pose


def crate_motion(duration: float = 2.0):
    m, boxes = stick_humanoid(duration=duration)
    m = Motion(time=m.time, joint_names=m.joint_names, q=m.q, points=m.points, link_names=m.link_names,
               link_poses=m.link_poses, prop_names=["crate"], prop_poses=sliding_crate(m.time))
    return m, boxes


def _crate_pixels(img: np.ndarray) -> np.ndarray:
    """Where an RGB image shows the crate's tan (lit or in shade): red ahead of green
    ahead of blue in its ratios; not the filmstrip robots' blue or orange, the ball or the
    floor (the video's tan-brown robot passes)."""
    r, g, b = (img[..., i].astype(float) for i in range(3))
    return (r - b > 25) & (g > 0.74 * r) & (g < 0.92 * r) & (b > 0.42 * r) & (b < 0.78 * r)


def test_block_keys_are_checked_and_a_task_s_box_prop_is_drawn_as_a_block():
    from evohum.physics.spec import Prop
    from evohum.tasks import get_task
    from evohum.viz.viewer import BLOCK_COLOR

    block = check_props(BLOCK_PROPS)[0]
    assert block == {"kind": "block", "prop": "crate", "name": "crate", "color": BLOCK_COLOR, "size": list(CRATE)}
    with pytest.raises(ValueError, match=r"prop 0 \(block\): unknown key 'szie'; did you mean 'size'\?"):
        check_props([{"kind": "block", "prop": "crate", "szie": [0.1, 0.1, 0.1]}])
    with pytest.raises(ValueError, match=r"prop 0 \(block\): missing 'size'"):
        check_props([{"kind": "block", "prop": "crate"}])
    for bad in ([0.1, 0.1], [0.1, 0.0, 0.1], [0.1, float("nan"), 0.1], "big", "123", 0.1):
        with pytest.raises(ValueError, match=r"'size' must be 3"):
            check_props([{"kind": "block", "prop": "crate", "size": bad}])
    plain, _ = stick_humanoid(duration=0.2)
    with pytest.raises(ValueError, match=r"a block of prop 'crate', but the motion has no props"):
        check_prop_refs(check_props(BLOCK_PROPS), plain)

    # a task's scene props are drawn by default: a sphere as a ball, a box as a block
    kick = get_task("kick")()
    crate = Prop(name="crate", shape="box", size=CRATE, mass=0.2, position=(0.3, 0.0, CRATE[2] / 2))

    class WithCrate(type(kick)):
        def scene_props(self):
            return (*super().scene_props(), crate)

    drawn = check_props(WithCrate().props())
    assert [(p["kind"], p["prop"]) for p in drawn] == [("ball", "ball"), ("prop_trace", "ball"),
                                                        ("block", "crate"), ("prop_trace", "crate")]
    assert drawn[2]["size"] == list(CRATE)


def test_the_replay_page_carries_the_block_and_its_poses(tmp_path):
    m, boxes = crate_motion()
    data = _embedded(write_replay_html(tmp_path / "replay.html", [("GA", m)], boxes, BLOCK_PROPS, fps=50)
                     .read_text(encoding="utf-8"))
    assert data["props"][0]["kind"] == "block" and data["props"][0]["size"] == list(CRATE)
    tr = data["tracks"][0]
    assert tr["prop_names"] == ["crate"]
    pos = _decode_vec3(tr["prop_pos"]).reshape(tr["n"], 1, 3)
    np.testing.assert_allclose(pos, m.resample(50).prop_poses[:, :, :3], atol=2e-5)
    js = (Path(__file__).parents[1] / "python/evohum/viz/assets/replay.js").read_text(encoding="utf-8")
    assert 'p.kind === "block"' in js and "BoxGeometry(p.size[0], p.size[1], p.size[2])" in js


def test_the_filmstrip_and_the_video_draw_the_block_where_it_slides(tmp_path):
    import imageio.v3 as iio
    from PIL import Image

    from evohum.viz import plots
    from evohum.viz.video import block_faces, write_video

    # its faces: six quads around its centre, at its extents, turned with it
    pose = sliding_crate(np.array([0.0, 1.0, 2.0]))[-1, 0]
    quads, nrm, _ = block_faces(pose, CRATE, np.ones(3))
    local = (quads.reshape(-1, 3) - pose[:3]) @ evohum_rot(pose).T.T
    np.testing.assert_allclose(np.abs(local).max(axis=0), np.array(CRATE) / 2, atol=1e-12)
    np.testing.assert_allclose(np.einsum("fj,fj->f", quads.mean(axis=1) - pose[:3], nrm) > 0, True)

    m, boxes = crate_motion()
    strip = plots.plot_filmstrip([("ga", m)], boxes, tmp_path / "crate.png", times=[0.0, 1.0, 2.0], props=BLOCK_PROPS)
    plain = plots.plot_filmstrip([("ga", m)], boxes, tmp_path / "plain.png", times=[0.0, 1.0, 2.0], props=[])
    tan = _crate_pixels(np.asarray(Image.open(strip).convert("RGB")))
    assert _crate_pixels(np.asarray(Image.open(plain).convert("RGB"))).sum() == 0
    thirds = np.array_split(np.arange(tan.shape[1]), 3)
    assert all(tan[:, c].sum() > 30 for c in thirds), [int(tan[:, c].sum()) for c in thirds]

    # the fixed camera: a follow camera would keep the crate near the same pixels as it slides
    n = write_video(tmp_path / "crate.gif", m, boxes, BLOCK_PROPS, fps=5, size=(320, 240), progress=False,
                    camera="fixed")
    frames = iio.imread(tmp_path / "crate.gif", index=None, plugin="pillow")[..., :3]
    assert frames.shape[0] == n
    # the video's robot is a tan-brown too: the crate is what differs from the same video without it
    plain = iio.imread(_plain_video(tmp_path, m, boxes), index=None, plugin="pillow")[..., :3]
    first, last = (_crate_pixels(frames[k]) & np.any(frames[k] != plain[k], axis=-1) for k in (0, -1))
    assert first.sum() > 40 and last.sum() > 40, (first.sum(), last.sum())
    assert np.hypot(*(np.argwhere(last).mean(axis=0) - np.argwhere(first).mean(axis=0))) > 20


def evohum_rot(pose: np.ndarray) -> np.ndarray:
    from evohum.physics.geometry import quat_to_matrix

    return quat_to_matrix(np.asarray(pose[3:7], float))
