"""Replay a saved genome without evolving: ``python -m evohum.replay FILE``.

FILE is a run's ``best.json`` or a genome file from ``examples/``. The best genome is
simulated again and ``trajectory.csv`` (the reference angles to send to a robot),
``motion.csv``, ``torques.csv`` and ``torques.png`` (each joint's torque against its
effort) and ``filmstrip.png`` are written, plus ``replay.html`` (a 3D viewer that opens
offline in any browser) and, on request, a video.

The file records what its genomes were evolved with (task id, options and file,
physics, the model's hash, the evohum and ODE versions); replay rebuilds exactly that
and says what differs here. A replayed fitness that is not the stored one, bit for
bit, is an error (exit status 3) unless ``--allow-mismatch``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evohum.physics.config import PhysicsConfig
from evohum.physics.model import Model, load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.run.results import (
    ALGORITHM_LABELS,
    episode_json,
    file_sha256,
    labelled,
    replay_best,
    saturation_highlights,
    versions_json,
    write_figures,
    write_motion_files,
)
from evohum.rundir import genome_from_best, read_best
from evohum.tasks import Task, get_task, load_task_file
from evohum.tasks.evaluation import evaluate

__all__ = ["replay", "hold_check", "exact_scores", "open_best", "OpenedBest", "current_metrics", "physics_of", "task_of", "differences",
           "ReplayMismatch", "ReplayDifference"]


class ReplayMismatch(ValueError):
    """A replayed fitness (or fall) is not the one stored in the file."""


class ReplayDifference(UserWarning):
    """What the replay is rebuilt with differs from what the file records."""


def hold_check(sim: Simulator, genome, hold_seconds: float) -> dict:
    """Does the robot stay up when its final reference is held ``hold_seconds`` longer?
    The fitness is taken at the episode's last instant, so a pose caught mid-fall can
    score as stable; a robot should only be sent a trajectory that passes this check."""
    refs = sim.reference(genome)
    extra = int(round(hold_seconds / sim.physics.dt))
    held = np.concatenate([refs, np.repeat(refs[-1:], extra, axis=0)])
    result = sim.run_references(held)
    fell = bool(result.fell[0])
    return {"hold_seconds": hold_seconds, "stays_up": not fell,
            "fall_time_s": float(result.fall_step[0] * sim.physics.dt) if fell else None}


def physics_of(best: dict, task_cls) -> PhysicsConfig:
    """The physics a best.json was evolved with: its ``physics`` section (files written
    before it existed: the task version's defaults with the stored dt)."""
    if "physics" in best:
        return PhysicsConfig.from_dict(best["physics"])
    return PhysicsConfig.from_dict({**task_cls.physics_defaults, "dt": float(best["episode"]["dt"])})


def task_of(best: dict, path: str | Path, task_file: str | Path | None = None) -> tuple[type[Task], Path | None]:
    """The Task class a best.json names, and the task file it came from (None: built in).

    A task evolved from a file is loaded from ``task_file`` when given, else from the
    recorded path (as given, then beside the best.json)."""
    recorded = best.get("task_file")
    if task_file is None and recorded:
        candidates = [Path(recorded["path"]), Path(path).parent / Path(recorded["path"]).name]
        task_file = next((c for c in candidates if c.exists()), None)
        if task_file is None:
            raise FileNotFoundError(f"{path}: its genomes were evolved with the task file {recorded['path']}, "
                                    f"which is not here; give it with --task-file FILE")
    if task_file is not None:
        task_cls = load_task_file(task_file)
        if task_cls(None).id != best["task"]:
            raise ValueError(f"{path}: the genomes were evolved for {best['task']}, but {task_file} defines "
                             f"{task_cls(None).id}")
        return task_cls, Path(task_file)
    try:
        return get_task(best["task"]), None
    except ValueError as e:
        raise ValueError(f"{path}: the genome was evolved for {best['task']}: {e}"
                         + ("" if recorded else " (a task from a file: give it with --task-file FILE)")) from None


def differences(best: dict, *, task: Task, task_file: Path | None, physics: PhysicsConfig, model: Model) -> list[str]:
    """What a replay rebuilt with ``task``, ``physics`` and ``model`` has that differs
    from what ``best`` records (empty: the same). Only recorded fields are compared."""
    out = []
    recorded = best.get("task_file")
    if recorded and task_file is not None:
        sha = file_sha256(task_file)
        if sha != recorded["sha256"]:
            out.append(f"task file: {task_file} hashes {sha[:12]}..., the run's {recorded['path']} "
                       f"hashed {recorded['sha256'][:12]}... (the task's code changed)")
    elif task_file is not None:
        out.append(f"task file: the file records none, the replay uses {task_file}")
    if "physics" not in best:
        out.append(f"physics: the file records none; the replay uses {task.id}'s defaults at its dt")
    episode = episode_json(task.episode_spec(physics.dt), physics)
    for key, value in best.get("episode", {}).items():
        if key in episode and episode[key] != value:
            out.append(f"episode {key}: {value!r} in the file, {episode[key]!r} here")
    sha = best.get("model", {}).get("sha256")
    if sha is not None and sha != model.sha256:
        out.append(f"model: the file's robot model hashes {sha[:12]}..., this one ({model.name}) "
                   f"{model.sha256[:12]}... (another URDF or companion)")
    versions, now = best.get("versions") or {}, versions_json(physics)
    for key in ("version", "configuration"):
        then = (versions.get("ode") or {}).get(key)
        if then is not None and then != now["ode"][key]:
            out.append(f"ODE {key}: {then!r} made the file, {now['ode'][key]!r} replays it")
    if "mujoco" in versions and "mujoco" in now and versions["mujoco"] != now["mujoco"]:
        out.append(f"MuJoCo: {versions['mujoco']} made the file, {now['mujoco']} replays it")
    return out


def version_difference(best: dict, physics: PhysicsConfig) -> str | None:
    """The evohum release that made ``best``, when another replays it. Not a replay
    difference by itself (a task version gives the same results in every release that
    has it), but named when a replay does not reproduce the file."""
    then, now = (best.get("versions") or {}).get("evohum"), versions_json(physics)["evohum"]
    return f"evohum: {then} made the file, {now} replays it" if then is not None and then != now else None


@dataclass(frozen=True)
class OpenedBest:
    """A best.json (or examples/ file) with what its genomes were evolved with rebuilt:
    the task (class, instance with the stored options, and the task file if it came from
    one) and the physics. :meth:`genome` gives one algorithm's genome."""

    path: Path
    best: dict
    task_cls: type[Task]
    task_path: Path | None
    task: Task
    physics: PhysicsConfig

    @property
    def algorithms(self) -> list[str]:
        """The algorithms the file holds a genome of, in file order."""
        return list(self.best["algorithms"])

    def genome(self, algorithm: str) -> np.ndarray:
        """The genome (n_groups, L, 2) of ``algorithm``; a clear error if the file has none."""
        if algorithm not in self.best["algorithms"]:
            raise ValueError(f"{self.path}: has no genome of algorithm {algorithm!r} "
                             f"(it has {', '.join(self.best['algorithms'])})")
        return genome_from_best(self.best["algorithms"][algorithm], self.best["episode"]["groups"])

    def score(self, model: Model, sim: Simulator, algorithm: str):
        """The :class:`~evohum.tasks.Scores` of ``algorithm``'s genome simulated again in
        ``sim`` (a robust run's over the same perturbed worlds, from its recorded seed)."""
        return evaluate(self.task, model, sim, [self.genome(algorithm)],
                        seed=int((self.best.get("robust") or {}).get("seed", 0)))


def open_best(path: str | Path, task_file: str | Path | None = None,
              algorithms: list[str] | None = None) -> OpenedBest:
    """Read a best.json and rebuild its task and physics (:func:`task_of`,
    :func:`physics_of`). ``algorithms``: those that must be in the file (a clear error
    names a missing one)."""
    best = read_best(path)
    task_cls, task_path = task_of(best, path, task_file)
    opened = OpenedBest(Path(path), best, task_cls, task_path, task_cls(best.get("task_options")),
                        physics_of(best, task_cls))
    for name in algorithms or ():
        opened.genome(name)  # raises on a missing algorithm
    return opened


def exact_scores(path: str | Path, algorithm: str, model: Model | None = None) -> dict:
    """``algorithm``'s genome of a best.json replayed in the exact capped solution: the
    file's own physics (scaled motors included) with ``effort_weld = "never"``, so every
    motor is a capped high-gain motor and no held joint is welded, in the nominal world
    alone and by the task's own rule (:meth:`~evohum.tasks.Task.judged`: a robust run's
    worlds and the search's margins left out). Returns ``fell``, ``fitness`` and
    ``metrics`` there. The v3 servos' welds within effort flip a few
    verdicts of evolved genomes (BENCHMARKS.md); this is the check. A file whose motors
    are not capped has no exact capped solution: ValueError."""
    opened = open_best(path, algorithms=[algorithm])
    if not opened.physics.high_gain_effort_limit:
        raise ValueError(f"{path}: its motors are not capped at their efforts, so it has no exact capped "
                         "solution to replay in (this is for v3 physics)")
    physics = opened.physics.replace(effort_weld="never")
    model = model or load_model()
    task = opened.task.judged()
    with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
        scores = task.evaluate(sim.run_genomes(opened.genome(algorithm)[None]), model)
    return {"fell": bool(scores.fell[0]), "fitness": float(scores.fitness[0]), "metrics": scores.metrics[0]}


#: current_metrics of re-simulated files, by (path, modification time, size, model hash):
#: a study reads every run on each summary it writes, and a file's re-simulation need
#: not repeat
_RESCORED: dict[tuple[str, int, int, str], dict] = {}


def current_metrics(path: str | Path, model: Model | None = None) -> dict:
    """The ``algorithms`` table of a best.json with each genome's metrics as this
    evohum's task reads them. A file whose metrics predate one its task now needs (the
    longest flight, which a v2 verdict now checks) has its genomes re-simulated, once
    per process and file version; their fitness must be the stored one bit for bit (a
    :class:`ReplayDifference` warning otherwise, and the stored metrics are kept).
    Other files are returned as stored."""
    opened = open_best(path)
    table = opened.best["algorithms"]
    needed = [] if opened.task.max_flight_seconds is None else ["longest_flight_s"]
    if all(k in entry.get("metrics", {}) for entry in table.values() for k in needed):
        return table
    model = model or load_model()
    stat = Path(path).stat()
    key = (str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size, model.sha256)
    if key in _RESCORED:
        return _RESCORED[key]
    out = {}
    with Simulator(Scenario.of_task(model, opened.task, opened.physics), workers=1) as sim:
        for name, entry in table.items():
            scores = opened.score(model, sim, name)
            if float(scores.fitness[0]) != entry.get("fitness"):
                warnings.warn(f"{path}: {name}'s genome replays to {float(scores.fitness[0])!r}, not the stored "
                              f"{entry.get('fitness')!r}; its stored metrics are kept", ReplayDifference, stacklevel=2)
                out[name] = entry
            else:
                out[name] = {**entry, "metrics": scores.metrics[0]}
    _RESCORED[key] = out
    return out


def replay(path: str | Path, out: str | Path, *, algorithms: list[str] | None = None, html: str | Path | None = None,
           video: str | Path | None = None, video_fps: float = 25, video_size: tuple[int, int] = (640, 480),
           video_camera: str = "auto",
           motion_hz: float = 100.0, hold_seconds: float = 5.0, progress: bool = True,
           model: Model | str | Path | None = None, task_file: str | Path | None = None,
           allow_mismatch: bool = False) -> dict:
    """Re-simulate the genomes of a best.json into ``out``. Returns {algorithm:
    {"fitness": replayed, "stored": saved, "fell": bool, "metrics": ..., "physics": ...,
    "holds_final_pose": :func:`hold_check`, "over_effort_at_stop":
    :meth:`~evohum.physics.torques.TorqueTrace.over_effort_at_stop`}}.

    ``model``: the robot (a Model or a model file; default the packaged HOAP-1).
    ``task_file``: the file of a task evolved from one (default: the recorded path).
    ``video_camera``: the video's framing (:class:`~evohum.viz.camera.Camera`'s modes).
    Each :func:`differences` is warned as a :class:`ReplayDifference`. A replayed
    fitness or fall that differs from the stored one raises :class:`ReplayMismatch`
    before anything is written, unless ``allow_mismatch``."""
    opened = open_best(path, task_file, algorithms)
    best, task_path, task, physics = opened.best, opened.task_path, opened.task, opened.physics
    model = model if isinstance(model, Model) else load_model(model)
    algorithms = algorithms or opened.algorithms
    chosen = {**best, "algorithms": {k: best["algorithms"][k] for k in algorithms}}
    found = differences(best, task=task, task_file=task_path, physics=physics, model=model)
    for text in found:
        warnings.warn(f"{path}: {text}", ReplayDifference, stacklevel=2)
    with Simulator(Scenario.of_task(model, task, physics), workers=1) as sim:
        report = {}
        for name, entry in chosen["algorithms"].items():
            scores = opened.score(model, sim, name)
            report[name] = {"fitness": float(scores.fitness[0]), "stored": entry.get("fitness"), "fell": bool(scores.fell[0]),
                            "metrics": scores.metrics[0], "physics": physics.to_dict()}
        mismatched = [f"{name}: fitness {r['fitness']!r}{' (fell)' if r['fell'] else ''}, the file holds "
                      f"{r['stored']!r}{' (fell)' if chosen['algorithms'][name].get('fell') else ''}"
                      for name, r in report.items()
                      if r["stored"] is not None and (r["fitness"] != r["stored"]
                                                      or r["fell"] != chosen["algorithms"][name].get("fell", r["fell"]))]
        if mismatched and not allow_mismatch:
            named = found + [v for v in [version_difference(best, physics)] if v]
            why = ("; what differs: " + "; ".join(named)) if named else "; nothing recorded differs"
            raise ReplayMismatch(f"{path}: the replay does not reproduce the stored result: " + "; ".join(mismatched)
                                 + why + " (--allow-mismatch to replay anyway)")
        for name in chosen["algorithms"]:
            report[name]["holds_final_pose"] = hold_check(sim, opened.genome(name), hold_seconds)
        replays = replay_best(chosen, model, sim, motion_hz)
        for name, r in replays.items():
            report[name]["over_effort_at_stop"] = r.torques.over_effort_at_stop()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    primary = algorithms[0]
    write_motion_files(out, replays, model, physics.dt, primary)
    write_figures(out, task, model, replays)
    if html:
        from evohum.viz.viewer import write_replay_html

        write_replay_html(html, labelled({k: r.motion for k, r in replays.items()}), model.boxes,
                          props=task.props(), title=f"evohum {task.id}", highlights=saturation_highlights(replays, model))
    if video:
        from evohum.viz.video import write_video

        write_video(video, replays[primary].motion, model.boxes, props=task.props(), fps=video_fps, size=video_size,
                    progress=progress, camera=video_camera, title=f"{task.id} ({ALGORITHM_LABELS.get(primary, primary)})")
    return report
