"""Multi-seed studies: ``python -m evohum.study SPEC --out DIR``.

A study runs a grid of task x seed x named configuration variant, each cell an
ordinary run directory (GA and hill climbing together when both are asked), on all
cores, and summarises it with intervals (docs/study.md):

    DIR/study.json                     the spec the study was started with (for --resume)
    DIR/runs/<variant>/<task id>-seed<s>/  one run directory per cell (docs/run-directory.md)
    DIR/study.csv                      one row per run and algorithm
    DIR/fig5-<variant>-<task id>.png   best-so-far and fall rate per generation: mean over
                                       seeds with a 95 % bootstrap band, GA and hill climbing
    DIR/summary.md, DIR/summary.json   median [IQR] best fitness, success rates with Wilson
                                       intervals, paired GA-vs-hill-climbing comparisons

A killed or interrupted study continues with ``--resume DIR``: finished runs are kept,
interrupted ones resume from their last checkpointed generation, the rest start. The
outputs depend only on the runs' results, so a resumed study writes the same study.csv
(but for the wall_seconds column), summary.json and summary.md as an uninterrupted one.

The spec (TOML or JSON)::

    tasks = ["handstand"]          # names, or paths of .py task files
    algorithms = "both"            # "ga", "hillclimb" or "both"
    seeds = "0-4"                  # or [0, 1, 2, 3, 4]
    population = 20                # the budget, for both algorithms
    generations = 10
    [base.task]                    # config sections merged under every variant
    duration = 20.0
    [variants.default]             # a variant: config sections merged over the base
    [variants.iter10.physics]
    iterations = 10

The executor is a seam: :func:`execute` takes any :class:`concurrent.futures.Executor`
whose workers can import evohum; by default a local process pool of ``--jobs`` processes.
``--executor ray`` (``executor="ray"``) runs each run as a Ray task of one CPU on the
cluster at ``--ray-address``, so a grid fills a cluster (docs/ray.md); the results are
the same bits as with local processes.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import copy
import csv
import dataclasses
import difflib
import io
import json
import math
import multiprocessing as mp
import os
import re
import signal
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from . import __version__
from .experiment import ALGORITHMS, SECTIONS, Experiment
from .perturb import worlds_per_genome
from .runio import atomic_path, atomic_write_json, atomic_write_text, format_float, read_history
from .sim import ClusterError, ExecutorUnavailable, add_executor_arguments, check_executor, limit_blas_threads
from .stats import PairedComparison, bootstrap_band, format_success, paired_comparison, success_rate
from .tasks import Task, get_task, load_task_file

__all__ = ["StudySpec", "RunJob", "PlannedRun", "RunResult", "Interrupted", "load_spec", "load_study", "parse_seeds",
           "plan_study", "execute", "run_job", "run_job_resuming", "local_executor", "collect", "write_outputs", "run_study", "main"]

STUDY_FORMAT = "evohum-study-1"
SUMMARY_FORMAT = "evohum-study-summary-1"
SPEC_KEYS = ("name", "description", "tasks", "algorithms", "seeds", "population", "generations", "base", "variants")
VARIANT_KEYS = (*SECTIONS, "tasks")
#: boolean metrics that are not success verdicts (when a task names no ``verdicts``)
NOT_VERDICTS = frozenset({"fell", "unstable", "waist_penalty", "jumped"})
CSV_FIELDS = ("variant", "task", "algorithm", "seed", "best_fitness", "fell")
CSV_TAIL = ("evaluations", "fall_rate", "wall_seconds", "run_dir")
LABELS = {"ga": "genetic algorithm", "hillclimb": "next-ascent hill climbing"}
SHORT = {"ga": "GA", "hillclimb": "HC"}
COLORS = {"ga": "#1f5fa8", "hillclimb": "#d0612a"}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _suggest(word: str, choices: Iterable[str]) -> str:
    choices = list(choices)
    close = difflib.get_close_matches(str(word), choices, n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; valid: {', '.join(choices)}"


# ---------------------------------------------------------------------------------------
# The spec


def parse_seeds(value: Any) -> tuple[int, ...]:
    """Seeds from a list of ints or a text such as ``"0-9"`` or ``"0,3,5-7"``.

    >>> parse_seeds("0-3,7")
    (0, 1, 2, 3, 7)
    >>> parse_seeds([4, 2])
    (4, 2)
    """
    if isinstance(value, str):
        seeds: list[int] = []
        for part in value.replace(" ", "").split(","):
            m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
            if not m:
                raise ValueError(f"seeds {value!r}: expected numbers and ranges like '0-9' or '0,3,5-7'")
            lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
            if hi < lo:
                raise ValueError(f"seeds {value!r}: the range {part!r} is empty")
            seeds.extend(range(lo, hi + 1))
    elif isinstance(value, (list, tuple)):
        for s in value:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ValueError(f"seeds should be non-negative whole numbers, got {s!r}")
        seeds = list(value)
    else:
        raise TypeError(f"seeds should be a list of numbers or a text like '0-9', got {type(value).__name__} {value!r}")
    if not seeds:
        raise ValueError("seeds is empty: a study needs at least one seed")
    dupes = sorted({s for s in seeds if seeds.count(s) > 1})
    if dupes:
        raise ValueError(f"seeds lists {dupes[0]} more than once")
    return tuple(seeds)


def _algorithms(value: Any) -> tuple[str, ...]:
    if isinstance(value, str):
        if value == "both":
            return ALGORITHMS
        value = [value]
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"algorithms should be 'ga', 'hillclimb', 'both' or a list of them, got {value!r}")
    for a in value:
        if a not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {a!r} in the study spec{_suggest(a, (*ALGORITHMS, 'both'))}")
    return tuple(a for a in ALGORITHMS if a in value)


def _sections(table: Any, where: str, allowed: tuple[str, ...]) -> dict:
    if not isinstance(table, dict):
        raise TypeError(f"{where} should be a table of config sections ({', '.join(SECTIONS)}), got {type(table).__name__}")
    for key, value in table.items():
        if key not in allowed:
            raise ValueError(f"unknown section {key!r} in {where}{_suggest(key, allowed)}")
        if key == "tasks":
            continue
        if not isinstance(value, dict):
            raise TypeError(f"{where}.{key} should be a table of options, got {type(value).__name__}")
        if key == "run":
            for bad in ("seed", "algorithm"):
                if bad in value:
                    plural = "seeds" if bad == "seed" else "algorithms"
                    raise ValueError(f"{where}.run.{bad}: a study sets {plural!r} at the top of the spec, not per config")
        if key in ("ga", "hillclimb"):
            for bad in ("population", "generations"):
                if bad in value:
                    raise ValueError(f"{where}.{key}.{bad}: set the budget with 'population' and 'generations' at the "
                                     f"top of the spec, so that both algorithms get the same one")
    return copy.deepcopy(table)


def _merge(base: dict, over: dict) -> dict:
    """``over`` merged into a copy of ``base``, tables recursively."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


