"""Self-contained run files: best.json records what replay needs (task id, options and
file, physics, the model's hash, the versions); replay rebuilds it, says what differs,
and refuses a fitness it does not reproduce unless allowed."""

import json
import shutil
from pathlib import Path

import pytest

import evohum
from evohum.cli.run import main as run_main
from evohum.run.replay import ReplayDifference, ReplayMismatch, open_best, replay
from evohum.cli.replay import main as replay_main
from evohum.run.results import file_sha256

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_replay")

REPO = Path(__file__).resolve().parents[1]
TINY = {"task": {"duration": 1.0}, "ga": {"chromosome_length": 4}}


@pytest.fixture(scope="module")
def task_run(tmp_path_factory):
    """A tiny GA run of the example task file, copied to a folder of its own."""
    root = tmp_path_factory.mktemp("task-run")
    task_file = root / "reach_up.py"
    shutil.copy(REPO / "examples" / "tasks" / "reach_up.py", task_file)
    cfg = root / "config.json"
    cfg.write_text(json.dumps(TINY))
    out = root / "run"
    assert run_main([str(task_file), "--algorithm", "ga", "--population", "4", "--generations", "0",
                     "--workers", "1", "--config", str(cfg), "--out", str(out), "--no-progress"]) == 0
    return task_file, out / "best.json"


def test_best_json_records_what_a_replay_needs(task_run, model):
    task_file, best_path = task_run
    best = json.loads(best_path.read_text())
    assert best["task"] == "reach-up-v1" and best["task_options"]["duration"] == 1.0
    assert best["task_file"] == {"path": str(task_file), "sha256": file_sha256(task_file)}
    assert best["physics"] == evohum.PhysicsConfig().to_dict()  # a task without physics defaults: v1's
    assert best["model"]["sha256"] == model.sha256
    assert best["versions"] == {"evohum": evohum.__version__, "ode": evohum.ode_info()}


def test_a_task_from_a_file_replays_from_the_recorded_path_or_beside_the_file(task_run, tmp_path):
    task_file, best_path = task_run
    stored = json.loads(best_path.read_text())["algorithms"]["ga"]["fitness"]
    assert replay(best_path, tmp_path / "a", progress=False)["ga"]["fitness"] == stored
    # Moved with its task file, the run still replays: the file is found beside it.
    moved = tmp_path / "moved"
    moved.mkdir()
    data = json.loads(best_path.read_text())
    data["task_file"]["path"] = "/nowhere/reach_up.py"
    (moved / "best.json").write_text(json.dumps(data))
    shutil.copy(task_file, moved / "reach_up.py")
    assert replay(moved / "best.json", tmp_path / "b", progress=False)["ga"]["fitness"] == stored
    (moved / "reach_up.py").unlink()
    with pytest.raises(FileNotFoundError, match="--task-file"):
        replay(moved / "best.json", tmp_path / "c", progress=False)
    report = replay(moved / "best.json", tmp_path / "d", progress=False, task_file=task_file)
    assert report["ga"]["fitness"] == stored


def test_open_best_rebuilds_a_task_file_run_and_names_a_missing_algorithm(task_run):
    """claims, robustness and the bench open a best.json through open_best, so a run of
    a task file is read with that file's task, not looked up among the built-in ones."""
    task_file, best_path = task_run
    opened = open_best(best_path)
    assert opened.task.id == "reach-up-v1" and opened.task_path == task_file
    assert opened.task.options.duration == 1.0
    assert opened.physics == evohum.PhysicsConfig()
    assert opened.algorithms == ["ga"]
    groups = json.loads(best_path.read_text())["episode"]["groups"]
    assert opened.genome("ga").shape == (len(groups), 4, 2)
    with pytest.raises(ValueError, match="no genome of algorithm 'hillclimb'.*it has ga"):
        open_best(best_path, algorithms=["hillclimb"])


def test_a_changed_task_file_is_named(task_run, tmp_path):
    task_file, best_path = task_run
    changed = tmp_path / "reach_up.py"
    changed.write_text(task_file.read_text() + "\n# a comment changes the file's hash, not its results\n")
    with pytest.warns(ReplayDifference, match="task file: .*the task's code changed"):
        report = replay(best_path, tmp_path / "out", progress=False, task_file=changed)
    assert report["ga"]["fitness"] == json.loads(best_path.read_text())["algorithms"]["ga"]["fitness"]


