"""A study's records: the few files per run that resuming and judging it need.

A study directory holds, per run, its bulky outputs too (motion.csv, trajectory.csv,
torques.csv, replay.html and the figures: several MB). Resuming it and judging it
(``--resume``, ``python -m evohum.claims``, ``evohum publish``, ``evohum effort-scales``)
read only a few kB of it:

    study.json                                   the spec the study was started with
    runs/<variant>/<task id>-seed<s>/config.json  the run's configuration
    runs/<variant>/<task id>-seed<s>/checkpoint.json  where it stands (the last generation)
    runs/<variant>/<task id>-seed<s>/history.csv  per generation, per algorithm
    runs/<variant>/<task id>-seed<s>/best.json    a finished run's bests

:func:`copy_records` copies these into another directory, which is then a study
directory of its own: ``--resume`` continues it where the copy was taken (finished runs
are kept, interrupted ones go on from their checkpoint), and the bulky files of a run
are made again from its best.json by ``python -m evohum.replay``. So a long study can be
kept under version control while it is still under way, or moved between machines.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from evohum.analysis.study.runner import load_study
from evohum.fileio import atomic_path, directory_holder

__all__ = ["RUN_RECORDS", "copy_records"]

#: The files of a run directory that resuming and judging a study read.
RUN_RECORDS = ("config.json", "checkpoint.json", "history.csv", "best.json")


def _copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)


def copy_records(study: str | Path, dest: str | Path) -> dict:
    """Copy the records of the study in ``study`` into ``dest`` (made if missing).

    ``dest`` may be empty or hold an earlier copy of the same study, which is brought up
    to date (a run's files are replaced, a best.json the study no longer has is removed);
    a directory holding anything else is refused, and so is a study that is running (its
    runs' files change meanwhile: stop it first, Ctrl-C checkpoints it). Returns {"runs": number of run
    directories copied, "finished": of them finished, "bytes": bytes written}."""
    study, dest = Path(study), Path(dest)
    load_study(study)  # a study directory, of a format this evohum reads
    source_spec = json.loads((study / "study.json").read_text())["spec"]
    holder = directory_holder(study)
    if holder:
        raise ValueError(f"the study in {study} is running ({holder}): stop it first (Ctrl-C or SIGTERM "
                         "checkpoints its runs), then copy its records")
    if dest.resolve() == study.resolve():
        raise ValueError(f"{dest} is the study itself: give another directory")
    if dest.exists():
        if not dest.is_dir():
            raise ValueError(f"{dest} is a file, not a directory for the records")
        if (dest / "study.json").exists():
            if json.loads((dest / "study.json").read_text()).get("spec") != source_spec:
                raise ValueError(f"{dest} holds the records of another study; choose another directory")
        elif any(dest.iterdir()):
            raise ValueError(f"{dest} is not empty and holds no study records; choose an empty directory")
    runs = finished = written = 0
    for checkpoint in sorted(study.glob("runs/*/*/checkpoint.json")):
        run = checkpoint.parent
        rel = run.relative_to(study)
        runs += 1
        finished += (run / "best.json").exists()
        for name in RUN_RECORDS:
            src, dst = run / name, dest / rel / name
            if src.exists():
                _copy(src, dst)
                written += dst.stat().st_size
            elif dst.exists():  # the study's run no longer has it (started again)
                dst.unlink()
    _copy(study / "study.json", dest / "study.json")  # last: a copy cut short is not yet a study
    written += (dest / "study.json").stat().st_size
    return {"runs": runs, "finished": finished, "bytes": written}