@dataclass(frozen=True)
class StudySpec:
    """A study's grid. ``tasks``: registered names or absolute paths of .py task files;
    ``variants``: name -> config sections (plus an optional ``tasks`` list restricting the
    variant), merged over ``base``; ``population``/``generations``: the budget of both
    algorithms (None: the configuration's, the paper's 100 x 50 by default)."""

    name: str
    tasks: tuple[str, ...]
    algorithms: tuple[str, ...]
    seeds: tuple[int, ...]
    population: int | None = None
    generations: int | None = None
    base: dict = field(default_factory=dict)
    variants: dict = field(default_factory=lambda: {"default": {}})
    description: str = ""

    @classmethod
    def from_dict(cls, data: Any, *, base_dir: str | Path | None = None, default_name: str = "study") -> "StudySpec":
        """Check a spec table strictly: unknown keys raise ValueError with the close match."""
        if not isinstance(data, dict):
            raise TypeError(f"a study spec should be a table, got {type(data).__name__}")
        for key in data:
            if key not in SPEC_KEYS:
                raise ValueError(f"unknown key {key!r} in the study spec{_suggest(key, SPEC_KEYS)}")
        for key in ("tasks", "seeds"):
            if key not in data:
                raise ValueError(f"the study spec needs {key!r}")
        tasks = data["tasks"]
        if isinstance(tasks, str):
            tasks = [tasks]
        if not isinstance(tasks, list) or not tasks or not all(isinstance(t, str) for t in tasks):
            raise ValueError(f"tasks should be a non-empty list of task names or .py files, got {data['tasks']!r}")
        tasks = tuple(_task_ref(t, base_dir) for t in tasks)
        budget = {}
        for key in ("population", "generations"):
            v = data.get(key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int)):
                raise TypeError(f"{key} should be a whole number, got {type(v).__name__} {v!r}")
            budget[key] = v
        name = data.get("name", default_name)
        description = data.get("description", "")
        if not isinstance(name, str) or not isinstance(description, str):
            raise TypeError("name and description should be text")
        base = _sections(data.get("base", {}), "base", SECTIONS)
        raw_variants = data.get("variants", {"default": {}})
        if not isinstance(raw_variants, dict) or not raw_variants:
            raise ValueError("variants should be a non-empty table of named config variants, e.g. [variants.default]")
        variants = {}
        for vname, table in raw_variants.items():
            if not _NAME.match(vname):
                raise ValueError(f"variant name {vname!r} should be letters, digits, '_', '-' or '.' (it names a directory)")
            variants[vname] = _sections(table, f"variant {vname!r}", VARIANT_KEYS)
            if "tasks" in table:
                only = table["tasks"]
                if isinstance(only, str):
                    only = [only]
                refs = tuple(_task_ref(t, base_dir) for t in only) if isinstance(only, list) else ()
                if not refs or any(r not in tasks for r in refs):
                    raise ValueError(f"variant {vname!r}: tasks should list some of the study's tasks {list(tasks)}, got {table['tasks']!r}")
                variants[vname]["tasks"] = list(refs)
        return cls(name=name, tasks=tasks, algorithms=_algorithms(data.get("algorithms", "both")),
                   seeds=parse_seeds(data["seeds"]), population=budget["population"],
                   generations=budget["generations"], base=base, variants=variants, description=description)

    def to_dict(self) -> dict:
        out = {"name": self.name, "description": self.description, "tasks": list(self.tasks),
               "algorithms": list(self.algorithms), "seeds": list(self.seeds)}
        for key in ("population", "generations"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        out["base"] = copy.deepcopy(self.base)
        out["variants"] = copy.deepcopy(self.variants)
        return out

    def with_seeds(self, seeds: Iterable[int] | str) -> "StudySpec":
        d = self.to_dict()
        d["seeds"] = list(parse_seeds(seeds if isinstance(seeds, str) else list(seeds)))
        return StudySpec.from_dict(d)

    @property
    def algorithm(self) -> str:
        """The experiment's ``run.algorithm``: "ga", "hillclimb" or "both"."""
        return "both" if len(self.algorithms) == 2 else self.algorithms[0]

    def pinned(self) -> "StudySpec":
        """The same spec with each registered task name made an explicit ``name-vN``
        (the version this evohum runs), so that a resumed study keeps its task versions."""
        def pin(ref: str) -> str:
            if ref.endswith(".py"):
                return ref
            cls = get_task(ref)
            return f"{cls.name}-v{cls.version}"

        d = self.to_dict()
        d["tasks"] = [pin(t) for t in self.tasks]
        for table in d["variants"].values():
            if "tasks" in table:
                table["tasks"] = [pin(t) for t in table["tasks"]]
        return StudySpec.from_dict(d)

    def variant_config(self, variant: str) -> dict:
        """The config sections of ``variant``: its tables merged over the base."""
        v = {k: t for k, t in self.variants[variant].items() if k != "tasks"}
        return _merge(self.base, v)

    def variant_tasks(self, variant: str) -> tuple[str, ...]:
        only = self.variants[variant].get("tasks")
        return tuple(t for t in self.tasks if only is None or t in only)


def _task_ref(text: str, base_dir: str | Path | None) -> str:
    """A registered task name as given, or a .py task file as an absolute path (tried
    relative to the working directory, then to the spec's directory)."""
    if not text.endswith(".py"):
        return text
    path = Path(text)
    if not path.is_absolute() and not path.exists() and base_dir is not None and (Path(base_dir) / path).exists():
        path = Path(base_dir) / path
    if not path.exists():
        raise FileNotFoundError(f"task file not found: {text}")
    return str(path.resolve())


def load_spec(path: str | Path) -> StudySpec:
    """Read and check a spec file: TOML (``.toml``) or JSON (anything else)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"study spec not found: {path}")
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not valid {'TOML' if path.suffix == '.toml' else 'JSON'}: {e}") from None
    try:
        return StudySpec.from_dict(data, base_dir=path.parent, default_name=path.stem)
    except (ValueError, TypeError) as e:
        raise type(e)(f"{path}: {e}") from None


# ---------------------------------------------------------------------------------------
# The grid


def _task_class(ref: str) -> type[Task]:
    return load_task_file(ref) if ref.endswith(".py") else get_task(ref)


@dataclass(frozen=True)
class RunJob:
    """Everything a worker needs to make or continue one run (picklable, plain data)."""

    variant: str
    task: str  # a registered task name, or the absolute path of a .py task file
    seed: int
    config: dict
    out: str
    algorithm: str
    population: int | None = None
    generations: int | None = None
    resume: bool = False

    @property
    def task_file(self) -> str | None:
        return self.task if self.task.endswith(".py") else None

    def experiment(self, model=None) -> Experiment:
        return Experiment(_task_class(self.task), self.config, out=self.out, workers=1, model=model,
                          task_file=self.task_file, population=self.population, generations=self.generations,
                          seed=self.seed, algorithm=self.algorithm)


@dataclass
class PlannedRun:
    """One cell of the grid: its job, where it lives and how far it got."""

    job: RunJob
    task_id: str
    rel_dir: str  # runs/<variant>/<task id>-seed<seed>, relative to the study directory
    algorithms: tuple[str, ...]
    budgets: dict  # algorithm -> (population, generations)
    verdicts: tuple[str, ...] | None  # the task class's own success metrics, if it names them
    episode_steps: int  # physics steps of one episode (the hold included)
    episode_seconds: float  # simulated seconds of one episode
    worlds: int = 1  # episodes per evaluation: the nominal world, and a robust task's K perturbed ones
    status: str = "new"  # "new", "interrupted" or "finished"
    done_evaluations: int = 0
    # algorithm -> {"evaluations", "best" (best so far, or None), "verdict" (the task's first
    # verdict of that best, or None)}, from the checkpoint
    progress: dict = dataclasses.field(default_factory=dict)

    @property
    def variant(self) -> str:
        return self.job.variant

    @property
    def seed(self) -> int:
        return self.job.seed

    @property
    def out(self) -> Path:
        return Path(self.job.out)

    @property
    def evaluations(self) -> int:
        return sum(p * (g + 1) for p, g in self.budgets.values())

    @property
    def episodes(self) -> int:
        """Episodes of the whole run, an upper bound (a genome seen before costs none)."""
        return self.evaluations * self.worlds

    @property
    def remaining_episodes(self) -> int:
        return max(0, self.evaluations - self.done_evaluations) * self.worlds

    @property
    def remaining_cost(self) -> float:
        """Physics steps still to simulate (an upper bound: falls end episodes early)."""
        return float(self.remaining_episodes * self.episode_steps)


def _history_complete(run_dir: Path, budgets: dict) -> bool:
    path = run_dir / "history.csv"
    if not path.exists():
        return False
    try:
        history = read_history(path)
    except (OSError, KeyError, ValueError):
        return False
    for alg, (pop, gens) in budgets.items():
        h = history.get(alg)
        if h is None or len(h["evaluations"]) != gens + 1 or int(h["evaluations"][-1]) != pop * (gens + 1):
            return False
    return True


def _status(run: PlannedRun, expected_config: dict) -> None:
    """Set ``run.status`` from its directory; a directory holding another run raises."""
    d = run.out
    cfg = d / "config.json"
    if cfg.exists():
        try:
            saved = json.loads(cfg.read_text())
        except json.JSONDecodeError:
            saved = None
        if saved is None or saved.get("task") != run.task_id or saved.get("config") != expected_config:
            raise ValueError(f"{d} holds a run of another configuration than the spec asks for (was the spec or "
                             f"evohum changed?); move it away, or start the study in a new directory")
    checkpoint = d / "checkpoint.json"
    tracks = {}
    if checkpoint.exists():
        try:
            tracks = json.loads(checkpoint.read_text())["tracks"]
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            tracks = {}
    verdict = run.verdicts[0] if run.verdicts else None
    for name, t in tracks.items() if isinstance(tracks, dict) else ():
        try:
            best = t.get("best") or {}
            run.progress[name] = {"evaluations": int(t["evaluations"]), "best": t.get("best_so_far"),
                                  "verdict": (best.get("metrics") or {}).get(verdict) if verdict and best else None}
        except (AttributeError, KeyError, TypeError, ValueError):
            continue
    if (d / "best.json").exists() and checkpoint.exists() and _history_complete(d, run.budgets):
        run.status, run.done_evaluations = "finished", run.evaluations
    elif checkpoint.exists():
        run.status = "interrupted"
        run.done_evaluations = sum(p["evaluations"] for p in run.progress.values())
    else:
        run.status, run.done_evaluations = "new", 0


def cell_config(config: dict, task_id: str, seed: int) -> dict:
    """A variant's config for one cell of the grid: ``run.start_from`` (a warm start,
    a path that differs per run) may name ``{task}`` (the task id) and ``{seed}``, e.g.
    ``"runs/confirm-limbo-v2/runs/v2/{task}-seed{seed}/best.json"``."""
    start = config.get("run", {}).get("start_from")
    if not isinstance(start, str):
        return config
    try:
        path = start.format(task=task_id, seed=seed)
    except (KeyError, IndexError, ValueError) as e:
        raise ValueError(f"run.start_from {start!r}: only {{task}} and {{seed}} may be filled in ({e})") from None
    return {**config, "run": {**config["run"], "start_from": path}}


def plan_study(spec: StudySpec, out: str | Path, model=None) -> list[PlannedRun]:
    """Every run of the grid, in grid order (variant, task, seed), with its status.

    Builds each run's Experiment (without running it), so that any bad option of any
    variant fails here, before a run starts, with the variant and task named."""
    from .model import load_model

    out = Path(out)
    model = model or load_model()
    classes = {ref: _task_class(ref) for ref in spec.tasks}
    ids = [f"{cls.name}-v{cls.version}" for cls in classes.values()]
    for i in ids:
        if ids.count(i) > 1:
            raise ValueError(f"the study lists task {i} more than once")
    runs = []
    for variant in spec.variants:
        config = spec.variant_config(variant)
        for ref in spec.variant_tasks(variant):
            cls = classes[ref]
            task_id = f"{cls.name}-v{cls.version}"
            for seed in spec.seeds:
                rel = f"runs/{variant}/{task_id}-seed{seed}"
                job = RunJob(variant=variant, task=ref, seed=seed, config=cell_config(config, task_id, seed),
                             out=str((out / rel).absolute()),
                             algorithm=spec.algorithm, population=spec.population, generations=spec.generations)
                try:
                    exp = job.experiment(model)
                except (ValueError, TypeError, FileNotFoundError) as e:
                    raise type(e)(f"variant {variant!r}, task {task_id}: {e}") from None
                resolved = json.loads(json.dumps({k: v.to_dict() for k, v in exp.config.items()}))
                budgets = {a: (exp.config[a].population, exp.config[a].generations) for a in spec.algorithms}
                verdicts = getattr(cls, "verdicts", None)  # empty or absent: the boolean metrics
                run = PlannedRun(job=job, task_id=exp.task.id, rel_dir=rel,
                                 algorithms=spec.algorithms, budgets=budgets,
                                 verdicts=tuple(verdicts) if verdicts else None,
                                 episode_steps=exp.spec.n_steps, episode_seconds=exp.spec.n_steps * exp.physics.dt,
                                 worlds=worlds_per_genome(exp.task))
                _status(run, resolved)
                runs.append(run)
    return runs


# ---------------------------------------------------------------------------------------
# Running: the executor seam


_MODEL = None
_IN_POOL = False
_IN_RUN = False


def _worker_init() -> None:
    """A pool worker: Ctrl-C (SIGINT from the terminal) or SIGTERM from the study ends the
    current run as an interrupt (its last generation is checkpointed), then the worker."""
    global _IN_POOL
    import threading

    from tqdm import tqdm

    _IN_POOL = True
    # tqdm's default lock is a multiprocessing semaphore, which a stopped worker would
    # leave to the resource tracker; the runs' bars are off, a thread lock will do.
    tqdm.set_lock(threading.RLock())
    signal.signal(signal.SIGINT, _worker_stop)
    signal.signal(signal.SIGTERM, _worker_stop)
    limit_blas_threads()


def _worker_stop(signum, frame) -> None:
    if not _IN_RUN:
        raise SystemExit(130)  # idle, waiting for work: leave the pool
    raise KeyboardInterrupt


def run_job(job: RunJob) -> dict:
    """Make or continue one run directory (in this process, one simulation worker)."""
    global _MODEL, _IN_RUN
    from .model import load_model

    _IN_RUN = True
    try:
        if _MODEL is None:
            _MODEL = load_model()
        t0 = time.perf_counter()
        job.experiment(_MODEL).run(resume=job.resume, progress=False)
        return {"out": job.out, "seconds": time.perf_counter() - t0}
    except KeyboardInterrupt:
        if _IN_POOL:  # leave the pool: it must not go on to the next run
            os._exit(130)
        raise
    finally:
        _IN_RUN = False


_TASK_READY = False


def run_job_resuming(job: RunJob) -> dict:
    """:func:`run_job` in a Ray task. Ray reruns a task whose worker died; the run
    directory then holds the checkpoint that earlier attempt left (a run planned as new
    had none), so the rerun resumes from it instead of refusing the directory."""
    global _TASK_READY
    if not _TASK_READY:  # once per Ray worker process, as _worker_init for a local pool
        import threading

        from tqdm import tqdm

        tqdm.set_lock(threading.RLock())
        limit_blas_threads()
        _TASK_READY = True
    if not job.resume and (Path(job.out) / "checkpoint.json").exists():
        job = dataclasses.replace(job, resume=True)
    return run_job(job)


def local_executor(jobs: int) -> cf.ProcessPoolExecutor:
    """A process pool of ``jobs`` workers (forkserver, else spawn: never fork, whose
    copies of the parent's threads and locks are unsafe)."""
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("forkserver" if "forkserver" in methods else "spawn")
    return cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init)


