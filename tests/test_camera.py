"""The video's camera: the follow camera keeps the kicking robot whole and large, is
deterministic, and ``fixed`` keeps the old whole-path framing."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from evohum.physics.geometry import box_world_vertices, check_boxes
from evohum.physics.motion import Motion, read_motion_csv
from evohum.viz.camera import Camera, follow_windows, view_basis
from evohum.viz.video import _Renderer, write_video
from evohum.viz.viewer import check_props

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("_evohum_test_viewer_fixture", Path(__file__).with_name("test_viewer.py"))
_tv = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tv)
RADIUS = 0.035
BALL = [{"kind": "ball", "prop": "ball", "radius": RADIUS}, {"kind": "prop_trace", "prop": "ball"}]


def kicked(duration: float = 3.0, rate: float = 50.0, distance: float = 3.0) -> tuple[Motion, list]:
    """The synthetic humanoid with a ball at its foot kicked ``distance`` m along +x
    between 0.5 s and 2 s."""
    m, boxes = _tv.stick_humanoid(duration=duration, rate=rate)
    s = np.clip((m.time - 0.5) / 1.5, 0, 1)
    pose = np.zeros((len(m.time), 1, 7))
    pose[:, 0, 0], pose[:, 0, 1], pose[:, 0, 2], pose[:, 0, 3] = 0.12 + distance * np.sqrt(s), -0.04, RADIUS, 1.0
    return Motion(time=m.time, joint_names=m.joint_names, q=m.q, points=m.points, link_names=m.link_names,
                  link_poses=m.link_poses, prop_names=["ball"], prop_poses=pose), boxes


def _renderer(m: Motion, boxes, props, camera, size=(400, 300)) -> tuple[_Renderer, np.ndarray]:
    boxes = check_boxes(boxes, "test")
    verts = box_world_vertices(m.link_poses, m.link_names, boxes)
    return _Renderer(m, verts, boxes, check_props(props), *size, None, Camera.of(camera)), verts


@pytest.fixture(scope="module")
def kick_example(tmp_path_factory) -> Motion:
    """The first 3 s of examples/kick-v1-ga.json, re-simulated, at 10 frames a second."""
    from evohum.run.replay import replay

    out = tmp_path_factory.mktemp("kick")
    replay(ROOT / "examples" / "kick-v1-ga.json", out, progress=False)
    m = read_motion_csv(out / "motion.csv").resample(10)
    keep = m.time <= 3.0 + 1e-9
    return Motion(time=m.time[keep], joint_names=m.joint_names, q=m.q[keep], points={k: v[keep] for k, v in m.points.items()},
                  link_names=m.link_names, link_poses=m.link_poses[keep], prop_names=m.prop_names,
                  prop_poses=m.prop_poses[keep])


def test_the_follow_camera_keeps_the_kicking_robot_whole_large_and_the_ball_s_first_metre_in_view(kick_example):
    from evohum.physics.model import load_model
    from evohum.tasks import get_task

    m, (width, height) = kick_example, (400, 300)
    r, verts = _renderer(m, load_model().boxes, get_task("kick")().props(), "auto", (width, height))
    assert r.windows is not None  # a scene with a ball: auto follows
    ball = m.prop_pose("ball")
    shares = []
    try:
        for k in range(m.n_frames):
            r.frame(k)
            px = r.pixels(verts[k].reshape(-1, 3))
            assert px.min() >= 0 and px[:, 0].max() <= width and px[:, 1].max() <= height, (m.time[k], px.min(0), px.max(0))
            shares.append((px[:, 1].max() - px[:, 1].min()) / height)
            if ball[k, 0] - ball[0, 0] <= 0.9:  # the ball's first metre (from the robot's toes) is seen
                b = r.pixels(ball[k : k + 1, :3])[0]
                assert 0 <= b[0] <= width and 0 <= b[1] <= height, (m.time[k], b)
    finally:
        r.close()
    shares = np.array(shares)
    assert shares.min() >= 0.4, shares.round(2)  # the fixed framing of the whole path: about 0.17
    assert np.median(shares) >= 0.5, shares.round(2)
    # smooth: the robot's size on screen changes by less than 2 % of the frame a frame
    assert np.abs(np.diff(shares)).max() < 0.02, np.diff(shares).round(3)

    r, verts = _renderer(m, load_model().boxes, get_task("kick")().props(), "fixed", (width, height))
    try:
        r.frame(0)
        px = r.pixels(verts[0].reshape(-1, 3))
        assert (px[:, 1].max() - px[:, 1].min()) / height < 0.25  # what the issue saw: a sixth of the frame
    finally:
        r.close()


def test_the_follow_windows_hold_what_they_follow_at_every_frame_and_are_smooth():
    m, boxes = kicked()
    verts = box_world_vertices(m.link_poses, m.link_names, check_boxes(boxes, "t")).reshape(m.n_frames, -1, 3)
    ball = m.prop_pose("ball")[:, :3]
    cam = Camera(mode="follow")
    centre, half = follow_windows(verts, [(ball, RADIUS)], m.time, 4 / 3, cam, 17.0, 43.0)
    right, up, _ = view_basis(17.0, 43.0)
    seen = verts @ np.stack([right, up], axis=1)
    inner = 1 - 2 * cam.margin
    assert np.all(np.abs(seen[..., 0] - centre[:, :1]) <= half[:, None] * 4 / 3 * inner + 1e-9)
    assert np.all(np.abs(seen[..., 1] - centre[:, 1:]) <= half[:, None] * inner + 1e-9)
    # deterministic, and no jumps: the window moves and grows by at most a few cm a frame (50 frames a second)
    again = follow_windows(verts, [(ball, RADIUS)], m.time, 4 / 3, cam, 17.0, 43.0)
    np.testing.assert_array_equal(again[0], centre)
    np.testing.assert_array_equal(again[1], half)
    assert np.abs(np.diff(half)).max() < 0.03 and np.linalg.norm(np.diff(centre, axis=0), axis=1).max() < 0.05
    # the ball is followed while near (its first metre), then left: the window is back on the robot at the end
    b = ball @ np.stack([right, up], axis=1)
    near = ball[:, 0] - ball[0, 0] <= 0.9
    assert near.sum() > 10 and (~near).sum() > 10
    assert np.all(np.abs(b[near, 0] - centre[near, 0]) <= half[near] * 4 / 3 * inner)
    assert np.all(np.abs(b[near, 1] - centre[near, 1]) <= half[near] * inner)
    mid = 0.5 * (seen.min(axis=1) + seen.max(axis=1))
    assert np.linalg.norm(centre[-1] - mid[-1]) < 0.01 < np.linalg.norm(centre - mid, axis=1).max()


def test_a_video_is_the_same_twice_and_fixed_is_the_old_whole_path_framing(tmp_path):
    m, boxes = kicked(duration=2.0, rate=25.0)
    a = write_video(tmp_path / "a.gif", m, boxes, BALL, fps=5, size=(200, 150), progress=False)
    b = write_video(tmp_path / "b.gif", m, boxes, BALL, fps=5, size=(200, 150), progress=False, camera="follow")
    assert a == b and (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
    fixed = write_video(tmp_path / "f.gif", m, boxes, BALL, fps=5, size=(200, 150), progress=False, camera="fixed")
    assert fixed == a and (tmp_path / "f.gif").read_bytes() != (tmp_path / "a.gif").read_bytes()

    # fixed: the limits of before the camera, the same at every frame
    r, verts = _renderer(m.resample(5), boxes, BALL, "fixed", (200, 150))
    try:
        assert r.windows is None
        pts = verts.reshape(-1, 3)
        rlo, rhi = pts.min(axis=0), pts.max(axis=0)
        xyz = np.clip(m.resample(5).prop_pose("ball")[:, :3], rlo - 3.0, rhi + 3.0)
        allp = np.concatenate([pts, xyz - RADIUS, xyz + RADIUS, xyz])
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        centre = (lo + hi) / 2
        half = max(float(np.max(hi[:2] - lo[:2])) / 2, 0.15) + 0.12
        for k in (0, r.m.n_frames - 1):
            r.frame(k)
            np.testing.assert_allclose(r.ax.get_xlim(), (centre[0] - half, centre[0] + half), rtol=0, atol=1e-12)
            np.testing.assert_allclose(r.ax.get_ylim(), (centre[1] - half, centre[1] + half), rtol=0, atol=1e-12)
            np.testing.assert_allclose(r.ax.get_zlim(), (0.0, max(float(hi[2]) + 0.04, 0.2)), rtol=0, atol=1e-12)
    finally:
        r.close()

    # without a ball or a block, auto keeps the fixed framing
    plain, boxes = _tv.stick_humanoid(duration=1.0)
    write_video(tmp_path / "p.gif", plain, boxes, [], fps=5, size=(200, 150), progress=False)
    write_video(tmp_path / "q.gif", plain, boxes, [], fps=5, size=(200, 150), progress=False, camera="fixed")
    assert (tmp_path / "p.gif").read_bytes() == (tmp_path / "q.gif").read_bytes()


def test_camera_arguments_are_checked():
    assert Camera.of(None) == Camera() and Camera.of("fixed").mode == "fixed"
    with pytest.raises(ValueError, match="camera must be one of auto, follow, fixed, got 'orbit'"):
        Camera.of("orbit")
    for bad in ({"fill": 0.0}, {"fill": 1.5}, {"margin": 0.5}, {"reach": -1.0}, {"smooth": float("nan")}):
        with pytest.raises(ValueError, match="camera "):
            Camera(**bad)
    with pytest.raises(TypeError, match="camera must be a Camera"):
        Camera.of(3)
    m, boxes = kicked(duration=0.4)
    with pytest.raises(ValueError, match="camera must be one of"):
        write_video(Path("/nonexistent/x.gif"), m, boxes, BALL, progress=False, camera="zoom")
