"""Self-contained ``replay.html``: the robot's collision boxes in 3D, in any browser, offline.

3D library: three.js, taken from the Python package ``trimesh`` (MIT), whose wheel ships
a self-contained three.js viewer template (``trimesh/resources/templates/viewer.zip``,
three.js r140 as one minified UMD script). We embed that script's three.js core verbatim
into the page, so the HTML needs no network, no server and no CDN. Why trimesh: it is
actively maintained (releases through 2026), pure Python + numpy (no extra binary or
Jupyter stack), and its template is already a single inline script. The alternatives
were older (meshcat 0.3.2, 2021, three.js r132 bundled with a ZeroMQ server stack;
pythreejs 2.4.2, 2023, three.js r97 from 2018). We do not import trimesh itself, only
read that resource file.

The page: floor grid with shadows, play/pause, time slider with the time shown, speed
0.25x-4x, an orbiting camera (drag: orbit, right/shift-drag: pan, wheel: zoom), the
task's props (limbo bar, target point, reference-point traces drawn live from
``Motion.points``), and, with several tracks (GA and hill climbing), switching between
them or showing them side by side (the second robot offset in +y).

Data is resampled to ``fps`` (default 50) and embedded as base64 int16 (positions
quantised over each track's range, well below 0.1 mm; quaternions to 3e-5): a 20 s,
21-link episode adds about 0.4 MB per track to the ~0.65 MB of three.js.

Pure numpy: this module must not import ``evohum._core``.
"""

from __future__ import annotations

import base64
import difflib
import html
import importlib.util
import json
import math
import re
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from .geometry import Box, box_world_vertices, quat_normalize
from .motion import Motion
from .runio import atomic_write_text

__all__ = ["Box", "write_replay_html", "three_js_source"]

TRACK_COLORS = ["#e07b39", "#3a7bd5", "#4caf50", "#9b59b6", "#c0a000"]
POINT_COLORS = {
    "waist": "#d62728",
    "chest": "#2ca02c",
    "ankles": "#9467bd",
    "right_ankle": "#9467bd",
    "left_ankle": "#b48fd6",
    "hands": "#17becf",
    "right_hand": "#17becf",
    "left_hand": "#7fd8e3",
    "target": "#ff00aa",
}
OTHER_COLORS = ["#d62728", "#2ca02c", "#9467bd", "#17becf", "#8c564b", "#bcbd22", "#7f7f7f"]

_PROP_KEYS = {
    "bar": {"kind", "height", "x", "y", "width", "radius", "color", "name", "posts"},
    "point": {"kind", "name", "xyz", "color", "radius"},
    "trace": {"kind", "point", "name", "color", "path"},
}


# ---------------------------------------------------------------------------------
# three.js from the trimesh wheel
# ---------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def three_js_source() -> tuple[str, str]:
    """``(javascript, description)`` of the three.js build embedded in replay pages.

    Raises ``RuntimeError`` with an install hint when trimesh is missing or its viewer
    template no longer has the expected layout.
    """
    spec = importlib.util.find_spec("trimesh")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError(
            "replay.html needs three.js, which evohum takes from the 'trimesh' package: "
            "pip install trimesh (or pip install 'evohum[viewer]')"
        )
    root = Path(list(spec.submodule_search_locations)[0])
    zpath = root / "resources" / "templates" / "viewer.zip"
    try:
        version = _dist_version("trimesh")
        with zipfile.ZipFile(zpath) as z:
            name = next(n for n in z.namelist() if n.endswith(".template"))
            template = z.read(name).decode("utf-8")
    except (OSError, StopIteration, zipfile.BadZipFile, UnicodeDecodeError) as e:
        raise RuntimeError(
            f"cannot read the three.js viewer template of trimesh at {zpath}: {e}"
        ) from e
    m = re.search(r"<script>(.*?)</script>", template, re.S)
    if not m:
        raise RuntimeError(f"trimesh {version}: no inline <script> in {zpath.name}")
    js = m.group(1)
    # The script is three.js (one UMD statement), then TrackballControls and
    # GLTFLoader (IIFEs), then trimesh's own viewer code. Keep only three.js.
    end = re.search(r"\}\)\);\s*\n\(function\(\)\{", js)
    if end:
        js = js[: end.start() + 4]
    else:
        app = js.find("var camera")
        if app < 0:
            raise RuntimeError(f"trimesh {version}: unexpected layout of {zpath.name}")
        js = js[:app]
    if "WebGLRenderer" not in js or ".THREE=" not in js.replace(" ", ""):
        raise RuntimeError(f"trimesh {version}: {zpath.name} does not contain three.js")
    rev = re.search(r'const [\w$]+="(\d{2,3})"', js[:3000])
    js = js.replace("</script", "<\\/script")
    desc = (
        f"three.js r{rev.group(1) if rev else '?'} (MIT, Copyright 2010-2022 Three.js "
        f"Authors) from trimesh {version} (resources/templates/viewer.zip)"
    )
    return js, desc


