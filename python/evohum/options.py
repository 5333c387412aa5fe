"""Option tables: typed, frozen, and strict about their keys (in the manner of pycma).

An option table is a frozen dataclass deriving from :class:`Options`.  Built from a
dict or JSON it rejects unknown keys, suggesting the closest valid one, and checks
every value's type against the field's annotation (``int``, ``float``, ``bool``,
``str``, ``Literal[...]``, ``X | None`` and nested :class:`Options` sections).
Wrong types raise ``TypeError``, bad values or keys ``ValueError``.

The GA's and hill climber's tables (:mod:`evohum.search.options`) show it in use.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import os
import types
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, Self

__all__ = ["Options", "suggest", "env_count"]


def env_count(name: str, default: int, unit: str) -> int:
    """A count >= 0 from the environment variable ``name`` (unset or empty: ``default``);
    anything else is refused by name, with ``unit`` saying what it counts."""
    raw = os.environ.get(name)
    if raw is None or raw.strip() == "":
        return default
    try:
        value = int(raw)
    except ValueError:
        value = -1
    if value < 0:
        raise ValueError(f"{name} should be a number of {unit} >= 0, got {raw!r}")
    return value


def suggest(word: str, choices, *, valid: Literal["sorted", "listed", None] = "sorted") -> str:
    """The tail of an error about an unknown ``word``: "; did you mean 'x'?" with the
    closest of ``choices``, else the valid choices (``valid``: sorted, as listed, or
    none: an empty tail)."""
    choices = list(choices)
    close = difflib.get_close_matches(str(word), choices, n=1)
    if close:
        return f"; did you mean {close[0]!r}?"
    if valid is None:
        return ""
    shown = sorted(map(str, choices)) if valid == "sorted" else map(str, choices)
    return f"; valid: {', '.join(shown)}"


@functools.lru_cache(maxsize=None)
def _hints(cls: type) -> dict[str, Any]:
    """The resolved annotations of an option table (a class's never change; resolving
    them is most of the time it takes to build a table)."""
    return typing.get_type_hints(cls)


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
                + (suggest(value, choices) if isinstance(value, str) else "")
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
        hints = _hints(type(self))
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
        if data is not None and not isinstance(data, Mapping):
            raise TypeError(f"{where or cls.section} options should be a table of options, got {type(data).__name__}")
        merged = {**(data or {}), **overrides}
        where = where or cls.section
        valid = cls.keys()
        for key in merged:
            if key not in valid:
                raise ValueError(
                    f"unknown key {key!r} in {where} options" + suggest(str(key), valid)
                )
        hints = _hints(cls)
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
            if not (f.name in self.omit_at_default and getattr(self, f.name) == f.default
                    and f.name not in getattr(self, "_kept", ()))
        }

    def keeping(self, names) -> Self:
        """This table with the :attr:`omit_at_default` fields ``names`` written by
        :meth:`to_dict` even at their default: a value that overrides another default
        (a task version's) must be in the file to read back the same."""
        object.__setattr__(self, "_kept", frozenset(names))
        return self

    def replace(self, **changes: Any) -> Self:
        """A copy with ``changes`` applied, checked like :meth:`from_dict`."""
        return type(self).from_dict(self.to_dict(), **changes)
