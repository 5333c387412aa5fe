"""A study's records: the results of its finished runs, small enough to keep.

A study directory holds, per run, a checkpoint and bulky outputs (motion.csv,
trajectory.csv, torques.csv, replay.html, figures: several MB). Judging a study
(``python -m evohum.claims``, ``evohum publish``, ``evohum effort-scales``) and keeping
its finished runs when it goes on (``--resume``) read only three files of each finished
run. The records are those files and the spec, in a folder of their own::

    study.json                                the spec the study was started with
    <variant>/<task id>-seed<s>/config.json   the run's configuration
    <variant>/<task id>-seed<s>/best.json     its bests (genomes, fitness, verdicts)
    <variant>/<task id>-seed<s>/history.csv   per generation, per algorithm
    <variant>/<task id>-seed<s>/archive*.csv  a MAP-Elites run's archive and its course
    study.csv                                 the study's table (its wall times among it)

:func:`copy_records` writes them from a study directory (finished runs only: a run under
way is not a result yet), and :func:`restore_records` makes a study directory from them,
whose finished runs ``--resume`` keeps while it runs the rest, and whose bulky outputs
``python -m evohum.replay DIR/runs/.../best.json`` makes again. So a study longer than a
machine's session can be kept under version control and continued elsewhere.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from evohum.analysis.study.plan import plan_study
from evohum.analysis.study.runner import load_study
from evohum.fileio import atomic_path
from evohum.rundir import BEST, CHECKPOINT, CONFIG, RECORDS

__all__ = ["RUN_RECORDS", "OPTIONAL_RUN_RECORDS", "copy_records", "restore_records", "run_path"]

#: The files of a finished run that the records keep.
RUN_RECORDS = RECORDS
#: The files a finished run's records keep when it has them: a MAP-Elites run's archive
#: and its course (tens of kB; what a repertoire's judgement reads).
OPTIONAL_RUN_RECORDS = ("archive.csv", "archive-course.csv")


def _optional(run_dir: Path) -> list[str]:
    """The optional records ``run_dir`` holds (``archive-<algorithm>.csv`` too, where a
    run keeps several archives)."""
    return sorted({*(n for n in OPTIONAL_RUN_RECORDS if (run_dir / n).exists()),
                   *(p.name for p in run_dir.glob("archive-*.csv"))})


def run_path(study: str | Path, run_dir: str) -> Path:
    """Where a run of ``study.csv`` (its ``run_dir``, ``runs/<variant>/<task>-seed<s>``)
    is: in a study directory, or in a study's records, which keep it without ``runs/``."""
    study = Path(study)
    path = study / run_dir
    parts = Path(run_dir).parts
    if not path.exists() and parts[:1] == ("runs",) and (study / "study.json").exists():
        kept = study.joinpath(*parts[1:])
        if kept.exists():
            return kept
    return path


def _copy(src: Path, dst: Path) -> int:
    dst.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)
    return dst.stat().st_size


def _spec_of(directory: Path) -> dict:
    return json.loads((directory / "study.json").read_text())["spec"]


def _check_dest(dest: Path, spec: dict, what: str) -> None:
    """``dest`` may be missing, empty, or hold ``what`` of the same study."""
    if not dest.exists():
        return
    if not dest.is_dir():
        raise ValueError(f"{dest} is a file, not a directory for the {what}")
    if (dest / "study.json").exists():
        if _spec_of(dest) != spec:
            raise ValueError(f"{dest} holds another study; choose another directory")
    elif any(dest.iterdir()):
        raise ValueError(f"{dest} is not empty and holds no study; choose an empty directory")


def copy_records(study: str | Path, dest: str | Path) -> dict:
    """Write the records of the study in ``study`` into ``dest`` (made if missing; empty,
    or an earlier copy of the same study's records, brought up to date).

    The study may be running: a finished run's files no longer change (its best.json is
    written after its last history row), and runs under way are left out. Returns
    {"finished": runs copied, "interrupted": runs under way, left out, "bytes": bytes written}."""
    study, dest = Path(study), Path(dest)
    spec = load_study(study)  # a study directory, of a format this evohum reads
    if dest.resolve() == study.resolve():
        raise ValueError(f"{dest} is the study itself: give another directory")
    _check_dest(dest, _spec_of(study), "records")
    finished = interrupted = written = 0
    for run in plan_study(spec.pinned(), study):
        if run.status != "finished":
            interrupted += run.status == "interrupted"
            continue
        finished += 1
        rel = run.out.resolve().relative_to((study / "runs").resolve())  # study may be given relative
        for name in (*RUN_RECORDS, *_optional(run.out)):
            written += _copy(run.out / name, dest / rel / name)
    written += _copy(study / "study.json", dest / "study.json")
    if (study / "study.csv").exists():
        written += _copy(study / "study.csv", dest / "study.csv")
    return {"finished": finished, "interrupted": interrupted, "bytes": written}


def restore_records(records: str | Path, out: str | Path) -> dict:
    """Make (or add to) the study directory ``out`` from the records in ``records``: the
    spec and every finished run's files. A run ``out`` already holds is left as it is.
    Returns {"restored": runs written, "kept": runs already there}."""
    records, out = Path(records), Path(out)
    if not (records / "study.json").exists():
        raise FileNotFoundError(f"{records}: no study.json, so no study records")
    if (records / "runs").is_dir():
        raise ValueError(f"{records} is a study directory, not records: resume it with --resume {records}")
    spec = _spec_of(records)
    _check_dest(out, spec, "study")
    restored = kept = 0
    for best in sorted(records.glob(f"*/*/{BEST}")):
        rel = best.parent.relative_to(records)
        run = out / "runs" / rel
        if (run / CONFIG).exists() or (run / CHECKPOINT).exists():
            kept += 1
            continue
        missing = [n for n in RUN_RECORDS if not (best.parent / n).exists()]
        if missing:
            raise ValueError(f"{best.parent}: the records of a run lack {', '.join(missing)}")
        for name in (*RUN_RECORDS, *_optional(best.parent)):
            _copy(best.parent / name, run / name)
        restored += 1
    _copy(records / "study.json", out / "study.json")
    load_study(out)  # the spec reads back, in a format this evohum reads
    return {"restored": restored, "kept": kept}