def test_a_fitness_mismatch_is_an_error_unless_allowed(task_run, tmp_path, capsys):
    _, best_path = task_run
    data = json.loads(best_path.read_text())
    replayed = data["algorithms"]["ga"]["fitness"]
    data["algorithms"]["ga"]["fitness"] = replayed + 1e-9
    data["versions"]["evohum"] = "0.0.1"
    wrong = tmp_path / "best.json"
    wrong.write_text(json.dumps(data))
    # another release alone is no replay difference (no warning), but a mismatch names it
    with pytest.raises(ReplayMismatch, match=r"ga: fitness .* the file holds .*what differs: evohum: 0.0.1 made the file"):
        replay(wrong, tmp_path / "refused", progress=False)
    assert not (tmp_path / "refused").exists()  # nothing written
    report = replay(wrong, tmp_path / "allowed", progress=False, allow_mismatch=True)
    assert report["ga"]["fitness"] == replayed and (tmp_path / "allowed" / "motion.csv").exists()
    capsys.readouterr()
    assert replay_main([str(wrong), "--out", str(tmp_path / "cli")]) == 3
    err = capsys.readouterr().err
    assert "differs: " in err and "error: " in err and "--allow-mismatch" in err
    assert replay_main([str(wrong), "--out", str(tmp_path / "cli"), "--allow-mismatch"]) == 0
    assert "stored" in capsys.readouterr().out


def test_another_robot_model_is_named_and_its_fitness_refused(tmp_path, model):
    companion = model.companion
    companion["servo"]["default"] = {"kp": 60.0, "kd": 0.6}
    stiffer = model.with_companion(companion)
    with pytest.warns(ReplayDifference, match="model: the file's robot model hashes"):
        with pytest.raises(ReplayMismatch, match="model: "):
            replay(REPO / "examples" / "limbo.json", tmp_path, algorithms=["ga"], progress=False, model=stiffer)


def test_a_task_version_this_evohum_lacks_is_refused(tmp_path):
    data = json.loads((REPO / "examples" / "limbo.json").read_text())
    data["task"] = "limbo-v9"
    path = tmp_path / "best.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="evolved for limbo-v9.*limbo-v1, limbo-v2"):
        replay(path, tmp_path / "out", progress=False)


def test_a_task_file_changed_since_the_run_began_is_not_resumed(tmp_path, capsys):
    task_file = tmp_path / "reach_up.py"
    shutil.copy(REPO / "examples" / "tasks" / "reach_up.py", task_file)
    cfg = tmp_path / "config.json"
    cfg.write_text(json.dumps(TINY))
    args = [str(task_file), "--algorithm", "ga", "--population", "4", "--generations", "0", "--workers", "1",
            "--config", str(cfg), "--out", str(tmp_path / "run"), "--no-progress"]
    assert run_main(args) == 0
    task_file.write_text(task_file.read_text() + "\n# changed\n")
    assert run_main(["--resume", str(tmp_path / "run"), "--no-progress"]) == 2
    assert "changed since the run began" in capsys.readouterr().err


def test_current_metrics_re_derives_a_missing_flight_once_and_keeps_the_fitness(tmp_path, model, monkeypatch):
    """A v2 best.json written before the flight metric is re-simulated to get it (its
    fitness unchanged), once per file version; a file that has it is read as stored."""
    import evohum.run.replay as replay_module
    from evohum.run.replay import current_metrics

    example = REPO / "examples" / "handstand-v2-ga.json"
    data = json.loads(example.read_text())
    for entry in data["algorithms"].values():
        entry["metrics"].pop("longest_flight_s", None)
        entry["metrics"].pop("jumped", None)
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    table = current_metrics(old, model)
    assert table["ga"]["fitness"] == data["algorithms"]["ga"]["fitness"]
    assert 0 <= table["ga"]["metrics"]["longest_flight_s"] <= 0.1 and not table["ga"]["metrics"]["jumped"]
    monkeypatch.setattr(replay_module, "Simulator", None)  # a second read must not simulate
    assert current_metrics(old, model) == table
    fresh = tmp_path / "fresh.json"
    fresh.write_text(json.dumps({**data, "algorithms": table}))
    assert current_metrics(fresh, model) == table
