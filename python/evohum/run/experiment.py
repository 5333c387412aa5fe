"""Run the paper's experiments: ``python -m evohum.experiment {handstand,limbo}``.

Evolves a behaviour with one or more registered search algorithms (the paper's genetic
algorithm and next-ascent hill climbing, CMA-ES, MAP-Elites: :mod:`evohum.search.registry`)
at equal evaluation budgets, checkpointing after every generation, and writes a run
directory (docs/guide/run-directory.md):

    config.json      the resolved configuration and the versions that produced it
    history.csv      one row per algorithm and generation (hill climbing: per block of
                     `population` evaluations)
    best.json        each algorithm's best genome, fitness and task metrics
    archive.csv, archive.png   an archive's elites and their map (MAP-Elites)
    trajectory.csv   the best individual's reference angles, one row per physics step
    motion.csv       its simulated joint angles, reference points and link poses
    fitness.png, fall_rate.png, filmstrip.png, replay.html
    checkpoint.json  everything needed to resume (--resume DIR)

The same seed and configuration give byte-identical history.csv and best.json for any
--workers, on either --executor (local processes or a Ray cluster, docs/guide/ray.md), and
after --resume of an interrupted run.
"""

from __future__ import annotations

import hashlib
import json
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

from evohum._version import __version__
from evohum.fileio import atomic_write_json, directory_lock, read_json_file
from evohum.parallel import check_executor
from evohum.physics.engines import engine_versions
from evohum.physics.model import Model, load_model
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator, ode_info
from evohum.run.evaluator import Evaluator
from evohum.run.options import config_dict, resolve_config
from evohum.run.results import (
    archive_stem,
    best_json,
    write_archive,
    episode_json,
    file_sha256,
    replay_best,
    write_figures,
    write_motion_files,
)
from evohum.rundir import (
    BEST,
    CONFIG,
    HISTORY,
    HISTORY_FIELDS,
    RunDir,
    genome_from_best,
    read_best,
    read_config,
    write_best,
    write_config,
    write_history,
)
from evohum.search.base import SearchProblem
from evohum.search.genome import to_json
from evohum.search.record import Summary
from evohum.search.registry import algorithm_names, get_algorithm, stream
from evohum.tasks import Task, get_task, load_task_file
from evohum.tasks.evaluation import raced_count

__all__ = ["Experiment", "resolve_config", "saved_run", "saved_config", "best_so_far"]

CHECKPOINT_FORMAT = 1








def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def _history_row(row: Any) -> list:
    """A history.csv row of a checkpoint: [algorithm, then numbers]."""
    if not isinstance(row, list) or len(row) != len(HISTORY_FIELDS) or not isinstance(row[0], str) \
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in row[1:]):
        raise ValueError(f"a history row should be [algorithm, {len(HISTORY_FIELDS) - 1} numbers], got {row!r:.80}")
    return row


def _sha(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def _git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                             text=True, timeout=5)
        return (out.stdout.strip() or None) if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