def _stop_pool(executor: cf.ProcessPoolExecutor) -> None:
    """Stop a local pool at once: cancel the queued runs, end the running ones as at
    Ctrl-C (SIGTERM; each keeps its last checkpointed generation), then reap the pool."""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    for fut in getattr(executor, "_pending_work_items", {}).values():
        fut.future.cancel()
    for p in processes:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + 30
    for p in processes:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join()
    executor.shutdown(wait=True, cancel_futures=True)


class Interrupted(Exception):
    """The study was interrupted (Ctrl-C, SIGTERM); finished runs are kept."""


def execute(runs: list[PlannedRun], *, jobs: int, progress: bool = True, executor: cf.Executor | str | None = None,
            on_finished: Callable[[PlannedRun], None] | None = None, total: int | None = None,
            worker: Callable[[RunJob], dict] = run_job, ray_address: str | None = None) -> dict[str, str]:
    """Run (or resume) ``runs``, the longest-expected first, ``jobs`` at a time.

    ``executor``: any :class:`concurrent.futures.Executor` whose workers can import evohum
    and reach the study directory (a distributed engine's, for instance); by default
    (None or ``"local"``) a local process pool of ``jobs`` workers, or this process when
    ``jobs == 1``; ``"ray"``: every run a Ray task of one CPU on the cluster at
    ``ray_address`` (:class:`evohum.distributed.RayRuns`; ``jobs`` is not used, the
    cluster's CPUs are), a task rerun after its worker died resuming its run. Returns
    {run directory (relative): error text} for runs that failed; raises
    :class:`Interrupted` at Ctrl-C or SIGTERM after stopping the workers."""
    from tqdm import tqdm

    own_ray = False
    if isinstance(executor, str):
        if check_executor(executor) == "ray":
            from .distributed import RayRuns

            executor, own_ray = RayRuns(ray_address), True
            if worker is run_job:
                worker = run_job_resuming
        else:
            executor = None
    if ray_address is not None and not own_ray:
        raise ValueError(f"a Ray address ({ray_address}) is for executor='ray'")

    todo = sorted((r for r in runs if r.status != "finished"), key=lambda r: -r.remaining_cost)
    total = len(runs) if total is None else total
    bar = tqdm(total=total, initial=total - len(todo), unit="run", desc="study", dynamic_ncols=True,
               disable=not progress)
    failures: dict[str, str] = {}

    def finished(run: PlannedRun, error: BaseException | None) -> None:
        if isinstance(error, ClusterError):  # the cluster went away: no run can go on
            raise error
        if error is None:
            run.status = "finished"
            if on_finished is not None:
                on_finished(run)
        else:
            failures[run.rel_dir] = f"{type(error).__name__}: {error}"
            bar.write(f"failed: {run.rel_dir}: {failures[run.rel_dir]}")
        bar.update(1)
        bar.set_postfix_str(f"last {run.rel_dir.removeprefix('runs/')}" + (f", {len(failures)} failed" if failures else ""))

    def job_of(run: PlannedRun) -> RunJob:
        return dataclasses.replace(run.job, resume=run.status == "interrupted")

    try:
        if not todo:
            return failures
        if executor is None and jobs == 1:
            for run in todo:
                try:
                    worker(job_of(run))
                except Exception as e:  # noqa: BLE001 - a failed run is reported, the others go on
                    finished(run, e)
                else:
                    finished(run, None)
            return failures
        own = executor is None
        pool = local_executor(max(1, min(jobs, len(todo)))) if own else executor
        futures: dict[cf.Future, PlannedRun] = {}
        try:
            for run in todo:
                futures[pool.submit(worker, job_of(run))] = run
            for fut in cf.as_completed(futures):
                finished(futures[fut], fut.exception())
        except BaseException as e:
            if own:
                _stop_pool(pool)
            elif not isinstance(e, ClusterError):  # (nothing to cancel on a lost cluster)
                for fut in futures:
                    fut.cancel()
            raise
        if own or own_ray:
            pool.shutdown(wait=True)
        return failures
    except KeyboardInterrupt:
        raise Interrupted() from None
    finally:
        bar.close()


