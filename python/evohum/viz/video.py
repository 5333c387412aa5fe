"""Off-screen replay video (mp4 or GIF) of a motion's collision boxes.

Renderer: matplotlib's Agg backend with ``mplot3d`` polygons (orthographic camera,
back faces culled, painter's sort within one collection, flat Lambert shading and a
projected shadow on a grid floor). Why: it needs no display, no GPU and no OpenGL
context (CI machines have none), matplotlib is already a dependency, and for ~130 quads a
frame it renders a 640x480 frame in a few tens of milliseconds. Boxes are convex and do
not interpenetrate much, so the painter's sort is good enough for a replay. What each
frame shows is the camera's (:mod:`evohum.viz.camera`): by default it follows the robot
and a ball near it.

Encoding: mp4 (H.264, yuv420p) through ``imageio`` + ``imageio-ffmpeg`` (the ffmpeg
binary ships inside the imageio-ffmpeg wheel); GIF through Pillow (imageio's GIF
backend) with one palette for the whole clip, so colours do not flicker. Frames are
streamed to ffmpeg; a GIF keeps its palette-indexed frames in memory until it is saved
(about 0.3 MB a frame at 640x480: use a smaller ``size`` and ``fps`` for long GIFs).

Pure numpy + matplotlib: this module must not import ``evohum._core``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from evohum.fileio import atomic_path
from evohum.physics.geometry import (
    BOX_FACES,
    Box,
    box_side,
    box_world_vertices,
    check_boxes,
    quat_to_matrix,
)
from evohum.physics.motion import Motion, read_motion_csv
from evohum.viz.camera import Camera, follow_windows, view_basis
from evohum.viz.viewer import PROP_BODY_KINDS, TRACK_COLORS, check_prop_refs, check_props, prop_reach

__all__ = ["write_video", "Camera", "Box", "sphere_quads", "ball_faces", "block_faces"]

_AZIM_DEG = 43.0  # the same start view as replay.html: from the robot's front-left
_ELEV_DEG = 17.0
_EDGE = (0.1, 0.12, 0.16, 0.45)
_LIGHT = np.array([0.45, -0.35, 1.0]) / np.linalg.norm([0.45, -0.35, 1.0])


def _hex_rgb(h: str) -> np.ndarray:
    h = h.lstrip("#")
    return np.array([int(h[i : i + 2], 16) / 255.0 for i in (0, 2, 4)])


def _tint(rgb: np.ndarray, side: int) -> np.ndarray:
    if side > 0:
        return 1 - (1 - rgb) * 0.65
    if side < 0:
        return rgb * 0.85
    return rgb


def _hull2d(p: np.ndarray) -> np.ndarray:
    """Convex hull (Andrew's monotone chain) of 2-D points ``(n, 2)``, counter-clockwise."""
    pts = sorted(set(map(tuple, np.round(p, 6))))
    if len(pts) <= 2:
        return np.asarray(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return np.asarray(lower[:-1] + upper[:-1])


def sphere_quads(n_lon: int = 24, n_lat: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A unit sphere as ``n_lon * n_lat`` quads ``(M, 4, 3)`` (the poles' are triangles
    with a repeated corner) and which of them lie on its seam ``(M,)`` bool: a band
    around a great circle tilted 0.5 rad about x, as replay.html's ball has, so that a
    roll in any direction shows."""
    lon = np.linspace(0, 2 * np.pi, n_lon + 1)
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 1)
    v = np.stack([np.cos(lat)[None, :] * np.cos(lon)[:, None], np.cos(lat)[None, :] * np.sin(lon)[:, None],
                  np.broadcast_to(np.sin(lat)[None, :], (n_lon + 1, n_lat + 1))], axis=-1)  # (lon, lat, 3)
    quads = np.stack([v[:-1, :-1], v[1:, :-1], v[1:, 1:], v[:-1, 1:]], axis=2).reshape(-1, 4, 3)
    axis = np.array([0.0, -np.sin(0.5), np.cos(0.5)])
    centre = quads.mean(axis=1)
    seam = np.abs(centre @ axis) < 0.13 * np.linalg.norm(centre, axis=1)
    return quads, seam


_SPHERE, _SEAM = sphere_quads()
_SEAM_RGB = np.array([0.96, 0.96, 0.93])


def ball_faces(pose: np.ndarray, radius: float, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A ball at ``pose`` (``[x, y, z, qw, qx, qy, qz]``, m) as world quads ``(M, 4, 3)``,
    their outward unit normals ``(M, 3)`` and colours ``(M, 3)`` (the seam lighter)."""
    rot = quat_to_matrix(np.asarray(pose[3:7], float))
    quads = np.asarray(pose[:3], float) + radius * _SPHERE @ rot.T
    nrm = _SPHERE.mean(axis=1) @ rot.T
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    colors = np.where(_SEAM[:, None], _SEAM_RGB, np.asarray(rgb, float))
    return quads, nrm, colors


#: a box's corners in units of its half extents, in the order of ``BOX_FACES``
_UNIT_BOX = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                      [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], float)


def block_faces(pose: np.ndarray, size, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box prop at ``pose`` (``[x, y, z, qw, qx, qy, qz]``, m; its centre) of full
    extents ``size`` (3,) m as world quads ``(6, 4, 3)``, their outward unit normals
    ``(6, 3)`` and colours ``(6, 3)``."""
    rot = quat_to_matrix(np.asarray(pose[3:7], float))
    centre = np.asarray(pose[:3], float)
    quads = (centre + (_UNIT_BOX * (0.5 * np.asarray(size, float))) @ rot.T)[BOX_FACES]
    nrm = quads.mean(axis=1) - centre
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return quads, nrm, np.tile(np.asarray(rgb, float), (6, 1))


def _prop_boxes(props) -> list[tuple[np.ndarray, np.ndarray]]:
    """Static (corners (8,3), rgb, edges?) boxes for the bar props; the bar is cut in pieces so
    the painter's sort stays right next to the robot."""
    out = []
    unit = _UNIT_BOX
    for p in props:
        if p["kind"] != "bar":
            continue
        rgb = _hex_rgb(p["color"])
        n = 12
        seg = p["width"] / n
        for i in range(n):
            c = np.array([p["x"], p["y"] - p["width"] / 2 + (i + 0.5) * seg, p["height"]])
            half = np.array([p["radius"], seg / 2, p["radius"]])
            out.append((c + unit * half, rgb, False))
        if p["posts"]:
            h = p["height"] + p["radius"]
            for s in (-1, 1):
                c = np.array([p["x"], p["y"] + s * (p["width"] / 2 + 0.01), h / 2])
                out.append((c + unit * np.array([0.008, 0.008, h / 2]),
                            np.array([0.54, 0.56, 0.59]), True))
    return out


def write_video(path, motion, boxes, props=None, fps: float = 25, size=(640, 480),
                progress: bool = True, title: str | None = None, camera: Camera | str | None = None) -> int:
    """Render ``motion`` (a :class:`Motion` or the path of a ``motion.csv``) off-screen.

    ``path`` ending in ``.mp4`` -> H.264 via imageio-ffmpeg; ``.gif`` -> an animated GIF.
    ``boxes``: the collision boxes; ``props``: as for
    :func:`evohum.viz.viewer.write_replay_html`. Frames are at ``t0 + k / fps`` (see
    :func:`evohum.physics.motion.sample_times`), each exactly ``size = (width, height)`` pixels.
    ``camera``: a :class:`~evohum.viz.camera.Camera` or a mode's name: ``"follow"``
    keeps the robot large and follows it and a ball near it; ``"fixed"`` frames
    everywhere the robot and its props go, in one window for the whole clip; the
    default, ``"auto"``, follows when the scene has a ball or a block.
    Shows a tqdm progress bar when ``progress``. Written atomically. Returns the number
    of frames.
    """
    camera = Camera.of(camera)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise ValueError(f"{path}: video must end in .mp4 or .gif, got {path.suffix!r}")
    if not isinstance(motion, Motion):
        motion = read_motion_csv(motion)
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), got {size!r}") from None
    if width < 16 or height < 16:
        raise ValueError(f"size must be at least 16x16 pixels, got {width}x{height}")
    if suffix == ".mp4" and (width % 2 or height % 2):
        raise ValueError(f"an mp4 (yuv420p) needs an even width and height, got {width}x{height}")
    boxes = check_boxes(boxes, "write_video")
    props = check_props(props)
    for p in props:
        if p["kind"] == "trace" and p["point"] not in motion.points:
            raise ValueError(
                f"trace of reference point {p['point']!r}, but the motion has only "
                f"{sorted(motion.points) or 'no points'}"
            )
    check_prop_refs(props, motion)
    m = motion.resample(fps)
    verts = box_world_vertices(m.link_poses, m.link_names, boxes)  # (F, nb, 8, 3)
    n_frames = m.n_frames

    renderer = _Renderer(m, verts, boxes, props, width, height, title, camera)
    from tqdm import tqdm

    bar = tqdm(total=n_frames, desc=f"video {path.name}", unit="frame", disable=not progress,
               leave=True, dynamic_ncols=True)
    try:
        with atomic_path(path, suffix=".tmp" + suffix) as tmp:
            (_write_mp4 if suffix == ".mp4" else _write_gif)(str(tmp), renderer, n_frames, fps, bar)
    finally:
        bar.close()
        renderer.close()
    return n_frames


def _write_mp4(tmp: str, renderer, n: int, fps: float, bar) -> None:
    try:
        import imageio.v2 as iio
        import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary)
    except ImportError as e:
        raise RuntimeError(
            "mp4 output needs imageio and imageio-ffmpeg: pip install 'evohum[video]' "
            "(or pip install imageio imageio-ffmpeg)"
        ) from e
    writer = iio.get_writer(
        tmp, format="FFMPEG", mode="I", fps=float(fps), codec="libx264",
        pixelformat="yuv420p", quality=7, macro_block_size=2, ffmpeg_log_level="error",
        output_params=["-movflags", "+faststart"],
    )
    try:
        for k in range(n):
            writer.append_data(renderer.frame(k))
            bar.update(1)
    finally:
        writer.close()


def _write_gif(tmp: str, renderer, n: int, fps: float, bar) -> None:
    from PIL import Image

    # one palette for the whole clip, from the first, middle and last frames
    keys = sorted({0, n // 2, n - 1})
    sample = np.concatenate([renderer.frame(k) for k in keys], axis=0)
    # the props' small markers would lose their colour to the median cut: give each a
    # swatch so it gets palette entries of its own
    swatch_rows = max(2, sample.shape[0] // 50)
    for rgb in renderer.key_colors():
        sw = np.empty((swatch_rows, sample.shape[1], 3), np.uint8)
        sw[:] = np.round(np.asarray(rgb) * 255).astype(np.uint8)
        sample = np.concatenate([sample, sw], axis=0)
    palette = Image.fromarray(sample).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    frames = []
    for k in range(n):
        im = Image.fromarray(renderer.frame(k)).quantize(palette=palette, dither=Image.Dither.NONE)
        frames.append(im)
        bar.update(1)
    duration = max(20, int(round(1000.0 / fps)))  # ms; GIF players clamp below 20 ms
    frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                   duration=duration, loop=0, optimize=False, disposal=1)


def _padded(polys: list[np.ndarray]) -> np.ndarray:
    """Polygons of different lengths as one ``(n, max_len, 3)`` array, each padded with
    its last vertex. Why: mplot3d pads a ragged list with uninitialised memory, which it
    masks but still projects, and that can overflow (a RuntimeWarning) once a ball's
    many-cornered shadow makes the padding long."""
    if not polys:
        return np.zeros((0, 3, 3))
    n = max(len(q) for q in polys)
    return np.stack([np.concatenate([q, np.repeat(q[-1:], n - len(q), axis=0)]) for q in polys])


class _Renderer:
    """One matplotlib figure, re-posed for every frame."""

    def __init__(self, m: Motion, verts: np.ndarray, boxes: list[Box], props: list[dict],
                 width: int, height: int, title: str | None, camera: Camera | None = None):
        """One function because the scene's pieces are built once, in drawing order, from the same arrays."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

        self.m, self.verts, self.props = m, verts, props
        self.camera = Camera.of(camera)
        self.width, self.height = width, height
        dpi = 100.0
        self.fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="#eef1f5")
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.fig.add_axes((0, 0, 1, 1), projection="3d")
        self.ax = ax
        ax.set_axis_off()
        ax.set_facecolor("#eef1f5")
        ax.computed_zorder = False
        ax.set_proj_type("ortho")
        ax.view_init(elev=_ELEV_DEG, azim=_AZIM_DEG)
        az, el = np.radians(_AZIM_DEG), np.radians(_ELEV_DEG)
        self.view = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])

        base = _hex_rgb(TRACK_COLORS[0])
        self.box_rgb = np.array([_tint(base, box_side(b)) for b in boxes])
        self.static = _prop_boxes(props)

        # scene bounds (robot over time, props), equal scale on all axes
        pts = [verts.reshape(-1, 3)]
        pts += [c for c, _, _ in self.static]
        pts += [np.asarray(p["xyz"])[None] for p in props if p["kind"] == "point"]
        pts += [m.points[p["point"]] for p in props if p["kind"] == "trace"]
        # a ball: in the picture wherever it rolls (up to 3 m beyond the robot's reach, so a
        # ball that flew off does not shrink the robot to a dot)
        rlo, rhi = pts[0].min(axis=0), pts[0].max(axis=0)
        self.balls = [(m.prop_pose(p["prop"]), p["radius"], _hex_rgb(p["color"]))
                      for p in props if p["kind"] == "ball"]
        self.blocks = [(m.prop_pose(p["prop"]), p["size"], _hex_rgb(p["color"]))
                       for p in props if p["kind"] == "block"]
        for p in props:
            if p["kind"] not in ("ball", "block"):
                continue
            xyz, radius = np.clip(m.prop_pose(p["prop"])[:, :3], rlo - 3.0, rhi + 3.0), prop_reach(p)
            pts += [xyz - radius, xyz + radius]
        pts += [np.clip(m.prop_pose(p["prop"])[:, :3], rlo - 3.0, rhi + 3.0)
                for p in props if p["kind"] == "prop_trace"]
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        lo[2] = 0.0
        hi[2] = max(hi[2], 0.05)
        centre = (lo + hi) / 2
        half = max(float(np.max(hi[:2] - lo[:2])) / 2, 0.15) + 0.12
        ztop = max(float(hi[2]) + 0.04, 0.2)
        xl = (centre[0] - half, centre[0] + half)
        yl = (centre[1] - half, centre[1] + half)
        zl = (0.0, ztop)
        ax.set_xlim(*xl)
        ax.set_ylim(*yl)
        ax.set_zlim(*zl)
        ax.set_box_aspect((2 * half, 2 * half, ztop), zoom=1.75)
        self.windows = None
        mode = self.camera.mode
        if mode == "auto":
            mode = "follow" if self.balls or self.blocks else "fixed"
        if mode == "follow":
            self.windows = self._follow()
            # a window on the robot sees the floor behind it too: lay it 1.5 m around the robot
            xl = (min(xl[0], float(rlo[0]) - 1.5), max(xl[1], float(rhi[0]) + 1.5))
            yl = (min(yl[0], float(rlo[1]) - 1.5), max(yl[1], float(rhi[1]) + 1.5))

        # floor and grid (0.1 m), always drawn first
        floor = Poly3DCollection([[(xl[0], yl[0], 0), (xl[1], yl[0], 0), (xl[1], yl[1], 0),
                                   (xl[0], yl[1], 0)]], facecolor="#dde2e8", edgecolor="none",
                                 zorder=0)
        ax.add_collection3d(floor)
        floor.set_clip_on(False)
        segs = []
        for gx in np.arange(np.ceil(xl[0] * 10), np.floor(xl[1] * 10) + 1) / 10:
            segs.append([(gx, yl[0], 0), (gx, yl[1], 0)])
        for gy in np.arange(np.ceil(yl[0] * 10), np.floor(yl[1] * 10) + 1) / 10:
            segs.append([(xl[0], gy, 0), (xl[1], gy, 0)])
        grid = Line3DCollection(segs, colors="#b9c1cb", linewidths=0.6, zorder=0.5)
        ax.add_collection3d(grid)
        grid.set_clip_on(False)

        self.shadow = Poly3DCollection([], facecolor=(0.1, 0.12, 0.16, 0.16), edgecolor="none",
                                       zorder=1)
        ax.add_collection3d(self.shadow)
        self.shadow.set_clip_on(False)
        self.solid = Poly3DCollection([], edgecolor=_EDGE, linewidths=0.45,
                                      zorder=2)
        ax.add_collection3d(self.solid)
        self.solid.set_clip_on(False)

        self.traces = []
        for p in props:
            rgb = _hex_rgb(p["color"])
            if p["kind"] == "point":
                ax.plot([p["xyz"][0]] * 2, [p["xyz"][1]] * 2, [0, p["xyz"][2]], color=rgb,
                        alpha=0.5, lw=0.8, zorder=3)
                ax.scatter([p["xyz"][0]], [p["xyz"][1]], [p["xyz"][2]], color=rgb, s=40,
                           depthshade=False, zorder=4)
            elif p["kind"] == "trace":
                xyz = m.points[p["point"]]
                (line,) = ax.plot(xyz[:1, 0], xyz[:1, 1], xyz[:1, 2], color=rgb, lw=1.0,
                                  alpha=0.8, zorder=3)
                dot = ax.scatter(xyz[:1, 0], xyz[:1, 1], xyz[:1, 2], color=rgb, s=18,
                                 depthshade=False, zorder=5)
                self.traces.append((xyz, line if p["path"] else None, dot))
            elif p["kind"] == "prop_trace":
                # under the robot and the ball (zorder 1.5): the path is on the floor
                xyz = m.prop_pose(p["prop"])[:, :3]
                (line,) = ax.plot(xyz[:1, 0], xyz[:1, 1], xyz[:1, 2], color=rgb, lw=1.2,
                                  alpha=0.85, zorder=1.5)
                self.traces.append((xyz, line, None))
        if title:
            self.fig.text(0.015, 0.975, title, ha="left", va="top", fontsize=10,
                          color="#1d2430", weight="bold")
        self.clock = self.fig.text(0.015, 0.02, "", ha="left", va="bottom", fontsize=10,
                                   color="#1d2430", family="monospace")

    def _follow(self):
        """The follow camera's windows (see :func:`~evohum.viz.camera.follow_windows`) and
        what puts them on screen: per frame the 3-D cube ``(centre (F, 3), half side (F,))``
        to give matplotlib as its limits."""
        bodies = [(poses[:, :3], radius) for poses, radius, _ in self.balls]
        bodies += [(poses[:, :3], 0.5 * float(np.linalg.norm(size))) for poses, size, _ in self.blocks]
        # the scene's fixed pieces near the robot (a limbo bar and its posts, a target point)
        n = self.m.n_frames
        bodies += [(np.broadcast_to(c.mean(axis=0), (n, 3)), 0.5 * float(np.linalg.norm(np.ptp(c, axis=0))))
                   for c, _, _ in self.static]
        bodies += [(np.broadcast_to(np.asarray(p["xyz"], float), (n, 3)), 0.0) for p in self.props if p["kind"] == "point"]
        centre, half = follow_windows(self.verts.reshape(n, -1, 3), bodies, self.m.time,
                                      self.width / self.height, self.camera, _ELEV_DEG, _AZIM_DEG)
        # calibrate matplotlib's orthographic projection: a cube of half side 1 m shows
        # ``scale`` pixels a metre, its centre ``offset`` pixels from the frame's centre
        right, up, towards = view_basis(_ELEV_DEG, _AZIM_DEG)
        self._set_cube(np.zeros(3), 1.0)
        self.canvas.draw()
        px = self.pixels(np.array([np.zeros(3), right]))
        scale = float(px[1, 0] - px[0, 0])
        offset = px[0] - 0.5 * np.array([self.width, self.height])
        side = 2.0 * scale * half / self.height  # pixels a metre: scale / side = (height / 2) / half
        depth = float(np.mean(self.verts @ towards))
        cube = (centre[:, :1] + offset[0] * side[:, None] / scale) * right \
            + (centre[:, 1:] - offset[1] * side[:, None] / scale) * up + depth * towards
        return cube, side

    def _set_cube(self, centre: np.ndarray, half: float) -> None:
        self.ax.set_xlim(centre[0] - half, centre[0] + half)
        self.ax.set_ylim(centre[1] - half, centre[1] + half)
        self.ax.set_zlim(centre[2] - half, centre[2] + half)
        self.ax.set_box_aspect((1, 1, 1), zoom=1.0)

    def pixels(self, xyz: np.ndarray) -> np.ndarray:
        """World points ``(n, 3)`` m as pixels ``(n, 2)`` (column, row from the top) of the
        frame as posed now (after :meth:`frame`)."""
        from mpl_toolkits.mplot3d import proj3d

        xyz = np.asarray(xyz, float).reshape(-1, 3)
        x, y, _ = proj3d.proj_transform(xyz[:, 0], xyz[:, 1], xyz[:, 2], self.ax.get_proj())
        d = self.ax.transData.transform(np.column_stack([x, y]))
        return np.column_stack([d[:, 0], self.height - d[:, 1]])

    def _faces(self, k: int):
        cubes = [(self.verts[k, b], self.box_rgb[b], True) for b in range(self.verts.shape[1])]
        cubes += self.static
        polys, colors, edges, shadows = [], [], [], []
        for corners, rgb, edged in cubes:
            quads = corners[BOX_FACES]  # (6, 4, 3)
            nrm = np.cross(quads[:, 1] - quads[:, 0], quads[:, 2] - quads[:, 0])
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
            lit = 0.5 + 0.5 * np.clip(nrm @ _LIGHT, 0, 1)
            for f in np.nonzero(nrm @ self.view > 1e-9)[0]:
                polys.append(quads[f])
                colors.append((*(rgb * lit[f]), 1.0))
                edges.append(_EDGE if edged else (*(rgb * lit[f]), 1.0))
            # shadow: the corners projected along the light onto the floor
            lift = np.clip(corners[:, 2], 0, None)
            flat = corners[:, :2] - _LIGHT[None, :2] * (lift / _LIGHT[2])[:, None]
            hull = _hull2d(flat)
            if len(hull) >= 3:
                shadows.append(np.column_stack([hull, np.full(len(hull), 0.0005)]))
        bodies = [(*ball_faces(poses[k], radius, rgb), False) for poses, radius, rgb in self.balls]
        bodies += [(*block_faces(poses[k], size, rgb), True) for poses, size, rgb in self.blocks]
        for quads, nrm, rgbs, edged in bodies:
            lit = 0.5 + 0.5 * np.clip(nrm @ _LIGHT, 0, 1)
            for f in np.nonzero(nrm @ self.view > 1e-9)[0]:
                polys.append(quads[f])
                colors.append((*(rgbs[f] * lit[f]), 1.0))
                edges.append(_EDGE if edged else (*(rgbs[f] * lit[f]), 1.0))  # a ball has no edge lines
            corners = quads.reshape(-1, 3)
            flat = corners[:, :2] - _LIGHT[None, :2] * (np.clip(corners[:, 2], 0, None) / _LIGHT[2])[:, None]
            hull = _hull2d(flat)
            if len(hull) >= 3:
                shadows.append(np.column_stack([hull, np.full(len(hull), 0.0005)]))
        return polys, colors, edges, shadows

    def frame(self, k: int) -> np.ndarray:
        polys, colors, edges, shadows = self._faces(k)
        self.solid.set_verts(polys)
        self.solid.set_facecolor(colors)
        self.solid.set_edgecolor(edges)
        self.shadow.set_verts(_padded(shadows))
        for xyz, line, dot in self.traces:
            if line is not None:
                line.set_data_3d(xyz[: k + 1, 0], xyz[: k + 1, 1], xyz[: k + 1, 2])
            if dot is not None:
                dot._offsets3d = (xyz[k : k + 1, 0], xyz[k : k + 1, 1], xyz[k : k + 1, 2])
        clock = f"t = {self.m.time[k]:6.2f} s"
        if self.windows is not None:
            cube, side = self.windows
            self._set_cube(cube[k], float(side[k]))
            for poses, _, _ in self.balls:  # it may have rolled out of the picture: how far, as the filmstrip says
                clock += f"   ball {poses[k, 0] - poses[0, 0]:+.2f} m"
        self.clock.set_text(clock)
        self.canvas.draw()
        img = np.asarray(self.canvas.buffer_rgba())[..., :3]
        h, w = img.shape[:2]
        if (w, h) != (self.width, self.height):  # float round-off of figsize * dpi
            out = np.full((self.height, self.width, 3), 238, np.uint8)
            out[: min(h, self.height), : min(w, self.width)] = img[: self.height, : self.width]
            img = out
        return np.ascontiguousarray(img)

    def key_colors(self) -> list[np.ndarray]:
        """Colours of the point, trace, ball, block and prop path props (RGB in 0..1)."""
        return [_hex_rgb(p["color"]) for p in self.props if p["kind"] in ("point", "trace", *PROP_BODY_KINDS)]

    def close(self) -> None:
        self.fig.clear()