def _dist_version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


# ---------------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------------
def _check_tracks(tracks) -> list[tuple[str, Motion]]:
    if isinstance(tracks, Motion):
        tracks = [("best", tracks)]
    out = []
    for item in tracks:
        try:
            label, motion = item
        except (TypeError, ValueError):
            raise ValueError(f"tracks must be (label, Motion) pairs, got {item!r}") from None
        if not isinstance(motion, Motion):
            raise ValueError(f"track {label!r}: expected a Motion, got {type(motion).__name__}")
        out.append((str(label), motion))
    if not out:
        raise ValueError("write_replay_html: no tracks given")
    return out


def _check_boxes(boxes) -> list[Box]:
    out = []
    for b in boxes:
        if isinstance(b, dict):
            b = Box(**b)
        if not isinstance(b, Box):
            raise ValueError(f"boxes must be Box instances, got {type(b).__name__}")
        out.append(b)
    if not out:
        raise ValueError("write_replay_html: no boxes given (nothing to draw)")
    return out


def _color(value, default: str, where: str) -> str:
    if value is None:
        return default
    if isinstance(value, str) and re.fullmatch(r"#[0-9a-fA-F]{6}", value):
        return value.lower()
    raise ValueError(f"{where}: color must look like '#rrggbb', got {value!r}")


