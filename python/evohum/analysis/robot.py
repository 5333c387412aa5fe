"""The robot-ready run: a search in stages that ends with a behaviour judged for the robot
(docs/guide/robot-ready.md).

A robot-ready run is a short chain of runs in one directory, each stage a whole
ordinary run (``OUT/stages/<k>-<name>/``: config.json, checkpoint, best.json, ...) that
starts from the previous stage's best (the GA's warm start, ``run.start_from``; the
first stage may run another algorithm, such as CMA-ES), and
then the robustness report of the last stage's best, in worlds the search never scored
in. The stages change what the search is asked, never how a behaviour is judged:

- a **strength curriculum**: a stage may scale every effort (physics ``effort_scale``),
  so that the handstand is found on stronger motors first and then carried down to
  the HOAP-1's own (x1);
- a **robust refinement**: the last stage scores every genome in the nominal world and
  ``robust = K`` perturbed ones, with the task's search margins (a trunk clearance, a
  bar margin), v2's recipe that made study C's bests sendable (docs/research/robustness.md).

The last stage runs on the robot's own motors (``effort_scale`` 1) in every built-in
plan, so its best is what the report judges and what ``trajectory.csv`` sends; a plan
for stronger motors (:attr:`Plan.effort_scale`) ends on those and says so. The report uses its own
worlds (seed 0, ``[0, k]``), which the search's worlds (drawn from the stage seed and
each genome's hash, :func:`evohum.physics.perturb.robust_worlds`) never equal.

Layout of ``OUT``::

    robot-ready.json       the plan (stages, report settings), the seed, versions
    stages/1-strong/ ...   one run directory per stage
    best.json, trajectory.csv, motion.csv, torques.csv, filmstrip.png, torques.png,
    replay.html            the last stage's (or the stage the validation chose), copied
    history.csv            every stage's rows (its algorithm's), generations and evaluations continued
    stages.csv             each stage: name, effort scale, robust worlds, generations,
                           evaluations, episodes, best fitness, seconds
    fitness.png, fall_rate.png   the whole course
    robustness.json, robustness.png   the report of the best
    summary.json           what the last lines say: the verdicts and whether it is sendable
    selection.json         with ``select_worlds``: the candidates' validation shares, the one chosen

Every stage checkpoints, so ``resume`` continues where a run stopped, to the same bytes.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

from evohum._version import __version__
from evohum.analysis.duty import RATED_TORQUE, motor_duty, rated_torque
from evohum.analysis.robustness import format_report, plot_report, primary_verdict, robustness
from evohum.analysis.validation import SELECTION, select_best
from evohum.fileio import (
    atomic_write_json,
    atomic_write_text,
    csv_text,
    directory_lock,
    read_json_file,
    read_table_file,
)
from evohum.options import suggest
from evohum.run.experiment import Experiment
from evohum.run.results import versions_json
from evohum.rundir import (
    BEST,
    HISTORY,
    HISTORY_FIELDS,
    TRAJECTORY,
    RunDir,
    read_history,
    read_history_rows,
    write_history,
)
from evohum.tasks import Task, get_task
from evohum.tasks.evaluation import raced_count
from evohum.search.registry import get_algorithm

__all__ = ["Stage", "Plan", "PLANS", "plan_for", "RobotReadyRun", "FORMAT", "is_robot_ready_dir", "sendable_lines",
           "load_plan", "motor_duty", "rated_torque", "held_behaviour", "RATED_TORQUE"]

FORMAT = "evohum-robot-ready-1"
PLAN_FILE = "robot-ready.json"
#: A stage's run seed is the run's seed plus this times its index (plus
#: :data:`RESTART_SEED_STRIDE` times its restart), so that no two stages draw the same
#: random stream.
STAGE_SEED_STRIDE = 1000
RESTART_SEED_STRIDE = 100_000


@dataclass(frozen=True)
class Stage:
    """One stage: a run of ``algorithm`` (the GA by default; any registered algorithm
    for the first stage, the GA's warm start for the others) of ``population`` x
    (``generations`` + 1) evaluations with every effort x ``effort_scale`` and the task
    options ``task`` (e.g. ``robust``, ``trunk_clearance``); ``ga``: further options of
    the stage's algorithm. Each stage but the first starts from the previous stage's best."""

    name: str
    population: int
    generations: int
    effort_scale: float = 1.0
    task: dict = field(default_factory=dict)
    ga: dict = field(default_factory=dict)
    algorithm: str = "ga"

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name:
            raise ValueError(f"a stage's name should be a short word, got {self.name!r}")
        get_algorithm(self.algorithm)  # a registered one (the error suggests the close names)
        if self.population < 2 or self.generations < 0:
            raise ValueError(f"stage {self.name!r}: population should be >= 2 and generations >= 0, "
                             f"got {self.population} and {self.generations}")
        if not self.effort_scale > 0:
            raise ValueError(f"stage {self.name!r}: effort_scale should be > 0, got {self.effort_scale}")

    @property
    def robust_worlds(self) -> int:
        return int(self.task.get("robust", 0))

    @property
    def episodes(self) -> int:
        """The episodes the stage costs at most (every evaluation a new genome): each
        genome's nominal one, and the perturbed worlds' and engines' for every genome or,
        raced (``robust_race``), for each batch's raced ones."""
        extra = self.robust_worlds + len(self.task.get("robust_engines", ()))
        race = float(self.task.get("robust_race", 1.0)) if get_algorithm(self.algorithm).races else 1.0
        raced = raced_count(race, self.population)
        return (self.generations + 1) * (self.population + raced * extra)

    def config(self, seed: int, start_from: str | None, start_algorithm: str = "ga") -> dict:
        """The stage's run configuration (from ``start_algorithm``'s best in ``start_from``)."""
        run: dict[str, Any] = {"algorithm": self.algorithm, "seed": seed}
        if start_from is not None:
            run["start_from"] = start_from
            if start_algorithm != "ga":  # the default left out: the hashes of GA-only plans stay
                run["start_algorithm"] = start_algorithm
        sizes = {"population": self.population, "generations": self.generations}
        # The sizes go to both search sections, as a study's do, so a stage's configuration
        # (and its hash) is the study run's of the same settings.
        config = {"run": run, "ga": dict(sizes), "hillclimb": dict(sizes),
                  "physics": {} if self.effort_scale == 1.0 else {"effort_scale": self.effort_scale},
                  "task": dict(self.task)}
        config[self.algorithm] = {**self.ga, **sizes}
        return config

    def to_dict(self) -> dict:
        out = asdict(self)
        if self.algorithm == "ga":  # left out for the GA, so plans written before it read back the same
            del out["algorithm"]
        return out


@dataclass(frozen=True)
class Plan:
    """A robot-ready run's plan: the task id, its stages (the last on the motors the
    behaviour is for: ``effort_scale``, 1 for the HOAP-1's own; more only to say what a
    stronger robot could do, which the run's last lines then say), the report's worlds,
    and ``restarts``: how many times the stages between
    the first and the last (the curriculum) run, each chain from the first stage's best
    with random streams of its own; the last stage starts from the chain whose end holds
    the task's behaviour with the highest fitness (a second search for a seed that one
    search misses, as H22 found for v2's limbo). ``select_worlds`` > 0: the run's best is
    chosen among the refinements' bests (:attr:`Plan.candidates`) in that many validation
    worlds per engine (:mod:`evohum.analysis.validation`, H-RR13), not the last stage's alone."""

    task: str
    stages: tuple[Stage, ...]
    report_worlds: int = 20
    report_seed: int = 0
    restarts: int = 1
    #: what the run's last lines say when its best lacks the behaviour (measured advice)
    when_missing: str = ""
    #: the motors the behaviour is for, as every effort x this (the last stage's); 1: the HOAP-1's
    effort_scale: float = 1.0
    #: validation worlds per engine that choose the best among the candidates (0: the last stage's)
    select_worlds: int = 0

    def __post_init__(self) -> None:
        get_task(self.task)  # a known task
        if not self.stages:
            raise ValueError("a robot-ready plan needs at least one stage")
        names = [s.name for s in self.stages]
        if len(set(names)) != len(names):
            raise ValueError(f"stage names should be distinct, got {names}")
        if self.stages[-1].effort_scale != self.effort_scale:
            raise ValueError(f"the last stage ({self.stages[-1].name!r}) must run on the motors the plan is for "
                             f"(the plan's effort_scale, {self.effort_scale:g}; 1: the robot's own), got "
                             f"{self.stages[-1].effort_scale:g}: its best is what is sent")
        later = [s for s in self.stages[1:] if not get_algorithm(s.algorithm).takes_start]
        if later:
            raise ValueError(f"stage {later[0].name!r} ({later[0].algorithm}) starts from the previous stage's best, "
                             f"which {later[0].algorithm} cannot take: only the first stage may run it")
        if self.report_worlds < 1:
            raise ValueError(f"report_worlds should be >= 1, got {self.report_worlds}")
        if self.restarts < 1 or (self.restarts > 1 and len(self.stages) < 3):
            raise ValueError(f"restarts should be >= 1, and more than 1 only with stages between the first and the "
                             f"last to restart; got {self.restarts} with {len(self.stages)} stage(s)")
        if self.select_worlds < 0 or (self.select_worlds and len(self.candidates) < 2):
            raise ValueError(f"select_worlds should be >= 0, and more than 0 only with two or more refinement "
                             f"stages (robust worlds, on the plan's motors) to choose between; got "
                             f"{self.select_worlds} with {len(self.candidates)}")

    @property
    def candidates(self) -> tuple[int, ...]:
        """The indices of the stages whose bests the validation chooses between: those on
        the plan's motors that score in robust worlds (the refinements), the last always."""
        last = len(self.stages) - 1
        return tuple(k for k, s in enumerate(self.stages)
                     if k == last or (s.effort_scale == self.effort_scale and s.robust_worlds > 0))

    @property
    def curriculum(self) -> range:
        """The indices of the stages that restart: those between the first and the last."""
        return range(1, len(self.stages) - 1)

    @property
    def episodes(self) -> int:
        """Episodes at most: every stage's, and the validation's (each candidate nominally
        and in ``select_worlds`` worlds in each engine)."""
        validation = (1 + 2 * self.select_worlds) * len(self.candidates) if self.select_worlds else 0
        return validation + sum(s.episodes * (self.restarts if k in self.curriculum else 1)
                                for k, s in enumerate(self.stages))

    def to_dict(self) -> dict:
        out = {"task": self.task, "stages": [s.to_dict() for s in self.stages],
               "report_worlds": self.report_worlds, "report_seed": self.report_seed}
        if self.restarts != 1:  # left out at 1, so plans written before it read back the same
            out["restarts"] = self.restarts
        if self.when_missing:
            out["when_missing"] = self.when_missing
        if self.effort_scale != 1.0:  # left out at 1, so plans written before it read back the same
            out["effort_scale"] = self.effort_scale
        if self.select_worlds:  # likewise left out at 0
            out["select_worlds"] = self.select_worlds
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Plan":
        keys = ("task", "stages", "report_worlds", "report_seed", "restarts", "when_missing", "effort_scale",
                "select_worlds")
        for key in data:
            if key not in keys:
                raise ValueError(f"unknown key {key!r} in a robot-ready plan{suggest(key, keys)}")
        stage_keys = ("name", "population", "generations", "effort_scale", "task", "ga", "algorithm")
        stages = []
        for i, s in enumerate(data.get("stages", [])):
            for key in s:
                if key not in stage_keys:
                    raise ValueError(f"unknown key {key!r} in stage {i + 1} of a robot-ready plan"
                                     f"{suggest(key, stage_keys)}")
            stages.append(Stage(**s))
        return cls(task=data["task"], stages=tuple(stages), report_worlds=int(data.get("report_worlds", 20)),
                   report_seed=int(data.get("report_seed", 0)), restarts=int(data.get("restarts", 1)),
                   when_missing=str(data.get("when_missing", "")), effort_scale=float(data.get("effort_scale", 1.0)),
                   select_worlds=int(data.get("select_worlds", 0)))

    def scaled(self, population: int | None = None, generations: int | None = None) -> "Plan":
        """This plan with every stage's population and/or generations replaced (a quick
        look or a test; the plan's own sizes are what was measured)."""
        stages = tuple(Stage(s.name, population or s.population, s.generations if generations is None else generations,
                             s.effort_scale, dict(s.task), dict(s.ga), s.algorithm) for s in self.stages)
        return Plan(self.task, stages, self.report_worlds, self.report_seed, self.restarts, self.when_missing,
                    self.effort_scale, self.select_worlds)


#: The built-in plans, by task name (docs/guide/robot-ready.md gives the measurements
#: behind them, docs/research/robot-ready.md the hypotheses).
PLANS: dict[str, Plan] = {
    # The handstand is found on x1.5 motors (V3-E: 10 of 10 at the paper's budget, 0 of 10
    # at x1), carried down to x1, then refined as H18 refined v2's (10 of 10 sendable).
    "handstand": Plan("handstand-v3", (
        Stage("strong", 50, 15, effort_scale=1.5),
        Stage("x1.25", 50, 10, effort_scale=1.25),
        Stage("x1", 50, 10),
        Stage("robust", 30, 5, task={"robust": 6, "robust_draw": "run", "trunk_clearance": 0.01}),
    ), when_missing="the HOAP-1's own motors are too weak for this search's handstand: on seeds 0-9 this chain kept "
                    "one at x1 in 2 of 10; refined on stronger motors it was sendable in 4 of 10 at x1.25, 8 of 10 "
                    "at x1.5 (the better of two refinements, chosen in validation worlds) and 5 of 10 at x2, and no "
                    "scale is confirmed at 9 of 10 yet (docs/research/robot-ready.md). For motors x1.5: "
                    "--plan studies/plans/handstand-x1.5.toml; on these motors another --seed may find one"),
    # The paper's search, then H19's refinement of v2's limbo: 12 common worlds and
    # margins under the bar and past the lean, so that the posture is not millimetres away.
    "limbo": Plan("limbo-v3", (
        Stage("search", 100, 50),
        Stage("robust", 30, 5, task={"robust": 12, "robust_draw": "run", "bar_margin": 0.02,
                                     "lean_margin_deg": 5.0}),
    )),
    # The paper's search, then 6 common worlds that move the ball and the reference timing.
    "kick": Plan("kick-v1", (
        Stage("search", 100, 50),
        Stage("robust", 30, 5, task={"robust": 6, "robust_draw": "run"}),
    )),
}


def plan_for(task: str) -> Plan:
    """The built-in plan of a task name (``handstand``, ``limbo``, ``kick``) or of the
    task id a plan runs (``handstand-v3``)."""
    for name, plan in PLANS.items():
        if task in (name, plan.task):
            return plan
    known = list(PLANS) + [p.task for p in PLANS.values()]
    raise ValueError(f"no robot-ready plan for task {task!r}{suggest(task, known, valid='listed')}")


def load_plan(path: str | Path) -> Plan:
    """A plan from a TOML or JSON file (the keys of :meth:`Plan.to_dict`; a stage's
    ``effort_scale``, ``task`` and ``ga`` may be left out)."""
    path = Path(path)
    data = read_table_file(path, "robot-ready plan")
    if not isinstance(data, dict) or "task" not in data:
        raise ValueError(f"{path}: a robot-ready plan needs a task and stages")
    try:
        return Plan.from_dict(data)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: {e}") from None


def is_robot_ready_dir(path: str | Path) -> bool:
    """Whether ``path`` holds a robot-ready run (its plan file)."""
    return (Path(path) / PLAN_FILE).exists()


# The files of the last stage's run directory that the robot-ready run's directory holds too.
_COPIED = (BEST, TRAJECTORY, "motion.csv", "torques.csv", "filmstrip.png", "torques.png", "replay.html")


class RobotReadyRun:
    """A robot-ready run of ``plan`` with ``seed`` into ``out``.

    >>> run = RobotReadyRun(plan_for("handstand"), seed=0, out="runs/handstand-robot")  # doctest: +SKIP
    >>> summary = run.run()                                                                # doctest: +SKIP
    >>> summary["sendable"]                                                                # doctest: +SKIP

    ``workers``, ``executor``, ``ray_address``: where the episodes run (no result
    depends on them).
    """

    def __init__(self, plan: Plan, *, seed: int, out: str | Path, workers: int | None = None,
                 executor: str = "local", ray_address: str | None = None):
        self.plan, self.seed, self.out = plan, int(seed), Path(out)
        self.task_cls: type[Task] = get_task(plan.task)
        self.placement = {"workers": workers, "executor": executor, "ray_address": ray_address}

    @classmethod
    def from_dir(cls, out: str | Path, **placement) -> "RobotReadyRun":
        """The robot-ready run recorded in ``out`` (to resume it)."""
        data = read_json_file(Path(out) / PLAN_FILE, "robot-ready plan")
        if data.get("format") != FORMAT:
            raise ValueError(f"{Path(out) / PLAN_FILE}: format {data.get('format')!r}, this evohum reads {FORMAT}")
        return cls(Plan.from_dict(data["plan"]), seed=data["seed"], out=out, **placement)

    def stage_dir(self, k: int, chain: int = 0) -> Path:
        """Stage ``k``'s run directory (``chain``: its restart, 0 for the first)."""
        return self.out / "stages" / (f"{k + 1}-{self.plan.stages[k].name}" + (f"-r{chain}" if chain else ""))

    def _plan_json(self) -> dict:
        return {"format": FORMAT, "plan": self.plan.to_dict(), "seed": self.seed,
                "episodes_at_most": self.plan.episodes, "versions": versions_json()}

    # -- the run -------------------------------------------------------------------------
    def run(self, *, resume: bool = False, progress: bool = True,
            say: Callable[[str], None] = print) -> dict:
        """Run (or, ``resume``, continue) every stage, then the report. Returns the
        summary (also written to ``summary.json``)."""
        plan_path = self.out / PLAN_FILE
        if resume:
            recorded = read_json_file(plan_path, "robot-ready plan")
            if recorded.get("plan") != self.plan.to_dict() or recorded.get("seed") != self.seed:
                raise ValueError(f"cannot resume {self.out}: its plan or seed differs from this run's")
        elif plan_path.exists():
            raise FileExistsError(f"{self.out} already holds a robot-ready run; resume it with --resume {self.out} "
                                  "or choose another --out")
        self.out.mkdir(parents=True, exist_ok=True)
        with directory_lock(self.out, "robot-ready run"):
            if not resume:
                atomic_write_json(plan_path, self._plan_json())
            stages, last = self.plan.stages, len(self.plan.stages) - 1
            rows = [self._stage(0, stages[0], None, progress, say)]
            chains = []  # per restart: (its rows, the best.json its last stage ends with)
            for chain in range(self.plan.restarts if self.plan.curriculum else 1):
                start, chain_rows = str(self.stage_dir(0) / BEST), []
                for k in self.plan.curriculum:
                    chain_rows.append(self._stage(k, stages[k], start, progress, say, chain))
                    start = str(self.stage_dir(k, chain) / BEST)
                chains.append((chain_rows, start))
            chosen = self._choose([c[0] for c in chains])
            path_rows = rows + chains[chosen][0]
            if last > 0:
                path_rows.append(self._stage(last, stages[last], chains[chosen][1], progress, say))
            every = rows + [r for c in chains for r in c[0]] + path_rows[len(rows) + len(chains[chosen][0]):]
            for r in every:
                r["chosen"] = any(r is p for p in path_rows)
            best = self._select(path_rows, say) if self.plan.select_worlds else path_rows[-1]
            self._write_course(path_rows, every, best)
            return self._report(path_rows, say, every, best)

    def _select(self, rows: list[dict], say) -> dict:
        """The row of the candidate stage whose best the validation worlds choose
        (:func:`~evohum.analysis.validation.select_best`, recorded in selection.json)."""
        rows = [r for r in rows if r["stage"] - 1 in self.plan.candidates]
        selection = select_best({r["name"]: (self.stage_dir(r["stage"] - 1, r.get("restart", 0)) / BEST,
                                             self.plan.stages[r["stage"] - 1].algorithm) for r in rows},
                                worlds=self.plan.select_worlds, seed=self.seed, record=self.out / SELECTION,
                                workers=self.placement["workers"], say=say)
        return next(r for r in rows if r["name"] == selection["chosen"])

    def _choose(self, chains: list[list[dict]]) -> int:
        """The restart the last stage continues: the one whose curriculum ends with the
        task's first verdict held, then with the highest fitness (ties: the first)."""
        if len(chains) == 1 or not chains[0]:
            return 0
        primary = primary_verdict({"task": self.plan.task})
        keys = [(bool(c[-1]["verdicts"].get(primary, False)), c[-1]["best_fitness"], -i) for i, c in enumerate(chains)]
        return max(range(len(chains)), key=lambda i: keys[i])

    def _stage(self, k: int, stage: Stage, start: str | None, progress: bool, say, chain: int = 0) -> dict:
        """Run stage ``k`` of restart ``chain`` (or take its finished result); its row of
        stages.csv."""
        where = self.stage_dir(k, chain)
        done = where / "stage.json"
        if done.exists():
            return read_json_file(done, "stage summary")
        say(f"stage {k + 1}/{len(self.plan.stages)} {stage.name}" + (f" (restart {chain + 1})" if chain else "")
            + f": efforts x{stage.effort_scale:g}, "
            f"{stage.population} x {stage.generations + 1} genomes"
            + (f", each in {1 + stage.robust_worlds} worlds" if stage.robust_worlds else "")
            + ("" if start is None else ", from the previous stage's best"))
        seed = self.seed + STAGE_SEED_STRIDE * k + RESTART_SEED_STRIDE * chain
        # only the last stage's figures (or a candidate's, when the validation chooses) can be the run directory's
        figures = k == len(self.plan.stages) - 1 or (self.plan.select_worlds > 0 and k in self.plan.candidates)
        config = stage.config(seed, start, self.plan.stages[k - 1].algorithm if k else "ga")
        exp = Experiment(self.task_cls, config, out=where, figures=figures, **self.placement)
        t0 = time.perf_counter()
        summary = exp.run(resume=exp.checkpoint_path.exists(), progress=progress)
        ga = summary["algorithms"][stage.algorithm]
        row = {"stage": k + 1, "name": stage.name, "restart": chain, "effort_scale": stage.effort_scale,
               "robust_worlds": stage.robust_worlds, "population": stage.population,
               "generations": stage.generations, "evaluations": ga["evaluations"],
               "best_fitness": ga["best_fitness"], "verdicts": ga["verdicts"],
               "wall_seconds": round(ga["wall_seconds"], 1), "stage_seconds": round(time.perf_counter() - t0, 1)}
        atomic_write_json(done, row)
        return row

    def _write_course(self, rows: list[dict], every: list[dict], best: dict) -> None:
        """history.csv (the stages that led to the best, continued), stages.csv (every
        stage, restarts too, marked whether it led to the best), fitness.png,
        fall_rate.png and the files of the best's stage (``best``: its row) copied into the run directory."""
        from evohum.viz import plots

        history, generation, evaluations = [], 0, 0
        for row in rows:
            stage = RunDir(self.stage_dir(row["stage"] - 1, row.get("restart", 0)))
            algorithm = self.plan.stages[row["stage"] - 1].algorithm
            stage_rows = [r for r in read_history_rows(stage.history) if r["algorithm"] == algorithm]
            for r in stage_rows:
                history.append([algorithm, generation + int(r["generation"]), evaluations + int(r["evaluations"]),
                                *(r[c] for c in HISTORY_FIELDS[3:])])
            if stage_rows:
                generation += int(stage_rows[-1]["generation"]) + 1
                evaluations += int(stage_rows[-1]["evaluations"])
        write_history(self.out / HISTORY, HISTORY_FIELDS, history)
        columns = ["stage", "name", "effort_scale", "robust_worlds", "population", "generations", "evaluations",
                   "best_fitness", "wall_seconds"] + (["restart", "chosen"] if self.plan.restarts > 1 else [])
        atomic_write_text(self.out / "stages.csv", csv_text(columns, every, ignore_extra=True))
        last = self.stage_dir(best["stage"] - 1, best.get("restart", 0))
        for name in _COPIED:
            if (last / name).exists():
                shutil.copyfile(last / name, self.out / name)
        course = read_history(self.out / HISTORY)
        title = f"{self.plan.task}, robot-ready ({' -> '.join(s.name for s in self.plan.stages)})"
        plots.plot_fitness(course, self.out / "fitness.png", title)
        plots.plot_fall_rate(course, self.out / "fall_rate.png", title)

    def _motors_over_rated(self) -> dict[str, dict]:
        """The joints whose RMS torque over the final hold is above their probable rated
        torque (:func:`motor_duty`), from the best's torques.csv (empty without one)."""
        from evohum.physics.model import load_model
        from evohum.physics.torques import read_torques_csv

        path = self.out / "torques.csv"
        if not path.exists():
            return {}
        options = self.task_cls.Options.from_dict(self.plan.stages[-1].task)
        hold = float(getattr(options, "hold_seconds", 0.0)) or 1.0  # a task without a hold: its last second
        duty = motor_duty(read_torques_csv(path, load_model().effort), hold, self.plan.effort_scale)
        return {j: d for j, d in duty.items() if d["rms_hold_nm"] > d["rated_nm"]}

    def _report(self, rows: list[dict], say, every: list[dict] | None = None, best: dict | None = None) -> dict:
        """The robustness report of the best (robustness.json, robustness.png) and the
        summary the run ends with."""
        best = best or rows[-1]
        algorithm = self.plan.stages[best["stage"] - 1].algorithm
        report_path = self.out / "robustness.json"
        settings = {"worlds": self.plan.report_worlds, "seed": self.plan.report_seed}
        report = read_json_file(report_path, "robustness report") if report_path.exists() else None
        if report is None or any(report.get(k) != v for k, v in settings.items()):
            say(f"robustness report: the best in {self.plan.report_worlds} perturbed worlds "
                f"(seed {self.plan.report_seed}, never scored by the search) and in the other engine")
            report = robustness(self.out / BEST, worlds=self.plan.report_worlds, seed=self.plan.report_seed,
                                algorithms=[algorithm],
                                workers=self.placement["workers"])
            atomic_write_json(report_path, report)
        plot_report(report, self.out / "robustness.png")
        entry = report["algorithms"][algorithm]
        summary = {
            "task": self.plan.task, "out": str(self.out), "seed": self.seed, "evohum": __version__,
            "stages": every or rows, "best_fitness": best["best_fitness"], "verdicts": best["verdicts"],
            "report": {"worlds": report["worlds"], "seed": report["seed"],
                       "success_rates": entry["success_rates"], "survival_rate": entry["survival_rate"],
                       "other_engine": _other_summary(entry.get("other_engine")),
                       "torque_feasible": entry["nominal"].get("torque_feasible"),
                       **({"other_engine_worlds": entry["other_engine_worlds"]} if "other_engine_worlds" in entry
                          else {})},
            # the search scored in the other engine: sendable is counted on its held-out worlds too
            "sendable": bool(entry["sendable_held_out"] if report.get("other_engine_seen_by_search")
                             else entry["sendable"]),
            "when_missing": self.plan.when_missing,
            "effort_scale": self.plan.effort_scale,
            "motors_over_rated": self._motors_over_rated(),
            "wall_seconds": round(sum(r["stage_seconds"] for r in (every or rows)), 1),
        }
        if self.plan.select_worlds:
            summary["selection"] = read_json_file(self.out / SELECTION, "selection")
        atomic_write_json(self.out / "summary.json", summary)
        say(format_report(report))
        return summary


def _other_summary(other: dict | None) -> dict | None:
    if other is None:
        return None
    return {k: v for k, v in other.items() if not isinstance(v, (list, dict))}


def held_behaviour(summary: dict) -> tuple[str, float, bool | None]:
    """A robot-ready summary's behaviour (the task's first verdict), the share of the
    report's worlds it held in, and whether it held in the other engine (None: not
    replayed), as :func:`evohum.analysis.robustness.sendable` reads them."""
    primary, report = primary_verdict(summary), summary["report"]
    other = report.get("other_engine") or {}
    return (primary, report["success_rates"].get(primary, report["survival_rate"]),
            other.get(primary, other.get("survived")))


def sendable_lines(summary: dict) -> list[str]:
    """The last lines of a robot-ready run: what it found and whether it can be sent."""
    report = summary["report"]
    primary, rate, in_other = held_behaviour(summary)
    other = report["other_engine"] or {}
    lines = [f"{summary['task']} robot-ready run finished: {summary['out']} ({summary['wall_seconds']:.0f} s)",
             f"  best fitness {summary['best_fitness']:.3f}; "
             + "; ".join(f"{k.replace('_', ' ')}: {'yes' if v else 'no'}" for k, v in summary["verdicts"].items()),
             f"  {primary} in {100 * rate:.0f} % of {report['worlds']} perturbed worlds the search never saw; "
             f"in {other.get('engine', 'the other engine')}: "
             + ("not replayed" if in_other is None else "yes" if in_other else "no")
             + f"; within the motors' efforts: {'yes' if report['torque_feasible'] else 'no'}"]
    held_out = report.get("other_engine_worlds")
    if held_out is not None:  # the search saw the other engine's nominal world
        lines.append(f"  the search scored in {other.get('engine')}'s nominal world: there, {primary} in "
                     f"{100 * held_out['success_rate']:.0f} % of the same perturbed worlds")
    selection = summary.get("selection")
    if selection:
        shares = next(c["shares"] for c in selection["candidates"] if c["stage"] == selection["chosen"])
        lines.append(f"  the best is stage {selection['chosen']}'s, chosen among "
                     f"{', '.join(c['stage'] for c in selection['candidates'])} in {selection['worlds']} validation "
                     "worlds: " + ", ".join(f"{e} {100 * v:.0f} %" for e, v in shares.items()))
    held = bool(summary["verdicts"].get(primary, True))
    for joint, d in (summary.get("motors_over_rated") or {}).items() if held else ():  # a pose worth holding
        lines.append(f"  motor duty: {joint.replace('_', ' ')} holds at {d['rms_hold_nm']:.2f} N·m RMS over the final "
                     f"hold, above its probable rated torque {d['rated_nm']:.2f} N·m: check the servo's continuous "
                     "rating before sending")
    scale = float(summary.get("effort_scale", 1.0))
    if scale != 1.0:
        lines.append(f"  motors: every effort x{scale:g} the HOAP-1's (shoulders {3 * scale:g} N·m): the verdicts "
                     "below are for a robot with motors that strong, not for the HOAP-1")
    if summary["sendable"]:
        lines.append(f"  SENDABLE{'' if scale == 1.0 else f' on motors x{scale:g}'}: {summary['out']}/trajectory.csv "
                     "is the joint trajectory to send (docs/guide/robot.md)")
    else:
        why = []
        if not summary["verdicts"].get(primary, True):
            why.append(f"the best is no {primary}")
        if rate < 0.9:
            why.append(f"it holds in {100 * rate:.0f} % of the worlds (needs 90 %)")
        if in_other is False:
            why.append(f"it fails in {other.get('engine')}")
        elif held_out is not None and held_out["success_rate"] < 0.9:
            why.append(f"it holds in {100 * held_out['success_rate']:.0f} % of the worlds in {other.get('engine')} "
                       "(needs 90 %)")
        if not report["torque_feasible"]:
            why.append("it asks a joint for more than its effort")
        lines.append("  NOT SENDABLE: " + ("; ".join(why) or "see robustness.json"))
        if summary.get("when_missing") and not summary["verdicts"].get(primary, True):
            lines.append("  " + summary["when_missing"])
    return lines
