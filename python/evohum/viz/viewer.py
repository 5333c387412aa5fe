"""Self-contained ``replay.html``: the robot's collision boxes in 3D, in any browser, offline.

3D library: three.js r140 (MIT), a pinned copy that evohum ships as package data in
``evohum/viz/assets/three/`` (``three.min.js`` with its ``VERSION``, checksum and
``LICENSE`` beside it), embedded verbatim into the page, so the HTML needs no network,
no server and no CDN.

The page: floor grid with shadows, play/pause, time slider with the time shown, speed
0.25x-4x, an orbiting camera (drag: orbit, right/shift-drag: pan, wheel: zoom), the
task's props (limbo bar, target point, reference-point traces drawn live from
``Motion.points``, a ball that moves with its recorded pose in ``Motion.prop_poses``
and that pose's path), and, with several tracks (GA and hill climbing), switching between
them or showing them side by side (the second robot offset in +y).

Data is resampled to ``fps`` (default 50) and embedded as base64 int16 (positions
quantised over each track's range, well below 0.1 mm; quaternions to 3e-5): a 20 s,
21-link episode adds about 0.4 MB per track to the ~0.65 MB of three.js.

The page itself (markup, style and the viewer's JavaScript) is package data:
``evohum/viz/assets/replay.html`` (a template with ``@@NAME@@`` slots), ``replay.css`` and
``replay.js``; this module fills them in.

Pure numpy: this module must not import ``evohum._core``.
"""

from __future__ import annotations

import base64
import difflib
import html
import json
import math
import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Sequence

import numpy as np

from evohum.fileio import atomic_write_text
from evohum.physics.geometry import (
    Box,
    box_side,
    box_world_vertices,
    check_boxes,
    quat_normalize,
)
from evohum.physics.motion import Motion
from evohum.physics.torques import any_since_previous

__all__ = ["Box", "LinkHighlight", "write_replay_html", "three_js_source", "asset", "check_props",
           "check_prop_refs", "prop_reach"]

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
BALL_COLOR = "#c8dc00"  # a tennis ball's optic yellow, a little darker to stand out on the floor
BLOCK_COLOR = "#c8a165"  # a box prop: a wooden tan, apart from the robots' blue and orange
#: the prop kinds that draw a prop of the scene (``Motion.prop_names``) and its path
PROP_BODY_KINDS = ("ball", "block", "prop_trace")
OTHER_COLORS = ["#d62728", "#2ca02c", "#9467bd", "#17becf", "#8c564b", "#bcbd22", "#7f7f7f"]

_PROP_KEYS = {
    "bar": {"kind", "height", "x", "y", "width", "radius", "color", "name", "posts"},
    "point": {"kind", "name", "xyz", "color", "radius"},
    "trace": {"kind", "point", "name", "color", "path"},
    "ball": {"kind", "prop", "name", "radius", "color"},
    "block": {"kind", "prop", "name", "size", "color"},
    "prop_trace": {"kind", "prop", "name", "color"},
}


# ---------------------------------------------------------------------------------
# the page: package data in evohum/assets (replay.html, replay.css, replay.js)
# ---------------------------------------------------------------------------------
@lru_cache(maxsize=None)
def asset(name: str) -> str:
    """The text of a viewer file shipped in the package (``evohum/assets/<name>``)."""
    try:
        return (resources.files("evohum.viz") / "assets" / name).read_text(encoding="utf-8")
    except (FileNotFoundError, NotADirectoryError):
        raise RuntimeError(f"the viewer file evohum/viz/assets/{name} is missing from the installed evohum; "
                           f"reinstall evohum") from None


def fill_template(template: str, values: dict[str, str]) -> str:
    """Replace every ``@@NAME@@`` of ``template`` by ``values[NAME]`` in one pass (the
    inserted text is not scanned again); an unknown or unused name is an error."""
    used = set()

    def put(m: re.Match) -> str:
        used.add(m.group(1))
        try:
            return values[m.group(1)]
        except KeyError:
            raise ValueError(f"the viewer template has @@{m.group(1)}@@, which nothing fills") from None

    page = re.sub(r"@@([A-Z_]+)@@", put, template)
    if set(values) - used:
        raise ValueError(f"the viewer template lacks @@{sorted(set(values) - used)[0]}@@")
    return page


# ---------------------------------------------------------------------------------
# three.js, shipped as package data (evohum/viz/assets/three: the script, VERSION, LICENSE)
# ---------------------------------------------------------------------------------
THREE_JS_DESCRIPTION = "three.js r140 (MIT, Copyright 2010-2022 Three.js Authors), shipped with evohum"


@lru_cache(maxsize=1)
def three_js_source() -> tuple[str, str]:
    """``(javascript, description)`` of the three.js build embedded in replay pages: the
    pinned copy in ``evohum/viz/assets/three`` (its version, checksum and licence beside
    it), written so that it can sit inside an HTML ``<script>`` element."""
    js = asset("three/three.min.js")
    if "WebGLRenderer" not in js or ".THREE=" not in js.replace(" ", ""):
        raise RuntimeError("evohum/viz/assets/three/three.min.js does not hold three.js: reinstall evohum")
    return js, THREE_JS_DESCRIPTION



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
            close = difflib.get_close_matches(str(kind), sorted(_PROP_KEYS), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"{where}: unknown kind {kind!r}{hint}; known: {sorted(_PROP_KEYS)}")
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
        elif kind in PROP_BODY_KINDS:
            q = _prop_body(p, kind, where)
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