def _float(d: dict, key: str, default, where: str) -> float:
    v = d.get(key, default)
    if v is None:
        raise ValueError(f"{where}: missing {key!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {key!r} must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ValueError(f"{where}: {key!r} must be finite, got {v!r}")
    return f


def check_props(props) -> list[dict]:
    """Validate and normalise prop dicts (fills defaults); ``ValueError`` names the problem."""
    out = []
    n_other = 0
    for i, p in enumerate(props or []):
        where = f"prop {i}"
        if not isinstance(p, dict):
            raise ValueError(f"{where}: expected a dict, got {type(p).__name__}")
        kind = p.get("kind")
        if kind not in _PROP_KEYS:
            raise ValueError(f"{where}: unknown kind {kind!r}; known: {sorted(_PROP_KEYS)}")
        where = f"prop {i} ({kind})"
        for k in p:
            if k not in _PROP_KEYS[kind]:
                close = difflib.get_close_matches(k, sorted(_PROP_KEYS[kind]), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ValueError(
                    f"{where}: unknown key {k!r}{hint} (known: {sorted(_PROP_KEYS[kind])})"
                )
        if kind == "bar":
            q = {
                "kind": "bar",
                "name": str(p.get("name", "limbo bar")),
                "height": _float(p, "height", None, where),
                "x": _float(p, "x", 0.0, where),
                "y": _float(p, "y", 0.0, where),
                "width": _float(p, "width", 0.6, where),
                "radius": _float(p, "radius", 0.008, where),
                "posts": bool(p.get("posts", True)),
                "color": _color(p.get("color"), "#c0392b", where),
            }
            if q["width"] <= 0 or q["radius"] <= 0 or q["height"] <= 0:
                raise ValueError(f"{where}: height, width and radius must be positive")
        elif kind == "point":
            name = str(p.get("name", "point"))
            try:
                xyz = [float(v) for v in p["xyz"]]
            except KeyError:
                raise ValueError(f"{where}: missing 'xyz'") from None
            except (TypeError, ValueError):
                raise ValueError(f"{where}: 'xyz' must be 3 numbers, got {p['xyz']!r}") from None
            if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
                raise ValueError(f"{where}: 'xyz' must be 3 finite numbers, got {p['xyz']!r}")
            default = POINT_COLORS.get(name, OTHER_COLORS[n_other % len(OTHER_COLORS)])
            n_other += name not in POINT_COLORS
            q = {
                "kind": "point",
                "name": name,
                "xyz": xyz,
                "radius": _float(p, "radius", 0.015, where),
                "color": _color(p.get("color"), default, where),
            }
        else:
            if not isinstance(p.get("point"), str):
                raise ValueError(f"{where}: 'point' must name a reference point, got {p.get('point')!r}")
            name = p["point"]
            default = POINT_COLORS.get(name, OTHER_COLORS[n_other % len(OTHER_COLORS)])
            n_other += name not in POINT_COLORS
            q = {
                "kind": "trace",
                "point": name,
                "name": str(p.get("name", name)),
                "path": bool(p.get("path", True)),
                "color": _color(p.get("color"), default, where),
            }
        out.append(q)
    return out


# ---------------------------------------------------------------------------------
# encoding
# ---------------------------------------------------------------------------------
def _b64_i16(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<i2").tobytes()).decode("ascii")


def _encode_vec3(arr: np.ndarray) -> dict:
    flat = np.asarray(arr, dtype=float).reshape(-1, 3)
    if flat.shape[0] == 0:
        return {"b64": "", "lo": [0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}
    lo = flat.min(axis=0)
    scale = np.maximum((flat.max(axis=0) - lo) / 65534.0, 1e-9)
    q = np.clip(np.round((flat - lo) / scale) - 32767, -32767, 32767)
    return {"b64": _b64_i16(q), "lo": [float(v) for v in lo], "scale": [float(v) for v in scale]}


def _encode_quat(arr: np.ndarray) -> str:
    q = quat_normalize(np.asarray(arr, dtype=float))
    return _b64_i16(np.clip(np.round(q * 32767), -32767, 32767))


def _side(box: Box) -> int:
    """+1 for a left-side box, -1 for a right-side one, 0 otherwise (from the names)."""
    words = set(re.split(r"[^a-z]+", f"{box.link} {box.name}".lower()))
    if words & {"left", "l"}:
        return 1
    if words & {"right", "r"}:
        return -1
    return 0


def _build_payload(tracks, boxes, props, fps: float, title: str) -> dict:
    links = list(dict.fromkeys(b.link for b in boxes))
    traces = [p["point"] for p in props if p["kind"] == "trace"]
    sampled = []
    for label, m in tracks:
        missing = [lk for lk in links if lk not in m.link_names]
        if missing:
            raise ValueError(
                f"track {label!r}: the motion has no pose for link(s) {missing} that the "
                f"boxes use (motion links: {m.link_names or 'none'})"
            )
        for pt in traces:
            if pt not in m.points:
                raise ValueError(
                    f"track {label!r}: trace of reference point {pt!r}, but the motion has "
                    f"only {sorted(m.points) or 'no points'}"
                )
        sampled.append(m.resample(fps))

    t0 = min(float(m.time[0]) for m in sampled)
    offsets = [int(round((float(m.time[0]) - t0) * fps)) for m in sampled]
    n_frames = max(o + m.n_frames for o, m in zip(offsets, sampled))

    # scene extents: robot boxes over time (a subsample of frames is plenty)
    bounds = []
    for m in sampled:
        idx = [m.link_names.index(lk) for lk in links]
        step = max(1, m.n_frames // 200)
        poses = m.link_poses[::step][:, idx]
        v = box_world_vertices(poses, links, boxes).reshape(-1, 3)
        bounds.append((v.min(axis=0), v.max(axis=0)))
    lo = np.min([b[0] for b in bounds], axis=0)
    hi = np.max([b[1] for b in bounds], axis=0)
    width_y = max(float(b[1][1] - b[0][1]) for b in bounds)
    bar_w = max([p["width"] for p in props if p["kind"] == "bar"] + [0.0])
    spacing = round(max(width_y + 0.3, bar_w + 0.15, 0.5), 3)

    # points of props extend the scene too
    extra = [p["xyz"] for p in props if p["kind"] == "point"]
    for p in props:
        if p["kind"] == "bar":
            extra += [[p["x"], p["y"] - p["width"] / 2, p["height"]],
                      [p["x"], p["y"] + p["width"] / 2, p["height"]]]
    if extra:
        e = np.asarray(extra)
        lo, hi = np.minimum(lo, e.min(axis=0)), np.maximum(hi, e.max(axis=0))
    hi_sbs = hi + np.array([0.0, spacing * (len(tracks) - 1), 0.0])
    margin = 1.0
    cx = round(float(lo[0] + hi_sbs[0]) / 2, 1)
    cy = round(float(lo[1] + hi_sbs[1]) / 2, 1)
    half = max(float(hi_sbs[0] - lo[0]), float(hi_sbs[1] - lo[1])) / 2 + margin
    floor_size = math.ceil(2 * half / 0.5) * 0.5

    def view(lo_, hi_, k=1.9):
        c = (lo_ + hi_) / 2
        diag = float(np.linalg.norm(hi_ - lo_))
        return {
            "target": [float(c[0]), float(c[1]), float(max(c[2], 0.1))],
            "distance": float(max(0.9, k * diag)),
        }

    views = [view(*b) for b in bounds]
    views.append(view(lo, hi_sbs, 1.45))

    link_index = {lk: i for i, lk in enumerate(links)}
    track_data = []
    for k, ((label, _), m, off) in enumerate(zip(tracks, sampled, offsets)):
        idx = [m.link_names.index(lk) for lk in links]
        poses = m.link_poses[:, idx]
        pnames = list(dict.fromkeys(traces))
        pts = (np.stack([m.points[p] for p in pnames], axis=1) if pnames
               else np.zeros((m.n_frames, 0, 3)))
        track_data.append({
            "label": label,
            "color": TRACK_COLORS[k % len(TRACK_COLORS)],
            "n": m.n_frames,
            "offset": off,
            "pos": _encode_vec3(poses[:, :, 0:3]),
            "quat": _encode_quat(poses[:, :, 3:7]),
            "point_names": pnames,
            "points": _encode_vec3(pts),
            "duration": float(m.time[-1] - m.time[0]),
        })

    return {
        "title": title,
        "fps": float(fps),
        "t0": t0,
        "n_frames": int(n_frames),
        "links": links,
        "boxes": [
            {
                "name": b.name,
                "li": link_index[b.link],
                "size": [round(v, 6) for v in b.size],
                "xyz": [round(v, 6) for v in b.xyz],
                "quat": [round(v, 7) for v in b.quat],
                "side": _side(b),
            }
            for b in boxes
        ],
        "props": props,
        "tracks": track_data,
        "spacing": spacing,
        "floor": {"cx": cx, "cy": cy, "size": float(floor_size)},
        "views": views,
        "top": float(hi[2]),
    }


def write_replay_html(path, tracks, boxes, props=None, fps: float = 50,
                      title: str = "evohum replay", autoplay: bool = True) -> Path:
    """Write a self-contained replay page (three.js embedded, data embedded) to ``path``.

    ``tracks``: list of ``(label, Motion)``, e.g. ``[("GA", m1), ("hill climbing", m2)]``
    (a single ``Motion`` is accepted too). ``boxes``: the collision boxes
    (:class:`~evohum.geometry.Box`). ``props``: prop dicts, e.g.
    ``{"kind": "bar", "height": 0.30, "x": -0.05, "width": 0.6}`` (limbo bar: axis at
    ``height`` m, across y, centred at ``y`` = 0), ``{"kind": "point", "name": "target",
    "xyz": [x, y, z]}``, ``{"kind": "trace", "point": "waist"}`` (the live position of a
    reference point from ``Motion.points``, with its path). Optional keys: ``color``
    (``"#rrggbb"``), ``name``, bar ``radius``/``posts``, point ``radius``, trace ``path``.
    Motions are resampled to ``fps``. The file is written atomically. Returns its path.
    """
    tracks = _check_tracks(tracks)
    boxes = _check_boxes(boxes)
    props = check_props(props)
    payload = _build_payload(tracks, boxes, props, fps, str(title))
    payload["autoplay"] = bool(autoplay)
    three, three_desc = three_js_source()
    data = json.dumps(payload, separators=(",", ":"), allow_nan=False)
    data = data.replace("</", "<\\/")
    page = "".join([
        _HEAD.replace("@@TITLE@@", html.escape(str(title))).replace(
            "@@THREE_DESC@@", html.escape(three_desc)),
        "<script>\n", three, "\n</script>\n",
        '<script type="application/json" id="evohum-data">', data, "</script>\n",
        "<script>\n", _APP_JS, "\n</script>\n</body>\n</html>\n",
    ])
    path = Path(path)
    atomic_write_text(path, page)
    return path


# ---------------------------------------------------------------------------------
# the page
# ---------------------------------------------------------------------------------
_HEAD = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>@@TITLE@@</title>
<!-- evohum replay viewer (python/evohum/viewer.py). Self-contained: opens offline.
     3D: @@THREE_DESC@@, embedded verbatim below. -->
<style>
html, body { margin: 0; height: 100%; overflow: hidden; background: #eef1f5;
  font: 13px/1.35 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1d2430; }
#view { position: fixed; inset: 0; }
#view canvas { display: block; touch-action: none; }
#hud { position: fixed; top: 8px; left: 10px; max-width: 46em; pointer-events: none;
  background: rgba(255,255,255,0.72); border-radius: 6px; padding: 6px 9px; }
#hud .title { font-weight: 600; font-size: 14px; }
#legend span.sw { display: inline-block; width: 10px; height: 10px; border-radius: 2px;
  margin: 0 4px 0 10px; vertical-align: -1px; }
#legend span.sw:first-child { margin-left: 0; }
#hud .help { color: #5a6472; font-size: 11px; margin-top: 2px; }
#panel { position: fixed; left: 0; right: 0; bottom: 0; display: flex; gap: 10px;
  align-items: center; padding: 7px 10px; background: rgba(255,255,255,0.88);
  border-top: 1px solid #c9d0da; }
#panel button { min-width: 5.2em; padding: 3px 8px; font: inherit; }
#slider { flex: 1; min-width: 120px; }
#time { font-variant-numeric: tabular-nums; min-width: 10.5em; text-align: right; }
#panel label { white-space: nowrap; }
.tlabel { position: fixed; transform: translate(-50%, -100%); pointer-events: none;
  padding: 1px 6px; border-radius: 4px; color: #fff; font-weight: 600; font-size: 12px;
  white-space: nowrap; }
#fatal { position: fixed; inset: 30% 10% auto 10%; padding: 16px; background: #fff3f3;
  border: 1px solid #d88; border-radius: 6px; display: none; font-size: 15px; }
</style>
</head>
<body>
<div id="view"></div>
<div id="hud"><div class="title" id="title"></div><div id="legend"></div>
<div class="help">drag: orbit &middot; right- or shift-drag: pan &middot; wheel: zoom &middot;
double-click: reset view &middot; space: play/pause &middot; &larr;/&rarr;: step</div></div>
<div id="labels"></div>
<div id="panel">
  <button id="play" type="button" title="play / pause (space)">Pause</button>
  <input id="slider" type="range" min="0" max="0" step="1" value="0" aria-label="time">
  <span id="time">0.00 s</span>
  <label>speed <select id="speed">
    <option value="0.25">0.25&times;</option><option value="0.5">0.5&times;</option>
    <option value="1" selected>1&times;</option><option value="2">2&times;</option>
    <option value="4">4&times;</option></select></label>
  <label id="viewlabel">show <select id="view-select"></select></label>
  <label title="start again at the end"><input type="checkbox" id="loop" checked> loop</label>
  <label title="camera follows the robot"><input type="checkbox" id="follow"> follow</label>
  <label title="paths of the reference points"><input type="checkbox" id="paths" checked> paths</label>
</div>
<div id="fatal"></div>
"""

_APP_JS = r"""
(function () {
"use strict";
var api = { ready: false, errors: [] };
window.evohum = api;
window.addEventListener("error", function (e) { api.errors.push(String(e.message)); });
function fatal(msg) {
  var el = document.getElementById("fatal");
  el.textContent = msg; el.style.display = "block";
  console.error("evohum replay: " + msg);
}
if (typeof THREE === "undefined") { fatal("three.js is missing from this page."); return; }

var D = JSON.parse(document.getElementById("evohum-data").textContent);
var FPS = D.fps, NF = D.n_frames, T0 = D.t0, NL = D.links.length;
var DURATION = (NF - 1) / FPS;

function i16(b64) {
  var s = atob(b64), n = s.length, u = new Uint8Array(n);
  for (var i = 0; i < n; i++) u[i] = s.charCodeAt(i);
  return new Int16Array(u.buffer);
}
function vec3(enc) {
  var q = i16(enc.b64), out = new Float32Array(q.length);
  for (var i = 0; i < q.length; i++) { var a = i % 3; out[i] = enc.lo[a] + (q[i] + 32767) * enc.scale[a]; }
  return out;
}
function quats(b64) {
  var q = i16(b64), out = new Float32Array(q.length);
  for (var i = 0; i < q.length; i++) out[i] = q[i] / 32767;
  return out;
}

// ---- renderer, scene, camera -------------------------------------------------------
var renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true });
} catch (e) {
  fatal("This replay needs WebGL, which this browser could not start (" + e.message + ").");
  return;
}
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.shadowMap.enabled = true;
renderer.shadowMap.type = THREE.PCFSoftShadowMap;
var canvas = renderer.domElement;
document.getElementById("view").appendChild(canvas);

var scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef1f5);
var camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.01, 200);
camera.up.set(0, 0, 1);

