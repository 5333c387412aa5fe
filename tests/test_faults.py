"""Faults during a run (issue #22): a run directory made read-only, SIGTERM, and a
local worker killed with SIGKILL. Each stops cleanly or recovers, and the run ends
with the bytes of an uninterrupted one. (A full disk: tests/test_experiment.py.)"""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import wait_for_history_rows

import evohum.fileio as fileio
import evohum.physics.simulator as simulator
import evohum.run.experiment as experiment
from evohum.cli.run import main

# a handstand-v3 of 2 s held 0.5 s: what these tests assert does not depend on the length
TINY = {"task": {"duration": 2.0, "hold_seconds": 0.5}, "ga": {"chromosome_length": 6}, "hillclimb": {"batch_size": 3}}


def run_cli(tmp_path, name, *args, config=TINY):
    cfg = tmp_path / f"{name}.config.json"
    cfg.write_text(json.dumps(config))
    out = tmp_path / name
    return main([*args, "--config", str(cfg), "--out", str(out), "--no-progress"]), out


def _same_bytes(a: Path, b: Path) -> None:
    for name in ("history.csv", "best.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_a_run_directory_made_read_only_stops_the_run_with_one_line_and_it_resumes(tmp_path, monkeypatch, capsys):
    """The directory turns read-only after generation 1's checkpoint (chmod 555; as
    root, which chmod does not stop, the file system's refusal is emulated where a
    file is created in it): one line names the file, the checkpoint is intact, and
    once writable again --resume gives the uninterrupted run's bytes."""
    args = ["limbo", "--algorithm", "ga", "--population", "4", "--generations", "3", "--workers", "1", "--seed", "4"]
    whole = run_cli(tmp_path, "whole", *args)[1]
    cut = tmp_path / "cut"
    read_only = {"on": False}
    mkstemp = fileio.tempfile.mkstemp

    def refusing_mkstemp(*a, dir=None, **k):
        if read_only["on"] and Path(dir) == cut:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(Path(dir) / "tmp"))
        return mkstemp(*a, dir=dir, **k)

    monkeypatch.setattr(fileio.tempfile, "mkstemp", refusing_mkstemp)
    write_history = experiment.write_history
    calls = {"n": 0}

    def turns_read_only(path, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:  # generation 2's history, after generation 1's checkpoint
            os.chmod(cut, 0o555)
            read_only["on"] = os.geteuid() == 0
        return write_history(path, *a, **k)

    monkeypatch.setattr(experiment, "write_history", turns_read_only)
    try:
        code, _ = run_cli(tmp_path, "cut", *args)
    finally:
        os.chmod(cut, 0o755)
        read_only["on"] = False
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1, err
    assert err[0].startswith(f"error: could not write {cut / 'history.csv'}: permission denied."), err[0]
    assert f"--resume {cut}" in err[0]
    checkpoint = json.loads((cut / "checkpoint.json").read_text())  # intact
    assert len(checkpoint["history"]) < len((whole / "history.csv").read_text().splitlines()) - 1
    assert not [p for p in cut.iterdir() if p.name.startswith(".") and p.name != fileio.LOCK_NAME], "a temporary file was left behind"
    monkeypatch.setattr(experiment, "write_history", write_history)
    assert main(["--resume", str(cut), "--no-progress"]) == 0
    _same_bytes(cut, whole)


def test_sigterm_checkpoints_and_exits_cleanly_and_the_run_resumes_to_the_same_bytes(tmp_path):
    args = ["handstand", "--population", "6", "--generations", "6", "--seed", "2"]
    whole = run_cli(tmp_path, "whole", *args, "--workers", "1")[1]
    cfg = tmp_path / "term.config.json"
    cfg.write_text(json.dumps(TINY))
    out = tmp_path / "term"
    proc = subprocess.Popen([sys.executable, "-m", "evohum.experiment", *args, "--workers", "2", "--config", str(cfg),
                             "--out", str(out), "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    wait_for_history_rows(out)  # stop it once a few generations are checkpointed
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted: the last completed generation is checkpointed" in err and f"--resume {out}" in err
    assert "Traceback" not in err
    rows = len((out / "history.csv").read_text().splitlines())
    assert 4 <= rows < len((whole / "history.csv").read_text().splitlines()), "the run was not interrupted"
    json.loads((out / "checkpoint.json").read_text())  # intact
    assert main(["--resume", str(out), "--no-progress", "--workers", "1"]) == 0
    _same_bytes(out, whole)


def _children(pid: int) -> set[int]:
    """The children of ``pid``; none if it has exited (its /proc entry, or one of its
    threads', may vanish while it is read)."""
    out = set()
    try:
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except OSError:
        return out
    for task in tasks:
        try:
            out.update(int(p) for p in (task / "children").read_text().split())
        except OSError:
            pass
    return out


def _workers() -> set[int]:
    """This process's descendants that have no children of their own and are not
    multiprocessing's resource tracker: the pool's workers (whether forked from here or
    from a fork server)."""
    found, todo = set(), [os.getpid()]
    while todo:
        kids = _children(todo.pop())
        found |= kids
        todo += kids
    workers = set()
    for pid in found:
        try:
            if not _children(pid) and b"resource_tracker" not in Path(f"/proc/{pid}/cmdline").read_bytes():
                workers.add(pid)
        except OSError:
            pass
    return workers


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc to find the worker processes")
def test_a_local_worker_killed_mid_run_has_its_batch_rerun_and_the_run_keeps_its_bytes(tmp_path, monkeypatch):
    """A worker is killed with SIGKILL while generation 1's batch is under way (its
    chunks submitted, not yet collected), from the thread that runs the batch, so the
    kill always lands mid-run: the batch is rerun once in a fresh pool and the run ends
    with the bytes of an uninterrupted one."""
    args = ["limbo", "--algorithm", "ga", "--population", "8", "--generations", "3", "--seed", "7"]
    whole = run_cli(tmp_path, "whole", *args, "--workers", "1")[1]
    before = _workers()
    killed, pools = [], []
    map_chunks = simulator.map_chunks

    def killing_map_chunks(pool, fn, chunks):
        pools.append(pool)
        if len(pools) < 2 or killed:  # generation 0's batch, and every call after the kill
            return map_chunks(pool, fn, chunks)
        futures = [pool.submit(fn, *c) for c in chunks]  # the pool's workers are started now
        workers = sorted(_workers() - before)
        assert workers, "no worker process of the pool was found"
        os.kill(workers[0], signal.SIGKILL)
        killed.append(workers[0])
        return [f.result() for f in futures]

    monkeypatch.setattr(simulator, "map_chunks", killing_map_chunks)
    code, out = run_cli(tmp_path, "killed", *args, "--workers", "2")
    assert code == 0 and len(killed) == 1, "no worker was killed during the run"
    fresh = [i for i in range(1, len(pools)) if pools[i] is not pools[i - 1]]
    assert len(fresh) == 1 and pools[fresh[0] - 1] is pools[1], "the killed batch was not rerun in one fresh pool"
    _same_bytes(out, whole)


def test_a_directory_lock_refuses_a_second_writer_names_the_first_and_dies_with_its_process(tmp_path):
    """The lock is the kernel's: a second holder is refused with the first one's pid,
    and a holder killed with SIGKILL leaves the directory free (nothing to clean up)."""
    with fileio.directory_lock(tmp_path / "run") as path:
        assert path.name == ".evohum.lock"
        assert f"pid {os.getpid()}" in fileio.directory_holder(tmp_path / "run")
        with pytest.raises(fileio.DirectoryBusy, match=rf"another evohum process is writing this run \(pid {os.getpid()} "):
            with fileio.directory_lock(tmp_path / "run"):
                pass
    assert fileio.directory_holder(tmp_path / "run") is None
    holder = subprocess.Popen([sys.executable, "-c",
                               "import sys, time; import evohum.fileio as f\n"
                               "with f.directory_lock(sys.argv[1], 'study'):\n"
                               "    print('held', flush=True); time.sleep(60)", str(tmp_path / "study")],
                              stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(fileio.DirectoryBusy, match=rf"writing this study \(pid {holder.pid} "):
            with fileio.directory_lock(tmp_path / "study", "study"):
                pass
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert fileio.directory_holder(tmp_path / "study") is None
    with fileio.directory_lock(tmp_path / "study", "study"):
        pass


def test_a_run_directory_another_process_writes_is_refused_and_left_as_it_was(tmp_path, capsys):
    """Two processes resuming one run would interleave its checkpoints: the second
    gets one line naming the first, exit status 2, and the directory keeps its bytes."""
    args = ["limbo", "--algorithm", "ga", "--population", "4", "--generations", "1", "--workers", "1"]
    rc, out = run_cli(tmp_path, "run", *args)
    assert rc == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".evohum.lock"}
    capsys.readouterr()
    with fileio.directory_lock(out):
        assert main(["--resume", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {out}: another evohum process is writing this run (pid {os.getpid()} ") and err.count("\n") == 1
    assert before == {p.name: p.read_bytes() for p in out.iterdir() if p.is_file() and p.name != ".evohum.lock"}


def test_a_study_another_process_runs_is_refused_and_its_dry_run_says_running(tmp_path, capsys):
    """A second --resume of a running study is refused with one line and the command to
    continue with, and leaves the study as it was; the dry run shows which run is being
    written and that the study is running."""
    import re

    from evohum.cli.study import main as study_main

    spec = tmp_path / "tiny.toml"
    spec.write_text('tasks = ["limbo-v2"]\nalgorithms = "ga"\nseeds = "0-1"\npopulation = 4\ngenerations = 1\n'
                    '[base.task]\nduration = 1.0\nhold_seconds = 0.2\n[base.ga]\nchromosome_length = 4\n'
                    '[base.physics]\ndt = 0.005\n[variants.default]\n')
    out = tmp_path / "study"
    assert study_main([str(spec), "--out", str(out), "--jobs", "1", "--no-progress", "--seeds", "0"]) == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".evohum.lock"}
    capsys.readouterr()
    with fileio.directory_lock(out, "study"):
        assert study_main(["--resume", str(out), "--seeds", "0-1", "--jobs", "1", "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {out}: another evohum process is writing this study (pid {os.getpid()} ")
        assert err.rstrip().endswith(f"then continue with: python -m evohum.study --resume {out}")
        with fileio.directory_lock(out / "runs" / "default" / "limbo-v2-seed1"):
            assert study_main(["--resume", str(out), "--seeds", "0-1", "--dry-run"]) == 0
        text = capsys.readouterr().out
        assert re.search(r"limbo-v2\s+1\s+running\s", text) and re.search(r"limbo-v2\s+0\s+finished\s", text)
        assert f"the study is running now (pid {os.getpid()} " in text
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".evohum.lock"}
    assert after == before  # the refused resume wrote nothing, and seed 1 was not started


def test_a_run_whose_process_is_killed_leaves_its_lock_free_though_its_workers_live_on(tmp_path):
    """The local pool forks its workers while the run holds its directory's lock; they
    close their copies of it at once, so SIGKILL of the run's process alone (its idle
    workers left behind) frees the directory for --resume."""
    args = ["limbo", "--algorithm", "ga", "--population", "8", "--generations", "30", "--workers", "2"]
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(TINY))
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "evohum.experiment", *args, "--config", str(cfg), "--out", str(out),
                             "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        wait_for_history_rows(out, rows=3)
        assert f"pid {proc.pid} " in fileio.directory_holder(out)
        children = [int(p) for p in Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()]
        assert children, "the run's workers"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert any(Path(f"/proc/{c}").exists() for c in children)  # a worker outlives the run...
        deadline = time.time() + 10
        while fileio.directory_holder(out) is not None and time.time() < deadline:
            time.sleep(0.05)
        assert fileio.directory_holder(out) is None  # ...without the lock
        with fileio.directory_lock(out):
            pass
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
