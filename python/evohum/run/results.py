"""A run's results: ``best.json``, the replay of its genomes, ``trajectory.csv``,
``motion.csv``, ``torques.csv`` and the figures (``fitness.png``, ``fall_rate.png``,
``filmstrip.png``, ``torques.png``, ``replay.html``), and an archive's ``archive.csv`` and
``archive.png``.

The experiment writes them at the end of a run; ``python -m evohum.replay`` rebuilds
them from a ``best.json``. A ``best.json`` is self-contained: it records what its
genomes need to be replayed anywhere (task id, options and file, episode layout,
physics, the model's hash, the evohum and ODE versions), see :func:`best_json`.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from evohum._version import __version__
from evohum.fileio import atomic_write_text, csv_text, format_float
from evohum.physics.config import PhysicsConfig
from evohum.physics.model import Model
from evohum.physics.motion import Motion, write_motion_csv
from evohum.physics.simulator import Simulator, ode_info
from evohum.physics.spec import EpisodeSpec
from evohum.physics.torques import TorqueTrace, at_range_stop, write_torques_csv
from evohum.rundir import (  # noqa: F401  (BEST_FORMAT, genome_from_best: re-exported, their old home)
    BEST_FORMAT,
    HISTORY,
    TRAJECTORY,
    genome_from_best,
    read_history,
    write_best,
    write_trajectory,
)
from evohum.search.genome import to_json
from evohum.search.mapelites import Archive
from evohum.search.registry import labels
from evohum.tasks import Task

__all__ = ["BEST_FORMAT", "ALGORITHM_LABELS", "episode_json", "file_sha256", "task_file_json", "versions_json",
           "best_json", "write_best_json", "genome_from_best", "replay_best", "Replayed", "write_motion_files", "write_figures", "saturation_highlights",
           "evolved_joints", "write_archive", "ARCHIVE_FIELDS", "COURSE_FIELDS", "archive_stem", "read_archive", "best_of_cell"]

#: How the figures and the viewer name the algorithms of a run (the registry's track labels).
ALGORITHM_LABELS = labels("track_label")


def episode_json(spec: EpisodeSpec, physics: PhysicsConfig) -> dict:
    """The episode layout a saved genome needs to be replayed."""
    return {"n_slots": spec.n_slots, "steps_per_slot": spec.steps_per_slot,
            "dt": physics.dt, "speed": spec.speed, "hold_steps": spec.hold_steps,
            "groups": [{"name": g.name, "joints": list(g.joints)} for g in spec.groups],
            "fall_on_contact": list(spec.fall_on_contact), "stop_at_fall": spec.stop_at_fall}


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def task_file_json(path: str | Path | None) -> dict | None:
    """``{"path", "sha256"}`` of the file a task was loaded from (None: a built-in task)."""
    if path is None:
        return None
    return {"path": str(path), "sha256": file_sha256(path)}


def versions_json(physics: PhysicsConfig | None = None) -> dict:
    """The versions that decide a result's bits: evohum, ODE's version and build, and
    with the MuJoCo engine MuJoCo's version."""
    from evohum.physics.engines import engine_versions

    return {"evohum": __version__, "ode": ode_info(), **({} if physics is None else engine_versions(physics))}


def best_json(task: Task, spec: EpisodeSpec, physics: PhysicsConfig, model: Model,
              algorithms: Mapping[str, dict], *, task_file: str | Path | None = None, seed: int = 0) -> dict:
    """The content of ``best.json``. ``algorithms``: {name: entry}, each entry holding
    ``genome`` (one chromosome per joint group, as :func:`evohum.genome.to_json`
    gives), ``fitness``, ``fell``, ``metrics`` and whatever else the caller records.
    A task scored in perturbed worlds (``robust = K > 0``) also records ``robust``:
    the worlds and the run seed they are drawn from (``seed``), so that a replay
    scores the genomes the same way."""
    best = {
        "format": BEST_FORMAT,
        "task": task.id,
        "task_options": task.options.to_dict(),
    }
    if task_file is not None:
        best["task_file"] = task_file_json(task_file)
    best.update({
        "episode": episode_json(spec, physics),
        "physics": physics.to_dict(),
        "model": {"name": model.name, "sha256": model.sha256},
        "versions": versions_json(physics),
        "algorithms": {name: {**entry, "genome": {g.name: chrom for g, chrom in zip(spec.groups, entry["genome"])}}
                       for name, entry in algorithms.items()},
    })
    robust = task.robust_scoring()
    if robust.extra:
        best["robust"] = {"worlds": robust.worlds, **({"engines": list(robust.engines)} if robust.engines else {}),
                          "seed": int(seed), "aggregate": robust.score}
        if robust.draw != "genome":
            best["robust"]["draw"] = robust.draw
        if robust.race < 1:
            best["robust"]["race"] = robust.race
    return best