var hemi = new THREE.HemisphereLight(0xffffff, 0x6a7788, 0.75);
hemi.position.set(0, 0, 1);
scene.add(hemi);
var F = D.floor;
var sun = new THREE.DirectionalLight(0xffffff, 0.7);
sun.position.set(F.cx + 1.2, F.cy - 0.8, 3.0);
sun.target.position.set(F.cx, F.cy, 0);
scene.add(sun); scene.add(sun.target);
sun.castShadow = true;
sun.shadow.mapSize.set(2048, 2048);
var sr = Math.min(F.size / 2, 4);
sun.shadow.camera.left = -sr; sun.shadow.camera.right = sr;
sun.shadow.camera.top = sr; sun.shadow.camera.bottom = -sr;
sun.shadow.camera.near = 0.5; sun.shadow.camera.far = 8;
sun.shadow.bias = -0.0004;

var floor = new THREE.Mesh(new THREE.PlaneGeometry(F.size, F.size),
  new THREE.MeshLambertMaterial({ color: 0xdde2e8 }));
floor.position.set(F.cx, F.cy, 0);
floor.receiveShadow = true;
scene.add(floor);
var grid = new THREE.GridHelper(F.size, Math.round(F.size / 0.1), 0x8d99a8, 0xc3cad3);
grid.rotation.x = Math.PI / 2;
grid.position.set(F.cx, F.cy, 0.0005);
scene.add(grid);