class _Track:
    """Book-keeping of one algorithm in a run: its search object, its best individual,
    and (an algorithm told in small batches, ``row_per_tell`` False: hill climbing) the
    block of `population` evaluations being accumulated for its next history row."""

    def __init__(self, name: str, search, population: int):
        self.name = name
        self.search = search
        self.population = population
        self.done = False
        self.best: dict | None = None
        self.best_so_far = -np.inf
        self.block_fitness: list[float] = []
        self.block_fell: list[bool] = []
        self.blocks = 0
        self.evaluations = 0
        self.seconds = 0.0

    def observe(self, genomes, fitness, fell, metrics) -> list[Summary]:
        """Record told evaluations; returns the history rows they complete."""
        rows = []
        for g, f, fl, m in zip(genomes, fitness, fell, metrics):
            self.evaluations += 1
            if f > self.best_so_far:
                self.best_so_far = float(f)
                self.best = {"genome": to_json(g), "fitness": float(f), "fell": bool(fl), "metrics": m,
                             "found_at_evaluation": self.evaluations}
            if not self.search.row_per_tell:
                self.block_fitness.append(float(f))
                self.block_fell.append(bool(fl))
                if len(self.block_fitness) == self.population:
                    rows.append(self._block_row())
        return rows

    def _block_row(self) -> Summary:
        row = Summary.of(self.blocks, self.evaluations, np.array(self.block_fitness), np.array(self.block_fell),
                         self.best_so_far)
        self.blocks += 1
        self.block_fitness, self.block_fell = [], []
        return row

    def rows(self, summary: Summary, genomes, fitness, fell, metrics) -> list[Summary]:
        """The history rows one told batch completes: the tell's own summary, or the
        blocks of `population` evaluations it fills (and, once done, a last partial one)."""
        rows = [summary] if self.search.row_per_tell else []
        rows += self.observe(genomes, fitness, fell, metrics)
        self.done = self.search.done
        if self.done and not self.search.row_per_tell:
            rows += self.flush()
        return rows

    def flush(self) -> list[Summary]:
        """A last, partial block (only when the budget is not a multiple)."""
        return [self._block_row()] if self.block_fitness else []

    def state(self) -> dict:
        return {"search": self.search.state_dict(), "done": self.done, "best": self.best,
                "best_so_far": self.best_so_far if np.isfinite(self.best_so_far) else None,
                "block_fitness": self.block_fitness, "block_fell": self.block_fell, "blocks": self.blocks,
                "evaluations": self.evaluations, "seconds": self.seconds}

    def load(self, state: dict) -> None:
        """Restore :meth:`state`; a value of the wrong kind raises ValueError or TypeError."""
        self.search.load_state_dict(state["search"])
        done, best = state["done"], state["best"]
        if not isinstance(done, bool):
            raise TypeError(f"{self.name}.done should be true or false, got {done!r}")
        if best is not None and not (isinstance(best, dict) and isinstance(best.get("genome"), list)
                                     and _is_number(best.get("fitness")) and isinstance(best.get("fell"), bool)
                                     and isinstance(best.get("metrics"), dict)):
            raise TypeError(f"{self.name}.best should be a table with genome, fitness, fell and metrics")
        best_so_far = state["best_so_far"]
        if best_so_far is not None and not _is_number(best_so_far):
            raise TypeError(f"{self.name}.best_so_far should be a number or null, got {best_so_far!r}")
        block_fitness, block_fell = list(state["block_fitness"]), list(state["block_fell"])
        if not all(map(_is_number, block_fitness)) or not all(isinstance(f, bool) for f in block_fell) \
                or len(block_fitness) != len(block_fell) or len(block_fitness) >= self.population:
            raise ValueError(f"{self.name}: the partial block of evaluations is malformed")
        counts = {k: state[k] for k in ("blocks", "evaluations")}
        for key, value in counts.items():
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"{self.name}.{key} should be a whole number >= 0, got {value!r}")
        if not _is_number(state["seconds"]):
            raise TypeError(f"{self.name}.seconds should be a number, got {state['seconds']!r}")
        self.done, self.best = done, best
        self.best_so_far = -np.inf if best_so_far is None else float(best_so_far)
        self.block_fitness, self.block_fell = [float(f) for f in block_fitness], block_fell
        self.blocks, self.evaluations, self.seconds = counts["blocks"], counts["evaluations"], float(state["seconds"])


def saved_run(out: str | Path) -> tuple[dict, type[Task]]:
    """The configuration a run directory was made with (its ``config.json``) and its
    task class (from the task file it records, if it was evolved from one). A missing
    file, a task this evohum lacks, or a task file that now defines another task is a
    clear error."""
    out = Path(out)
    saved = read_config(out)
    if saved.get("task_file"):
        task_cls = load_task_file(saved["task_file"])
        if task_cls(None).id != saved["task"]:
            raise ValueError(f"{out} was made with task {saved['task']}, its file now defines {task_cls(None).id}")
    else:
        task_cls = get_task(saved["task"])  # refuses a version this evohum lacks
    return saved, task_cls


def saved_config(out: str | Path) -> dict:
    """The configuration of the run in ``out`` resolved as it ran: every section of its
    config.json with the defaults of its task (version) filled in, as
    :func:`resolve_config` gives them (``saved_config(out)["physics"].effort_scale``)."""
    saved, task_cls = saved_run(out)
    return resolve_config(task_cls, saved["config"])