def prop_reach(p: dict) -> float:
    """m: how far a checked ``"ball"`` or ``"block"`` prop dict reaches from its centre
    (the radius; a box's half diagonal), for framing a view around it."""
    return p["radius"] if p["kind"] == "ball" else 0.5 * math.dist((0, 0, 0), p["size"])


def _prop_body(p: dict, kind: str, where: str) -> dict:
    """A normalised ``"ball"``, ``"block"`` or ``"prop_trace"`` prop dict (:func:`check_props`)."""
    prop = p.get("prop")
    if not isinstance(prop, str) or not prop:
        raise ValueError(f"{where}: 'prop' must name one of the scene's props (Motion.prop_names), got {prop!r}")
    default = {"ball": BALL_COLOR, "block": BLOCK_COLOR}.get(kind, "#8a9a00")
    q = {"kind": kind, "prop": prop, "name": str(p.get("name", prop)), "color": _color(p.get("color"), default, where)}
    if kind == "ball":
        q["radius"] = _float(p, "radius", None, where)
        if q["radius"] <= 0:
            raise ValueError(f"{where}: radius must be positive, got {q['radius']!r}")
    elif kind == "block":
        try:
            if not isinstance(p["size"], (list, tuple)):
                raise TypeError
            size = [float(v) for v in p["size"]]
        except KeyError:
            raise ValueError(f"{where}: missing 'size'") from None
        except (TypeError, ValueError):
            raise ValueError(f"{where}: 'size' must be 3 numbers (m), got {p['size']!r}") from None
        if len(size) != 3 or not all(math.isfinite(v) and v > 0 for v in size):
            raise ValueError(f"{where}: 'size' must be 3 extents > 0 m, got {p['size']!r}")
        q["size"] = size
    return q


def check_prop_refs(props: list[dict], motion: Motion, where: str = "") -> None:
    """Every ball, block and prop path of ``props`` names a prop of ``motion``, or ValueError."""
    what = {"ball": "a ball", "block": "a block", "prop_trace": "the path"}
    for p in props:
        if p["kind"] in PROP_BODY_KINDS and p["prop"] not in motion.prop_names:
            raise ValueError(
                f"{where}{what[p['kind']]} of prop {p['prop']!r}, but the "
                f"motion has {'only ' + str(motion.prop_names) if motion.prop_names else 'no props'} "
                "(Motion.prop_names)"
            )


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


