"""The run directory's format: the one module that names, reads, writes and checks the
files a run leaves (docs/guide/run-directory.md).

    config.json      the resolved configuration, the task id, the episode layout, the
                     versions and the model's hash            :func:`read_config`, :func:`write_config`
    history.csv      :data:`HISTORY_FIELDS`, one row per algorithm and generation
                                                              :func:`read_history`, :func:`write_history`
    best.json        per algorithm its best genome, fitness, fall and metrics, and what
                     a replay rebuilds (format :data:`BEST_FORMAT`)
                                                              :func:`read_best`, :func:`write_best`
    trajectory.csv   ``time,<joints>``: the best's reference angles      :func:`write_trajectory`

What goes into them is built above (``evohum.run.experiment`` for config.json and the
history rows, ``evohum.run.results.best_json`` for best.json); every module that opens
one of these files goes through here (``tests/test_layout.py`` checks it). A reader's
error names the file and what is wrong in it. The writers are atomic
(:func:`evohum.fileio.atomic_path`) and write floats so they read back to the same bits.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from evohum.encoding import from_json
from evohum.fileio import atomic_write_json, atomic_write_text, format_float, read_json_file

__all__ = ["CONFIG", "HISTORY", "BEST", "CHECKPOINT", "TRAJECTORY", "RECORDS", "BEST_FORMAT", "HISTORY_FIELDS",
           "RunDir", "read_config", "write_config", "read_best", "write_best", "genome_from_best", "read_history",
           "read_history_rows", "write_history", "write_trajectory"]

#: The file names of a run directory.
CONFIG = "config.json"
HISTORY = "history.csv"
BEST = "best.json"
CHECKPOINT = "checkpoint.json"
TRAJECTORY = "trajectory.csv"
#: What a finished run's records are (a study keeps these of each run).
RECORDS = (CONFIG, BEST, HISTORY)

#: The ``format`` a best.json records.
BEST_FORMAT = "evohum-best-1"

#: Columns of ``history.csv``.
HISTORY_FIELDS = (
    "algorithm",
    "generation",
    "evaluations",
    "best_fitness",
    "best_so_far",
    "mean_fitness",
    "fall_rate",
)


@dataclass(frozen=True)
class RunDir:
    """A run directory's paths and readers: ``RunDir(out).best`` is its best.json,
    ``RunDir(out).read_config()`` its checked config.json."""

    path: Path

    def __init__(self, path: str | Path):
        object.__setattr__(self, "path", Path(path))

    @property
    def config(self) -> Path:
        return self.path / CONFIG

    @property
    def history(self) -> Path:
        return self.path / HISTORY

    @property
    def best(self) -> Path:
        return self.path / BEST

    @property
    def checkpoint(self) -> Path:
        return self.path / CHECKPOINT

    def read_config(self) -> dict:
        return read_config(self.path)

    def read_best(self) -> dict:
        return read_best(self.best)

    def read_history(self) -> dict[str, dict[str, np.ndarray]]:
        return read_history(self.history)


# -- config.json --------------------------------------------------------------------------

def read_config(run_dir: str | Path) -> dict:
    """A run directory's ``config.json``, checked: a JSON object with the ``task`` id
    (text), the ``config`` sections (a table of tables) and, where present, the
    ``task_file`` (text or null), the ``episode`` layout and the warm ``start`` (tables).
    A missing file is a FileNotFoundError, any other fault a ValueError naming the
    file and the key."""
    run_dir = Path(run_dir)
    path = run_dir / CONFIG
    if not path.exists():
        raise FileNotFoundError(f"{run_dir}: no {CONFIG}, so no run there")
    data = read_json_file(path, "run configuration")
    _kind(data.get("task"), str, "task", "a task id", path)
    _kind(data.get("config"), dict, "config", "a table of configuration sections", path)
    for name, section in data["config"].items():
        _kind(section, dict, f"config.{name}", "a table of options", path)
    if data.get("task_file") is not None:
        _kind(data["task_file"], str, "task_file", "a path", path)
    for key in ("episode", "start", "versions", "model"):
        if data.get(key) is not None:
            _kind(data[key], dict, key, "a table", path)
    return data


def write_config(run_dir: str | Path, config: dict) -> Path:
    """Write ``config`` as ``run_dir``'s config.json (atomically)."""
    return atomic_write_json(Path(run_dir) / CONFIG, config)


# -- best.json ----------------------------------------------------------------------------