# ---------------------------------------------------------------------------------------
# Results


@dataclass
class RunResult:
    """One finished run: per algorithm its best and history."""

    run: PlannedRun
    best: dict  # algorithm -> best.json entry
    history: dict  # algorithm -> {column: array}
    seconds: dict  # algorithm -> search wall time (s), from the checkpoint


def _load_result(run: PlannedRun) -> RunResult | None:
    d = run.out
    if not ((d / "best.json").exists() and _history_complete(d, run.budgets)):
        return None
    from .replay import current_metrics  # replay imports the study's neighbours; import late

    best = current_metrics(d / "best.json")  # a verdict added since the run is read as it is now
    history = read_history(d / "history.csv")
    seconds = {}
    try:
        tracks = json.loads((d / "checkpoint.json").read_text())["tracks"]
        seconds = {a: float(t["seconds"]) for a, t in tracks.items()}
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError):
        pass
    if not all(a in best for a in run.algorithms):
        return None
    return RunResult(run, best, history, seconds)


def collect(runs: list[PlannedRun]) -> list[RunResult]:
    """The finished runs' results, in grid order."""
    return [r for r in (_load_result(run) for run in runs) if r is not None]


def _mean_fall_rate(h: dict) -> float:
    """Share of a run's evaluations that fell (rows weighted by their evaluations)."""
    w = np.diff(h["evaluations"], prepend=0.0)
    return float(np.sum(h["fall_rate"] * w) / np.sum(w)) if np.sum(w) > 0 else float("nan")


