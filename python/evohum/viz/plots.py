"""The run directory's figures: fitness.png and fall_rate.png (the paper's Fig. 5, GA
and hill climbing together), filmstrip.png (snapshots as in Fig. 3 and 4) and an
archive's map (archive.png, MAP-Elites)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from evohum.rundir import read_history  # noqa: E402,F401  (re-exported: plots.read_history)
from evohum.physics.geometry import BOX_FACES, Box, box_world_vertices  # noqa: E402
from evohum.physics.motion import Motion  # noqa: E402
from evohum.physics.torques import TorqueTrace  # noqa: E402
from evohum.search.registry import labels  # noqa: E402
from evohum.viz.camera import footprint_gap  # noqa: E402
from evohum.viz.video import ball_faces, block_faces  # noqa: E402
from evohum.viz.viewer import check_prop_refs, check_props  # noqa: E402

__all__ = ["read_history", "plot_fitness", "plot_fall_rate", "plot_filmstrip", "filmstrip_times", "plot_torques", "plot_archive"]

#: The algorithms' names and colours in figures (the registry's)
LABELS = labels("label")
COLORS = {name: c for name, c in labels("color").items() if c}


def plot_archive(archive, path: str | Path, title: str) -> Path:
    """An archive's map (:class:`evohum.search.mapelites.Archive`): each cell coloured by
    its elite's fitness (empty cells blank), and a star on the cells whose elite holds
    the task's verdicts."""
    grid = archive.grid()
    x, y = archive.edges(0), archive.edges(1)
    fig, ax = plt.subplots(figsize=(6.0, 4.8))
    mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(grid).T, cmap="viridis", shading="flat")
    fig.colorbar(mesh, ax=ax, label="fitness of the cell's elite")
    marked = [e for e in archive.elites if e.marked]
    if marked:
        cx = [0.5 * (x[e.cell[0]] + x[e.cell[0] + 1]) for e in marked]
        cy = [0.5 * (y[e.cell[1]] + y[e.cell[1] + 1]) for e in marked]
        ax.scatter(cx, cy, marker="*", s=90, color="white", edgecolors="black", linewidths=0.8,
                   label="elite holds the task's verdict")
        ax.legend(fontsize=8, loc="upper right")
    d0, d1 = archive.descriptors
    ax.set_xlabel(d0.label or d0.metric)
    ax.set_ylabel(d1.label or d1.metric)
    ax.set_title(f"{title}: {len(archive.elites)} of {grid.size} cells filled, {len(marked)} with the verdict",
                 fontsize=9)
    return _save(fig, path)


def plot_archive_course(archive, path: str | Path, title: str) -> Path:
    """An archive's course against evaluations: filled and marked cells (left axis) and
    the QD-score (right axis)."""
    c = archive.course
    evals = [r["evaluations"] for r in c]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(evals, [r["elites"] for r in c], color="#8e44ad", label="filled cells")
    ax.plot(evals, [r["behaviours"] for r in c], color="#27ae60", label="cells holding the verdict")
    ax.set_xlabel("evaluations")
    ax.set_ylabel(f"cells (of {archive.bins[0] * archive.bins[1]})")
    ax.grid(alpha=0.3)
    right = ax.twinx()
    right.plot(evals, [r["qd_score"] for r in c], color="0.4", ls="--", label="QD-score (right)")
    right.set_ylabel("QD-score (elites' fitness summed)")
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="upper left")
    ax.set_title(f"{title}: its course", fontsize=9)
    return _save(fig, path)


def _save(fig, path: str | Path, *, dpi: int = 120, tight: bool = True) -> Path:
    """Write the figure atomically and close it. ``tight``: crop to the drawn content (a
    second draw; a figure with constrained layout needs none)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None)
    plt.close(fig)
    tmp.replace(path)
    return path


def plot_fitness(history: dict, path: str | Path, task: str) -> Path:
    """Best-so-far (solid) and per-generation best and mean fitness against generation."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for alg, h in history.items():
        c = COLORS.get(alg, None)
        ax.plot(h["generation"], h["best_so_far"], color=c, lw=2, label=f"{LABELS.get(alg, alg)}: best so far")
        ax.plot(h["generation"], h["best_fitness"], color=c, lw=0.8, alpha=0.6, label="  best of generation")
        ax.plot(h["generation"], h["mean_fitness"], color=c, lw=0.8, ls=":", alpha=0.8, label="  mean of generation")
    ax.set_xlabel("generation (hill climbing: block of population-size evaluations)")
    ax.set_ylabel("fitness")
    ax.set_title(f"{task}: best fitness")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path)