#: The old name of :func:`evohum.rundir.write_best`.
write_best_json = write_best


class Replayed(NamedTuple):
    """One genome re-simulated with recording on: its ``motion`` (frames at the motion
    rate), the ``references`` it drove the servos with ((steps, n_joints) rad) and its
    ``torques`` at every physics step."""

    motion: Motion
    references: np.ndarray
    torques: TorqueTrace


def replay_best(best: dict, model: Model, sim: Simulator, motion_hz: float) -> dict[str, Replayed]:
    """Re-simulate every algorithm's best genome of a best.json, recording every step.
    Returns {algorithm: :class:`Replayed`}; the motion keeps every ``1 / (motion_hz dt)``-th
    step and the last."""
    every = max(1, int(round(1.0 / (motion_hz * sim.physics.dt))))
    out = {}
    for name, entry in best["algorithms"].items():
        genome = genome_from_best(entry, best["episode"]["groups"])
        result = sim.run_genomes(genome[None], record_every=1)
        rec = result.recordings[0]
        # the frames a recording every `every` steps holds: step 0, every `every`-th, the last
        keep = np.arange(0, len(rec["time"]), every)
        if keep[-1] != len(rec["time"]) - 1:
            keep = np.append(keep, len(rec["time"]) - 1)
        motion = Motion(time=rec["time"][keep], joint_names=list(model.joint_names), q=rec["q"][keep],
                        points={p: rec["points"][keep, i] for i, p in enumerate(result.point_names)},
                        link_names=list(model.link_names), link_poses=rec["links"][keep],
                        prop_names=list(sim.spec.prop_names), prop_poses=rec["props"][keep])
        # frame 0 is the start (no step before it); frame k > 0 holds step k's torque
        torques = TorqueTrace(time=rec["time"][1:], joint_names=list(model.joint_names), torque=rec["torque"][1:],
                              effort=np.array(sim.scenario.efforts),
                              at_stop=at_range_stop(rec["q"][1:], model.lower, model.upper))
        out[name] = Replayed(motion, sim.reference(genome), torques)
    return out


def write_motion_files(out: Path, replays: Mapping[str, Replayed], model: Model, dt: float,
                       primary: str) -> list[str]:
    """``trajectory.csv``, ``motion.csv`` and ``torques.csv`` of the ``primary``
    algorithm's replay."""
    motion, refs, torques = replays[primary]
    write_trajectory(out / TRAJECTORY, dt, model.joint_names, refs)
    write_motion_csv(out / "motion.csv", motion)
    write_torques_csv(out / "torques.csv", torques)
    return ["trajectory.csv", "motion.csv", "torques.csv"]


def evolved_joints(task: Task) -> list[list[str]]:
    """The joints a task's chromosomes drive, per group (right, then its mirror)."""
    return [list(g.joints) for g in task.groups()]


def write_figures(out: Path, task: Task, model: Model, replays: Mapping[str, Replayed]) -> list[str]:
    """fitness.png, fall_rate.png (when history.csv exists), filmstrip.png, torques.png,
    replay.html (joints drawn red while their motors saturate)."""
    from evohum.viz import plots
    from evohum.viz.viewer import write_replay_html

    motions = {k: r.motion for k, r in replays.items()}
    written = []
    history_path = out / HISTORY
    if history_path.exists():
        history = read_history(history_path)
        if history:
            plots.plot_fitness(history, out / "fitness.png", task.id)
            plots.plot_fall_rate(history, out / "fall_rate.png", task.id)
            written += ["fitness.png", "fall_rate.png"]
    plots.plot_filmstrip(list(motions.items()), model.boxes, out / "filmstrip.png", props=task.props(),
                         title=f"{task.id}: best individual")
    written.append("filmstrip.png")
    plots.plot_torques([(k, r.torques) for k, r in replays.items()], evolved_joints(task), out / "torques.png",
                       title=task.id)
    written.append("torques.png")
    write_replay_html(out / "replay.html", labelled(motions), model.boxes, props=task.props(),
                      title=f"evohum {task.id}", highlights=saturation_highlights(replays, model))
    written.append("replay.html")
    return written


def saturation_highlights(replays: Mapping[str, Replayed], model: Model) -> list:
    """For the replay page, per algorithm: the links each joint moves, lit while the
    joint's motor is saturated (at or over its effort)."""
    from evohum.viz.viewer import LinkHighlight

    return [LinkHighlight(time=r.torques.time, links=list(model.joint_links), on=r.torques.saturated)
            for r in replays.values()]


def labelled(motions: Mapping[str, Motion]) -> Sequence[tuple[str, Motion]]:
    """``(label, Motion)`` tracks for the viewer and the video, in the given order."""
    names = labels("track_label")
    return [(names.get(k, k), m) for k, m in motions.items()]