def _task_verdicts(results: list[RunResult], planned: list[PlannedRun]) -> dict[str, tuple[str, ...]]:
    """task name -> its success verdicts: the class's ``verdicts``, else every boolean
    metric of its runs' bests except fell/unstable/waist_penalty (in order of appearance)."""
    out: dict[str, list[str]] = {}
    for run in planned:
        if run.verdicts is not None:
            out.setdefault(run.task_id, list(run.verdicts))
    for res in results:
        if res.run.verdicts is not None:
            continue
        names = out.setdefault(res.run.task_id, [])
        for alg in res.run.algorithms:
            for key, value in res.best[alg].get("metrics", {}).items():
                if isinstance(value, bool) and key not in NOT_VERDICTS and key not in names:
                    names.append(key)
    return {k: tuple(v) for k, v in out.items()}


def _verdict_columns(verdicts: dict[str, tuple[str, ...]]) -> list[str]:
    cols: list[str] = []
    for names in verdicts.values():
        cols += [n for n in names if n not in cols]
    return cols


def _column(name: str) -> str:
    return f"verdict_{name}" if name in (*CSV_FIELDS, *CSV_TAIL) else name


def _verdict(entry: dict, name: str) -> bool | None:
    value = entry.get("metrics", {}).get(name)
    return value if isinstance(value, bool) else None


def study_csv(results: list[RunResult], planned: list[PlannedRun]) -> str:
    """study.csv's text: one row per run and algorithm, in grid order."""
    verdicts = _task_verdicts(results, planned)
    columns = _verdict_columns(verdicts)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*CSV_FIELDS, *(_column(c) for c in columns), *CSV_TAIL])
    for res in results:
        run = res.run
        for alg in run.algorithms:
            entry = res.best[alg]
            cells = []
            for c in columns:
                v = _verdict(entry, c) if c in verdicts.get(run.task_id, ()) else None
                cells.append("" if v is None else int(v))
            secs = res.seconds.get(alg)
            w.writerow([run.variant, run.task_id, alg, run.seed, format_float(entry["fitness"]), int(bool(entry["fell"])),
                        *cells, int(res.history[alg]["evaluations"][-1]), format_float(_mean_fall_rate(res.history[alg])),
                        "" if secs is None else f"{secs:.2f}", run.rel_dir])
    return buf.getvalue()