def plot_fall_rate(history: dict, path: str | Path, task: str) -> Path:
    """Share of each generation's evaluations that fell."""
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    for alg, h in history.items():
        ax.plot(h["generation"], 100 * h["fall_rate"], color=COLORS.get(alg), lw=1.5, label=LABELS.get(alg, alg))
    ax.set_ylim(-2, 102)
    ax.set_xlabel("generation (hill climbing: block of population-size evaluations)")
    ax.set_ylabel("fall rate (%)")
    ax.set_title(f"{task}: fall rate")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


#: m: how far beyond the robot's reach a filmstrip still frames a ball
BALL_VIEW = 0.5


def _draw_robot(ax, corners: np.ndarray, boxes: Sequence[Box], color: str, balls: Sequence[tuple] = (),
                blocks: Sequence[tuple] = ()) -> None:
    """The robot's boxes, each ``(pose (7,), radius m, "#rrggbb")`` of ``balls`` as a
    shaded sphere and each ``(pose (7,), size (3,) m, "#rrggbb")`` of ``blocks`` as a
    shaded box, in one collection, so that mplot3d's depth sort orders their faces."""
    faces = [corners[b][face] for b in range(len(boxes)) for face in BOX_FACES]
    shade = []
    edges = [(0, 0, 0, 0.35)] * len(faces)
    for b in range(len(boxes)):
        base = np.array(matplotlib.colors.to_rgb(color))
        if boxes[b].link.startswith("left_"):
            base = 0.65 * base + 0.35
        for k in range(len(BOX_FACES)):
            shade.append((*(base * (0.75 + 0.25 * (k % 2))), 1.0))
    light = np.array([0.45, -0.35, 1.0]) / np.linalg.norm([0.45, -0.35, 1.0])  # the video's light
    for pose, radius, ball_color in balls:
        quads, nrm, rgbs = ball_faces(pose, radius, matplotlib.colors.to_rgb(ball_color))
        lit = 0.55 + 0.45 * np.clip(nrm @ light, 0, 1)
        faces += list(quads)
        rgba = [(*(c * v), 1.0) for c, v in zip(rgbs, lit)]
        shade += rgba
        edges += rgba  # no edge lines: a ball, not a box
    for pose, size, block_color in blocks:
        quads, nrm, rgbs = block_faces(pose, size, matplotlib.colors.to_rgb(block_color))
        lit = 0.55 + 0.45 * np.clip(nrm @ light, 0, 1)
        faces += list(quads)
        shade += [(*(c * v), 1.0) for c, v in zip(rgbs, lit)]
        edges += [(0, 0, 0, 0.35)] * len(quads)
    ax.add_collection3d(Poly3DCollection(faces, facecolors=shade, edgecolors=edges, linewidths=0.3))


def filmstrip_times(motions: Sequence[tuple[str, Motion]], props: Sequence[dict] = ()) -> list[float]:
    """The filmstrip's default snapshot times (s): six evenly spaced over the longest
    motion (0, 4, ... 20 s for the paper's 20 s); with a ball or a block that leaves the
    robot (a kick), 0, four snapshots up to when it is 0.8 BALL_VIEW m from the robot's
    footprint (the last moment a panel frames it), and the end, so that the kick itself is seen and not only its outcome."""
    end = max(float(m.time[-1]) for _, m in motions)
    even = [end * k / 5 for k in range(6)]
    gone = []
    for _, m in motions:
        if not m.prop_names:
            continue
        xy = m.link_poses[:, :, :2]
        foot_lo, foot_hi = xy.min(axis=1), xy.max(axis=1)
        for p in check_props(props):
            if p["kind"] not in ("ball", "block") or p["prop"] not in m.prop_names:
                continue
            at = m.prop_pose(p["prop"])[:, :2]
            out = np.nonzero(footprint_gap(foot_lo, foot_hi, at) > 0.8 * BALL_VIEW)[0]  # the last snapshot still frames it
            if len(out):
                gone.append(float(m.time[out[0]]))
    if not gone or max(gone) > 0.6 * end:
        return even
    t_out = max(gone)
    return [t_out * k / 4 for k in range(5)] + [end]


