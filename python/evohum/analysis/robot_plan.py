"""A robot-ready run's plan: its stages and what it ends with (docs/guide/robot-ready.md).

A :class:`Plan` is data: the task, a few :class:`Stage` runs chained by warm starts, the
report's worlds, and the optional restarts of its curriculum and choice of its best in
validation worlds. :data:`PLANS` holds the built-in ones, :func:`load_plan` reads a plan
file; :class:`evohum.analysis.robot.RobotReadyRun` runs one.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from evohum.analysis.robustness import ROBUST_SURVIVAL
from evohum.fileio import read_table_file
from evohum.options import suggest
from evohum.search.registry import GA, get_algorithm, paper_defaults
from evohum.tasks import get_task
from evohum.tasks.evaluation import raced_count

__all__ = ["Stage", "Plan", "PLANS", "plan_for", "load_plan", "STAGE_SEED_STRIDE", "RESTART_SEED_STRIDE",
           "RETRY_SEED_STRIDE"]

#: A stage's run seed is the run's seed plus this times its index (plus
#: :data:`RESTART_SEED_STRIDE` times its restart), so that no two stages draw the same
#: random stream.
STAGE_SEED_STRIDE = 1000
RESTART_SEED_STRIDE = 100_000
#: ... plus this times its retry (:attr:`Plan.retries`).
RETRY_SEED_STRIDE = 10_000_000


@dataclass(frozen=True)
class Stage:
    """One stage: a run of ``algorithm`` (the GA by default; any registered algorithm
    for the first stage, the GA's warm start for the others) of ``population`` x
    (``generations`` + 1) evaluations with every effort x ``effort_scale`` and the task
    options ``task`` (e.g. ``robust``, ``trunk_clearance``); ``ga``: further options of
    the stage's algorithm. Each stage but the first starts from the previous stage's best,
    or, with ``start``, from the best of the earlier stage of that name (a branch: two
    refinements of one search's best, as H22 and H-RR20 choose between)."""

    name: str
    population: int
    generations: int
    effort_scale: float = 1.0
    task: dict = field(default_factory=dict)
    ga: dict = field(default_factory=dict)
    algorithm: str = GA
    #: the earlier stage whose best this one starts from ("": the previous stage)
    start: str = ""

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

    def config(self, seed: int, start_from: str | None, start_algorithm: str = GA) -> dict:
        """The stage's run configuration (from ``start_algorithm``'s best in ``start_from``)."""
        run: dict[str, Any] = {"algorithm": self.algorithm, "seed": seed}
        if start_from is not None:
            run["start_from"] = start_from
            if start_algorithm != GA:  # the default left out: the hashes of GA-only plans stay
                run["start_algorithm"] = start_algorithm
        sizes = {"population": self.population, "generations": self.generations}
        # The sizes go to both search sections, as a study's do, so a stage's configuration
        # (and its hash) is the study run's of the same settings.
        config = {"run": run, **paper_defaults(sizes),
                  "physics": {} if self.effort_scale == 1.0 else {"effort_scale": self.effort_scale},
                  "task": dict(self.task)}
        config[self.algorithm] = {**self.ga, **sizes}
        return config

    def to_dict(self) -> dict:
        out = asdict(self)
        if self.algorithm == GA:  # left out for the GA, so plans written before it read back the same
            del out["algorithm"]
        if not self.start:  # likewise left out for the previous stage
            del out["start"]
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
    worlds per engine (:mod:`evohum.analysis.validation`, H-RR13), not the last stage's alone;
    ``retries`` (with ``select_worlds``): while the chosen best fails the validation's bar
    (:func:`~evohum.analysis.validation.passes`), every stage runs again with streams and
    worlds of its own, at most that many times, and the best is chosen among every
    attempt's candidates (H-RR15); ``select_bar``: that bar's share of each engine's
    validation worlds (the report's 90 % by default; H-RR16 asks for more); ``select_duty``:
    the bar and the choice also ask that a candidate's nominal episode holds no joint above
    its probable rated torque over the final hold (H-RR22, :func:`~evohum.analysis.validation.over_rated`);
    ``retry_when`` (with ``retries``): verdict -> value; an attempt whose first stage's best
    has every one of these verdicts (nominally, as its run judged it) is not refined, and the
    stages run again at once, as they would once its refinements failed the validation
    (H-RR27: the limbo's ``{limbo_posture = false, clears_bar = true}``, a forward bow that
    no refinement has turned into a lean back); the last attempt is always refined. Each
    attempt's streams are its own, so the stages a gated run makes are the same attempts'
    bytes ungated, and it sends the same best unless the ungated run would have sent, or
    stopped at, a candidate of an attempt the gate skips."""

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
    #: how many times the stages may run again while the chosen best fails the validation
    retries: int = 0
    #: the share of each engine's validation worlds the chosen best must hold its behaviour
    #: in to pass the validation's bar (the report's own 90 % by default)
    select_bar: float = ROBUST_SURVIVAL
    #: whether the validation's bar and choice ask for no joint above its rated torque over the hold
    select_duty: bool = False
    #: the search best's verdicts (name -> value) at which an attempt skips its refinements (retries)
    retry_when: dict = field(default_factory=dict)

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
        for k, s in enumerate(self.stages):
            if s.start and s.start not in names[:k]:
                raise ValueError(f"stage {s.name!r} starts from stage {s.start!r}, which is not an earlier stage "
                                 f"of the plan (earlier: {', '.join(names[:k]) or 'none'})")
        if self.branches and self.restarts > 1:
            raise ValueError("a stage's start (a branch) and restarts > 1 (chains of the curriculum) do not mix: "
                             "which chain would the branch start from?")
        if self.report_worlds < 1:
            raise ValueError(f"report_worlds should be >= 1, got {self.report_worlds}")
        if self.restarts < 1 or (self.restarts > 1 and len(self.stages) < 3):
            raise ValueError(f"restarts should be >= 1, and more than 1 only with stages between the first and the "
                             f"last to restart; got {self.restarts} with {len(self.stages)} stage(s)")
        if self.select_worlds < 0 or (self.select_worlds and len(self.candidates) < 2):
            raise ValueError(f"select_worlds should be >= 0, and more than 0 only with two or more refinement "
                             f"stages (robust worlds, on the plan's motors) to choose between; got "
                             f"{self.select_worlds} with {len(self.candidates)}")
        if self.retries < 0 or (self.retries and not self.select_worlds):
            raise ValueError(f"retries should be >= 0, and more than 0 only with select_worlds (the validation "
                             f"decides whether to run again); got {self.retries}")
        if not 0.0 < self.select_bar <= 1.0 or (self.select_bar != ROBUST_SURVIVAL and not self.select_worlds):
            raise ValueError(f"select_bar should be a share in (0, 1], set only with select_worlds (the validation "
                             f"it is the bar of); got {self.select_bar}")
        if not isinstance(self.select_duty, bool) or (self.select_duty and not self.select_worlds):
            raise ValueError(f"select_duty should be true or false, and true only with select_worlds (the validation "
                             f"whose bar it joins); got {self.select_duty!r}")
        if not isinstance(self.retry_when, dict):
            raise ValueError(f"retry_when should be a table of verdicts and true or false (e.g. "
                             f"{{limbo_posture = false}}), got {self.retry_when!r}")
        if self.retry_when and not self.retries:
            raise ValueError(f"retry_when is set only with retries (an attempt it skips is retried); got "
                             f"{self.retry_when!r} with retries = 0")
        verdicts = get_task(self.task).verdicts
        for name, value in self.retry_when.items():
            if name not in verdicts:
                raise ValueError(f"retry_when names {name!r}, not a verdict of {self.task}"
                                 f"{suggest(name, verdicts, valid='listed')}")
            if not isinstance(value, bool):
                raise ValueError(f"retry_when's {name!r} should be true or false, got {value!r}")

    @property
    def candidates(self) -> tuple[int, ...]:
        """The indices of the stages whose bests the validation chooses between: those on
        the plan's motors that score in robust worlds (the refinements), the last always."""
        last = len(self.stages) - 1
        return tuple(k for k, s in enumerate(self.stages)
                     if k == last or (s.effort_scale == self.effort_scale and s.robust_worlds > 0))

    @property
    def branches(self) -> bool:
        """Whether a stage starts from a stage other than the previous one (``Stage.start``)."""
        return any(s.start for s in self.stages)

    def start_of(self, k: int) -> int | None:
        """The index of the stage whose best stage ``k`` starts from (None for the first)."""
        if k == 0:
            return None
        start = self.stages[k].start
        return [s.name for s in self.stages].index(start) if start else k - 1

    def lineage(self, k: int) -> list[int]:
        """The indices of the stages that lead to stage ``k``'s best, first to ``k``."""
        chain = [k]
        while (j := self.start_of(chain[-1])) is not None:
            chain.append(j)
        return chain[::-1]

    @property
    def curriculum(self) -> range:
        """The indices of the stages that restart: those between the first and the last."""
        return range(1, len(self.stages) - 1)

    @property
    def episodes(self) -> int:
        """Episodes at most: every stage's, and the validation's (each candidate nominally
        and in ``select_worlds`` worlds in each engine, and once more for the motors' duty
        with ``select_duty``)."""
        per_candidate = 1 + 2 * self.select_worlds + (1 if self.select_duty else 0)
        validation = per_candidate * len(self.candidates) if self.select_worlds else 0
        return (1 + self.retries) * (validation + sum(s.episodes * (self.restarts if k in self.curriculum else 1)
                                                      for k, s in enumerate(self.stages)))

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
        if self.retries:
            out["retries"] = self.retries
        if self.select_bar != ROBUST_SURVIVAL:  # likewise left out at the report's 90 %
            out["select_bar"] = self.select_bar
        if self.select_duty:  # likewise left out when false
            out["select_duty"] = True
        if self.retry_when:  # likewise left out when empty
            out["retry_when"] = dict(self.retry_when)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "Plan":
        keys = ("task", "stages", "report_worlds", "report_seed", "restarts", "when_missing", "effort_scale",
                "select_worlds", "retries", "select_bar", "select_duty", "retry_when")
        for key in data:
            if key not in keys:
                raise ValueError(f"unknown key {key!r} in a robot-ready plan{suggest(key, keys)}")
        stage_keys = tuple(f.name for f in fields(Stage))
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
                   select_worlds=int(data.get("select_worlds", 0)), retries=int(data.get("retries", 0)),
                   select_bar=float(data.get("select_bar", ROBUST_SURVIVAL)),
                   select_duty=data.get("select_duty", False), retry_when=_copied(data.get("retry_when", {})))

    def scaled(self, population: int | None = None, generations: int | None = None) -> "Plan":
        """This plan with every stage's population and/or generations replaced (a quick
        look or a test; the plan's own sizes are what was measured)."""
        stages = tuple(replace(s, population=population or s.population,
                               generations=s.generations if generations is None else generations,
                               task=dict(s.task), ga=dict(s.ga)) for s in self.stages)
        return replace(self, stages=stages, retry_when=dict(self.retry_when))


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
    ), when_missing="the HOAP-1's own motors are too weak for this search's handstand; motors 1.5 times as strong "
                    "would do: there the robot-ready run (--plan studies/plans/handstand-x1.5-duty-retry4.toml) "
                    "was sendable in 9 of 10 seeds 0-9 and in 10 of 10 fresh seeds 120-129. This chain kept a "
                    "handstand at x1 in 2 of 10 seeds 0-9; refined on x1.25 motors it was sendable in 4 of 10 "
                    "(docs/research/robot-ready.md); on these motors another --seed may find one"),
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


def _copied(value: Any) -> Any:
    """A table read from a plan file copied (so the plan holds its own), anything else as it
    is (for :class:`Plan`'s check to name)."""
    return dict(value) if isinstance(value, dict) else value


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