def _clean(obj: Any) -> Any:
    """JSON-ready: numpy scalars to Python, NaN and infinities to None."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _quartiles(x: np.ndarray) -> dict:
    if len(x) == 0:
        return {"n": 0, "median": None, "q1": None, "q3": None, "min": None, "max": None, "mean": None}
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return {"n": int(len(x)), "median": float(med), "q1": float(q1), "q3": float(q3), "min": float(np.min(x)),
            "max": float(np.max(x)), "mean": float(np.mean(x))}


def _group_stats(variant: str, task_id: str, results: list[RunResult], algorithms: tuple[str, ...],
                 verdicts: tuple[str, ...]) -> dict:
    by_alg: dict[str, dict] = {}
    per_seed: dict[str, dict[int, dict]] = {}
    for alg in algorithms:
        rows = {}
        for res in results:
            e = res.best[alg]
            rows[res.run.seed] = {"best": float(e["fitness"]), "fell": bool(e["fell"]),
                                  "fall_rate": _mean_fall_rate(res.history[alg]),
                                  **{f"v:{v}": _verdict(e, v) for v in verdicts}}
        per_seed[alg] = rows
        seeds = sorted(rows)
        success = {"stable": success_rate([not rows[s]["fell"] for s in seeds])}
        for v in verdicts:
            success[v] = success_rate([rows[s][f"v:{v}"] for s in seeds if rows[s][f"v:{v}"] is not None])
        by_alg[alg] = {"seeds": seeds, "best_fitness": _quartiles(np.array([rows[s]["best"] for s in seeds])),
                       "mean_fall_rate": _quartiles(np.array([rows[s]["fall_rate"] for s in seeds])),
                       "success": success}
    paired = None
    if len(algorithms) == 2:
        ga, hc = per_seed["ga"], per_seed["hillclimb"]
        seeds = sorted(set(ga) & set(hc))

        def pair(key: str, **kw) -> PairedComparison:
            return paired_comparison([ga[s][key] for s in seeds], [hc[s][key] for s in seeds], **kw)

        paired = {"seeds": seeds,
                  "best_fitness": pair("best", statistic="median", test="wilcoxon").to_dict(),
                  "mean_fall_rate": pair("fall_rate", statistic="median", test="wilcoxon").to_dict(),
                  "success": {}}
        stable = paired_comparison([float(not ga[s]["fell"]) for s in seeds], [float(not hc[s]["fell"]) for s in seeds],
                                   statistic="mean", test="sign")
        paired["success"]["stable"] = stable.to_dict()
        for v in verdicts:
            both = [s for s in seeds if ga[s][f"v:{v}"] is not None and hc[s][f"v:{v}"] is not None]
            c = paired_comparison([float(ga[s][f"v:{v}"]) for s in both], [float(hc[s][f"v:{v}"]) for s in both],
                                  statistic="mean", test="sign")
            paired["success"][v] = c.to_dict()
    return {"variant": variant, "task": task_id, "algorithms": by_alg, "paired": paired}


def _figure_name(variant: str, task: str) -> str:
    return f"fig5-{variant}-{task}.png"


def plot_group(path: Path, title: str, histories: dict[str, list[dict]]) -> Path | None:
    """The paper's Fig. 5 over seeds: best-so-far (top) and fall rate (bottom) per
    generation, the mean over seeds with its 95 % bootstrap band and each seed faintly."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 6.4), sharex=True, height_ratios=(3, 2))
    drawn = False
    for alg, hs in histories.items():
        if not hs:
            continue
        length = min(len(h["generation"]) for h in hs)
        gen = hs[0]["generation"][:length]
        c = COLORS.get(alg)
        for ax, key, scale in ((top, "best_so_far", 1.0), (bottom, "fall_rate", 100.0)):
            m = np.stack([h[key][:length] for h in hs]) * scale
            band = bootstrap_band(m)
            for row in m:
                ax.plot(gen, row, color=c, lw=0.7, alpha=0.3)
            ax.fill_between(gen, band.low, band.high, color=c, alpha=0.22, lw=0)
            label = f"{LABELS.get(alg, alg)} (mean of {len(hs)} seeds, 95 % band)" if ax is top else LABELS.get(alg, alg)
            ax.plot(gen, band.center, color=c, lw=2.0, label=label)
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    top.set_ylabel("best fitness so far")
    top.set_title(title, fontsize=10)
    top.grid(alpha=0.3)
    top.legend(fontsize=7, loc="best")
    bottom.set_ylabel("fall rate (%)")
    bottom.set_ylim(-2, 102)
    bottom.set_xlabel("generation (hill climbing: block of population-size evaluations)")
    bottom.grid(alpha=0.3)
    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return path


def _p(p: float | None) -> str:
    if p is None:
        return "–"
    return f"{p:.2g}" if p < 0.001 else f"{p:.3f}"


def _iqr(q: dict, digits: int = 2, scale: float = 1.0) -> str:
    if not q["n"]:
        return "–"
    return f"{q['median'] * scale:.{digits}f} [{q['q1'] * scale:.{digits}f}, {q['q3'] * scale:.{digits}f}]"


def _paired_row(what: str, c: dict, digits: int = 2, scale: float = 1.0, unit: str = "") -> str:
    if not c["n"]:
        return f"| {what} | – | – | {c['test']} | – | 0 |"
    lo, hi = c["ci"]
    return (f"| {what} | {c['effect'] * scale:+.{digits}f}{unit} | [{lo * scale:+.{digits}f}, {hi * scale:+.{digits}f}]{unit} "
            f"| {c['test']} | {_p(c['p_value'])} | {c['n']} |")


