"""Tasks: what the robot is asked to do, and how an episode is scored.

A task is one small class (see ``handstand.py``): the joint groups its chromosomes
drive, the episode's timing and fall criterion, and a fitness computed from the
episode's results. Copy one to define a behaviour of your own; register it with
:func:`register` or load it from a file with :func:`load_task_file`.

Tasks are versioned (``handstand-v1``): the version is bumped whenever a change could
change results, and a checkpoint of another version is refused on resume.
"""

from __future__ import annotations

import difflib
import importlib.util
import re
from pathlib import Path

from evohum.tasks.base import Scores, Task, TaskOptions
from evohum.tasks.handstand import Handstand, HandstandV2, HandstandV3
from evohum.tasks.kick import Kick
from evohum.tasks.limbo import Limbo, LimboV2, LimboV3

__all__ = ["Task", "TaskOptions", "Scores", "Handstand", "HandstandV2", "Limbo", "LimboV2", "HandstandV3", "LimboV3", "Kick", "register", "get_task",
           "parse_task_id", "task_names", "task_ids", "load_task_file"]

_REGISTRY: dict[str, dict[int, type[Task]]] = {}
_TASK_ID = re.compile(r"^(?P<name>.+?)(?:-v(?P<version>[0-9]+))?$")


def parse_task_id(task_id: str) -> tuple[str, int | None]:
    """``"handstand-v2"`` -> ``("handstand", 2)``; ``"handstand"`` -> ``("handstand", None)``.
    Only a trailing ``-v<digits>`` is a version, so a name may itself contain ``-v``."""
    m = _TASK_ID.match(task_id)
    if m is None or not m["name"]:
        raise ValueError(f"bad task id {task_id!r}: expected 'name' or 'name-vN'")
    return m["name"], (int(m["version"]) if m["version"] else None)


def register(cls: type[Task]) -> type[Task]:
    """Make a Task class available by its ``name`` and ``version`` (usable as a class
    decorator). The highest registered version of a name is its default."""
    parse_task_id(cls.name)  # a valid name
    _REGISTRY.setdefault(cls.name, {})[int(cls.version)] = cls
    return cls


def task_names() -> list[str]:
    return sorted(_REGISTRY)


def task_ids() -> list[str]:
    """Every registered ``name-vN``."""
    return [f"{n}-v{v}" for n in sorted(_REGISTRY) for v in sorted(_REGISTRY[n])]


def get_task(task_id: str) -> type[Task]:
    """The Task class registered as ``task_id``: ``name`` (its newest version) or
    ``name-vN`` for an explicit version."""
    name, version = parse_task_id(task_id)
    versions = _REGISTRY.get(name)
    if versions is None:
        close = difflib.get_close_matches(name, task_names(), n=1)
        raise ValueError(f"unknown task {task_id!r}" + (f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(task_names())}"))
    if version is None:
        return versions[max(versions)]
    if version not in versions:
        raise ValueError(f"task {task_id!r} is not available: this evohum has "
                         + ", ".join(f"{name}-v{v}" for v in sorted(versions)))
    return versions[version]


def load_task_file(path: str | Path) -> type[Task]:
    """Import a Python file that defines ``TASK = <Task subclass>`` and register it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"task file not found: {path}")
    spec = importlib.util.spec_from_file_location(f"evohum_user_task_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    cls = getattr(module, "TASK", None)
    if not (isinstance(cls, type) and issubclass(cls, Task)):
        raise ValueError(f"{path}: a task file must define TASK = <a subclass of evohum.tasks.Task>")
    return register(cls)


register(Handstand)
register(Limbo)
register(HandstandV2)
register(LimboV2)
register(HandstandV3)
register(LimboV3)
register(Kick)