ARCHIVE_FIELDS = ("cell_0", "cell_1", "fitness", "fell", "marked", "found_at_evaluation")
#: The columns of an archive's course (``archive-course.csv``), one row per generation.
COURSE_FIELDS = ("generation", "evaluations", "elites", "coverage", "behaviours", "qd_score")


def archive_stem(algorithm: str, several: bool) -> str:
    """The name (without suffix) of a run's archive files: ``archive``, or
    ``archive-<algorithm>`` when the run keeps ``several`` archives."""
    return f"archive-{algorithm}" if several else "archive"


def write_archive(out: Path, stem: str, archive: Archive, task_id: str, algorithm: str) -> list[str]:
    """``<stem>.csv`` (one row per elite, in cell order: its cell, its two descriptor
    values under their metrics' names, fitness, fall, whether it holds the task's
    verdicts, the evaluation that found it and its genome as JSON), ``<stem>.png``
    (the map: fitness by cell, the verdict's cells marked) and, with the archive's
    course, ``<stem>-course.csv`` (:data:`COURSE_FIELDS`) and ``<stem>-course.png``."""
    from evohum.viz import plots

    d0, d1 = (d.metric for d in archive.descriptors)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([*ARCHIVE_FIELDS[:2], d0, d1, *ARCHIVE_FIELDS[2:], "genome"])
    for e in archive.elites:
        writer.writerow([e.cell[0], e.cell[1], format_float(e.measures[0]), format_float(e.measures[1]),
                         format_float(e.fitness), str(e.fell).lower(), str(e.marked).lower(), e.found_at,
                         json.dumps(to_json(e.genome), separators=(",", ":"))])
    atomic_write_text(out / f"{stem}.csv", buf.getvalue())
    title = f"{task_id}: {labels().get(algorithm, algorithm)} archive"
    plots.plot_archive(archive, out / f"{stem}.png", title)
    written = [f"{stem}.csv", f"{stem}.png"]
    if archive.course:
        cells = archive.bins[0] * archive.bins[1]
        rows = [{**c, "coverage": format_float(c["elites"] / cells), "qd_score": format_float(c["qd_score"])}
                for c in archive.course]
        atomic_write_text(out / f"{stem}-course.csv", csv_text(COURSE_FIELDS, rows))
        plots.plot_archive_course(archive, out / f"{stem}-course.png", title)
        written += [f"{stem}-course.csv", f"{stem}-course.png"]
    return written


def read_archive(path: str | Path) -> list[dict]:
    """The elites of an ``archive.csv`` (:func:`write_archive`), one dict per row: ``cell``
    ``(i, j)``, the two descriptor values under their metrics' names, ``fitness``,
    ``fell``, ``marked``, ``found_at_evaluation`` and ``genome`` (its JSON form)."""
    path = Path(path)
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in (*ARCHIVE_FIELDS, "genome") if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path} is no MAP-Elites archive: it lacks the columns {', '.join(missing)}")
        rows = []
        for row in reader:
            rows.append({**row, "cell": (int(row["cell_0"]), int(row["cell_1"])), "fitness": float(row["fitness"]),
                         "fell": row["fell"] == "true", "marked": row["marked"] == "true",
                         "found_at_evaluation": int(row["found_at_evaluation"]), "genome": json.loads(row["genome"])})
    return rows


def best_of_cell(best: dict, elites: list[dict], cell: tuple[int, int], algorithm: str) -> dict:
    """``best`` (a run's best.json) with ``algorithm``'s entry replaced by the elite of
    ``cell`` in ``elites`` (:func:`read_archive`), so that replay, the robustness report
    and the viewer read that elite as the run's best; an empty cell names the filled
    ones nearest to it."""
    chosen = [e for e in elites if e["cell"] == tuple(cell)]
    if not chosen:
        near = sorted(elites, key=lambda e: (e["cell"][0] - cell[0]) ** 2 + (e["cell"][1] - cell[1]) ** 2)[:3]
        names = ", ".join("{},{}".format(*e["cell"]) for e in near)
        raise ValueError(f"cell {cell[0]},{cell[1]} of the archive is empty"
                         + (f"; filled cells near it: {names}" if near else ": the archive holds no elite"))
    e = chosen[0]
    groups = [g["name"] for g in best["episode"]["groups"]]
    if len(groups) != len(e["genome"]):
        raise ValueError(f"the archive's genomes have {len(e['genome'])} chromosomes, the run's episode "
                         f"{len(groups)} joint groups: is the archive this run's?")
    entry = {"genome": dict(zip(groups, e["genome"])), "fitness": e["fitness"], "fell": e["fell"], "metrics": {},
             "cell": list(e["cell"]), "marked": e["marked"]}
    return {**best, "algorithms": {algorithm: entry}}