// ---- robots and props --------------------------------------------------------------
var edgeMat = new THREE.LineBasicMaterial({ color: 0x1d2430, transparent: true, opacity: 0.35 });
function tint(hex, side) {
  var c = new THREE.Color(hex);
  if (side > 0) c.offsetHSL(0, -0.05, 0.12);
  else if (side < 0) c.offsetHSL(0, 0, -0.08);
  return c;
}
function marker(color, radius, onTop) {
  var m = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12),
    new THREE.MeshBasicMaterial({ color: color, depthTest: !onTop, transparent: !!onTop }));
  if (onTop) m.renderOrder = 10;
  return m;
}
var tracks = D.tracks.map(function (tr, ti) {
  var T = { label: tr.label, color: tr.color, n: tr.n, offset: tr.offset,
            pos: vec3(tr.pos), quat: quats(tr.quat), pnames: tr.point_names,
            pts: tr.point_names.length ? vec3(tr.points) : new Float32Array(0),
            root: new THREE.Group(), robot: new THREE.Group(), links: [], traces: [], paths: [] };
  T.root.add(T.robot);
  scene.add(T.root);
  for (var l = 0; l < NL; l++) { var g = new THREE.Group(); T.robot.add(g); T.links.push(g); }
  D.boxes.forEach(function (b) {
    var geo = new THREE.BoxGeometry(b.size[0], b.size[1], b.size[2]);
    var mesh = new THREE.Mesh(geo, new THREE.MeshStandardMaterial(
      { color: tint(tr.color, b.side), roughness: 0.7, metalness: 0.0 }));
    mesh.position.set(b.xyz[0], b.xyz[1], b.xyz[2]);
    mesh.quaternion.set(b.quat[1], b.quat[2], b.quat[3], b.quat[0]);
    mesh.castShadow = true; mesh.receiveShadow = true;
    mesh.name = b.name;
    mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(geo), edgeMat));
    T.links[b.li].add(mesh);
  });
  var np_ = T.pnames.length;
  D.props.forEach(function (p) {
    if (p.kind === "bar") {
      var bar = new THREE.Mesh(new THREE.CylinderGeometry(p.radius, p.radius, p.width, 24),
        new THREE.MeshStandardMaterial({ color: p.color, roughness: 0.5 }));
      bar.position.set(p.x, p.y, p.height);   // CylinderGeometry's axis is y: across the robot
      bar.castShadow = true;
      T.root.add(bar);
      if (p.posts) {
        [-1, 1].forEach(function (s) {
          var post = new THREE.Mesh(new THREE.BoxGeometry(0.016, 0.016, p.height + p.radius),
            new THREE.MeshStandardMaterial({ color: 0x8a8f96, roughness: 0.6 }));
          post.position.set(p.x, p.y + s * (p.width / 2 + 0.01), (p.height + p.radius) / 2);
          post.castShadow = true;
          T.root.add(post);
        });
      }
    } else if (p.kind === "point") {
      var m = marker(p.color, p.radius, false);
      m.position.set(p.xyz[0], p.xyz[1], p.xyz[2]);
      T.root.add(m);
      var stem = new THREE.BufferGeometry().setFromPoints(
        [new THREE.Vector3(p.xyz[0], p.xyz[1], 0), new THREE.Vector3(p.xyz[0], p.xyz[1], p.xyz[2])]);
      T.root.add(new THREE.Line(stem, new THREE.LineBasicMaterial({ color: p.color, transparent: true, opacity: 0.5 })));
    } else if (p.kind === "trace") {
      var j = T.pnames.indexOf(p.point);
      var mk = marker(p.color, 0.011, true);
      T.root.add(mk);
      T.traces.push({ mesh: mk, j: j });
      if (p.path) {
        var arr = new Float32Array(T.n * 3);
        for (var f = 0; f < T.n; f++)
          for (var a = 0; a < 3; a++) arr[3 * f + a] = T.pts[(f * np_ + j) * 3 + a];
        var pg = new THREE.BufferGeometry();
        pg.setAttribute("position", new THREE.BufferAttribute(arr, 3));
        var line = new THREE.Line(pg, new THREE.LineBasicMaterial({ color: p.color, transparent: true, opacity: 0.55 }));
        T.root.add(line);
        T.paths.push(line);
      }
    }
  });
  var lab = document.createElement("div");
  lab.className = "tlabel"; lab.textContent = tr.label; lab.style.background = tr.color;
  document.getElementById("labels").appendChild(lab);
  T.labelEl = lab;
  return T;
});