def best_so_far(out: str | Path) -> tuple[dict, str]:
    """What an unfinished run in ``out`` would write as its best.json now, from its
    checkpoint, and a line saying how far each algorithm got ("ga 2700/5100 evaluations,
    hillclimb not started"). Nothing in ``out`` is written."""
    saved, task_cls = saved_run(out)
    exp = Experiment(task_cls, saved["config"], out=out, task_file=saved.get("task_file"), workers=1)
    exp.load_checkpoint()
    best = exp.best_json()
    if not best["algorithms"]:
        raise ValueError(f"{out}: its checkpoint holds no evaluated genome yet")

    def how_far(name: str, track: _Track) -> str:
        if track.done:
            return f"{name} done"
        if track.evaluations == 0:
            return f"{name} not started"
        return f"{name} {track.evaluations}/{exp.budget(name)} evaluations"

    return best, ", ".join(how_far(name, track) for name, track in exp.tracks.items())


class Experiment:
    """One run: a task, its configuration and a run directory.

    >>> exp = Experiment("handstand", {"run": {"algorithm": "ga"}}, out="runs/demo")  # doctest: +SKIP
    >>> exp.run()                                                                     # doctest: +SKIP

    ``workers``, ``executor`` and ``ray_address`` say where the episodes run, as for
    :class:`~evohum.physics.simulator.Simulator`; they change no result. ``figures``:
    False leaves out the figures and replay.html (a stage of a robot-ready run, whose
    run directory draws its own; ``python -m evohum.replay`` draws them later).
    """

    def __init__(self, task: str | type[Task], config: dict | None = None, *, out: str | Path,
                 workers: int | None = None, model: Model | None = None, task_file: str | None = None,
                 executor: str = "local", ray_address: str | None = None, figures: bool = True, **overrides: Any):
        self.figures = bool(figures)
        self.executor = check_executor(executor)
        if ray_address is not None and executor != "ray":
            raise ValueError(f"a Ray address ({ray_address}) is for the ray executor; this run's is {executor!r}")
        if executor == "ray":  # now, not after the run directory is made
            from evohum.parallel.ray import import_ray

            import_ray()
        self.ray_address = ray_address
        self.task_cls = get_task(task) if isinstance(task, str) else task
        self.task_file = task_file
        self.config = resolve_config(self.task_cls, config, **overrides)
        self.task = self.task_cls(self.config["task"])
        self.out = Path(out)
        self.workers = workers
        self.model = model or load_model()
        self.physics = self.config["physics"]
        self.scenario = Scenario.of_task(self.model, self.task, self.physics)
        self.spec = self.scenario.spec
        self.history: list[tuple] = []
        # Each algorithm draws from its own stream of the seed, its registration index
        # (the GA 0, hill climbing 1, as they always were).
        seeds = np.random.SeedSequence(self.config["run"].seed).spawn(len(algorithm_names()))
        problem = SearchProblem(n_groups=len(self.spec.groups), n_slots=self.spec.n_slots,
                                # > 0: every chromosome evolves its speed too
                                speed_levels=len(self.spec.speed_levels),
                                descriptors=tuple(self.task.descriptors), verdicts=tuple(self.task.verdicts))
        self.start = self._start_genome()
        self.tracks: dict[str, _Track] = {}
        for name in self.config["run"].algorithms:
            cls = get_algorithm(name)
            search = cls.create(self.config[name], problem, np.random.default_rng(seeds[stream(name)]),
                                start=None if self.start is None else self.start[0])
            self.tracks[name] = _Track(name, search, self.config[name].population)
            self._check_race(cls)
        #: s the searches had run before this process resumed them (0 for a fresh run): what
        #: a caller adds to its own clock for the run's whole wall time
        self.resumed_seconds = 0.0

    def _check_race(self, cls) -> None:
        """A raced task (``robust_race < 1``) must race at least the genomes an algorithm
        carries from one batch to the next (the GA's elitism), so that they are raced."""
        q = self.task.robust_scoring().race
        if q >= 1 or not self.task.robust_scoring().extra or not cls.races:
            return
        options = self.config[cls.name]
        kept, raced = cls.kept_per_tell(options), raced_count(q, options.population)
        if kept > raced:
            raise ValueError(f"task option robust_race = {q} races {raced} of a {cls.name} batch of "
                             f"{options.population}, fewer than the {kept} it keeps ({cls.name}.elitism): "
                             f"raise robust_race to at least {kept / options.population:g}")

    def budget(self, algorithm: str) -> int:
        """Evaluations ``algorithm`` may spend: population x (generations + 1)."""
        return get_algorithm(algorithm).budget(self.config[algorithm])

    def _start_genome(self) -> tuple[np.ndarray, dict] | None:
        """The warm start of ``run.start_from``: (genome, provenance), or None."""
        run = self.config["run"]
        if run.start_from is None:
            return None
        takers = [name for name in algorithm_names() if get_algorithm(name).takes_start]
        if not all(name in takers for name in run.algorithms):
            raise ValueError(f"run option start_from seeds the GA's generation 0; this run's algorithm is "
                             f"{run.algorithm!r} (set algorithm = {' or '.join(map(repr, takers))})")
        path = Path(run.start_from)
        if not path.exists():
            recorded = self._recorded_start(run.start_from)
            if recorded is not None:
                return recorded
            raise FileNotFoundError(f"run option start_from: {path} does not exist")
        best = read_best(path)
        entry = best["algorithms"].get(run.start_algorithm)
        if entry is None:
            raise ValueError(f"run option start_from: {path} has no genome of {run.start_algorithm!r} "
                             f"(it has {', '.join(best['algorithms'])}); set start_algorithm")
        here, there = self.episode_json(), best["episode"]
        for key, what in (("groups", "joint groups"), ("n_slots", "transition-time slots")):
            if here[key] != there[key]:
                raise ValueError(f"run option start_from: {path}'s genome has the {what} {there[key]}, "
                                 f"this run's task has {here[key]}")
        genome = genome_from_best(entry, best["episode"]["groups"])
        return genome, {"path": str(path), "sha256": file_sha256(path), "task": best["task"],
                        "algorithm": run.start_algorithm, "fitness": entry.get("fitness"),
                        "genome": to_json(genome)}

    def _recorded_start(self, start_from: str) -> tuple[np.ndarray, dict] | None:
        """The warm start as this run's config.json recorded it, for resuming a run whose
        start_from file has gone (moved with the run directory, say): the run began
        from the recorded genome, and its checkpoint was made with the recorded hash.
        None unless ``self.out`` holds a resumable run that recorded this start."""
        if not (self.checkpoint_path.exists() and RunDir(self.out).config.exists()):
            return None
        recorded = read_config(self.out).get("start")
        if not recorded or recorded.get("path") != start_from or "genome" not in recorded:
            return None  # another start, or a run recorded before config.json kept the genome
        return np.asarray(recorded["genome"], dtype=np.int64), recorded

    # -- provenance ----------------------------------------------------------------------
    def fingerprint(self) -> dict:
        """What a checkpoint must match to be resumed by this run."""
        fingerprint = {"task": self.task.id, "config_sha256": _sha(config_dict(self.config)),
                       "physics": self.physics.to_dict(),
                       "model_sha256": self.model.sha256, "ode_configuration": ode_info()["configuration"]}
        fingerprint.update({f"{name}_version": v for name, v in engine_versions(self.physics).items()})
        if self.task_file is not None:
            fingerprint["task_file_sha256"] = file_sha256(self.task_file)
        if self.start is not None:
            fingerprint["start_sha256"] = self.start[1]["sha256"]
        return fingerprint

    def episode_json(self) -> dict:
        """The episode layout a saved genome needs to be replayed."""
        return episode_json(self.spec, self.physics)

    def config_json(self) -> dict:
        return {
            "task": self.task.id,
            "task_file": self.task_file,
            "task_file_sha256": None if self.task_file is None else file_sha256(self.task_file),
            "config": config_dict(self.config),
            "episode": self.episode_json(),
            "versions": {"evohum": __version__, "ode": ode_info(), **engine_versions(self.physics),
                         "python": platform.python_version(), "numpy": np.__version__, "git_commit": _git_commit()},
            "model": {"name": self.model.name, "urdf": str(self.model.urdf_path), "sha256": self.model.sha256},
            "workers": self.workers,
            "executor": self.executor,
            **({} if self.start is None else {"start": self.start[1]}),
        }

    # -- checkpoints ---------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path:
        return RunDir(self.out).checkpoint

    def save_checkpoint(self) -> None:
        atomic_write_json(self.checkpoint_path, {
            "format": CHECKPOINT_FORMAT, "fingerprint": self.fingerprint(),
            "history": [list(r) for r in self.history],
            "tracks": {name: t.state() for name, t in self.tracks.items()},
        })

    def load_checkpoint(self) -> None:
        if not self.checkpoint_path.exists():
            raise FileNotFoundError(f"{self.out}: no checkpoint.json to resume from")
        state = read_json_file(self.checkpoint_path, "checkpoint")
        if state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{self.checkpoint_path}: checkpoint format {state.get('format')!r}, this evohum reads {CHECKPOINT_FORMAT}")
        saved, now = state.get("fingerprint"), self.fingerprint()
        if not isinstance(saved, dict) or not all(isinstance(saved.get(k), str) for k in ("task", "config_sha256")):
            raise ValueError(f"{self.checkpoint_path}: a damaged checkpoint (its fingerprint is missing or not a table)")
        if "physics" in saved and saved["physics"] != now["physics"]:
            keys = sorted(set(saved["physics"]) | set(now["physics"]))
            diff = [f"{k} = {saved['physics'].get(k)!r} there, {now['physics'].get(k)!r} here"
                    for k in keys if saved["physics"].get(k) != now["physics"].get(k)]
            raise ValueError(f"cannot resume {self.out}: its physics differs: " + "; ".join(diff))
        reasons = {
            "task": f"it was made with task {saved['task']}, this evohum runs {now['task']}",
            "config_sha256": "its configuration differs from this run's",
            "model_sha256": "it was made with another robot model (URDF or companion file changed)",
            "ode_configuration": f"it was made with another ODE build ({saved.get('ode_configuration')})",
        }
        for key, why in reasons.items():
            if saved.get(key) != now[key]:
                raise ValueError(f"cannot resume {self.out}: {why}")
        if saved.get("mujoco_version") != now.get("mujoco_version"):
            raise ValueError(f"cannot resume {self.out}: it was made with MuJoCo {saved.get('mujoco_version')}, "
                             f"this one is {now.get('mujoco_version')}")
        if saved.get("start_sha256") != now.get("start_sha256"):
            raise ValueError(f"cannot resume {self.out}: its start_from file {self.config['run'].start_from} "
                             f"changed since the run began")
        if "task_file_sha256" in saved and saved["task_file_sha256"] != now.get("task_file_sha256"):
            raise ValueError(f"cannot resume {self.out}: its task file {self.task_file} changed since the run began")
        try:  # written by evohum: anything that does not fit is damage, named with the file
            history = [tuple(_history_row(r)) for r in state["history"]]
            for name, track in self.tracks.items():
                track.load(state["tracks"][name])
        except (KeyError, IndexError, TypeError, ValueError, AttributeError, OverflowError) as e:
            what = f"missing {e}" if isinstance(e, KeyError) else str(e)
            raise ValueError(f"{self.checkpoint_path}: a damaged checkpoint, it cannot be resumed ({what}); "
                             f"start the run again or restore the file") from None
        self.history = history
        self.resumed_seconds = sum(t.seconds for t in self.tracks.values())

    # -- the run -------------------------------------------------------------------------
    def run(self, *, resume: bool = False, progress: bool = True, lock_wait_seconds: float = 0.5) -> dict:
        """Evolve, checkpointing after every generation, then write the results.
        Returns the summary printed at the end. The run directory is locked meanwhile
        (:func:`evohum.fileio.directory_lock`; ``lock_wait_seconds``: how long a lock
        another process holds is waited for before :class:`~evohum.fileio.DirectoryBusy`)."""
        if self.executor == "ray":  # reach the cluster before a run directory is made
            from evohum.parallel.ray import connect

            connected = connect(self.ray_address)
            try:
                return self._run(resume, progress, lock_wait_seconds)
            finally:
                if connected:
                    import ray

                    ray.shutdown()
        return self._run(resume, progress, lock_wait_seconds)

    def _run(self, resume: bool, progress: bool, lock_wait_seconds: float) -> dict:
        with directory_lock(self.out, "run", lock_wait_seconds):  # one process writes a run at a time
            return self._run_locked(resume, progress)

    def _run_locked(self, resume: bool, progress: bool) -> dict:
        if resume:
            self.load_checkpoint()
        else:
            if self.checkpoint_path.exists():
                raise FileExistsError(f"{self.out} already holds a run; resume it with --resume {self.out} or choose another --out")
            write_config(self.out, self.config_json())
            self.save_checkpoint()
        budgets = {name: self.budget(name) for name in self.tracks}
        from tqdm import tqdm

        with Simulator(self.scenario, workers=self.workers, executor=self.executor, ray_address=self.ray_address) as sim:
            evaluate = Evaluator(self.task, self.model, sim, self.config["run"].seed)
            bar = tqdm(total=sum(budgets.values()), initial=sum(t.evaluations for t in self.tracks.values()),
                       unit="ep", desc=self.task.id, dynamic_ncols=True, disable=not progress)
            try:
                for name, track in self.tracks.items():
                    while not track.done:
                        t0 = time.perf_counter()
                        genomes = track.search.ask()
                        fitness, fell, metrics = evaluate(genomes, race=type(track.search).races)
                        summary = track.search.tell(fitness, fell, metrics)
                        rows = track.rows(summary, genomes, fitness, fell, metrics)
                        self.history.extend(r.as_row(name) for r in rows)
                        track.seconds += time.perf_counter() - t0
                        self.save_checkpoint()
                        self._write_history()
                        bar.update(len(genomes))
                        bar.set_postfix_str(f"{name} gen {summary.generation} best {track.best_so_far:.2f} "
                                            f"falls {100 * np.mean(fell):.0f}%")
            finally:
                bar.close()
            self._write_history()
            return self.write_results(sim)

    def _write_history(self) -> None:
        write_history(RunDir(self.out).history, HISTORY_FIELDS, self.history)

    # -- results -------------------------------------------------------------------------
    def best_json(self) -> dict:
        return best_json(self.task, self.spec, self.physics, self.model,
                         {name: t.best for name, t in self.tracks.items() if t.best is not None},
                         task_file=self.task_file, seed=self.config["run"].seed)

    def verdicts_of(self, best: dict | None) -> dict:
        """The task's success verdicts of a best (and ``jumped``, s of flight, when it jumped)."""
        metrics = (best or {}).get("metrics", {})
        out = {v: bool(metrics[v]) for v in self.task.verdicts if v in metrics}
        if metrics.get("jumped"):
            out["jumped"] = float(metrics["longest_flight_s"])
        return out

    def write_results(self, sim: Simulator) -> dict:
        best = self.best_json()
        write_best(RunDir(self.out).best, best)
        replays = replay_best(best, self.model, sim, self.config["run"].motion_hz)
        primary = next(iter(replays))  # the run's first algorithm (the GA of the paper's pair)
        written = write_motion_files(self.out, replays, self.model, self.physics.dt, primary)
        if self.figures:
            written += write_figures(self.out, self.task, self.model, replays)
        archives = {name: a for name, t in self.tracks.items() if (a := t.search.archive()) is not None}
        for name, archive in archives.items():
            stem = archive_stem(name, len(archives) > 1)
            written += write_archive(self.out, stem, archive, self.task.id, name)
        summary = {
            "task": self.task.id, "out": str(self.out),
            "algorithms": {name: {"best_fitness": t.best_so_far, "fell": t.best["fell"] if t.best else None,
                                  "evaluations": t.evaluations, "wall_seconds": round(t.seconds, 1),
                                  "verdicts": self.verdicts_of(t.best)}
                           for name, t in self.tracks.items()},
            "files": [CONFIG, HISTORY, BEST, *written],
        }
        return summary


# ---------------------------------------------------------------------------------------
# CLI
