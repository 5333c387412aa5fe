"""replay.html: written, self-contained, small, and really drawn in a browser.

The physics core is not needed: the motions are synthetic (a 21-box stick humanoid that
raises its right arm and leans its torso forward over the episode).

The ``browser`` tests drive Debian's headless Chromium (``chromium`` +
``chromium-driver``) with Selenium. Where they cannot run, they skip with the reason,
except when ``CI=true``, where that is a failure.
"""

from __future__ import annotations

import base64
import io
import math
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from evohum.physics.geometry import Box, quat_to_matrix
from evohum.physics.motion import Motion, read_motion_csv, sample_times, write_motion_csv
from evohum.viz.viewer import check_props, three_js_source, write_replay_html

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_viewer")

JOINTS = [
    f"{side}_{j}"
    for side in ("right", "left")
    for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll",
              "shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow")
]

# ---------------------------------------------------------------------------------
# a synthetic stick humanoid (HOAP-1-like proportions, ~0.48 m tall)
# ---------------------------------------------------------------------------------
Y = (0.0, 1.0, 0.0)
X = (1.0, 0.0, 0.0)
Z = (0.0, 0.0, 1.0)


def _links():
    """(name, parent, offset in parent frame, joint axis, box size, box centre)."""
    L = []
    L.append(("body_link", None, (0, 0, 0.25), None, (0.09, 0.13, 0.05), (0, 0, 0)))
    L.append(("chest_link", "body_link", (0, 0, 0.03), Y, (0.08, 0.14, 0.12), (0, 0, 0.06)))
    L.append(("head_link", "chest_link", (0, 0, 0.12), Z, (0.06, 0.06, 0.06), (0, 0, 0.035)))
    for side, s in (("right", -1), ("left", 1)):
        L.append((f"{side}_hip_yaw_link", "body_link", (0, s * 0.04, -0.03), Z,
                  (0.03, 0.03, 0.02), (0, 0, 0)))
        L.append((f"{side}_hip_roll_link", f"{side}_hip_yaw_link", (0, 0, -0.01), X,
                  (0.025, 0.025, 0.02), (0, 0, 0)))
        L.append((f"{side}_thigh_link", f"{side}_hip_roll_link", (0, 0, -0.01), Y,
                  (0.04, 0.04, 0.09), (0, 0, -0.045)))
        L.append((f"{side}_shin_link", f"{side}_thigh_link", (0, 0, -0.09), Y,
                  (0.04, 0.04, 0.09), (0, 0, -0.045)))
        L.append((f"{side}_foot_link", f"{side}_shin_link", (0, 0, -0.09), Y,
                  (0.10, 0.05, 0.02), (0.015, 0, -0.01)))
        L.append((f"{side}_shoulder_link", "chest_link", (0, s * 0.085, 0.10), Y,
                  (0.03, 0.03, 0.03), (0, 0, 0)))
        L.append((f"{side}_upper_arm_link", f"{side}_shoulder_link", (0, s * 0.01, 0), X,
                  (0.03, 0.03, 0.08), (0, 0, -0.04)))
        L.append((f"{side}_forearm_link", f"{side}_upper_arm_link", (0, 0, -0.08), Y,
                  (0.028, 0.028, 0.07), (0, 0, -0.035)))
        L.append((f"{side}_hand_link", f"{side}_forearm_link", (0, 0, -0.07), Y,
                  (0.02, 0.035, 0.03), (0, 0, -0.015)))
    return L


def _axis_quat(axis, angle):
    a = np.asarray(axis, float)
    angle = np.asarray(angle, float)
    return np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * a], axis=1)


def _qmul(a, b):
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)


