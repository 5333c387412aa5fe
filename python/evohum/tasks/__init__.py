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
from pathlib import Path

from .base import Scores, Task, TaskOptions
from .handstand import Handstand
from .limbo import Limbo

__all__ = ["Task", "TaskOptions", "Scores", "Handstand", "Limbo", "register", "get_task", "task_names", "load_task_file"]

_REGISTRY: dict[str, type[Task]] = {}


def register(cls: type[Task]) -> type[Task]:
    """Make a Task class available by its ``name`` (usable as a class decorator)."""
    _REGISTRY[cls.name] = cls
    return cls


def task_names() -> list[str]:
    return sorted(_REGISTRY)


def get_task(name: str) -> type[Task]:
    """The Task class registered as ``name``, or ``name-vN`` for an explicit version."""
    base, _, version = name.partition("-v")
    cls = _REGISTRY.get(base)
    if cls is None:
        close = difflib.get_close_matches(base, task_names(), n=1)
        raise ValueError(f"unknown task {name!r}" + (f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(task_names())}"))
    if version and int(version) != cls.version:
        raise ValueError(f"task {name!r} is not available: this evohum has {cls.name}-v{cls.version}")
    return cls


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
