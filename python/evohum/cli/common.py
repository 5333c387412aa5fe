"""What the subcommands share: executor options, config files read with their name in
every error, and the one line a run prints when a file cannot be written."""

from __future__ import annotations

import errno
from pathlib import Path

from evohum.fileio import read_json_file

__all__ = ["add_executor_arguments", "read_json_file", "write_failure_line"]


def add_executor_arguments(parser, where: str) -> None:
    """``--executor local|ray`` and ``--ray-address`` on a CLI's ``parser``; ``where``
    says what runs on the executor ("episodes", "runs, one Ray task per run")."""
    parser.add_argument("--executor", default="local", metavar="local|ray",
                        help=f"where {where} run: local processes (default) or a Ray cluster "
                             "(pip install 'evohum[ray]'; docs/guide/ray.md); results do not depend on it")
    parser.add_argument("--ray-address", metavar="ADDRESS|auto",
                        help="the Ray cluster for --executor ray: its head's ip:port, or auto (the one `ray start` "
                             "made on this machine); default: RAY_ADDRESS, else a Ray instance started here")


def write_failure_line(error: OSError, resume_dir: str | Path | None) -> str | None:
    """The one line for a run stopped because a file could not be written (a full disk,
    a quota, a read-only directory), or None for another OSError."""
    if error.errno not in (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM):
        return None
    where = error.filename or "a file"
    why = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded",
           errno.EROFS: "the file system is read-only"}.get(error.errno, "permission denied")
    line = f"error: could not write {where}: {why}."
    if resume_dir is not None and (Path(resume_dir) / "checkpoint.json").exists():
        line += (f" The last completed generation is checkpointed: free space (or make the directory writable), "
                 f"then continue with  python -m evohum.experiment --resume {resume_dir}")
    return line