def stick_humanoid(duration=4.0, rate=100.0, x_drift=0.10, phase=1.0):
    """(Motion, boxes): 21 links; the right arm rises to overhead, the torso leans
    forward, the knees bend a little and the body drifts forward by ``x_drift``."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    s = np.clip(t / duration, 0, 1) * phase
    s = s * s * (3 - 2 * s)  # smoothstep 0 -> 1
    angles = {
        "chest_link": 0.6 * s,
        "right_shoulder_link": -2.6 * s,  # pitch about +y: negative swings the arm forward/up
        "left_shoulder_link": 0.3 * np.sin(2 * np.pi * t / duration),
        "right_forearm_link": -0.4 * s,
        "right_thigh_link": -0.35 * s,
        "left_thigh_link": -0.35 * s,
        "right_shin_link": 0.7 * s,
        "left_shin_link": 0.7 * s,
        "right_foot_link": -0.35 * s,
        "left_foot_link": -0.35 * s,
    }
    links = _links()
    n = len(t)
    pose = {}
    for name, parent, off, axis, _size, _c in links:
        if parent is None:
            pos = np.tile(np.asarray(off, float), (n, 1))
            pos[:, 0] += x_drift * s
            pos[:, 2] -= 0.02 * s  # knees bend: the body sinks
            quat = np.tile([1.0, 0, 0, 0], (n, 1))
        else:
            ppos, pq = pose[parent]
            rot = quat_to_matrix(pq)
            pos = ppos + np.einsum("fij,j->fi", rot, np.asarray(off, float))
            ang = angles.get(name, np.zeros(n))
            quat = _qmul(pq, _axis_quat(axis, ang)) if axis is not None else pq
        pose[name] = (pos, quat)
    names = [l[0] for l in links]
    poses = np.stack([np.concatenate(pose[nm], axis=1) for nm in names], axis=1)

    def world(link, local):
        p, q = pose[link]
        return p + np.einsum("fij,j->fi", quat_to_matrix(q), np.asarray(local, float))

    points = {
        "waist": world("body_link", (0, 0, 0)),
        "chest": world("chest_link", (0, 0, 0.08)),
        "ankles": (world("right_foot_link", (0, 0, 0)) + world("left_foot_link", (0, 0, 0))) / 2,
    }
    q = np.zeros((n, 20))
    q[:, JOINTS.index("right_shoulder_pitch")] = -2.6 * s
    q[:, JOINTS.index("right_knee")] = 0.7 * s
    motion = Motion(time=t, joint_names=list(JOINTS), q=q, points=points,
                    link_names=names, link_poses=poses)
    boxes = [Box(link=nm, name=f"{nm}_box", size=size, xyz=c) for nm, _p, _o, _a, size, c in links]
    return motion, boxes


PROPS = [
    {"kind": "bar", "height": 0.30, "x": 0.20, "width": 0.6},
    {"kind": "point", "name": "target", "xyz": [0.35, 0.0, 0.05]},
    {"kind": "trace", "point": "waist"},
    {"kind": "trace", "point": "chest"},
    {"kind": "trace", "point": "ankles"},
]


# ---------------------------------------------------------------------------------
# plain tests
# ---------------------------------------------------------------------------------
def test_humanoid_fixture_has_21_links_and_moves():
    m, boxes = stick_humanoid()
    assert len(m.link_names) == 21 and len(boxes) == 21
    hand = m.link_pose("right_hand_link")[:, :3]
    assert hand[-1, 2] > hand[0, 2] + 0.1  # the arm went up
    assert m.link_poses[:, :, 2].min() > -1e-6  # nothing under the floor


def test_html_is_self_contained(tmp_path):
    m, boxes = stick_humanoid(duration=2.0)
    out = write_replay_html(tmp_path / "replay.html", [("GA", m)], boxes, PROPS, title="limbo <GA>")
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    # no external script, stylesheet, image or frame
    assert not re.search(r"""<(script|link|img|iframe)\b[^>]*\b(src|href)\s*=""", text, re.I)
    assert not re.search(r"""\b(src|href)\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert "@import" not in text
    assert "THREE" in text and "WebGLRenderer" in text
    assert "<title>limbo &lt;GA&gt;</title>" in text
    js, desc = three_js_source()
    assert desc.startswith("three.js r") and "MIT" in desc
    assert desc.replace("&", "&amp;") in text or desc in text
    assert not list(tmp_path.glob(".*tmp"))  # atomic write left no temp file


