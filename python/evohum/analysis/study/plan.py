"""The grid planned: one run directory per task, variant, seed, with its status
(new, interrupted, finished) and its expected cost."""


import dataclasses
import math
import json
from dataclasses import dataclass
from pathlib import Path

from evohum.analysis.study.spec import StudySpec
from evohum.run.experiment import Experiment
from evohum.rundir import BEST, CHECKPOINT, CONFIG, HISTORY, read_config, read_history
from evohum.tasks import Task, get_task, load_task_file
from evohum.tasks.evaluation import worlds_per_genome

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
    worlds: float = 1  # episodes per evaluation: the nominal world, a robust task's K perturbed ones (raced: on average)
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
        return math.ceil(self.evaluations * self.worlds)

    @property
    def remaining_episodes(self) -> int:
        return math.ceil(max(0, self.evaluations - self.done_evaluations) * self.worlds)

    @property
    def remaining_cost(self) -> float:
        """Physics steps still to simulate (an upper bound: falls end episodes early)."""
        return float(self.remaining_episodes * self.episode_steps)


def history_complete(run_dir: Path, budgets: dict) -> bool:
    path = run_dir / HISTORY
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
    if (d / CONFIG).exists():
        try:
            saved = read_config(d)
        except ValueError:  # not a run's config.json (a fault named by read_config)
            saved = None
        if saved is None or saved.get("task") != run.task_id or saved.get("config") != expected_config:
            raise ValueError(f"{d} holds a run of another configuration than the spec asks for (was the spec or "
                             f"evohum changed?); move it away, or start the study in a new directory")
    checkpoint = d / CHECKPOINT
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
    # finished: its bests and a complete history (a run restored from a study's records,
    # evohum.analysis.study.records, has no checkpoint)
    if (d / BEST).exists() and history_complete(d, run.budgets):
        run.status, run.done_evaluations = "finished", run.evaluations
    elif checkpoint.exists():
        run.status = "interrupted"
        run.done_evaluations = sum(p["evaluations"] for p in run.progress.values())
    else:
        run.status, run.done_evaluations = "new", 0


def cell_config(config: dict, task_id: str, seed: int) -> dict:
    """A variant's config for one cell of the grid: ``run.start_from`` (a warm start,
    a path that differs per run) may name ``{task}`` (the task id) and ``{seed}``, e.g.
    ``f"runs/confirm-limbo-v2/runs/v2/{task}-seed{seed}/{BEST}"``."""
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
    from evohum.physics.model import load_model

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
                                 episode_steps=exp.spec.n_steps, episode_seconds=exp.scenario.seconds,
                                 worlds=worlds_per_genome(exp.task))
                _status(run, resolved)
                runs.append(run)
    return runs
