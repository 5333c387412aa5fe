"""What can go wrong with the processes or cluster a batch runs on, and the executor names."""

from __future__ import annotations

import difflib

__all__ = ["EXECUTORS", "WorkerError", "ClusterError", "ExecutorUnavailable", "check_executor"]

#: Where the workers run: ``"local"`` (processes on this machine) or ``"ray"`` (Ray
#: actors or tasks, on this machine or a cluster; docs/guide/ray.md).
EXECUTORS = ("local", "ray")


class WorkerError(RuntimeError):
    """A worker process died (crash, out of memory, killed)."""


class ClusterError(WorkerError):
    """The Ray cluster cannot be reached or went away (or its workers keep dying), so a
    batch cannot be completed. A run stopped by it resumes from its checkpoint."""


class ExecutorUnavailable(ImportError):
    """The executor asked for cannot run here (Ray is not installed); the message says
    what to install."""


def check_executor(name: str) -> str:
    """``name`` if it is one of :data:`EXECUTORS`, else a ValueError with the close match."""
    if name not in EXECUTORS:
        close = difflib.get_close_matches(str(name), EXECUTORS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; executors: {', '.join(EXECUTORS)}"
        raise ValueError(f"unknown executor {name!r}{hint}")
    return name
