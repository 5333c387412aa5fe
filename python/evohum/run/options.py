"""A run's configuration: the ``run`` section and the resolution of a config file plus
command-line overrides into every section's option table (docs/guide/configuration.md).
The search algorithms and their sections come from the registry
(:mod:`evohum.search.registry`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from evohum.options import Options, suggest
from evohum.physics.config import PhysicsConfig
from evohum.search.registry import (
    DEFAULT_RUN,
    algorithm_choices,
    algorithm_names,
    default_algorithm,
    get_algorithm,
    run_algorithms,
)
from evohum.tasks import Task


def sections() -> tuple[str, ...]:
    """The sections a configuration may hold: the task's, one per registered search
    algorithm, the physics' and the run's."""
    return ("task", *algorithm_names(), "physics", "run")


@dataclass(frozen=True)
class RunOptions(Options):
    """seed: the run's random seed (each algorithm draws from its own stream of it).
    algorithm: a registered search algorithm (:func:`evohum.search.registry.algorithm_names`)
    or both (the paper's pair). motion_hz: sampling rate of motion.csv.
    start_from: a best.json (or examples/ file) whose ``start_algorithm`` genome (default
    the GA's) the GA starts from, a warm start: generation 0 is that genome and
    ``population - 1`` mutants of it (for instance, refining a run's best under robust
    evaluation, docs/guide/robustness.md). Only for algorithms that take a start (the GA).
    config.json records the start genome, so a run resumes without the file."""

    section: ClassVar[str] = "run"
    omit_at_default: ClassVar[tuple[str, ...]] = ("start_from", "start_algorithm")

    seed: int = 0
    algorithm: str = DEFAULT_RUN
    motion_hz: float = 100.0
    start_from: str | None = None
    start_algorithm: str = default_algorithm()

    def check(self) -> None:
        if self.algorithm not in algorithm_choices():
            raise ValueError(f"run option 'algorithm' should be one of {algorithm_choices()}, got {self.algorithm!r}"
                             + suggest(self.algorithm, algorithm_choices(), valid=None))
        if self.start_algorithm not in algorithm_names():
            raise ValueError(f"run option 'start_algorithm' should be one of {algorithm_names()}, got "
                             f"{self.start_algorithm!r}" + suggest(self.start_algorithm, algorithm_names(), valid=None))

    @property
    def algorithms(self) -> tuple[str, ...]:
        return run_algorithms(self.algorithm)


def resolve_config(task_cls: type[Task], data: dict | None = None, **overrides: Any) -> dict[str, Options]:
    """Build every section of a run's configuration from a config-file dict plus CLI
    overrides (``population``, ``generations``, ``seed``, ``algorithm``). Unknown keys
    raise ValueError with the close match."""
    data = dict(data or {})
    known = sections()
    for key in data:
        if key not in known:
            raise ValueError(f"unknown section {key!r} in the configuration{suggest(key, known, valid='listed')}")
        if not isinstance(data[key], dict):
            raise TypeError(f"configuration section {key!r} should be a table of options ({{...}}), "
                            f"got {type(data[key]).__name__} {data[key]!r:.60}")
    run = dict(data.get("run", {}))
    for name in ("seed", "algorithm"):
        if overrides.get(name) is not None:
            run[name] = overrides[name]
    run_options = RunOptions.from_dict(run)
    # A task version may bring search settings of its own (v2: the study's winners);
    # the file's keys override them.
    search = getattr(task_cls, "search_defaults", {}) or {}
    raw = {name: {**search.get(name, {}), **data.get(name, {})} for name in algorithm_names()}
    for name in ("population", "generations"):
        if overrides.get(name) is not None:
            for section in raw.values():
                section[name] = overrides[name]
    raw = {name: get_algorithm(name).section_defaults(raw[name], raw) for name in raw}
    # The paper's two sections are in every run's configuration (config.json and the
    # checkpoints' hashes stay as they were); another algorithm's only when it runs or
    # the file sets it.
    configured = [name for name in algorithm_names() if get_algorithm(name).always_configured
                  or name in run_options.algorithms or name in data]
    return {
        "task": task_cls.Options.from_dict(data.get("task", {})),
        **{name: _kept(get_algorithm(name).Options.from_dict(raw[name]), search.get(name, {})) for name in configured},
        # A task version brings its own physics (v2: high-gain); the file may override it.
        "physics": _kept(PhysicsConfig.from_dict({**task_cls.physics_defaults, **data.get("physics", {})}),
                         task_cls.physics_defaults),
        "run": run_options,
    }


def _kept(table: Options, task_defaults: dict) -> Options:
    """``table`` writing the fields it would omit at their default when the task
    version's default for them is another value (so config.json reads back the same)."""
    names = [n for n in table.omit_at_default if n in task_defaults and getattr(table, n) != task_defaults[n]]
    return table.keeping(names) if names else table


def config_dict(config: dict[str, Options]) -> dict:
    return {k: v.to_dict() for k, v in config.items()}