def read_best(path: str | Path) -> dict:
    """Read a best.json (or an examples/ genome file) and check its shape."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"genome file not found: {path}")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: a genome file is UTF-8 text ({e.reason} at byte {e.start})") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(data, dict) or "task" not in data or "algorithms" not in data:
        raise ValueError(f"{path}: not an evohum best.json (needs 'task' and 'algorithms')")
    if not data["algorithms"]:
        raise ValueError(f"{path}: holds no genome (the 'algorithms' table is empty)")
    _check_best(data, path)
    return data


def write_best(path: str | Path, best: dict) -> Path:
    """Write the document ``best`` (``evohum.run.results.best_json``) to ``path``
    (a run's best.json, a best-so-far.json), atomically."""
    return atomic_write_json(path, best)


def genome_from_best(entry: dict, groups: list[dict]) -> np.ndarray:
    """The genome array (n_groups, L, 2) of one algorithm's entry of best.json."""
    table = entry["genome"]
    missing = [g["name"] for g in groups if g["name"] not in table]
    if missing:
        raise ValueError(f"the genome has no chromosome for joint group {missing[0]!r}")
    return from_json([table[g["name"]] for g in groups])


def _kind(value: Any, kinds, where: str, what: str, path: Path) -> None:
    """A ValueError naming ``path`` and ``where`` unless ``value`` is one of ``kinds``
    (a bool counts as a number only where ``bool`` is one of them)."""
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        raise ValueError(f"{path}: {where} should be {what}, got {type(value).__name__} {value!r:.60}")


def _check_best(data: dict, path: Path) -> None:
    """The sections of a best.json have the shapes replay reads: text where a name is,
    tables where sections are, a genome table per algorithm, numbers where they are read
    as numbers. A ValueError names the file and the key."""
    _kind(data["task"], str, "task", "a task id", path)
    _kind(data["algorithms"], dict, "algorithms", "a table of algorithm -> entry", path)
    for name, entry in data["algorithms"].items():
        _kind(entry, dict, f"algorithms.{name}", "a table", path)
        _kind(entry.get("genome"), dict, f"algorithms.{name}.genome", "a table of joint group -> genes", path)
        if entry.get("fitness") is not None:
            _kind(entry["fitness"], (int, float), f"algorithms.{name}.fitness", "a number", path)
        _kind(entry.get("fell", False), bool, f"algorithms.{name}.fell", "true or false", path)
        _kind(entry.get("metrics", {}), dict, f"algorithms.{name}.metrics", "a table", path)
    for key in ("task_options", "physics", "model", "versions", "robust", "task_file"):
        if data.get(key) is not None:
            _kind(data[key], dict, key, "a table", path)
    episode = data.get("episode")
    _kind(episode, dict, "episode", "a table", path)
    _kind(episode.get("groups"), list, "episode.groups", "a list of joint groups", path)
    for i, group in enumerate(episode["groups"]):
        _kind(group, dict, f"episode.groups[{i}]", "a table", path)
        _kind(group.get("name"), str, f"episode.groups[{i}].name", "a name", path)
    if "physics" not in data:
        _kind(episode.get("dt"), (int, float), "episode.dt", "a number (s)", path)
    if data.get("task_file") is not None:
        for key in ("path", "sha256"):
            _kind(data["task_file"].get(key), str, f"task_file.{key}", "text", path)
    for key, value in (data.get("model") or {}).items():
        if key == "sha256":
            _kind(value, str, "model.sha256", "text", path)
    versions = data.get("versions") or {}
    if versions.get("ode") is not None:
        _kind(versions["ode"], dict, "versions.ode", "a table", path)
    if (data.get("robust") or {}).get("seed") is not None:
        _kind(data["robust"]["seed"], int, "robust.seed", "a whole number", path)


# -- history.csv and trajectory.csv -------------------------------------------------------

def read_history(path: str | Path) -> dict[str, dict[str, np.ndarray]]:
    """history.csv -> {algorithm: {column: array}}."""
    out: dict[str, dict[str, list]] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            cols = out.setdefault(row["algorithm"], {})
            for key, value in row.items():
                if key != "algorithm":
                    cols.setdefault(key, []).append(float(value))
    return {alg: {k: np.asarray(v) for k, v in cols.items()} for alg, cols in out.items()}


def read_history_rows(path: str | Path) -> list[dict[str, str]]:
    """history.csv's rows as written ({column: text}), in file order: for a writer that
    copies them on (a robot-ready run's course), so no value passes through a float."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_history(path: str | Path, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write a history.csv: ``header`` (:data:`HISTORY_FIELDS`), then ``rows``; a float
    as the shortest text that reads back to its bits, anything else as ``str`` gives it."""
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for row in rows:
        buf.write(",".join(format_float(v) if isinstance(v, float) else str(v) for v in row) + "\n")
    return atomic_write_text(path, buf.getvalue())


def write_trajectory(path: str | Path, dt: float, joint_names: Sequence[str], refs: np.ndarray) -> Path:
    """trajectory.csv: ``time,<joints>``, one row per physics step, radians."""
    refs = np.asarray(refs, dtype=float)
    time = np.arange(len(refs)) * dt
    buf = io.StringIO()
    buf.write("time," + ",".join(joint_names) + "\n")
    np.savetxt(buf, np.column_stack([time, refs]), delimiter=",", fmt="%.9g")
    return atomic_write_text(path, buf.getvalue())
