"""The registry of search algorithms, as :mod:`evohum.tasks` has one for tasks: the one
place that knows the algorithms' names.

>>> algorithm_names()
['ga', 'hillclimb', 'cmaes', 'mapelites']
>>> get_algorithm("hillclimb").label
'next-ascent hill climbing'
>>> run_algorithms("both")  # the paper's pair
('ga', 'hillclimb')
>>> get_algorithm("cmaess")
Traceback (most recent call last):
...
ValueError: unknown search algorithm 'cmaess'; did you mean 'cmaes'?
"""

from __future__ import annotations

from evohum.options import suggest
from evohum.search.base import SearchAlgorithm
from evohum.search.cmaes import CMAES
from evohum.search.ga import GeneticAlgorithm
from evohum.search.hillclimb import NextAscentHillClimber
from evohum.search.mapelites import MapElites

__all__ = ["register", "get_algorithm", "algorithm_names", "algorithm_choices", "run_algorithms", "PAPER_PAIR",
           "PAIR_NAME", "GA", "HC", "DEFAULT_RUN", "stream", "default_algorithm", "paper_defaults", "labels"]

_REGISTRY: dict[str, type[SearchAlgorithm]] = {}

#: The paper's two algorithms, compared at equal budgets (Aydemir & Iba).
PAPER_PAIR: tuple[str, str] = (GeneticAlgorithm.name, NextAscentHillClimber.name)
#: The pair's names, for the analyses of the paper's comparison (claims, reports)
GA, HC = PAPER_PAIR
#: What a run's ``algorithm`` (and the CLI's ``--algorithm``) may say to mean the pair.
PAIR_NAME = "both"
#: A run's algorithm by default: the paper's pair.
DEFAULT_RUN = PAIR_NAME


def register(cls: type[SearchAlgorithm]) -> type[SearchAlgorithm]:
    """Make a :class:`~evohum.search.base.SearchAlgorithm` available by its ``name``
    (usable as a class decorator). Its random stream in a run is its registration
    index, so the built-in algorithms keep theirs whatever is registered after them."""
    name = getattr(cls, "name", "")
    if not isinstance(name, str) or not name or name == PAIR_NAME:
        raise ValueError(f"a search algorithm needs a name other than {PAIR_NAME!r}, got {name!r}")
    if name in _REGISTRY and _REGISTRY[name] is not cls:
        raise ValueError(f"a search algorithm named {name!r} is already registered")
    if getattr(cls.Options, "section", None) != name:
        raise ValueError(f"search algorithm {name!r}: its Options.section should be {name!r}, "
                         f"got {getattr(cls.Options, 'section', None)!r}")
    _REGISTRY[name] = cls
    return cls


def algorithm_names() -> list[str]:
    """The registered algorithms, in registration order (the built-in ones first)."""
    return list(_REGISTRY)


def algorithm_choices() -> list[str]:
    """What a run's ``algorithm`` may be: a registered name or the pair's."""
    return [*_REGISTRY, PAIR_NAME]


def get_algorithm(name: str) -> type[SearchAlgorithm]:
    """The algorithm registered as ``name``; an unknown name is a ValueError with the
    closest registered one."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown search algorithm {name!r}{suggest(name, algorithm_choices(), valid='listed')}") \
            from None


def run_algorithms(algorithm: str) -> tuple[str, ...]:
    """The algorithms a run's ``algorithm`` setting runs, in order: one name, or the pair."""
    if algorithm == PAIR_NAME:
        return PAPER_PAIR
    return (get_algorithm(algorithm).name,)


def stream(name: str) -> int:
    """The index of ``name``'s random stream in a run (its registration index)."""
    get_algorithm(name)
    return list(_REGISTRY).index(name)


def default_algorithm(available=None) -> str:
    """The algorithm whose result a tool reads when told none: the first registered one
    (the GA), or the first of ``available`` in registration order."""
    if available is None:
        return next(iter(_REGISTRY))
    available = list(available)
    ranked = [n for n in _REGISTRY if n in available] + [n for n in available if n not in _REGISTRY]
    if not ranked:
        raise ValueError("no algorithm to choose from")
    return ranked[0]


def paper_defaults(options: dict) -> dict[str, dict]:
    """The same options for both of the paper's algorithms: ``{section: options}``, as a
    task's ``search_defaults`` says them."""
    return {name: dict(options) for name in PAPER_PAIR}


def labels(kind: str = "label") -> dict[str, str]:
    """``{name: its label}`` (``kind`` "label", "short", "color" or "track_label") of every
    registered algorithm (a track label it leaves empty is its label)."""
    return {name: getattr(cls, kind) or (cls.label if kind == "track_label" else getattr(cls, kind))
            for name, cls in _REGISTRY.items()}


for _cls in (GeneticAlgorithm, NextAscentHillClimber, CMAES, MapElites):
    register(_cls)