def _build_payload(tracks, boxes, props, fps: float, title: str) -> dict:
    """One function because the page's data is one JSON document built field by field."""
    links = list(dict.fromkeys(b.link for b in boxes))
    traces = [p["point"] for p in props if p["kind"] == "trace"]
    prop_names = list(dict.fromkeys(p["prop"] for p in props if p["kind"] in PROP_BODY_KINDS))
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
        check_prop_refs(props, m, f"track {label!r}: ")
        sampled.append(m.resample(fps))

    t0 = min(float(m.time[0]) for m in sampled)
    offsets = [int(round((float(m.time[0]) - t0) * fps)) for m in sampled]
    n_frames = max(o + m.n_frames for o, m in zip(offsets, sampled))

    # scene extents: robot boxes over time (a subsample of frames is plenty), and the
    # balls, so that the camera frames where they roll (up to 3 m beyond the robot: a
    # ball that flew off must not shrink the robot to a dot)
    radius = max([prop_reach(p) for p in props if p["kind"] in ("ball", "block")] + [0.0])
    bounds = []
    for m in sampled:
        idx = [m.link_names.index(lk) for lk in links]
        step = max(1, m.n_frames // 200)
        poses = m.link_poses[::step][:, idx]
        v = box_world_vertices(poses, links, boxes).reshape(-1, 3)
        blo, bhi = v.min(axis=0), v.max(axis=0)
        for pr in prop_names:
            xyz = np.clip(m.prop_pose(pr)[:, :3], blo - 3.0, bhi + 3.0)
            blo, bhi = np.minimum(blo, xyz.min(axis=0) - radius), np.maximum(bhi, xyz.max(axis=0) + radius)
        bounds.append((blo, bhi))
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
    # the floor reaches wherever a ball rolls (within 10 m: a ball that flew off must not
    # blow the floor grid up)
    for m in sampled:
        for pr in prop_names:
            xyz = np.clip(m.prop_pose(pr)[:, :3], lo - 10.0, hi + 10.0)
            extra += [xyz.min(axis=0) - radius, xyz.max(axis=0) + radius]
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
        prop_poses = m.prop_poses[:, [m.prop_names.index(pr) for pr in prop_names]]
        track_data.append({
            "label": label,
            "color": TRACK_COLORS[k % len(TRACK_COLORS)],
            "n": m.n_frames,
            "offset": off,
            "pos": _encode_vec3(poses[:, :, 0:3]),
            "quat": _encode_quat(poses[:, :, 3:7]),
            "point_names": pnames,
            "points": _encode_vec3(pts),
            "prop_names": prop_names,
            "prop_pos": _encode_vec3(prop_poses[:, :, 0:3]),
            "prop_quat": _encode_quat(prop_poses[:, :, 3:7]),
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
                "side": box_side(b),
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


@dataclass
class LinkHighlight:
    """Links to draw lit while flagged: ``time (S,)`` s, increasing; ``links`` (K link
    names, repeats allowed); ``on (S, K)`` bool. A frame lights a link when any of its
    flags held since the frame before (no flagged step is skipped by the sampling)."""

    time: np.ndarray
    links: list[str]
    on: np.ndarray

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float).reshape(-1)
        self.on = np.asarray(self.on, dtype=bool)
        self.links = list(self.links)
        if self.on.shape != (len(self.time), len(self.links)):
            raise ValueError(f"LinkHighlight.on should be (steps, links) = ({len(self.time)}, {len(self.links)}), "
                             f"got {self.on.shape}")


def _encode_highlight(hl: LinkHighlight, frame_times: np.ndarray, links: list[str]) -> dict:
    """The lit links of each frame: ``links`` (indices into the page's links) and
    ``bits`` (base64 of frames x links bytes, 1: lit)."""
    names = [lk for lk in dict.fromkeys(hl.links) if lk in links]
    per_link = np.zeros((len(hl.time), len(names)), dtype=bool)
    for k, lk in enumerate(hl.links):
        if lk in names:
            per_link[:, names.index(lk)] |= hl.on[:, k]
    if len(hl.time) == 0:
        lit = np.zeros((len(frame_times), len(names)), dtype=bool)
    else:
        lit = any_since_previous(hl.time, per_link, frame_times)
    return {"links": [links.index(lk) for lk in names],
            "bits": base64.b64encode(lit.astype(np.uint8).tobytes()).decode("ascii")}


def write_replay_html(path, tracks, boxes, props=None, fps: float = 50,
                      title: str = "evohum replay", autoplay: bool = True,
                      highlights: Sequence[LinkHighlight | None] | None = None) -> Path:
    """Write a self-contained replay page (three.js embedded, data embedded) to ``path``.

    ``tracks``: list of ``(label, Motion)``, e.g. ``[("GA", m1), ("hill climbing", m2)]``
    (a single ``Motion`` is accepted too). ``boxes``: the collision boxes
    (:class:`~evohum.physics.geometry.Box`). ``props``: prop dicts, e.g.
    ``{"kind": "bar", "height": 0.30, "x": -0.05, "width": 0.6}`` (limbo bar: axis at
    ``height`` m, across y, centred at ``y`` = 0), ``{"kind": "point", "name": "target",
    "xyz": [x, y, z]}``, ``{"kind": "trace", "point": "waist"}`` (the live position of a
    reference point from ``Motion.points``, with its path), ``{"kind": "ball", "prop":
    "ball", "radius": 0.0335}`` (a sphere of ``radius`` m that moves and turns with prop
    ``"ball"``'s pose in ``Motion.prop_poses``), ``{"kind": "block", "prop": "box", "size":
    [0.1, 0.1, 0.05]}`` (a box of those full extents in m, posed the same way),
    ``{"kind": "prop_trace", "prop": "ball"}``
    (the path of that prop's centre). Optional keys: ``color`` (``"#rrggbb"``), ``name``,
    bar ``radius``/``posts``, point ``radius``, trace ``path``.
    Motions are resampled to ``fps``. ``highlights``: per track, a
    :class:`LinkHighlight` (or None): links drawn red while flagged (evohum's runs: a
    joint's motor saturated). The file is written atomically. Returns its path.
    """
    tracks = _check_tracks(tracks)
    boxes = check_boxes(boxes, "write_replay_html")
    props = check_props(props)
    payload = _build_payload(tracks, boxes, props, fps, str(title))
    if highlights is not None:
        if len(highlights) != len(tracks):
            raise ValueError(f"highlights: one per track ({len(tracks)}), got {len(highlights)}")
        for data, hl, (_, m) in zip(payload["tracks"], highlights, tracks):
            if hl is not None:
                data["highlight"] = _encode_highlight(hl, m.resample(fps).time, payload["links"])
    payload["autoplay"] = bool(autoplay)
    three, three_desc = three_js_source()
    data = json.dumps(payload, separators=(",", ":"), allow_nan=False)
    data = data.replace("</", "<\\/")
    page = fill_template(asset("replay.html"), {
        "TITLE": html.escape(str(title)),
        "THREE_DESC": html.escape(three_desc),
        "STYLE": asset("replay.css"),
        "THREE_JS": three,
        "DATA": data,
        "APP_JS": asset("replay.js"),
    })
    path = Path(path)
    atomic_write_text(path, page)
    return path