// ---- legend ------------------------------------------------------------------------
(function () {
  document.getElementById("title").textContent = D.title;
  document.title = D.title;
  var lg = document.getElementById("legend");
  function add(color, text) {
    var sw = document.createElement("span"); sw.className = "sw"; sw.style.background = color;
    lg.appendChild(sw); lg.appendChild(document.createTextNode(text));
  }
  tracks.forEach(function (T) { add(T.color, T.label); });
  D.props.forEach(function (p) {
    if (p.kind === "bar") add(p.color, p.name + " (" + (p.height * 100).toFixed(1) + " cm)");
    else if (p.kind === "point") add(p.color, p.name);
    else add(p.color, p.name + " (live)");
  });
  lg.appendChild(document.createTextNode("  \u00b7 lighter boxes: left side"));
})();

// ---- frames ------------------------------------------------------------------------
var frame = -1, tcur = 0, playing = !!D.autoplay, speed = 1, loop = true, follow = false;
var dirty = true, renderCount = 0, renderedFrame = -1;
var slider = document.getElementById("slider"), timeEl = document.getElementById("time");
var playBtn = document.getElementById("play");
slider.max = String(NF - 1);
function fmt(t) { return t.toFixed(2) + " s"; }
function applyFrame(k) {
  k = Math.max(0, Math.min(NF - 1, k | 0));
  frame = k;
  tracks.forEach(function (T) {
    var f = Math.max(0, Math.min(T.n - 1, k - T.offset));
    for (var l = 0; l < NL; l++) {
      var p = 3 * (f * NL + l), q = 4 * (f * NL + l), g = T.links[l];
      g.position.set(T.pos[p], T.pos[p + 1], T.pos[p + 2]);
      g.quaternion.set(T.quat[q + 1], T.quat[q + 2], T.quat[q + 3], T.quat[q]).normalize();
    }
    var np_ = T.pnames.length;
    T.traces.forEach(function (tr) {
      var o = 3 * (f * np_ + tr.j);
      tr.mesh.position.set(T.pts[o], T.pts[o + 1], T.pts[o + 2]);
    });
  });
  slider.value = String(k);
  timeEl.textContent = fmt(T0 + k / FPS) + " / " + fmt(T0 + DURATION);
  dirty = true;
}
function frameOf(t) { return Math.max(0, Math.min(NF - 1, Math.floor(t * FPS + 1e-6))); }
function setPlaying(p) {
  playing = p;
  playBtn.textContent = p ? "Pause" : "Play";
  if (p && !loop && frame >= NF - 1) tcur = 0;
}
function seek(k) { tcur = k / FPS; applyFrame(k); }

