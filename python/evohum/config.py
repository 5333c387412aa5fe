"""Option tables: typed, frozen, and strict about their keys (in the manner of pycma).

An option table is a frozen dataclass deriving from :class:`Options`.  Built from a
dict or JSON it rejects unknown keys, suggesting the closest valid one, and checks
every value's type against the field's annotation (``int``, ``float``, ``bool``,
``str``, ``Literal[...]``, ``X | None`` and nested :class:`Options` sections).
Wrong types raise ``TypeError``, bad values or keys ``ValueError``.

>>> GAOptions.from_dict({"population": 20}).population
20
>>> GAOptions.from_dict({"poplation": 20})
Traceback (most recent call last):
...
ValueError: unknown key 'poplation' in ga options; did you mean 'population'?
>>> GAOptions(p_mut=1)  # ints are accepted where floats are expected
GAOptions(population=100, generations=50, chromosome_length=30, p_mut=1.0, mutation_lower=-5, mutation_upper=5, p_crossover=0.9, selection='roulette', tournament_size=2, elitism=1, p_flip=0.0, initial_change_prob=None)
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, Self

__all__ = ["GAOptions", "HillClimbOptions", "Options"]


def _suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    if close:
        return f"; did you mean {close[0]!r}?"
    return f"; valid: {', '.join(sorted(map(str, choices)))}"


def _type_name(tp) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _coerce(value: Any, tp: Any, where: str, name: str) -> Any:
    """``value`` checked (and, int -> float only, converted) against annotation ``tp``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None:
            if type(None) in args:
                return None
            raise TypeError(f"{where} option {name!r} should be {_type_name(tp)}, got None")
        for arg in args:
            if arg is not type(None):
                try:
                    return _coerce(value, arg, where, name)
                except TypeError:
                    pass
        raise TypeError(
            f"{where} option {name!r} should be {_type_name(tp)}, "
            f"got {type(value).__name__} {value!r}"
        )
    if origin is tuple:
        # tuple[float, float, float] (fixed) or tuple[int, ...]; JSON gives lists.
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise TypeError(f"{where} option {name!r} should be {_type_name(tp)}, got {type(value).__name__} {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            args = (args[0],) * len(value)
        if len(args) != len(value):
            raise ValueError(f"{where} option {name!r} should have {len(args)} values, got {len(value)}")
        return tuple(_coerce(v, a, where, f"{name}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if origin is Literal:
        choices = typing.get_args(tp)
        if value not in choices or isinstance(value, bool) != isinstance(choices[0], bool):
            raise ValueError(
                f"{where} option {name!r} should be one of {list(choices)}, got {value!r}"
                + (_suggest(value, choices) if isinstance(value, str) else "")
            )
        return value
    if isinstance(tp, type) and issubclass(tp, Options):
        if isinstance(value, tp):
            return value
        if isinstance(value, Mapping):
            return tp.from_dict(value, where=f"{where}.{name}")
        raise TypeError(
            f"{where} option {name!r} should be a {tp.section} options table, "
            f"got {type(value).__name__}"
        )
    ok = {
        bool: lambda v: isinstance(v, bool),
        int: lambda v: isinstance(v, int) and not isinstance(v, bool),
        float: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    }.get(tp, lambda v: isinstance(v, tp))
    if not ok(value):
        raise TypeError(
            f"{where} option {name!r} should be {_type_name(tp)}, "
            f"got {type(value).__name__} {value!r}"
        )
    return float(value) if tp is float else value


@dataclasses.dataclass(frozen=True)
class Options:
    """Base of the option tables; subclasses are ``@dataclass(frozen=True)``.

    Set the class variable ``section`` (used in messages) and override
    :meth:`check` for constraints between fields.
    """

    section: ClassVar[str] = "options"
    #: fields added after files were first written: :meth:`to_dict` leaves them out
    #: while they hold their default, so an older file's table (and its hash) is unchanged
    omit_at_default: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        hints = typing.get_type_hints(type(self))
        for field in dataclasses.fields(self):
            value = _coerce(getattr(self, field.name), hints[field.name], self.section, field.name)
            object.__setattr__(self, field.name, value)
        self.check()

    def check(self) -> None:
        """Cross-field constraints; raise ``ValueError``.  Default: none."""

    def _fail(self, name: str, requirement: str) -> typing.NoReturn:
        raise ValueError(
            f"{self.section} option {name!r} should be {requirement}, got {getattr(self, name)!r}"
        )

    @classmethod
    def keys(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None = None, *, where: str | None = None,
                  **overrides: Any) -> Self:
        """Build from a mapping (plus keyword overrides); unknown keys raise ``ValueError``."""
        merged = {**(data or {}), **overrides}
        where = where or cls.section
        valid = cls.keys()
        for key in merged:
            if key not in valid:
                raise ValueError(
                    f"unknown key {key!r} in {where} options" + _suggest(str(key), valid)
                )
        hints = typing.get_type_hints(cls)
        values = {}
        for key, value in merged.items():
            tp = hints[key]
            # Nested sections are built here so their messages carry the full path.
            if isinstance(tp, type) and issubclass(tp, Options) and isinstance(value, Mapping):
                value = tp.from_dict(value, where=f"{where}.{key}")
            values[key] = value
        try:
            return cls(**values)
        except (TypeError, ValueError) as exc:
            text = str(exc)
            if where != cls.section and text.startswith(cls.section + " "):
                # re-label messages of nested sections with their full path
                raise type(exc)(where + text[len(cls.section):]) from None
            raise

    @classmethod
    def from_json(cls, text: str) -> Self:
        """Build from a JSON object given as a string."""
        data = json.loads(text)
        if not isinstance(data, dict):
            raise ValueError(
                f"{cls.section} options JSON should be an object, got {type(data).__name__}"
            )
        return cls.from_dict(data)

    @classmethod
    def coerce(cls, obj: Self | Mapping[str, Any] | None) -> Self:
        """``None`` -> defaults, a mapping -> :meth:`from_dict`, an instance -> itself."""
        if obj is None:
            return cls()
        if isinstance(obj, cls):
            return obj
        if isinstance(obj, Mapping):
            return cls.from_dict(obj)
        raise TypeError(
            f"{cls.section} options should be {cls.__name__} or a dict, got {type(obj).__name__}"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (nested sections become dicts). A field named in
        :attr:`omit_at_default` is left out while it holds its default."""
        return {
            f.name: (v.to_dict() if isinstance(v := getattr(self, f.name), Options)
                     else list(v) if isinstance(v, tuple) else v)
            for f in dataclasses.fields(self)
            if not (f.name in self.omit_at_default and getattr(self, f.name) == f.default)
        }

    def replace(self, **changes: Any) -> Self:
        """A copy with ``changes`` applied, checked like :meth:`from_dict`."""
        return type(self).from_dict(self.to_dict(), **changes)


@dataclasses.dataclass(frozen=True)
class GAOptions(Options):
    """Generational GA settings; defaults are the paper's Table 3 where it gives them.

    population (100), generations (50):
        Table 3.  ``generations`` counts the bred generations after the initial
        population (generation 0), so ``population * (generations + 1)`` genomes are
        evaluated.
    chromosome_length (30):
        genes per joint group, Table 3.
    p_mut (0.1):
        per-gene probability of range mutation, Table 3 (read as in the paper's
        text; see :func:`evohum.operators.range_mutation`).
    mutation_lower (-5), mutation_upper (5):
        range of the time perturbation in slots.  The paper does not give the
        bounds; +-5 slots is our choice (a local move, a few primitive actions).
    p_crossover (0.9):
        probability that a selected pair is crossed (per joint group, time-cut
        crossover), Table 3.
    selection ('roulette'):
        'roulette' (Table 3) or 'tournament' (of ``tournament_size``).
    elitism (1):
        best individuals copied unchanged into the next generation.  The paper
        does not say; one elite keeps the best-so-far monotone and costs nothing,
        since an unchanged genome is not simulated again (the run caches results
        by :func:`evohum.genome.genome_key`).
    p_flip (0.0):
        per-gene probability of flipping a type after range mutation.  Not in the
        paper (0 keeps its operator set); types then change only by crossover.
    initial_change_prob (None):
        None: generation 0 is uniformly random genomes (the paper's reading). A
        probability p: "quiet" genomes instead, whose types in time order change with
        probability p, so that most genes are "still" and the joints move little
        (:func:`evohum.genome.quiet_genome`). Not in the paper: a deviation, named
        where a task version uses it.
    """

    section: ClassVar[str] = "ga"

    population: int = 100
    generations: int = 50
    chromosome_length: int = 30
    p_mut: float = 0.1
    mutation_lower: int = -5
    mutation_upper: int = 5
    p_crossover: float = 0.9
    selection: Literal["roulette", "tournament"] = "roulette"
    tournament_size: int = 2
    elitism: int = 1
    p_flip: float = 0.0
    initial_change_prob: float | None = None

    omit_at_default: ClassVar[tuple[str, ...]] = ("initial_change_prob",)

    def check(self) -> None:
        if self.population < 2:
            self._fail("population", ">= 2")
        if self.generations < 0:
            self._fail("generations", ">= 0")
        if self.chromosome_length < 1:
            self._fail("chromosome_length", ">= 1")
        for name in ("p_mut", "p_crossover", "p_flip"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                self._fail(name, "in [0, 1]")
        _check_change_prob(self)
        _check_bounds(self)
        if self.tournament_size < 1:
            self._fail("tournament_size", ">= 1")
        if not 0 <= self.elitism < self.population:
            self._fail("elitism", f"in [0, population) = [0, {self.population})")


@dataclasses.dataclass(frozen=True)
class HillClimbOptions(Options):
    """Next-ascent hill climbing settings.

    population (100), generations (50):
        size only the evaluation budget, ``population * (generations + 1)``, the
        GA's, so the two compare at equal cost.
    chromosome_length (30):
        genes per joint group, as the GA.
    mutation_lower (-5), mutation_upper (5):
        a neighbour moves one time by a non-zero offset in this range (mod
        ``n_slots``), the GA's mutation range; or flips one type.
    batch_size (None = population):
        candidates per ask(); with the default one batch is one GA generation's
        worth of evaluations, so history rows line up.
    initial_change_prob (None):
        each climb's (and restart's) starting genome, as the GA's generation 0:
        None uniformly random, a probability p a quiet genome.
    """

    section: ClassVar[str] = "hillclimb"

    population: int = 100
    generations: int = 50
    chromosome_length: int = 30
    mutation_lower: int = -5
    mutation_upper: int = 5
    batch_size: int | None = None
    initial_change_prob: float | None = None

    omit_at_default: ClassVar[tuple[str, ...]] = ("initial_change_prob",)

    @property
    def budget(self) -> int:
        """Total evaluations: ``population * (generations + 1)``."""
        return self.population * (self.generations + 1)

    def check(self) -> None:
        if self.population < 1:
            self._fail("population", ">= 1")
        if self.generations < 0:
            self._fail("generations", ">= 0")
        if self.chromosome_length < 1:
            self._fail("chromosome_length", ">= 1")
        _check_change_prob(self)
        _check_bounds(self)
        if self.batch_size is not None and self.batch_size < 1:
            self._fail("batch_size", ">= 1 or None")


def _check_change_prob(opts: GAOptions | HillClimbOptions) -> None:
    p = opts.initial_change_prob
    if p is not None and not (isinstance(p, (int, float)) and 0.0 <= p <= 1.0):
        opts._fail("initial_change_prob", "None or in [0, 1]")


def _check_bounds(opts: GAOptions | HillClimbOptions) -> None:
    if opts.mutation_lower > opts.mutation_upper:
        raise ValueError(
            f"{opts.section} options need mutation_lower <= mutation_upper, "
            f"got [{opts.mutation_lower}, {opts.mutation_upper}]"
        )
    if opts.mutation_lower == opts.mutation_upper == 0:
        raise ValueError(f"{opts.section} mutation range [0, 0] holds no non-zero offset")
