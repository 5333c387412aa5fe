"""Files written safely: atomic writes, bit-faithful floats, JSON files read with clear
errors, and the directory locks of runs and studies. The run directory's own files
(config.json, history.csv, best.json, trajectory.csv) are :mod:`evohum.rundir`'s."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

__all__ = ["atomic_path", "atomic_write_text", "atomic_write_json", "format_float", "read_json_file", "read_table_file", "csv_text",
           "DirectoryBusy",
           "directory_lock", "directory_holder"]

#: Names this module held before the run directory's format had a module of its own.
_MOVED = {"load_best": "read_best", "read_history": "read_history", "write_history": "write_history",
          "write_trajectory": "write_trajectory"}


LOCK_NAME = ".evohum.lock"

#: The descriptors of the directory locks this process holds. A forked child (a local
#: worker pool's) closes its copies at once: an flock lasts while any copy of its
#: descriptor is open, so a worker outliving a killed parent would keep the lock.
_HELD: set[int] = set()


def _close_held_locks_in_child() -> None:
    for fd in _HELD:
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD.clear()


os.register_at_fork(after_in_child=_close_held_locks_in_child)


class DirectoryBusy(RuntimeError):
    """A run or study directory that another evohum process is writing."""


def _holder_text(path: Path) -> str:
    """"pid N on HOST, since TIME" from a lock file's record, and whether that pid has
    ended (on this host): then a process it started still holds the lock."""
    import socket

    try:
        info = json.loads(path.read_text())
        text = f"pid {info['pid']} on {info['host']}, since {info['since']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "a process whose record is unreadable"
    if info["host"] == socket.gethostname():
        try:
            os.kill(int(info["pid"]), 0)
        except ProcessLookupError:
            text += "; that process has ended, so one it started holds the lock"
        except (PermissionError, ValueError, OverflowError):
            pass
    return text


@contextlib.contextmanager
def directory_lock(directory: str | Path, what: str = "run", wait_seconds: float = 0.5) -> Iterator[Path]:
    """Hold ``directory``'s lock while the block runs: two evohum processes writing one
    run (or study) directory would interleave their checkpoints, so the second is
    refused with :class:`DirectoryBusy`, which names the first (pid, host, start). The
    lock is the kernel's (``flock`` on ``directory/.evohum.lock``): it is released when the
    block ends or the process dies, so a crashed run leaves nothing to clean up.
    ``what`` ("run", "study") names the directory in the error; ``wait_seconds``: how
    long a held lock is retried before refusing (a dry run's look at it holds it for
    microseconds; a Ray task rerun on a network file system waits for the dead node's
    lock to expire). The directory is made if it does not exist."""
    import fcntl
    import socket
    import time

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / LOCK_NAME
    try:
        fd, writable = os.open(path, os.O_RDWR | os.O_CREAT, 0o666), True
    except PermissionError:  # another user's lock file in a shared directory: lock it all the same
        fd, writable = os.open(path, os.O_RDONLY), False
    try:
        deadline = time.monotonic() + wait_seconds
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise DirectoryBusy(f"{directory}: another evohum process is writing this {what} "
                                        f"({_holder_text(path)}); wait for it to end, or stop it") from None
                time.sleep(0.05 if wait_seconds <= 1.0 else 1.0)
            except OSError as e:  # a file system without locks (some network mounts): run unguarded
                import warnings

                warnings.warn(f"{directory}: its file system does not lock ({e.strerror}); nothing stops a second "
                              f"process from writing this {what} too", RuntimeWarning, stacklevel=3)
                break
        _HELD.add(fd)
        if writable:
            record = json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "since": time.strftime("%Y-%m-%d %H:%M:%S %z")}).encode()
            os.ftruncate(fd, 0)
            os.pwrite(fd, record, 0)
        yield path
    finally:
        _HELD.discard(fd)
        os.close(fd)  # releases the lock


def directory_holder(directory: str | Path) -> str | None:
    """Who holds ``directory``'s lock (:func:`directory_lock`), "pid N on HOST, since
    TIME", or None when no process does. It tries a shared lock for a moment (so a
    :func:`directory_lock` at that moment waits, it does not fail)."""
    import fcntl

    path = Path(directory) / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _holder_text(path)
    except OSError:  # no locks on this file system: nobody can be seen holding one
        return None
    finally:
        os.close(fd)
    return None


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` in one
    rename, on error it is removed. A reader (or a crash) sees the old file or the new
    one, never a part. ``suffix`` lets writers that go by the extension (imageio) see it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    except OSError as e:  # a read-only directory, a full disk: name the file meant, not the temporary
        raise type(e)(e.errno, e.strerror, str(path)) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if e.filename == tmp:
            raise type(e)(e.errno, e.strerror, str(path)) from None
        raise
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`), fsynced."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def csv_text(columns: Sequence[str], rows: Iterable[Mapping[str, Any]], *, ignore_extra: bool = False) -> str:
    """``rows`` (dicts) as CSV text under the header ``columns``, ``\n`` line ends: a
    table's file (study robustness, robot-ready runs). A key outside ``columns`` is an
    error unless ``ignore_extra``."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, list(columns), extrasaction="ignore" if ignore_extra else "raise", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def format_float(x: float) -> str:
    """Shortest text that reads back as the same float (so files are bit-faithful)."""
    return repr(float(x))


def read_table_file(path: str | Path, what: str) -> Any:
    """The content of a TOML (``.toml``) or JSON (any other suffix) file that people
    write by hand (a study spec, a robot-ready plan): a missing file is a
    FileNotFoundError, text that is not UTF-8 or not valid TOML/JSON a ValueError, each
    naming the file (``what`` says what it should have been)."""
    import tomllib

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: a {what} is UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        return tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not valid {'TOML' if path.suffix == '.toml' else 'JSON'}: {e}") from None


def read_json_file(path: str | Path, what: str = "configuration") -> dict:
    """A JSON object from ``path``; a file that is missing, not JSON or not an object is a
    ValueError naming the file (and the line and column of a syntax error)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such {what} file") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: the {what} file is not UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e.msg} (line {e.lineno}, column {e.colno})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a {what} file holds a JSON object ({{...}}), got {type(data).__name__}")
    return data


def __getattr__(name: str):
    if name in _MOVED:
        raise AttributeError(f"evohum.fileio.{name} is now evohum.rundir.{_MOVED[name]} (the run directory's format "
                             "has its own module)")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