// ---- view modes --------------------------------------------------------------------
var viewSel = document.getElementById("view-select"), mode = 0;
tracks.forEach(function (T, i) {
  var o = document.createElement("option"); o.value = String(i); o.textContent = T.label;
  viewSel.appendChild(o);
});
if (tracks.length > 1) {
  var o = document.createElement("option"); o.value = "sbs"; o.textContent = "side by side";
  viewSel.appendChild(o);
} else {
  document.getElementById("viewlabel").style.display = "none";
}
var orbit = { target: new THREE.Vector3(), r: 1.5, az: -2.3, el: 0.32 };
function resetCamera() {
  var v = D.views[mode === "sbs" ? tracks.length : mode];
  orbit.target.set(v.target[0], v.target[1], v.target[2]);
  orbit.r = v.distance; orbit.az = mode === "sbs" ? 0.5 : 0.75; orbit.el = 0.3;
  dirty = true;
}
function setMode(m) {
  mode = (m === "sbs" && tracks.length > 1) ? "sbs" : Math.max(0, Math.min(tracks.length - 1, parseInt(m, 10) || 0));
  viewSel.value = String(mode);
  tracks.forEach(function (T, i) {
    T.root.visible = (mode === "sbs" || mode === i);
    T.root.position.y = (mode === "sbs") ? i * D.spacing : 0;
    T.labelEl.style.display = (mode === "sbs") ? "block" : "none";
  });
  resetCamera();
}

