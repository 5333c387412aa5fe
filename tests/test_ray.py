"""Ray as the executor (docs/guide/ray.md), against a real local Ray cluster that this module
starts (4 logical CPUs, reached at 127.0.0.1) and stops afterwards: a run on Ray is
the bytes of a local run, a Ray worker killed mid-batch changes nothing, a study of
tiny runs on Ray, and a cluster that goes away stops a run with a clear error and the
run resumes. Without Ray installed these are skipped (the errors for a missing Ray and
an unknown executor are tested either way)."""

import csv
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import evohum
from evohum.analysis import study
from evohum.cli import run as experiment
from evohum.cli import study as study_cli
from evohum.parallel import ClusterError
from evohum.parallel import ray as ray_backend

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_ray")

# handstand-v1 (pd servos, 1 ms), 3 s episodes, 6 genes: a generation is a fraction of a second.
TINY = {"task": {"duration": 3.0}, "ga": {"chromosome_length": 6}, "hillclimb": {"batch_size": 2}}
RUN = ["handstand-v1", "--population", "4", "--generations", "4", "--seed", "3", "--no-progress"]
SPEC = """\
name = "tiny-ray"
tasks = ["handstand-v1"]
algorithms = "both"
seeds = "0-1"
population = 4
generations = 1

[base.task]
duration = 2.0

[base.ga]
chromosome_length = 6

[variants.default]
"""
NO_RAY = "Ray is not installed (pip install 'evohum[ray]'); the Ray executor tests need it"


@pytest.fixture(scope="module")
def cluster():
    """A local Ray cluster of 4 logical CPUs (so 1 to 4 actors fit on 2 cores), this
    process its driver; yields the address other processes reach it at."""
    ray = pytest.importorskip("ray", reason=NO_RAY)
    if ray.is_initialized():
        ray.shutdown()
    ray.init(address="local", num_cpus=4, include_dashboard=False, _node_ip_address="127.0.0.1",
             log_to_driver=False)
    port = ray.get_runtime_context().gcs_address.rsplit(":", 1)[1]
    yield f"127.0.0.1:{port}"
    ray.shutdown()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The reference: the tiny run on local worker processes."""
    root = tmp_path_factory.mktemp("local")
    cfg = root / "tiny.json"
    cfg.write_text(json.dumps(TINY))
    out = root / "run"
    assert experiment.main([*RUN, "--config", str(cfg), "--out", str(out), "--workers", "2"]) == 0
    return cfg, out


def same_bytes(a: Path, b: Path) -> None:
    for name in ("history.csv", "best.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def genomes(n: int) -> np.ndarray:
    g = np.zeros((n, 1, 2, 2), dtype=np.int64)
    g[:, 0, 1, 0] = np.arange(n) % 9 + 1  # a knee that bends at a different time in each
    g[:, 0, 0, 1] = 1
    return g


def assert_same_results(a, b) -> None:
    """Every field the same bits (but for the wall-clock times), recordings too."""
    for key in a.__dataclass_fields__:
        x, y = getattr(a, key), getattr(b, key)
        if key == "recordings":
            assert len(x) == len(y)
            for r, s in zip(x, y):
                assert (r is None) == (s is None) and (r is None or r.keys() == s.keys())
                assert r is None or all(np.array_equal(r[k], s[k]) for k in r), key
        elif key != "wall_seconds":
            assert (np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y), key


# -- a run on Ray is a local run, bit for bit ---------------------------------------------


@pytest.mark.parametrize("workers", ["3"])  # 3 actors against 2 local processes
def test_a_run_on_ray_gives_the_bytes_of_a_local_run(cluster, local_run, tmp_path, workers):
    cfg, reference = local_run
    out = tmp_path / "ray"
    assert experiment.main([*RUN, "--config", str(cfg), "--out", str(out), "--workers", workers,
                            "--executor", "ray", "--ray-address", cluster]) == 0
    same_bytes(out, reference)
    assert json.loads((out / "config.json").read_text())["executor"] == "ray"


def test_batches_on_ray_are_local_batches_in_episode_order_for_any_actor_count(cluster, model):
    spec = evohum.EpisodeSpec(groups=(evohum.JointGroup("knee", ("right_knee", "left_knee")),),
                              n_slots=10, steps_per_slot=100, speed=0.27, fall_on_contact=("torso",))
    batch = genomes(13)  # 13 episodes: chunks of 1 and 2, finishing in any order
    with evohum.Simulator(model, spec, workers=1) as sim:
        expected = sim.run_genomes(batch, record_every=50)
        one = sim.run_genomes(batch[:1])
    for workers in (2, 4):
        with evohum.Simulator(model, spec, workers=workers, executor="ray", ray_address=cluster) as sim:
            assert sim.workers == workers
            assert_same_results(sim.run_genomes(batch, record_every=50), expected)
            assert_same_results(sim.run_genomes(batch[:1]), one)


def test_episodes_with_a_prop_on_ray_are_the_local_episodes(cluster, model):
    """kick-v1's ball travels to the actors inside the episode spec: the same bits."""
    from conftest import short_kick_batch

    task, phys, spec, batch = short_kick_batch(5)
    with evohum.Simulator(model, spec, phys, workers=1, points=task.points) as sim:
        expected = sim.run_genomes(batch, record_every=100)
    with evohum.Simulator(model, spec, phys, workers=2, points=task.points, executor="ray",
                          ray_address=cluster) as sim:
        assert_same_results(sim.run_genomes(batch, record_every=100), expected)
    assert expected.recordings[0]["props"].shape[1:] == (1, 7)