def _panel_views(motion: Motion, frames: Sequence[int], corners: np.ndarray, props: Sequence[dict]):
    """A filmstrip row's views: ``(centres (panels, 2) m, half side m, top m)``.

    Each panel is framed on the robot at that moment and on a ball or block within
    BALL_VIEW m of it (a kicked ball that rolls metres away must not shrink the robot to a
    dot), at one scale for the whole row so that its poses compare, and up to the robot's
    top (or a bar's, a target's): the room above is empty. A ball out of the view is not
    drawn and its path is clipped to the view; the heading says how far it went."""
    xy = motion.link_poses[frames, :, :2]  # (panels, links, 2)
    foot_lo, foot_hi = xy.min(axis=1), xy.max(axis=1)
    lo, hi = foot_lo.copy(), foot_hi.copy()
    for p in props:
        if p["kind"] not in ("ball", "block"):
            continue
        at = motion.prop_pose(p["prop"])[frames, :2]
        near = np.all((at >= foot_lo - BALL_VIEW) & (at <= foot_hi + BALL_VIEW), axis=1)
        lo[near], hi[near] = np.minimum(lo[near], at[near]), np.maximum(hi[near], at[near])
    half = max(0.32, 0.5 * float(np.max(hi - lo)) + 0.12)
    tops = [float(corners[..., 2].max())] + [float(q["height"]) + 0.02 for q in props if q["kind"] == "bar"]
    tops += [float(q["xyz"][2]) for q in props if q["kind"] == "point"]
    return 0.5 * (lo + hi), half, max(tops) + 0.05