// ---- orbit camera ------------------------------------------------------------------
function updateCamera() {
  if (follow) {
    var c = new THREE.Vector3(), n = 0;
    tracks.forEach(function (T) {
      if (!T.root.visible) return;
      var w = new THREE.Vector3(); T.links[0].getWorldPosition(w); c.add(w); n++;
    });
    if (n) { c.multiplyScalar(1 / n); orbit.target.x = c.x; orbit.target.y = c.y; }
  }
  var ce = Math.cos(orbit.el);
  camera.position.set(orbit.target.x + orbit.r * ce * Math.cos(orbit.az),
                      orbit.target.y + orbit.r * ce * Math.sin(orbit.az),
                      orbit.target.z + orbit.r * Math.sin(orbit.el));
  camera.lookAt(orbit.target);
}
var drag = null;
canvas.addEventListener("pointerdown", function (e) {
  drag = { x: e.clientX, y: e.clientY, pan: e.button !== 0 || e.shiftKey };
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener("pointermove", function (e) {
  if (!drag) return;
  var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  if (drag.pan) {
    camera.updateMatrixWorld();
    var right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
    var up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
    var k = 2 * orbit.r * Math.tan(camera.fov * Math.PI / 360) / window.innerHeight;
    orbit.target.addScaledVector(right, -dx * k).addScaledVector(up, dy * k);
  } else {
    orbit.az -= dx * 0.008;
    orbit.el = Math.max(-0.15, Math.min(1.5, orbit.el + dy * 0.008));
  }
  dirty = true;
});
function endDrag(e) { if (drag) { drag = null; try { canvas.releasePointerCapture(e.pointerId); } catch (x) {} } }
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
canvas.addEventListener("wheel", function (e) {
  e.preventDefault();
  orbit.r = Math.max(0.15, Math.min(30, orbit.r * Math.exp(e.deltaY * 0.0012)));
  dirty = true;
}, { passive: false });
canvas.addEventListener("dblclick", resetCamera);
window.addEventListener("resize", function () {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  dirty = true;
});

// ---- controls ----------------------------------------------------------------------
playBtn.addEventListener("click", function () { setPlaying(!playing); });
slider.addEventListener("input", function () { seek(parseInt(slider.value, 10)); });
document.getElementById("speed").addEventListener("change", function (e) { speed = parseFloat(e.target.value); });
viewSel.addEventListener("change", function (e) { setMode(e.target.value); });
document.getElementById("loop").addEventListener("change", function (e) { loop = e.target.checked; });
document.getElementById("follow").addEventListener("change", function (e) { follow = e.target.checked; dirty = true; });
document.getElementById("paths").addEventListener("change", function (e) {
  var v = e.target.checked;
  tracks.forEach(function (T) { T.paths.forEach(function (l) { l.visible = v; }); });
  dirty = true;
});
document.addEventListener("keydown", function (e) {
  var tag = e.target && e.target.tagName;
  if (tag === "SELECT") return;
  if (e.key === " " && tag !== "BUTTON") { e.preventDefault(); setPlaying(!playing); }
  else if ((e.key === "ArrowRight" || e.key === "ArrowLeft") && e.target !== slider) {
    e.preventDefault(); setPlaying(false); seek(frame + (e.key === "ArrowRight" ? 1 : -1));
  }
});

// ---- loop --------------------------------------------------------------------------
var v3 = new THREE.Vector3();
function updateLabels() {
  if (mode !== "sbs") return;
  tracks.forEach(function (T) {
    var box = new THREE.Box3().setFromObject(T.robot);
    v3.set((box.min.x + box.max.x) / 2, (box.min.y + box.max.y) / 2, box.max.z + 0.04).project(camera);
    T.labelEl.style.left = ((v3.x + 1) / 2 * window.innerWidth) + "px";
    T.labelEl.style.top = ((1 - v3.y) / 2 * window.innerHeight) + "px";
  });
}
var last = null;
function tick(now) {
  requestAnimationFrame(tick);
  var dt = last === null ? 0 : Math.min(0.1, (now - last) / 1000);
  last = now;
  if (playing) {
    tcur += dt * speed;
    if (tcur > DURATION + 0.5 / FPS) {
      if (loop) tcur = 0; else { tcur = DURATION; setPlaying(false); }
    }
    var k = frameOf(tcur);
    if (k !== frame) applyFrame(k);
  }
  if (follow && playing) dirty = true;
  if (!dirty) return;
  dirty = false;
  updateCamera();
  renderer.render(scene, camera);
  updateLabels();
  renderedFrame = frame; renderCount++;
}

// ---- API (for tests and the console) -----------------------------------------------
api.nFrames = NF;
api.fps = FPS;
api.frame = function () { return frame; };
api.renderedFrame = function () { return renderedFrame; };
api.renderCount = function () { return renderCount; };
api.setFrame = function (k) { seek(k); };
api.play = function () { setPlaying(true); };
api.pause = function () { setPlaying(false); };
api.playing = function () { return playing; };
api.setSpeed = function (s) { speed = s; document.getElementById("speed").value = String(s); };
api.setView = function (m) { setMode(m); };
api.view = function () { return mode; };
api.setRobotVisible = function (v) { tracks.forEach(function (T) { T.robot.visible = !!v; }); dirty = true; };
api.robotScreenBox = function (i) {
  var box = new THREE.Box3().setFromObject(tracks[i || 0].robot), r = null;
  for (var c = 0; c < 8; c++) {
    v3.set(c & 1 ? box.max.x : box.min.x, c & 2 ? box.max.y : box.min.y, c & 4 ? box.max.z : box.min.z).project(camera);
    var x = (v3.x + 1) / 2 * window.innerWidth, y = (1 - v3.y) / 2 * window.innerHeight;
    r = r ? { x0: Math.min(r.x0, x), y0: Math.min(r.y0, y), x1: Math.max(r.x1, x), y1: Math.max(r.y1, y) }
          : { x0: x, y0: y, x1: x, y1: y };
  }
  return r;
};
api.linkPosition = function (i, name) {
  var l = D.links.indexOf(name); if (l < 0) return null;
  var w = new THREE.Vector3(); tracks[i || 0].links[l].getWorldPosition(w); return [w.x, w.y, w.z];
};

setMode(0);
setPlaying(playing);
applyFrame(0);
requestAnimationFrame(tick);
api.ready = true;
})();
"""