# -- worker failure -----------------------------------------------------------------------


def test_a_ray_worker_killed_mid_batch_has_its_episodes_rerun_and_nothing_changes(cluster, model):
    spec = evohum.EpisodeSpec(groups=(evohum.JointGroup("knee", ("right_knee", "left_knee")),),
                              n_slots=10, steps_per_slot=1000, speed=0.27)  # 10 s episodes, no fall
    batch = genomes(8)
    with evohum.Simulator(model, spec, workers=2, executor="ray", ray_address=cluster) as sim:
        victim = sim._ray.pids[0]

        def kill_soon():
            time.sleep(0.5)  # inside the batch (about 1.5 s on 2 actors), in the victim's second chunk
            os.kill(victim, signal.SIGKILL)

        killer = threading.Thread(target=kill_soon)
        killer.start()
        result = sim.run_genomes(batch)
        killer.join()
        assert sim._ray.reruns >= 1 and victim not in sim._ray.pids
    with evohum.Simulator(model, spec, workers=2) as sim:
        assert_same_results(result, sim.run_genomes(batch))


def test_a_cluster_that_goes_away_stops_the_run_clearly_and_it_resumes(cluster, local_run, tmp_path):
    # A cluster of its own, in a process of its own: killing that process takes the
    # cluster's head with it (Ray's head processes share their starter's fate).
    head = subprocess.Popen(
        [sys.executable, "-c", "import ray, sys, time; ray.init(address='local', num_cpus=2, include_dashboard=False);"
         "print(ray.get_runtime_context().gcs_address.rsplit(':', 1)[1], flush=True); time.sleep(600)"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    run = None
    try:
        port = head.stdout.readline().strip()
        cfg, reference = local_run
        out = tmp_path / "lost"
        run = subprocess.Popen([sys.executable, "-m", "evohum.experiment", *RUN, "--config", str(cfg), "--out", str(out),
                                "--workers", "1", "--executor", "ray", "--ray-address", f"127.0.0.1:{port}"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # Mid-run: after its first generation (a loaded machine may take long to start the actors).
        deadline = time.monotonic() + 180
        while not (out / "history.csv").exists() and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert run.poll() is None and (out / "history.csv").exists(), "the run did not get under way on the cluster"
        t_kill = time.monotonic()
        head.kill()
        head.wait()
        # Well inside the minute after which Ray's own client would end the process.
        _, stderr = run.communicate(timeout=45)
        print(f"stopped {time.monotonic() - t_kill:.1f} s after the head was killed")
    finally:
        head.kill()
        head.wait()
        head.stdout.close()
        if run is not None and run.poll() is None:  # never leave it to the next test
            run.kill()
            run.communicate()
    assert run.returncode == 1, stderr[-2000:]
    assert "Ray cluster at" in stderr and "went away" in stderr and f"--resume {out}" in stderr
    assert not (out / "best.json").exists()  # stopped mid-run ...
    assert experiment.main(["--resume", str(out), "--no-progress"]) == 0  # ... and it resumes, here locally
    same_bytes(out, reference)


def test_a_query_of_the_head_stops_waiting_when_the_head_goes_away(monkeypatch):
    # Ray's cluster queries (the pool's first, ray.cluster_resources) wait a minute on a
    # head that went away, then end the process with Ray's own message: evohum asks
    # them in a thread of their own while probing the head.
    ray = pytest.importorskip("ray", reason=NO_RAY)
    started = threading.Event()
    head_answers = [True]

    def waits_for_ever():
        started.set()
        head_answers[0] = False  # the head goes away while the call waits
        time.sleep(600)

    monkeypatch.setattr(ray_backend, "cluster_answers", lambda timeout=2.0: head_answers[0])
    monkeypatch.setattr(ray_backend, "_gcs_address", lambda: ("10.0.0.1", 6379))
    t0 = time.monotonic()
    with pytest.raises(ClusterError, match=r"cluster at 10.0.0.1:6379 went away.*workers were not started.*--resume"):
        ray_backend.ask_head(waits_for_ever, "the simulation workers were not started")
    assert started.is_set() and time.monotonic() - t0 < 5 * ray_backend.PROBE_SECONDS
    head_answers[0] = True
    assert ray_backend.ask_head(lambda: 42, "nothing") == 42
    with pytest.raises(ZeroDivisionError):  # the call's own error, as itself
        ray_backend.ask_head(lambda: 1 / 0, "nothing")

    def system_error():
        raise ray.exceptions.RaySystemError("Failed to connect to GCS")

    with pytest.raises(ray.exceptions.RaySystemError):  # the head answers: Ray's error, as itself
        ray_backend.ask_head(system_error, "nothing")
    head_answers[0] = False
    with pytest.raises(ClusterError, match="went away.*the run was not submitted.*Failed to connect to GCS"):
        ray_backend.ask_head(system_error, "the run was not submitted")


# -- the study tool -----------------------------------------------------------------------


def without_wall_seconds(text: str) -> list[list[str]]:
    rows = list(csv.reader(io.StringIO(text)))
    col = rows[0].index("wall_seconds")
    return [r[:col] + r[col + 1:] for r in rows]


def test_a_study_on_ray_runs_each_run_as_a_task_and_matches_a_local_study(cluster, tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    assert study_cli.main([str(spec), "--out", str(tmp_path / "local"), "--jobs", "2", "--no-progress"]) == 0
    assert study_cli.main([str(spec), "--out", str(tmp_path / "ray"), "--executor", "ray", "--ray-address", cluster,
                       "--no-progress"]) == 0
    for name in ("summary.json", "summary.md"):
        assert (tmp_path / "ray" / name).read_text() == (tmp_path / "local" / name).read_text(), name
    assert without_wall_seconds((tmp_path / "ray" / "study.csv").read_text()) == \
        without_wall_seconds((tmp_path / "local" / "study.csv").read_text())
    for seed in (0, 1):
        run = f"runs/default/handstand-v1-seed{seed}"
        same_bytes(tmp_path / "ray" / run, tmp_path / "local" / run)


def test_a_study_job_rerun_by_ray_resumes_its_run(cluster, tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC.replace('seeds = "0-1"', 'seeds = "0"'))
    planned = study.plan_study(study.load_spec(spec).pinned(), tmp_path / "s")
    job = planned[0].job
    study.run_job(job)  # an attempt that got as far as the end, then "died"
    (Path(job.out) / "best.json").unlink()
    study.run_job_resuming(job)  # Ray's rerun of the same task: resumes, does not refuse the directory
    assert (Path(job.out) / "best.json").exists()


# -- errors -------------------------------------------------------------------------------


def test_an_unknown_executor_suggests_the_close_one(tmp_path, capsys, model, arm_spec):
    assert experiment.main(["handstand-v1", "--executor", "rey", "--out", str(tmp_path / "x"), "--no-progress"]) == 2
    assert "unknown executor 'rey'; did you mean 'ray'?" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert study_cli.main(["studies/none.toml", "--executor", "locl"]) == 2
    assert "did you mean 'local'?" in capsys.readouterr().err
    with pytest.raises(ValueError, match="did you mean 'ray'"):
        evohum.Simulator(model, arm_spec, workers=1, executor="Ray")
    with pytest.raises(ValueError, match="is for executor='ray'"):
        evohum.Simulator(model, arm_spec, workers=1, ray_address="auto")


def test_the_ray_executor_without_ray_says_what_to_install(tmp_path, capsys, monkeypatch, model, arm_spec):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    assert experiment.main(["handstand-v1", "--executor", "ray", "--out", str(tmp_path / "x"), "--no-progress"]) == 2
    assert "pip install 'evohum[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # refused before a run directory was made
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    assert study_cli.main([str(spec), "--out", str(tmp_path / "s"), "--executor", "ray"]) == 2
    assert "pip install 'evohum[ray]'" in capsys.readouterr().err
    with pytest.raises(evohum.parallel.ExecutorUnavailable, match=r"pip install 'evohum\[ray\]'"):
        evohum.Simulator(model, arm_spec, executor="ray")


def test_the_evohum_command_forwards_the_executor_options(capsys):
    from evohum.cli import main

    for command in ("run", "study"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = capsys.readouterr().out
        assert "--executor" in text and "--ray-address" in text


def test_a_cluster_that_does_not_answer_is_a_clear_error_before_any_run_directory(tmp_path):
    pytest.importorskip("ray", reason=NO_RAY)
    out = tmp_path / "x"
    proc = subprocess.run([sys.executable, "-m", "evohum.experiment", "handstand-v1", "--executor", "ray",
                           "--ray-address", "127.0.0.1:1", "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert "no Ray cluster answers at 127.0.0.1:1" in proc.stderr and "--resume" not in proc.stderr
    assert not out.exists()