def test_html_size_bound_for_20s_two_tracks(tmp_path):
    m1, boxes = stick_humanoid(duration=20.0, rate=500.0)  # 10001 rows: more than the viewer needs
    m2, _ = stick_humanoid(duration=20.0, rate=500.0, x_drift=-0.05, phase=0.6)
    one = write_replay_html(tmp_path / "one.html", [("GA", m1)], boxes, PROPS, fps=50)
    two = write_replay_html(tmp_path / "two.html", [("GA", m1), ("hill climbing", m2)], boxes,
                            PROPS, fps=50)
    size1, size2 = one.stat().st_size, two.stat().st_size
    print(f"replay.html 20 s @ 50 fps, 21 links: 1 track {size1 / 1e6:.2f} MB, "
          f"2 tracks {size2 / 1e6:.2f} MB")
    assert size1 < 2.0e6
    assert size2 < 3.0e6
    # data round trip: decode the embedded track and compare with the resampled motion
    data = _embedded(two.read_text(encoding="utf-8"))
    assert data["n_frames"] == len(sample_times(0, 20, 50)) == 1001
    tr = data["tracks"][1]
    assert tr["label"] == "hill climbing"
    pos = _decode_vec3(tr["pos"]).reshape(tr["n"], len(data["links"]), 3)
    ref = m2.resample(50)
    idx = [ref.link_names.index(n) for n in data["links"]]
    np.testing.assert_allclose(pos, ref.link_poses[:, idx, :3], atol=2e-5)
    quat = np.frombuffer(base64.b64decode(tr["quat"]), "<i2").reshape(tr["n"], -1, 4) / 32767
    np.testing.assert_allclose(np.abs(np.sum(quat * ref.link_poses[:, idx, 3:], axis=-1)), 1, atol=1e-4)


def _embedded(text):
    import json

    m = re.search(r'<script type="application/json" id="evohum-data">(.*?)</script>', text, re.S)
    return json.loads(m.group(1).replace("<\\/", "</"))


def _decode_vec3(enc):
    q = np.frombuffer(base64.b64decode(enc["b64"]), "<i2").reshape(-1, 3).astype(float)
    return np.asarray(enc["lo"]) + (q + 32767) * np.asarray(enc["scale"])


def test_resample_grid_and_interpolation():
    m, _ = stick_humanoid(duration=2.0, rate=333.0)
    r = m.resample(50)
    assert r.n_frames == 101
    np.testing.assert_allclose(r.time, np.arange(101) / 50, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r.link_poses[:, :, 3:], axis=-1), 1, atol=1e-12)
    np.testing.assert_allclose(r.points["waist"][-1], m.points["waist"][-1], atol=1e-9)


def test_errors_name_the_problem(tmp_path):
    m, boxes = stick_humanoid(duration=1.0)
    with pytest.raises(ValueError, match="no pose for link.*'ghost'"):
        write_replay_html(tmp_path / "a.html", [("GA", m)], boxes + [Box("ghost", "g", (1, 1, 1))])
    with pytest.raises(ValueError, match="'hands'.*only"):
        write_replay_html(tmp_path / "a.html", [("GA", m)], boxes, [{"kind": "trace", "point": "hands"}])
    with pytest.raises(ValueError, match="did you mean 'height'"):
        check_props([{"kind": "bar", "heigth": 0.3}])
    with pytest.raises(ValueError, match="unknown kind"):
        check_props([{"kind": "ramp"}])
    with pytest.raises(ValueError, match="size must be positive"):
        Box("body", "b", (0.1, 0, 0.1))
    with pytest.raises(ValueError, match="no tracks"):
        write_replay_html(tmp_path / "a.html", [], boxes)
    assert not (tmp_path / "a.html").exists()


def test_motion_csv_round_trip(tmp_path):
    m, _ = stick_humanoid(duration=0.5)
    p = write_motion_csv(tmp_path / "run" / "motion.csv", m)
    header = p.read_text().splitlines()[0].split(",")
    assert header[0] == "time" and header[1] == "q_right_hip_yaw"
    assert header[21:24] == ["waist_x", "waist_y", "waist_z"]
    assert header[-7:] == [f"left_hand_link_{s}" for s in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    r = read_motion_csv(p)
    assert r.joint_names == m.joint_names and r.link_names == m.link_names
    assert list(r.points) == list(m.points)
    np.testing.assert_array_equal(r.time, m.time)
    np.testing.assert_array_equal(r.q, m.q)
    np.testing.assert_array_equal(r.link_poses, m.link_poses)
    for k in m.points:
        np.testing.assert_array_equal(r.points[k], m.points[k])


# ---------------------------------------------------------------------------------
# in a real browser
# ---------------------------------------------------------------------------------
def _unavailable(reason: str):
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"browser test cannot run in CI: {reason}")
    pytest.skip(reason)