def plot_filmstrip(
    motions: Sequence[tuple[str, Motion]],
    boxes: Sequence[Box],
    path: str | Path,
    times: Sequence[float] | None = None,
    props: Sequence[dict] = (),
    title: str = "",
) -> Path:
    """Snapshots of each motion (one row per motion) at ``times`` (s; default
    :func:`filmstrip_times`), drawn in 3D, each framed on the robot and a ball near it.

    ``props``: as for :func:`evohum.viz.viewer.write_replay_html`; a ``"ball"`` or a
    ``"block"`` is drawn at its pose in each snapshot, a ``"prop_trace"`` as its path so far."""
    props = check_props(props)
    if times is None:
        times = filmstrip_times(motions, props)
    n_rows, n_cols = len(motions), len(times)
    fig = plt.figure(figsize=(2.2 * n_cols, 2.6 * n_rows))
    for r, (label, motion) in enumerate(motions):
        check_prop_refs(props, motion, f"filmstrip row {label!r}: ")
        frames = [int(np.argmin(np.abs(motion.time - t))) for t in times]
        corners = box_world_vertices(motion.link_poses[frames], motion.link_names, boxes)
        centres, half, ztop = _panel_views(motion, frames, corners, props)
        for c, (t, k) in enumerate(zip(times, frames)):
            centre = centres[c]
            inside = (lambda p, centre=centre: np.all(np.abs(p[..., :2] - centre) <= half, axis=-1))
            ax = fig.add_subplot(n_rows, n_cols, r * n_cols + c + 1, projection="3d")
            shown = [p for p in props if p["kind"] in ("ball", "block") and inside(motion.prop_pose(p["prop"])[k])]
            balls = [(motion.prop_pose(p["prop"])[k], p["radius"], p["color"]) for p in shown if p["kind"] == "ball"]
            blocks = [(motion.prop_pose(p["prop"])[k], p["size"], p["color"]) for p in shown if p["kind"] == "block"]
            _draw_robot(ax, corners[c], boxes, COLORS.get(label, "#1f5fa8"), balls, blocks)
            for prop in props:
                if prop.get("kind") == "bar":
                    ax.plot([prop.get("x", 0.0)] * 2, [-0.3, 0.3], [prop["height"]] * 2, color="#a02020", lw=2)
                elif prop.get("kind") == "point":
                    x, y, z = prop["xyz"]
                    ax.scatter([x], [y], [z], color="#20a040", s=12)
                elif prop["kind"] == "prop_trace":  # the path so far, on the floor
                    so_far = motion.prop_pose(prop["prop"])[: k + 1, :3]
                    so_far = so_far[inside(so_far)]
                    ax.plot(so_far[:, 0], so_far[:, 1], so_far[:, 2], color=prop["color"], lw=1.0, alpha=0.9)
            ax.set_xlim(centre[0] - half, centre[0] + half)
            ax.set_ylim(centre[1] - half, centre[1] + half)
            ax.set_zlim(0, ztop)
            ax.set_box_aspect((1, 1, ztop / (2 * half)), zoom=1.25)
            ax.view_init(elev=12, azim=-70)
            xx, yy = np.meshgrid(np.linspace(centre[0] - half, centre[0] + half, 2), np.linspace(centre[1] - half, centre[1] + half, 2))
            ax.plot_surface(xx, yy, np.zeros_like(xx), color="#cccccc", alpha=0.3)
            ax.set_xticks([]), ax.set_yticks([]), ax.set_zticks([])
            at = float(motion.time[k])  # whole seconds as the paper's, tenths for a short motion
            heading = f"{at:.0f} s" if abs(at - round(at)) < 0.05 else f"{at:.1f} s"
            for p in props:
                if p["kind"] == "ball":  # how far the ball has gone along x from its start
                    course = motion.prop_pose(p["prop"])
                    heading += f", ball {course[k, 0] - course[0, 0]:+.2f} m"
            ax.set_title(heading, fontsize=9)
            if c == 0:
                ax.text2D(-0.1, 0.5, LABELS.get(label, label), transform=ax.transAxes, rotation=90, va="center", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(wspace=0.0, hspace=0.15)
    return _save(fig, path)


def plot_torques(traces: Sequence[tuple[str, TorqueTrace]], rows: Sequence[Sequence[str]], path: str | Path,
                 title: str) -> Path:
    """``torques.png``: one row per joint group (``rows``: each group's joints, the
    right one first, its mirror drawn dashed), one column per ``(label, trace)``: the
    torques against time, the group's effort as dashed black lines, and the steps at
    which any of its joints was saturated (at or over its effort) shaded red."""
    traces, rows = list(traces), [list(r) for r in rows]
    n_rows, n_cols = max(1, len(rows)), max(1, len(traces))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(5.2 * n_cols, 1.9 * n_rows + 0.6), sharex=True, squeeze=False,
                             layout="constrained")
    for c, (label, trace) in enumerate(traces):
        for r, joints in enumerate(rows):
            ax = axes[r][c]
            idx = [trace.joint_names.index(j) for j in joints]
            sat = trace.saturated[:, idx].any(axis=1)
            # one artist for every saturated stretch (there can be thousands)
            ax.fill_between(trace.time, 0, 1, where=sat, step="pre", transform=ax.get_xaxis_transform(),
                            color="#d62728", alpha=0.18, lw=0)
            for k, j in enumerate(idx):
                ax.plot(trace.time, trace.torque[:, j], color=COLORS.get(label, "#1f5fa8"), lw=0.7 if k == 0 else 0.5,
                        ls="-" if k == 0 else "--", alpha=1.0 if k == 0 else 0.7)
                at = trace.saturated[:, j]  # a stretch of a step or two is thinner than a pixel: mark its points
                ax.plot(trace.time[at], trace.torque[at, j], ".", color="#d62728", ms=2.5)
            for e in sorted({float(trace.effort[j]) for j in idx}):
                for sign in (-1, 1):
                    ax.axhline(sign * e, color="k", ls="--", lw=0.7, alpha=0.6)
            peak = float(np.abs(trace.torque[:, idx]).max()) if len(trace.time) else 0.0
            share = 100.0 * float(sat.mean()) if len(sat) else 0.0
            ax.set_ylabel(f"{joints[0]}\n(N·m)", fontsize=7)
            ax.text(0.99, 0.95, f"peak {peak:.2f} / effort {float(trace.effort[idx[0]]):g} N·m, "
                    f"saturated {share:.1f} % of steps", transform=ax.transAxes, ha="right", va="top", fontsize=6.5)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            if r == 0:
                ax.set_title(LABELS.get(label, label), fontsize=9)
        axes[-1][c].set_xlabel("time (s)")
    fig.suptitle(f"{title}: joint torques (solid: right joint, dashed: its mirror; black dashes: effort; "
                 "shaded: at or over it)", fontsize=9)
    return _save(fig, path, dpi=110, tight=False)