def summary_markdown(summary: dict) -> str:
    spec = summary["spec"]
    runs = summary["runs"]
    lines = [f"# Study: {spec['name']}", ""]
    if spec.get("description"):
        lines += [spec["description"], ""]
    budget = []
    for key in ("population", "generations"):
        budget.append(f"{key} {spec[key]}" if key in spec else f"{key}: the configuration's")
    lines += [
        f"Tasks {', '.join(summary['task_ids'])}; algorithms {', '.join(LABELS[a] for a in spec['algorithms'])}; "
        f"seeds {_seed_text(spec['seeds'])}; {', '.join(budget)}; variants {', '.join(spec['variants'])}.",
        f"{runs['finished']} of {runs['planned']} runs finished" + (f"; failed: {', '.join(runs['failed'])}" if runs["failed"] else "")
        + (f"; not finished: {', '.join(runs['missing'])}" if runs["missing"] else "") + ".",
        "Written by `python -m evohum.study` (evohum " + summary["evohum"] + "); the statistics are described in "
        "docs/study.md. Runs are in `runs/<variant>/<task id>-seed<seed>/`, one row per run and algorithm in `study.csv`.",
        "",
    ]
    both = len(spec["algorithms"]) == 2
    lines += ["## Overview", ""]
    head = ["variant", "task"]
    for a in spec["algorithms"]:
        head += [f"{SHORT[a]} best fitness, median [IQR]", f"{SHORT[a]} success"]
    if both:
        head += ["GA − HC best fitness (median diff.)", "p"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in summary["groups"]:
        row = [g["variant"], g["task"]]
        verdicts = g["verdicts"]
        for a in spec["algorithms"]:
            s = g["algorithms"][a]
            row.append(_iqr(s["best_fitness"]))
            row.append("; ".join(f"{v} {format_success(s['success'][v])}" for v in verdicts) or
                       f"stable {format_success(s['success']['stable'])}")
        if both:
            c = g["paired"]["best_fitness"]
            row += [f"{c['effect']:+.2f}" if c["n"] else "–", _p(c["p_value"])]
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    for g in summary["groups"]:
        lines += [f"## {g['variant']} / {g['task']}", ""]
        if g.get("figure"):
            lines += [f"![Fig. 5 of {g['variant']} / {g['task']}]({g['figure']})", ""]
        cols = ["algorithm", "seeds", "best fitness, median [IQR]", "mean fall rate, median [IQR]",
                "best is stable (95 % Wilson)", *[f"{v} (95 % Wilson)" for v in g["verdicts"]]]
        lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for a in spec["algorithms"]:
            s = g["algorithms"][a]
            cells = [LABELS[a], str(s["best_fitness"]["n"]), _iqr(s["best_fitness"]),
                     (_iqr(s["mean_fall_rate"], 0, 100.0) + " %") if s["mean_fall_rate"]["n"] else "–",
                     format_success(s["success"]["stable"]), *[format_success(s["success"][v]) for v in g["verdicts"]]]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        if g["paired"] is not None:
            p = g["paired"]
            lines += [f"Paired, GA − hill climbing over the {len(p['seeds'])} seeds both finished "
                      f"(effect: median of the paired differences for scores, difference of the success rates for "
                      f"verdicts; 95 % bootstrap interval):", "",
                      "| quantity | effect | 95 % CI | test | p | pairs |", "|---|---|---|---|---|---|",
                      _paired_row("best fitness", p["best_fitness"]),
                      _paired_row("mean fall rate", p["mean_fall_rate"], 1, 100.0, " pp"),
                      _paired_row("best is stable", p["success"]["stable"], 0, 100.0, " pp")]
            lines += [_paired_row(v, p["success"][v], 0, 100.0, " pp") for v in g["verdicts"]]
            lines.append("")
    lines += ["## Spec", "", "```json", json.dumps(spec, indent=2), "```", ""]
    return "\n".join(lines)


def _seed_text(seeds: list[int]) -> str:
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 2:
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def summarise(spec: StudySpec, planned: list[PlannedRun], results: list[RunResult],
              failures: dict[str, str] | None = None) -> dict:
    """summary.json's content (and what summary.md shows)."""
    failures = failures or {}
    verdicts = _task_verdicts(results, planned)
    finished = {r.run.rel_dir for r in results}
    groups = []
    order = []
    for run in planned:
        key = (run.variant, run.task_id)
        if key not in order:
            order.append(key)
    for variant, task in order:
        rs = [r for r in results if r.run.variant == variant and r.run.task_id == task]
        g = _group_stats(variant, task, rs, spec.algorithms, verdicts.get(task, ()))
        g["verdicts"] = list(verdicts.get(task, ()))
        g["figure"] = _figure_name(variant, task) if rs else None
        groups.append(g)
    task_ids = []
    for run in planned:
        if run.task_id not in task_ids:
            task_ids.append(run.task_id)
    return _clean({
        "format": SUMMARY_FORMAT, "evohum": __version__, "spec": spec.to_dict(), "task_ids": task_ids,
        "runs": {"planned": len(planned), "finished": len(results), "failed": sorted(failures),
                 "missing": [r.rel_dir for r in planned if r.rel_dir not in finished and r.rel_dir not in failures]},
        "groups": groups,
    })


def write_outputs(out: str | Path, spec: StudySpec, planned: list[PlannedRun],
                  failures: dict[str, str] | None = None) -> list[str]:
    """study.csv, the Fig. 5 plots, summary.json and summary.md from the finished runs."""
    out = Path(out)
    results = collect(planned)
    atomic_write_text(out / "study.csv", study_csv(results, planned))
    summary = summarise(spec, planned, results, failures)
    written = ["study.csv"]
    for g in summary["groups"]:
        rs = [r for r in results if r.run.variant == g["variant"] and r.run.task_id == g["task"]]
        if not rs:
            continue
        title = f"{g['task']}, variant {g['variant']}: mean over seeds, 95 % bootstrap band"
        histories = {a: [r.history[a] for r in rs] for a in spec.algorithms}
        if plot_group(out / g["figure"], title, histories) is None:
            g["figure"] = None
        else:
            written.append(g["figure"])
    atomic_write_json(out / "summary.json", summary)
    atomic_write_text(out / "summary.md", summary_markdown(summary))
    return [*written, "summary.json", "summary.md"]


# ---------------------------------------------------------------------------------------
# The study


def _study_json(spec: StudySpec) -> dict:
    return {"format": STUDY_FORMAT, "evohum": __version__, "spec": spec.to_dict()}


def load_study(out: str | Path) -> StudySpec:
    """The spec a study directory was started with."""
    path = Path(out) / "study.json"
    if not path.exists():
        raise FileNotFoundError(f"{out}: no study.json, so no study to resume")
    data = json.loads(path.read_text())
    if data.get("format") != STUDY_FORMAT:
        raise ValueError(f"{path}: study format {data.get('format')!r}, this evohum reads {STUDY_FORMAT}")
    return StudySpec.from_dict(data["spec"])


def run_study(spec: StudySpec, out: str | Path, *, resume: bool = False, jobs: int | None = None,
              progress: bool = True, executor: cf.Executor | str | None = None,
              ray_address: str | None = None) -> dict:
    """Run (or continue) a study and write its outputs. Returns {"planned", "finished",
    "ran", "failures", "files"}; raises :class:`Interrupted` at Ctrl-C (finished runs are kept).
    ``executor`` and ``ray_address`` as for :func:`execute`."""
    out = Path(out)
    spec = spec.pinned()
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ValueError(f"jobs should be >= 1, got {jobs}")
    if not resume and (out / "study.json").exists():
        raise FileExistsError(f"{out} already holds a study; continue it with --resume {out} or choose another --out")
    planned = plan_study(spec, out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "study.json", _study_json(spec))
    todo = [r for r in planned if r.status != "finished"]

    def partial(run: PlannedRun) -> None:  # study.csv grows while the study runs
        atomic_write_text(out / "study.csv", study_csv(collect(planned), planned))

    failures = execute(planned, jobs=jobs, progress=progress, executor=executor, on_finished=partial,
                       ray_address=ray_address)
    files = write_outputs(out, spec, planned, failures)
    finished = sum(1 for r in planned if _load_result(r) is not None)
    return {"planned": len(planned), "finished": finished, "ran": len(todo), "failures": failures, "files": files}


def _describe_variant(spec: StudySpec, name: str) -> str:
    flat = []

    def walk(prefix: str, table: dict) -> None:
        for k, v in table.items():
            if isinstance(v, dict):
                walk(f"{prefix}{k}.", v)
            else:
                flat.append(f"{prefix}{k} = {json.dumps(v)}")

    walk("", {k: v for k, v in spec.variants[name].items() if k != "tasks"})
    text = ", ".join(flat) or "(the base configuration)"
    if "tasks" in spec.variants[name]:
        text += f"; only for {', '.join(Path(t).stem for t in spec.variants[name]['tasks'])}"
    return text


def _progress_text(run: PlannedRun) -> str:
    """"ga 5100/5100 best 176.17 (limbo_posture), hillclimb 1610/5100 best 164.03"."""
    parts = []
    for name, p in run.progress.items():
        pop, gens = run.budgets.get(name, (0, 0))
        text = f"{name} {p['evaluations']}/{pop * (gens + 1)}"
        if p["best"] is not None:
            text += f" best {p['best']:.2f}"
            if p["verdict"] and run.verdicts:
                text += f" ({run.verdicts[0]})"
        parts.append(text)
    return ", ".join(parts)


def print_plan(spec: StudySpec, planned: list[PlannedRun], out: Path) -> None:
    n_tasks = len(spec.tasks)
    print(f"study {spec.name!r} in {out}: {len(spec.variants)} variant(s), {n_tasks} task(s), {len(spec.seeds)} seed(s):"
          f" {len(planned)} runs; algorithms {', '.join(spec.algorithms)}")
    if spec.base:
        print("base config: " + json.dumps(spec.base))
    print("variants (merged over the base config):")
    for name in spec.variants:
        print(f"  {name}: {_describe_variant(spec, name)}")
    width = max(len(r.variant) for r in planned)
    print(f"\n  {'variant':<{width}}  {'task':<14} {'seed':>5}  {'status':<11} {'episodes':>8}  {'run directory':<24}"
          f"  progress (evaluations done, best so far)")
    for r in planned:
        print(f"  {r.variant:<{width}}  {r.task_id:<14} {r.seed:>5}  {r.status:<11} {r.episodes:>8}  {r.rel_dir:<24}"
              f"  {_progress_text(r)}")
    todo = [r for r in planned if r.status != "finished"]
    episodes = sum(r.remaining_episodes for r in todo)
    seconds = sum(r.remaining_episodes * r.episode_seconds for r in todo)
    print(f"\n{len(todo)} run(s) to do ({len(planned) - len(todo)} finished): {episodes} episodes, at most "
          f"{seconds / 3600:.1f} simulated hours (an episode ends early at a fall)")


# ---------------------------------------------------------------------------------------
# CLI


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m evohum.study",
        description="Run a multi-seed study: a grid of tasks x seeds x named configuration variants, GA and/or "
                    "hill climbing in each run, on all cores; then summarise it with intervals and paired tests "
                    "(study.csv, fig5-<variant>-<task>.png, summary.md, summary.json).",
        epilog="Examples:\n"
               "  python -m evohum.study studies/servo.toml --out runs/servo --dry-run\n"
               "  python -m evohum.study studies/servo.toml --out runs/servo --jobs 2\n"
               "  python -m evohum.study --resume runs/servo                # after Ctrl-C or a crash\n"
               "  python -m evohum.study --resume runs/servo --seeds 0-9     # more seeds for the same study\n"
               "  python -m evohum.study studies/servo.toml --executor ray --ray-address auto   # on a Ray cluster\n"
               "The spec (TOML or JSON) holds tasks, algorithms, seeds, population, generations, base and "
               "variants; see docs/study.md.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", nargs="?", help="study spec file (.toml, or JSON)")
    p.add_argument("--out", help="study directory (default: runs/study-<spec name>)")
    p.add_argument("--resume", metavar="DIR", help="continue the study in DIR (finished runs are kept)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help=f"runs at a time, one process each (default: all cores, here {os.cpu_count()}); "
                        "results do not depend on it")
    add_executor_arguments(p, "runs (one Ray task per run)")
    p.add_argument("--seeds", help="override the spec's seeds, e.g. 0-9 or 0,2,5-7")
    p.add_argument("--dry-run", action="store_true", help="check the spec and print the grid, run nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    limit_blas_threads()

    def on_term(signum, frame):  # a killed study stops like an interrupted one
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    out: Path | None = None
    try:
        if check_executor(args.executor) == "ray":
            if args.jobs is not None:
                raise ValueError("--jobs is for the local executor: on Ray, runs fill the cluster's CPUs")
            if not args.dry_run:
                from .distributed import import_ray

                import_ray()  # now, before any run directory is made
        elif args.ray_address is not None:
            raise ValueError("--ray-address is for --executor ray")
        if args.resume:
            if args.out and Path(args.out) != Path(args.resume):
                raise ValueError("give --resume DIR alone: the study continues in its own directory")
            out = Path(args.resume)
            spec = load_study(out)
            if args.seeds:
                spec = spec.with_seeds(args.seeds)
            if args.spec:
                given = load_spec(args.spec).pinned()
                if args.seeds:
                    given = given.with_seeds(args.seeds)
                a, b = given.to_dict(), spec.to_dict()
                if a != b:
                    diff = [k for k in SPEC_KEYS if a.get(k) != b.get(k)]
                    hint = " (change seeds with --seeds)" if diff == ["seeds"] else ""
                    raise ValueError(f"{args.spec} differs from the spec {out} was started with ({', '.join(diff)}); "
                                     f"resume with --resume {out} alone{hint}, or start a new study")
        else:
            if not args.spec:
                parser.error("a study spec is required (or --resume DIR)")
            spec = load_spec(args.spec)
            if args.seeds:
                spec = spec.with_seeds(args.seeds)
            out = Path(args.out or f"runs/study-{Path(args.spec).stem}")
        if args.jobs is not None and args.jobs < 1:
            raise ValueError(f"--jobs should be >= 1, got {args.jobs}")
        if args.dry_run:
            if not args.resume and (out / "study.json").exists():
                print(f"note: {out} already holds a study; it would need --resume {out}")
            spec = spec.pinned()
            print_plan(spec, plan_study(spec, out), out)
            return 0
        result = run_study(spec, out, resume=bool(args.resume), jobs=args.jobs, progress=not args.no_progress,
                           executor=args.executor, ray_address=args.ray_address)
    except (Interrupted, KeyboardInterrupt):
        where = out if out is not None else "DIR"
        print(f"\ninterrupted: finished runs are kept and interrupted ones are checkpointed; continue with\n"
              f"  python -m evohum.study --resume {where}", file=sys.stderr)
        return 130
    except ClusterError as e:
        where = out if out is not None else "DIR"
        print(f"error: {e}\n  finished runs are kept; continue with: python -m evohum.study --resume {where}",
              file=sys.stderr)
        return 1
    except (ValueError, FileNotFoundError, FileExistsError, TypeError, ExecutorUnavailable) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"\nstudy {spec.name!r}: {result['finished']} of {result['planned']} runs finished "
          f"({result['ran']} run now) in {out}")
    for rel, err in result["failures"].items():
        print(f"  failed: {rel}: {err}", file=sys.stderr)
    print("  wrote: " + ", ".join(result["files"]))
    return 1 if result["failures"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
