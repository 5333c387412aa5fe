"""``evohum replay`` (``python -m evohum.replay``): re-simulate a best.json or an examples/
file: the viewer, a video, the trajectory, and a check that the fitness is the stored one."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import evohum.run.replay as _LIB
from evohum.fileio import directory_holder
from evohum.physics.engines import EngineUnavailable
from evohum.run.experiment import best_so_far
from evohum.run.replay import ReplayDifference, ReplayMismatch, replay
from evohum.run.results import archive_stem, best_of_cell, read_archive
from evohum.rundir import CONFIG, RunDir, read_best, write_best
from evohum.search.registry import algorithm_names, get_algorithm
from evohum.tasks.base import torque_feasible
from evohum.viz.camera import CAMERA_MODES


def _torque_line(torque: dict, servo: str, at_stop: dict | None = None) -> str:
    """The joints that work hardest, and whether the HOAP-1's effort limits hold
    (:func:`~evohum.tasks.base.torque_feasible`'s rule); ``at_stop``: per joint, its
    steps above the effort and how many of them at a range stop."""
    peak = sorted(torque["peak_nm"].items(), key=lambda kv: -kv[1])[:4]
    text = "peak " + ", ".join(f"{j} {v:.2f} N m" for j, v in peak)
    if torque["within_limits"]:
        return text + "; within the model's effort limits at every step"
    over = ", ".join(f"{j} {100 * s:.1f} %" for j, s in sorted(torque["over_effort_share"].items(), key=lambda kv: -kv[1]))
    if torque_feasible(servo, torque):
        return text + f"; saturated at the effort limit in {over} of the steps (pd servos are clamped there)"
    text += f"; above the effort limit in {over} of the steps: not feasible as is on the real robot"
    stops = [f"{j} {c['at_stop']} of {c['steps']}" for j, c in (at_stop or {}).items() if c["at_stop"]]
    if stops:  # the verdict counts them, conservatively; a person reading the torques should know
        text += (f" (at a range stop, where the joint's torque includes the stop's force: {', '.join(stops)} "
                 "of those steps)")
    return text


def _best_of_run_dir(run: Path, out: Path) -> Path:
    """A run directory's best.json; for an unfinished run, its best so far (from the
    checkpoint), written to ``out/best-so-far.json`` and said so."""
    where = RunDir(run)
    if where.best.exists():
        return where.best
    if not where.checkpoint.exists():
        runs = sorted(p.parent for p in run.glob(f"runs/*/*/{CONFIG}"))
        if (run / "study.json").exists() and runs:
            raise FileNotFoundError(f"{run} is a study of {len(runs)} runs: replay one of them, e.g. {runs[0]}")
        raise FileNotFoundError(f"{run}: neither best.json nor checkpoint.json, so no run to replay there")
    try:
        best, how_far = best_so_far(run)
    except ValueError as e:  # its checkpoint's checks speak of resuming
        raise ValueError(f"the best so far of {run} cannot be read here: {e}") from e
    out.mkdir(parents=True, exist_ok=True)
    path = write_best(out / "best-so-far.json", best)
    holder = directory_holder(run)
    state = f"running now ({holder}; {how_far})" if holder else f"unfinished ({how_far})"
    print(f"{run} is {state}: replaying its best so far ({path})")
    return path


def _best_of_cell(best_path: Path, cell: str, out: Path) -> Path:
    """``out/best-cell-I-J.json``: the run's best.json with the MAP-Elites entry replaced
    by the elite of archive cell ``I,J`` (the archive.csv beside ``best_path``)."""
    try:
        i, j = (int(v) for v in cell.split(","))
    except ValueError:
        raise ValueError(f"--cell should be I,J (two cell indices), got {cell!r}") from None
    best = read_best(best_path)
    entries = [name for name in best["algorithms"] if get_algorithm(name).keeps_archive]
    if not entries:
        raise ValueError(f"{best_path} holds no entry of an algorithm with an archive (its algorithms: "
                         f"{', '.join(best['algorithms'])}): --cell replays a MAP-Elites run")
    name = entries[0]
    # the run's only archive, or one of several beside it
    archive = best_path.parent / f"{archive_stem(name, several=True)}.csv"
    archive = archive if archive.exists() else best_path.parent / f"{archive_stem(name, several=False)}.csv"
    if not archive.exists():
        raise FileNotFoundError(f"{archive} does not exist: the run's archive is not beside {best_path}")
    out.mkdir(parents=True, exist_ok=True)
    path = write_best(out / f"best-cell-{i}-{j}.json", best_of_cell(best, read_archive(archive), (i, j), name))
    print(f"replaying the elite of cell {i},{j} of {archive} ({path})")
    return path


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m evohum.replay", description=_LIB.__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Example: python -m evohum.replay examples/handstand.json --html handstand.html --video handstand.mp4")
    p.add_argument("file", help="best.json of a run, a genome file from examples/, or a run directory (an unfinished "
                                "run: its best so far, from its checkpoint)")
    p.add_argument("--algorithm", choices=algorithm_names(), action="append",
                   help="which genome to replay (repeatable; default: all in the file, the first drives trajectory.csv)")
    p.add_argument("--out", help="folder for trajectory.csv, motion.csv, torques.csv, torques.png, filmstrip.png, "
                                 "replay.html (default: replay-<file stem>)")
    p.add_argument("--html", metavar="OUT.html", help="also write the 3D viewer here")
    p.add_argument("--video", metavar="OUT.mp4", help="also render a video (.mp4 or .gif)")
    p.add_argument("--fps", type=float, default=25, help="video frame rate (default 25)")
    p.add_argument("--size", default="640x480", help="video size WIDTHxHEIGHT in pixels (default 640x480)")
    p.add_argument("--camera", choices=CAMERA_MODES, default="auto",
                   help="video framing: follow (the robot large, and a ball while it is within 1 m of it), fixed (one "
                        "window over everywhere the robot and its props go) or auto (follow when the scene has a ball "
                        "or a block; the default)")
    p.add_argument("--motion-hz", type=float, default=100.0, help="sampling rate of motion.csv (default 100)")
    p.add_argument("--hold", type=float, default=5.0, help="seconds to hold the final pose in the stay-up check (default 5)")
    p.add_argument("--model", metavar="FILE", help="robot model file (.json companion or .urdf; default: the packaged HOAP-1)")
    p.add_argument("--task-file", metavar="FILE", help="the .py file of a task evolved from a file (default: the path it records)")
    p.add_argument("--cell", metavar="I,J",
                   help="a MAP-Elites run: replay the elite of this archive cell (from archive.csv beside the file) "
                        "instead of the run's best; its best.json is written to OUT/best-cell-I-J.json")
    p.add_argument("--allow-mismatch", action="store_true",
                   help="replay even when the fitness differs from the stored one (otherwise an error, exit status 3)")
    return p


def main(argv: list[str] | None = None) -> int:
    p = _parser()
    args = p.parse_args(argv)
    given = Path(args.file)
    out = Path(args.out or f"replay-{given.stem if given.suffix == '.json' else given.resolve().name}")
    if given.is_dir():
        try:
            args.file = _best_of_run_dir(given, out)
        except (ValueError, FileNotFoundError, TypeError, KeyError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    if args.cell is not None:
        try:
            args.file = _best_of_cell(Path(args.file), args.cell, out)
        except (ValueError, FileNotFoundError, KeyError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    try:
        width, _, height = args.size.partition("x")
        size = (int(width), int(height))
    except ValueError:
        p.error(f"--size should be WIDTHxHEIGHT, e.g. 640x480, got {args.size!r}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ReplayDifference)
        try:
            report = replay(args.file, out, algorithms=args.algorithm, html=args.html, video=args.video,
                            video_fps=args.fps, video_size=size, video_camera=args.camera, motion_hz=args.motion_hz, hold_seconds=args.hold,
                            model=args.model, task_file=args.task_file, allow_mismatch=args.allow_mismatch)
            error, code = None, 0
        except ReplayMismatch as e:
            error, code = e, 3
        except (ValueError, FileNotFoundError, EngineUnavailable) as e:
            error, code = e, 2
    for w in caught:
        if issubclass(w.category, ReplayDifference):
            print(f"differs: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if error is not None:
        print(f"error: {error}", file=sys.stderr)
        return code
    for name, r in report.items():
        same = "" if r["stored"] is None else (" = stored" if r["stored"] == r["fitness"] else f" (stored {r['stored']:.6g})")
        hold = r["holds_final_pose"]
        after = ("it fell during the episode" if r["fell"] else
                 f"stays up when its final pose is held {hold['hold_seconds']:g} s more" if hold["stays_up"] else
                 f"but falls at {hold['fall_time_s']:.2f} s when its final pose is held: caught mid-fall at the end")
        print(f"{name}: fitness {r['fitness']:.6g}{same}, {'fell' if r['fell'] else 'stable'}; {after}")
        if r["metrics"].get("jumped"):
            print(f"  jumps: {r['metrics']['longest_flight_s']:.2f} s with nothing on the floor, thrown by servo torques "
                  f"the real robot does not have; no success verdict holds")
        print(f"  torques ({r['physics']['servo']} servos, dt {r['physics']['dt'] * 1e3:g} ms): " + _torque_line(r["metrics"]["torque"], r["physics"]["servo"],
                                                                                             r.get("over_effort_at_stop")))
    print(f"wrote {out}/trajectory.csv, motion.csv, torques.csv, torques.png, filmstrip.png, replay.html" + (f", {args.html}" if args.html else "")
          + (f", {args.video}" if args.video else ""))
    return 0