def _find(*names):
    for n in names:
        p = shutil.which(n)
        if p:
            return p
    return None


@pytest.fixture(scope="module")
def browser():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _unavailable("selenium is not installed (pip install selenium)")
    chrome = _find("chromium", "chromium-browser", "google-chrome")
    driver_bin = _find("chromedriver")
    if chrome is None:
        _unavailable("no Chromium binary on PATH (apt-get install chromium)")
    if driver_bin is None:
        _unavailable("no chromedriver on PATH (apt-get install chromium-driver)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chrome
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
              "--window-size=1000,700", "--force-device-scale-factor=1",
              "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
              "--disable-background-networking", "--no-first-run", "--mute-audio"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    try:
        drv = webdriver.Chrome(service=Service(executable_path=driver_bin), options=opts)
    except Exception as e:  # noqa: BLE001 - any start failure is reported the same way
        _unavailable(f"headless Chromium ({chrome}) did not start: {type(e).__name__}: {e}")
    drv.set_page_load_timeout(60)
    drv.set_script_timeout(30)
    try:
        yield drv
    finally:
        drv.quit()


def _screenshot(drv, path: Path) -> np.ndarray:
    from PIL import Image

    png = drv.get_screenshot_as_png()
    path.write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _wait_render(drv, k=None):
    from selenium.webdriver.support.ui import WebDriverWait

    n0 = drv.execute_script("return evohum.renderCount()")
    if k is not None:
        drv.execute_script("evohum.setFrame(arguments[0])", k)
    else:
        drv.execute_script("evohum.setFrame(evohum.frame())")  # force a render
    WebDriverWait(drv, 20).until(lambda d: d.execute_script(
        "return evohum.renderCount() > arguments[0] && "
        "(arguments[1] === null || evohum.renderedFrame() === arguments[1])", n0, k))
    # one more animation frame so the compositor has the new canvas content
    drv.execute_async_script(
        "var done = arguments[arguments.length - 1];"
        "requestAnimationFrame(function () { requestAnimationFrame(done); });")


def _diff_count(a, b, region=None, thr=30):
    d = np.abs(a - b).sum(axis=2) > thr
    if region is not None:
        x0, y0, x1, y1 = region
        d = d[y0:y1, x0:x1]
    return int(d.sum())


def _region(box, shape, pad=4):
    h, w = shape[:2]
    return (max(0, int(math.floor(box["x0"])) - pad), max(0, int(math.floor(box["y0"])) - pad),
            min(w, int(math.ceil(box["x1"])) + pad), min(h, int(math.ceil(box["y1"])) + pad))


def _severe_logs(drv):
    return [e for e in drv.get_log("browser") if e.get("level") == "SEVERE"]


def _open(drv, path: Path):
    from selenium.webdriver.support.ui import WebDriverWait

    drv.get(path.resolve().as_uri())
    WebDriverWait(drv, 30).until(
        lambda d: d.execute_script("return !!(window.evohum && window.evohum.ready)"))
    drv.execute_script("evohum.pause()")


SHOTS = Path(os.environ.get("EVOHUM_SCREENSHOT_DIR", "")) if os.environ.get(
    "EVOHUM_SCREENSHOT_DIR") else None


@pytest.mark.browser
def test_replay_in_browser(browser, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    shots = SHOTS or tmp_path
    shots.mkdir(parents=True, exist_ok=True)
    m, boxes = stick_humanoid(duration=4.0)
    page = write_replay_html(tmp_path / "replay.html", [("GA", m)], boxes, PROPS, title="synthetic")
    drv = browser
    _open(drv, page)
    assert drv.execute_script("return evohum.nFrames") == 201
    assert drv.execute_script("return evohum.errors.length") == 0

    _wait_render(drv, 0)
    first = _screenshot(drv, shots / "replay_first.png")
    box0 = drv.execute_script("return evohum.robotScreenBox(0)")
    drv.execute_script("evohum.setRobotVisible(false)")
    _wait_render(drv)
    empty = _screenshot(drv, shots / "replay_empty.png")
    drv.execute_script("evohum.setRobotVisible(true)")

    # the robot is drawn: many pixels inside its projected box differ from the scene without it
    reg = _region(box0, first.shape)
    area = (reg[2] - reg[0]) * (reg[3] - reg[1])
    assert area > 2000, f"robot projects to a tiny region {reg}"
    drawn = _diff_count(first, empty, reg)
    assert drawn > 0.15 * area, f"only {drawn} of {area} px differ where the robot stands"
    # and not just a blank canvas: the background has colour variation (floor, grid)
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 50

    _wait_render(drv, 200)
    last = _screenshot(drv, shots / "replay_last.png")
    assert drv.execute_script("return document.getElementById('time').textContent").startswith("4.00 s")
    assert _diff_count(first, last) > 1500, "first and last frames look the same"

    # the slider moves the robot (keyboard on the focused slider, as a user would)
    slider = drv.find_element(By.ID, "slider")
    drv.execute_script("evohum.setFrame(0)")
    _wait_render(drv, 0)
    hand0 = drv.execute_script("return evohum.linkPosition(0, 'right_hand_link')")
    slider.send_keys(Keys.END)
    _wait_render(drv, None)
    assert drv.execute_script("return evohum.frame()") == 200
    assert int(slider.get_attribute("value")) == 200
    hand1 = drv.execute_script("return evohum.linkPosition(0, 'right_hand_link')")
    assert hand1[2] > hand0[2] + 0.1, (hand0, hand1)
    for _ in range(50):
        slider.send_keys(Keys.ARROW_LEFT)
    _wait_render(drv, None)
    assert drv.execute_script("return evohum.frame()") == 150
    mid = _screenshot(drv, shots / "replay_slider.png")
    assert _diff_count(mid, last) > 300

    # play advances time; speed control is there
    drv.execute_script("evohum.setSpeed(4); evohum.setFrame(0); evohum.play()")
    drv.execute_async_script("var d = arguments[arguments.length-1]; setTimeout(d, 600);")
    assert drv.execute_script("return evohum.frame()") > 20
    drv.execute_script("evohum.pause()")
    assert drv.find_element(By.ID, "play").text == "Play"

    errs = drv.execute_script("return evohum.errors")
    assert errs == [], errs
    severe = _severe_logs(drv)
    assert severe == [], severe


@pytest.mark.browser
def test_two_tracks_side_by_side_in_browser(browser, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    shots = SHOTS or tmp_path
    shots.mkdir(parents=True, exist_ok=True)
    m1, boxes = stick_humanoid(duration=3.0)
    m2, _ = stick_humanoid(duration=2.0, x_drift=-0.05, phase=0.5)
    page = write_replay_html(tmp_path / "replay2.html", [("GA", m1), ("hill climbing", m2)],
                             boxes, PROPS, title="GA vs hill climbing")
    drv = browser
    _open(drv, page)
    sel = Select(drv.find_element(By.ID, "view-select"))
    assert [o.text for o in sel.options] == ["GA", "hill climbing", "side by side"]
    _wait_render(drv, 100)
    ga = _screenshot(drv, shots / "replay_ga.png")
    sel.select_by_visible_text("hill climbing")
    _wait_render(drv, 100)
    hc = _screenshot(drv, shots / "replay_hc.png")
    assert _diff_count(ga, hc) > 1500
    sel.select_by_visible_text("side by side")
    _wait_render(drv, 100)
    sbs = _screenshot(drv, shots / "replay_side_by_side.png")
    b0 = drv.execute_script("return evohum.robotScreenBox(0)")
    b1 = drv.execute_script("return evohum.robotScreenBox(1)")
    assert (b1["x0"] + b1["x1"]) / 2 > (b0["x0"] + b0["x1"]) / 2 + 40  # GA left, HC right
    assert _diff_count(sbs, hc) > 1500
    y0 = drv.execute_script("return evohum.linkPosition(0, 'body_link')")[1]
    y1 = drv.execute_script("return evohum.linkPosition(1, 'body_link')")[1]
    assert y1 - y0 > 0.3
    assert drv.execute_script("return evohum.errors") == []
    assert _severe_logs(drv) == []


def test_browser_unavailable_skips_locally_but_fails_in_ci(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="no chromedriver"):
        _unavailable("no chromedriver on PATH")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="cannot run in CI: no chromedriver"):
        _unavailable("no chromedriver on PATH")


def test_the_page_is_built_from_the_package_s_asset_files(tmp_path):
    from importlib import resources

    from evohum.viz.viewer import asset, fill_template

    folder = resources.files("evohum.viz") / "assets"
    for name in ("replay.html", "replay.css", "replay.js"):
        assert (folder / name).is_file(), name
    m, boxes = stick_humanoid(duration=1.0)
    text = write_replay_html(tmp_path / "replay.html", m, boxes).read_text(encoding="utf-8")
    assert asset("replay.css") in text and asset("replay.js") in text
    assert "@@" not in text.replace(three_js_source()[0], "")  # every slot filled
    assert fill_template("a @@X@@ b", {"X": "@@Y@@"}) == "a @@Y@@ b"  # one pass
    with pytest.raises(ValueError, match="@@Y@@, which nothing fills"):
        fill_template("@@Y@@", {})
    with pytest.raises(ValueError, match="lacks @@X@@"):
        fill_template("none", {"X": "x"})


def test_the_shipped_three_js_is_the_pinned_copy_with_its_licence():
    """The package data carries three.js with its version, checksum and licence, and the
    script embedded in a page is that file, byte for byte."""
    import hashlib
    from importlib import resources

    folder = resources.files("evohum.viz") / "assets" / "three"
    script = (folder / "three.min.js").read_bytes()
    version = (folder / "VERSION").read_text()
    assert "r140" in version and hashlib.sha256(script).hexdigest() in version
    assert "MIT License" in (folder / "LICENSE").read_text()
    js, _ = three_js_source()
    assert js.encode("utf-8") == script and "</script" not in js


@pytest.mark.browser
def test_saturated_links_are_drawn_red_while_flagged_in_browser(browser, tmp_path):
    from evohum.viz.viewer import LinkHighlight

    m, boxes = stick_humanoid(duration=4.0)
    steps = np.arange(1, 4001) * 0.001          # a 1 ms trace under a 50 fps page
    on = np.zeros((len(steps), 2), dtype=bool)
    on[1000:1003, 0] = True                     # 3 ms at the shoulder: between two frames' samples
    on[3000:, 1] = True                         # the knee from 3 s on
    hl = LinkHighlight(time=steps, links=["right_shoulder_link", "right_shin_link"], on=on)
    page = write_replay_html(tmp_path / "lit.html", [("GA", m)], boxes, PROPS, title="lit", highlights=[hl])
    drv = browser
    _open(drv, page)
    drv.execute_script("evohum.pause(); evohum.setFrame(0)")
    assert drv.execute_script("return evohum.litLinks(0)") == []
    drv.execute_script("evohum.setFrame(51)")   # t = 1.02 s: the stretch 1.001-1.003 s is in (1.00, 1.02]
    assert drv.execute_script("return evohum.litLinks(0)") == ["right_shoulder_link"]
    drv.execute_script("evohum.setFrame(52)")
    assert drv.execute_script("return evohum.litLinks(0)") == []
    drv.execute_script("evohum.setFrame(180)")
    assert drv.execute_script("return evohum.litLinks(0)") == ["right_shin_link"]
    assert "saturated" in drv.find_element("id", "legend").text
    assert drv.execute_script("return evohum.errors") == []


@pytest.mark.browser
def test_the_ball_rolls_with_its_recorded_pose_in_browser(browser, tmp_path):
    m, boxes = stick_humanoid(duration=2.0)
    r = 0.0335
    x = 0.15 + 0.4 * m.time / m.time[-1]
    poses = np.zeros((m.n_frames, 1, 7))
    poses[:, 0, 0], poses[:, 0, 1], poses[:, 0, 2] = x, -0.04, r
    poses[:, 0, 3], poses[:, 0, 5] = np.cos((x - 0.15) / r / 2), np.sin((x - 0.15) / r / 2)  # rolling about +y
    m = Motion(time=m.time, joint_names=m.joint_names, q=m.q, points=m.points, link_names=m.link_names,
               link_poses=m.link_poses, prop_names=["ball"], prop_poses=poses)
    props = PROPS + [{"kind": "ball", "prop": "ball", "radius": r}, {"kind": "prop_trace", "prop": "ball"}]
    page = write_replay_html(tmp_path / "ball.html", [("GA", m)], boxes, props, title="ball")
    drv = browser
    _open(drv, page)
    legend = drv.find_element("id", "legend").text
    assert "ball" in legend and "ball (path)" in legend
    shots = SHOTS or tmp_path
    shots.mkdir(parents=True, exist_ok=True)
    centres = []
    for k in (0, 100):
        _wait_render(drv, k)
        np.testing.assert_allclose(drv.execute_script("return evohum.ballPosition(0, 'ball')"),
                                   poses[2 * k, 0, :3], atol=1e-3)  # the page's 50 fps: frame k is row 2k
        img = _screenshot(drv, shots / f"replay_ball_{k}.png")
        x0, y0, x1, y1 = _region(drv.execute_script("return evohum.ballScreenBox(0, 'ball')"), img.shape, pad=0)
        assert (x1 - x0) * (y1 - y0) > 30, (x0, y0, x1, y1)
        # the ball's optic yellow (lit or in shade) is drawn there, centred in its box
        r_, g_, b_ = (img[y0:y1, x0:x1, c] for c in range(3))
        yellow = (g_ > 90) & (r_ > 0.55 * g_) & (g_ >= r_ - 10) & (b_ < 0.45 * g_)
        assert yellow.sum() > 0.15 * yellow.size, (yellow.sum(), yellow.size)
        cy, cx = np.argwhere(yellow).mean(axis=0)
        assert abs(cx / (x1 - x0) - 0.5) < 0.2 and abs(cy / (y1 - y0) - 0.5) < 0.2, (cx, cy, x0, y0, x1, y1)
        centres.append((x0 + cx, y0 + cy))
    assert np.hypot(*np.subtract(centres[1], centres[0])) > 40, centres  # it rolled on the screen too
    assert drv.execute_script("return evohum.ballPosition(0, 'nothing')") is None
    assert drv.execute_script("return evohum.errors") == []
    assert _severe_logs(drv) == []


@pytest.mark.browser
def test_a_box_prop_is_drawn_as_a_block_that_moves_with_its_pose_in_browser(browser, tmp_path):
    m, boxes = stick_humanoid(duration=2.0)
    size = (0.08, 0.06, 0.05)
    poses = np.zeros((m.n_frames, 1, 7))
    poses[:, 0, 0], poses[:, 0, 1], poses[:, 0, 2] = 0.15 + 0.4 * m.time / m.time[-1], -0.04, size[2] / 2
    poses[:, 0, 3] = 1.0
    m = Motion(time=m.time, joint_names=m.joint_names, q=m.q, points=m.points, link_names=m.link_names,
               link_poses=m.link_poses, prop_names=["crate"], prop_poses=poses)
    props = PROPS + [{"kind": "block", "prop": "crate", "size": list(size)}, {"kind": "prop_trace", "prop": "crate"}]
    page = write_replay_html(tmp_path / "crate.html", [("GA", m)], boxes, props, title="crate")
    drv = browser
    _open(drv, page)
    assert "crate" in drv.find_element("id", "legend").text
    for k in (0, 100):
        _wait_render(drv, k)
        np.testing.assert_allclose(drv.execute_script("return evohum.ballPosition(0, 'crate')"),
                                   poses[2 * k, 0, :3], atol=1e-3)
        img = _screenshot(drv, (SHOTS or tmp_path) / f"replay_crate_{k}.png")
        x0, y0, x1, y1 = _region(drv.execute_script("return evohum.ballScreenBox(0, 'crate')"), img.shape, pad=0)
        r_, g_, b_ = (img[y0:y1, x0:x1, c].astype(float) for c in range(3))
        tan = (r_ - b_ > 25) & (g_ > 0.7 * r_) & (g_ < 0.95 * r_)
        assert tan.sum() > 0.3 * tan.size, (tan.sum(), tan.size)
    assert drv.execute_script("return evohum.errors") == []
    assert _severe_logs(drv) == []
