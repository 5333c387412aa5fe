"""A run's configuration: the ``run`` section and the resolution of a config file plus
command-line overrides into every section's option table (docs/guide/configuration.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from evohum.options import Options, suggest
from evohum.physics.config import PhysicsConfig
from evohum.search.options import GAOptions, HillClimbOptions
from evohum.tasks import Task

ALGORITHMS = ("ga", "hillclimb")


SECTIONS = ("task", "ga", "hillclimb", "physics", "run")


@dataclass(frozen=True)
class RunOptions(Options):
    """seed: the run's random seed (each algorithm draws from its own stream of it).
    algorithm: ga, hillclimb or both. motion_hz: sampling rate of motion.csv.
    start_from: a best.json (or examples/ file) whose ``start_algorithm`` genome (default
    the GA's) the GA starts from, a warm start: generation 0 is that genome and
    ``population - 1`` mutants of it (for instance, refining a run's best under robust
    evaluation, docs/guide/robustness.md). GA only. config.json records the start genome, so
    a run resumes without the file."""

    section: ClassVar[str] = "run"
    omit_at_default: ClassVar[tuple[str, ...]] = ("start_from", "start_algorithm")

    seed: int = 0
    algorithm: Literal["ga", "hillclimb", "both"] = "both"
    motion_hz: float = 100.0
    start_from: str | None = None
    start_algorithm: Literal["ga", "hillclimb"] = "ga"

    @property
    def algorithms(self) -> tuple[str, ...]:
        return ALGORITHMS if self.algorithm == "both" else (self.algorithm,)


def resolve_config(task_cls: type[Task], data: dict | None = None, **overrides: Any) -> dict[str, Options]:
    """Build every section of a run's configuration from a config-file dict plus CLI
    overrides (``population``, ``generations``, ``seed``, ``algorithm``). Unknown keys
    raise ValueError with the close match."""
    data = dict(data or {})
    for key in data:
        if key not in SECTIONS:
            raise ValueError(f"unknown section {key!r} in the configuration{suggest(key, SECTIONS, valid='listed')}")
        if not isinstance(data[key], dict):
            raise TypeError(f"configuration section {key!r} should be a table of options ({{...}}), "
                            f"got {type(data[key]).__name__} {data[key]!r:.60}")
    # A task version may bring search settings of its own (v2: the study's winners);
    # the file's keys override them.
    search = getattr(task_cls, "search_defaults", {}) or {}
    ga = {**search.get("ga", {}), **data.get("ga", {})}
    hc = {**search.get("hillclimb", {}), **data.get("hillclimb", {})}
    run = dict(data.get("run", {}))
    for name in ("population", "generations"):
        if overrides.get(name) is not None:
            ga[name] = hc[name] = overrides[name]
    for name in ("seed", "algorithm"):
        if overrides.get(name) is not None:
            run[name] = overrides[name]
    # Hill climbing is told in small batches (a batch's evaluations after an accepted
    # move are spent without use); 10 keeps that waste small and both cores busy.
    hc.setdefault("batch_size", 10)
    for key in ("chromosome_length", "mutation_lower", "mutation_upper"):
        if key in ga:
            hc.setdefault(key, ga[key])
    return {
        "task": task_cls.Options.from_dict(data.get("task", {})),
        "ga": _kept(GAOptions.from_dict(ga), search.get("ga", {})),
        "hillclimb": _kept(HillClimbOptions.from_dict(hc), search.get("hillclimb", {})),
        # A task version brings its own physics (v2: high-gain); the file may override it.
        "physics": _kept(PhysicsConfig.from_dict({**task_cls.physics_defaults, **data.get("physics", {})}),
                         task_cls.physics_defaults),
        "run": RunOptions.from_dict(run),
    }


def _kept(table: Options, task_defaults: dict) -> Options:
    """``table`` writing the fields it would omit at their default when the task
    version's default for them is another value (so config.json reads back the same)."""
    names = [n for n in table.omit_at_default if n in task_defaults and getattr(table, n) != task_defaults[n]]
    return table.keeping(names) if names else table


def config_dict(config: dict[str, Options]) -> dict:
    return {k: v.to_dict() for k, v in config.items()}
