"""End-to-end runs of the experiment CLI on tiny configurations: the run directory's
files, byte-identical results for any worker count and after a killed-and-resumed
run, and the errors for bad configurations."""

import csv
import io
import json
import os
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest
from conftest import wait_for_history_rows

from evohum.cli.run import main
from evohum.physics.motion import read_motion_csv
from evohum.run.results import genome_from_best

TINY = {"task": {"duration": 2.0}, "ga": {"chromosome_length": 6}, "hillclimb": {"batch_size": 3}}
# the same for the v2 and v3 tasks, held 0.5 s instead of 5 (the bytes and resumes asserted do not depend on it)
HELD = {**TINY, "task": {"duration": 2.0, "hold_seconds": 0.5}}
FILES = ["config.json", "history.csv", "best.json", "trajectory.csv", "motion.csv", "fitness.png",
         "fall_rate.png", "filmstrip.png", "replay.html", "checkpoint.json"]


def run_cli(tmp_path, name, *args, config=TINY):
    cfg = tmp_path / f"{name}.config.json"
    cfg.write_text(json.dumps(config))
    out = tmp_path / name
    code = main([*args, "--config", str(cfg), "--out", str(out), "--no-progress"])
    return code, out


@pytest.mark.parametrize("task", ["handstand", "limbo"])
def test_a_small_run_writes_every_file_with_the_contract_headers(tmp_path, task, model):
    # v1 (pd servos, 1 ms, no hold): the files of docs/guide/run-directory.md, row for row.
    code, out = run_cli(tmp_path, task, f"{task}-v1", "--population", "4", "--generations", "1", "--workers", "1")
    assert code == 0
    for name in FILES:
        assert (out / name).stat().st_size > 0, name
    with open(out / "history.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["algorithm", "generation", "evaluations", "best_fitness", "best_so_far", "mean_fitness", "fall_rate"]
    assert [r[0] for r in rows[1:]] == ["ga", "ga", "hillclimb", "hillclimb"]
    assert [int(r[2]) for r in rows[1:]] == [4, 8, 4, 8]
    best_so_far = [float(r[4]) for r in rows[1:3]]
    assert best_so_far[1] >= best_so_far[0]
    assert all(0.0 <= float(r[6]) <= 1.0 for r in rows[1:])
    with open(out / "trajectory.csv") as f:
        header = next(csv.reader(f))
        n_rows = sum(1 for _ in f)
    assert header == ["time", *model.joint_names]
    assert n_rows == 2000  # one row per 1 ms physics step of the 2 s episode
    config = json.loads((out / "config.json").read_text())
    assert config["task"] == f"{task}-v1"
    assert config["versions"]["ode"]["version"] and config["model"]["sha256"] == model.sha256
    best = json.loads((out / "best.json").read_text())
    assert set(best["algorithms"]) == {"ga", "hillclimb"}
    motion = read_motion_csv(out / "motion.csv")
    assert motion.q.shape[1] == 20 and motion.link_poses.shape[1] == 21
    html = (out / "replay.html").read_text()
    assert "<script src=\"http" not in html


def test_handstand_fitness_in_best_json_is_eq_1_2_of_the_final_motion(tmp_path):
    code, out = run_cli(tmp_path, "h", "handstand", "--population", "4", "--generations", "1",
                        "--workers", "1", "--algorithm", "ga")
    assert code == 0
    best = json.loads((out / "best.json").read_text())["algorithms"]["ga"]
    motion = read_motion_csv(out / "motion.csv")
    waist = motion.points["waist"][-1, 2] * 100
    chest = motion.points["chest"][-1, 2] * 100
    ankle = 0.5 * (motion.points["right_ankle"][-1, 2] + motion.points["left_ankle"][-1, 2]) * 100
    fitness = waist + chest + ankle - (waist if waist > ankle else 0.0)
    fitness *= motion.time[-1] / 2.0 if best["fell"] else 1.0  # the survival factor of a fall
    assert fitness == pytest.approx(best["fitness"], abs=1e-9)
    assert best["metrics"]["waist_alt_cm"] == pytest.approx(waist, abs=1e-9)


@pytest.mark.parametrize("task", ["limbo-v1", "limbo"])
def test_limbo_fitness_in_best_json_is_eq_3_5_of_the_final_motion(tmp_path, task):
    code, out = run_cli(tmp_path, "l", task, "--population", "4", "--generations", "1",
                        "--workers", "1", "--algorithm", "ga")
    assert code == 0
    best = json.loads((out / "best.json").read_text())["algorithms"]["ga"]
    motion = read_motion_csv(out / "motion.csv")
    hand = 0.5 * (motion.points["right_hand"][-1] + motion.points["left_hand"][-1])
    distance = np.linalg.norm(hand - np.array([-0.15, 0.0, 0.15])) * 100
    k2 = 100.0
    if task == "limbo":  # limbo-v2's reward: k2 (1 + g) / 2, g from the lean and the highest point
        m = best["metrics"]
        g = 0.5 * (np.clip(m["trunk_lean_back_deg"] / 20, 0, 1) + np.clip((47 - m["highest_point_cm"]) / 7, 0, 1))
        assert m["limbo_progress"] == pytest.approx(g, abs=1e-12)
        k2 = 100.0 * 0.5 * (1 + g)
    expected = motion.time[-1] * 1.0 if best["fell"] else (100 - distance) + k2
    assert expected == pytest.approx(best["fitness"], abs=1e-9)


def test_same_seed_gives_identical_bytes_for_one_and_two_workers(tmp_path):
    a = run_cli(tmp_path, "w1", "limbo", "--population", "6", "--generations", "2", "--workers", "1", "--seed", "5",
                config=HELD)[1]
    b = run_cli(tmp_path, "w2", "limbo", "--population", "6", "--generations", "2", "--workers", "2", "--seed", "5",
                config=HELD)[1]
    for name in ("history.csv", "best.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    c = run_cli(tmp_path, "s6", "limbo", "--population", "6", "--generations", "2", "--workers", "1", "--seed", "6",
                config=HELD)[1]
    assert (a / "history.csv").read_bytes() != (c / "history.csv").read_bytes()


def test_a_killed_run_resumes_to_the_same_bytes_as_an_uninterrupted_one(tmp_path):
    args = ["handstand", "--population", "6", "--generations", "6", "--workers", "1", "--seed", "2"]
    whole = run_cli(tmp_path, "whole", *args, config=HELD)[1]
    cfg = tmp_path / "killed.config.json"
    cfg.write_text(json.dumps(HELD))
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "evohum.experiment", *args, "--config", str(cfg), "--out", str(out),
                             "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_history_rows(out)  # kill it once a few generations are checkpointed
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rows_at_kill = len((out / "history.csv").read_text().splitlines())
    assert 4 <= rows_at_kill < len((whole / "history.csv").read_text().splitlines()), "the run was not interrupted"
    assert main(["--resume", str(out), "--no-progress"]) == 0
    for name in ("history.csv", "best.json"):
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name


def test_a_warm_run_resumes_without_its_start_file(tmp_path, monkeypatch):
    """config.json records the start genome, so a warm run interrupted after generation
    0 resumes, with its start_from file gone, to the bytes of the uninterrupted run."""
    import evohum.run.experiment as experiment

    code, first = run_cli(tmp_path, "first", "limbo", "--algorithm", "ga", "--population", "4", "--generations", "1",
                          "--workers", "1", "--seed", "3")
    assert code == 0
    start = tmp_path / "start.json"
    shutil.copy(first / "best.json", start)
    warm_config = {**TINY, "run": {"start_from": str(start)}}
    args = ["limbo", "--algorithm", "ga", "--population", "4", "--generations", "3", "--workers", "1", "--seed", "9"]
    whole = run_cli(tmp_path, "whole", *args, config=warm_config)[1]
    recorded = json.loads((whole / "config.json").read_text())["start"]
    stored = json.loads(start.read_text())
    assert recorded["genome"] == genome_from_best(stored["algorithms"]["ga"], stored["episode"]["groups"]).tolist()

    calls = {"n": 0}
    evaluate = experiment.Evaluator.__call__

    def interrupted_after_two_generations(self, genomes, **kwargs):
        calls["n"] += 1
        if calls["n"] > 2:
            raise KeyboardInterrupt
        return evaluate(self, genomes, **kwargs)

    monkeypatch.setattr(experiment.Evaluator, "__call__", interrupted_after_two_generations)
    code, cut = run_cli(tmp_path, "cut", *args, config=warm_config)
    assert code == 130 and len((cut / "history.csv").read_text().splitlines()) == 3  # header, generations 0 and 1
    monkeypatch.setattr(experiment.Evaluator, "__call__", evaluate)
    start.unlink()
    assert main(["--resume", str(cut), "--no-progress"]) == 0
    for name in ("history.csv", "best.json"):
        assert (cut / name).read_bytes() == (whole / name).read_bytes(), name
    # A new run still needs the file: the record only stands in for it on resume.
    assert run_cli(tmp_path, "again", *args, config=warm_config)[0] == 2


def test_resume_refuses_another_configuration_or_task_version(tmp_path, capsys):
    code, out = run_cli(tmp_path, "r", "limbo", "--population", "4", "--generations", "1", "--workers", "1")
    assert code == 0
    assert main(["--resume", str(out), "--population", "8", "--no-progress"]) == 2
    assert "was made with 4" in capsys.readouterr().err
    checkpoint = json.loads((out / "checkpoint.json").read_text())
    checkpoint["fingerprint"]["config_sha256"] = "0" * 64
    (out / "checkpoint.json").write_text(json.dumps(checkpoint))
    assert main(["--resume", str(out), "--no-progress"]) == 2
    assert "configuration differs" in capsys.readouterr().err
    checkpoint["fingerprint"]["task"] = "limbo-v0"
    (out / "checkpoint.json").write_text(json.dumps(checkpoint))
    assert main(["--resume", str(out), "--no-progress"]) == 2
    assert "limbo-v0" in capsys.readouterr().err


def test_a_finished_run_directory_is_not_overwritten(tmp_path, capsys):
    code, out = run_cli(tmp_path, "x", "limbo", "--population", "4", "--generations", "0", "--workers", "1")
    assert code == 0
    code, _ = run_cli(tmp_path, "x", "limbo", "--population", "4", "--generations", "0", "--workers", "1")
    assert code == 2 and "already holds a run" in capsys.readouterr().err


@pytest.mark.parametrize(
    "config, message",
    [
        ({"ga": {"poplation": 10}}, "unknown key 'poplation' in ga options; did you mean 'population'?"),
        ({"gaa": {}}, "unknown section 'gaa' in the configuration; did you mean 'ga'?"),
        ({"task": {"durration": 3.0}}, "did you mean 'duration'?"),
        ({"ga": {"p_mut": 2.0}}, "p_mut"),
        ({"task": {"k2": 1.0}}, "k2"),
    ],
)
def test_bad_configurations_are_rejected_with_a_suggestion(tmp_path, capsys, config, message):
    code, _ = run_cli(tmp_path, "bad", "limbo", "--workers", "1", config=config)
    assert code == 2
    assert message in capsys.readouterr().err


def test_unknown_task_suggests_the_close_one(tmp_path, capsys):
    code, _ = run_cli(tmp_path, "bad", "handstnd", "--workers", "1")
    assert code == 2 and "did you mean 'handstand'" in capsys.readouterr().err


def test_replay_reproduces_the_stored_fitness(tmp_path):
    code, out = run_cli(tmp_path, "rp", "limbo", "--population", "4", "--generations", "1", "--workers", "1")
    assert code == 0
    from evohum.run.replay import replay

    report = replay(out / "best.json", tmp_path / "replayed", progress=False)
    best = json.loads((out / "best.json").read_text())
    for name, r in report.items():
        assert r["fitness"] == best["algorithms"][name]["fitness"]
    assert (tmp_path / "replayed" / "trajectory.csv").read_bytes() == (out / "trajectory.csv").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("task", ["handstand-v2", "limbo-v2"])
def test_paper_scale_run(tmp_path, task):
    """The paper's Table 3 settings, GA and hill climbing, seed 0 (an hour or more on 2
    cores): the GA's best is the behaviour, held (study C's seed 0 on the v2 tasks,
    docs/research/results.md; on v3's motors the GA finds no handstand at this budget)."""
    out = tmp_path / task
    assert main([task, "--out", str(out), "--no-progress"]) == 0
    best = json.loads((out / "best.json").read_text())["algorithms"]
    ga = best["ga"]["metrics"]
    assert not best["ga"]["fell"] and not ga["unstable"] and not ga["jumped"]
    if task.startswith("handstand"):
        assert ga["handstand"] and ga["ankle_alt_cm"] > ga["waist_alt_cm"]
    else:  # stable, leaning back (the bar itself is study C's to measure over seeds)
        assert ga["trunk_lean_back_deg"] >= 20 and ga["limbo_progress"] > 0.9


def test_the_end_of_run_summary_names_each_verdict_and_a_jump(capsys):
    from evohum.cli.run import print_summary

    print_summary({"task": "handstand-v2", "out": "runs/x", "files": ["best.json"], "algorithms": {
        "ga": {"best_fitness": 83.0, "fell": False, "evaluations": 5100, "wall_seconds": 1.0,
               "verdicts": {"handstand": True}},
        "hillclimb": {"best_fitness": 81.85, "fell": False, "evaluations": 5100, "wall_seconds": 1.0,
                      "verdicts": {"handstand": False, "jumped": 0.684}}}})
    out = capsys.readouterr().out
    assert "83.000 (stable; handstand: yes)" in out
    assert "81.850 (stable; handstand: no; jumped: 0.68 s in the air, so no success)" in out


def test_start_from_warm_starts_the_ga_from_another_runs_best(tmp_path, capsys):
    """``run.start_from``: the GA's generation 0 holds the stored best, so the warm run's
    generation-0 best is at least the start's fitness; config.json names the file and
    its hash, and a changed file refuses --resume. Hill climbing, a missing file and a
    genome of other joint groups are clear errors."""
    code, first = run_cli(tmp_path, "first", "limbo", "--algorithm", "ga", "--population", "4", "--generations", "1",
                          "--workers", "1", "--seed", "3")
    assert code == 0
    start = json.loads((first / "best.json").read_text())["algorithms"]["ga"]
    warm_config = {**TINY, "run": {"start_from": str(first / "best.json")}}
    code, warm = run_cli(tmp_path, "warm", "limbo", "--algorithm", "ga", "--population", "4", "--generations", "1",
                         "--workers", "1", "--seed", "9", config=warm_config)
    assert code == 0
    rows = list(csv.DictReader(io.StringIO((warm / "history.csv").read_text())))
    assert float(rows[0]["best_fitness"]) >= start["fitness"]  # the start is among them (a mutant may beat it)
    recorded = json.loads((warm / "config.json").read_text())
    assert recorded["start"]["path"] == str(first / "best.json") and recorded["start"]["fitness"] == start["fitness"]
    assert recorded["config"]["run"]["start_from"] == str(first / "best.json")
    plain = json.loads((first / "config.json").read_text())["config"]["run"]
    assert "start_from" not in plain and "start_algorithm" not in plain  # omitted at the default
    best = json.loads((first / "best.json").read_text())
    best["algorithms"]["ga"]["fitness"] += 1.0
    (first / "best.json").write_text(json.dumps(best))
    assert main(["--resume", str(warm), "--no-progress"]) == 2
    assert "start_from file" in capsys.readouterr().err

    assert run_cli(tmp_path, "hc", "limbo", "--algorithm", "both", "--population", "4", "--generations", "1",
                   "--workers", "1", config=warm_config)[0] == 2
    assert "seeds the GA" in capsys.readouterr().err
    missing = {**TINY, "run": {"start_from": str(tmp_path / "nope.json")}}
    assert run_cli(tmp_path, "m", "limbo", "--algorithm", "ga", "--population", "4", "--generations", "1",
                   "--workers", "1", config=missing)[0] == 2
    assert "does not exist" in capsys.readouterr().err
    assert run_cli(tmp_path, "h", "handstand", "--algorithm", "ga", "--population", "4", "--generations", "1",
                   "--workers", "1", config=warm_config)[0] == 2
    assert "joint groups" in capsys.readouterr().err


def test_a_config_file_that_is_not_json_names_the_file_and_the_place(tmp_path, capsys):
    bad = tmp_path / "broken.json"
    bad.write_text('{"ga": {"population": 4,}}')
    assert main(["limbo", "--config", str(bad), "--out", str(tmp_path / "r"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {bad}: not valid JSON") and "line 1, column 25" in err
    assert len(err.splitlines()) == 1 and not (tmp_path / "r").exists()
    (tmp_path / "list.json").write_text("[1, 2]")
    assert main(["limbo", "--config", str(tmp_path / "list.json"), "--no-progress"]) == 2
    assert "list.json: a configuration file holds a JSON object" in capsys.readouterr().err
    assert main(["limbo", "--config", str(tmp_path / "missing.json"), "--no-progress"]) == 2
    assert "missing.json: no such configuration file" in capsys.readouterr().err


@pytest.mark.parametrize("errno_name", ["ENOSPC", "EROFS"])
def test_a_full_disk_stops_a_run_with_one_line_and_the_run_resumes_to_the_same_bytes(tmp_path, monkeypatch, capsys,
                                                                                      errno_name):
    """A write that fails for want of space (or a read-only directory) after generation 1
    ends the run with one line naming the file and the way on; the checkpoint written
    before it is intact, and --resume gives the bytes of an uninterrupted run."""
    import errno

    import evohum.run.experiment as experiment

    args = ["limbo", "--algorithm", "ga", "--population", "4", "--generations", "3", "--workers", "1", "--seed", "4"]
    whole = run_cli(tmp_path, "whole", *args, config=HELD)[1]
    write_history = experiment.write_history
    calls = {"n": 0}

    def disk_fills(path, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:  # generation 2's history, after generation 1's checkpoint
            raise OSError(getattr(errno, errno_name), os.strerror(getattr(errno, errno_name)), str(path))
        return write_history(path, *a, **k)

    monkeypatch.setattr(experiment, "write_history", disk_fills)
    code, cut = run_cli(tmp_path, "cut", *args, config=HELD)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1, err
    assert err[0].startswith(f"error: could not write {cut / 'history.csv'}: ")
    assert f"--resume {cut}" in err[0]
    json.loads((cut / "checkpoint.json").read_text())  # intact
    monkeypatch.setattr(experiment, "write_history", write_history)
    assert main(["--resume", str(cut), "--no-progress"]) == 0
    for name in ("history.csv", "best.json"):
        assert (cut / name).read_bytes() == (whole / name).read_bytes(), name


def test_an_unfinished_run_directory_replays_its_best_so_far_and_is_left_as_it_was(tmp_path, capsys):
    from evohum.cli.replay import main as replay_main

    args = ["handstand", "--population", "6", "--generations", "8", "--workers", "1", "--seed", "4"]
    cfg = tmp_path / "c.json"
    cfg.write_text(json.dumps(HELD))
    out = tmp_path / "unfinished"
    proc = subprocess.Popen([sys.executable, "-m", "evohum.experiment", *args, "--config", str(cfg), "--out", str(out),
                             "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_history_rows(out)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "best.json").exists()
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    checkpoint = json.loads((out / "checkpoint.json").read_text())
    ga = checkpoint["tracks"]["ga"]
    capsys.readouterr()
    assert replay_main([str(out), "--out", str(tmp_path / "r"), "--algorithm", "ga"]) == 0
    said = capsys.readouterr().out
    assert f"{out} is unfinished (ga {ga['evaluations']}/54 evaluations, hillclimb not started)" in said
    assert " = stored" in said  # the checkpoint's best, re-simulated to its stored fitness
    so_far = json.loads((tmp_path / "r" / "best-so-far.json").read_text())
    assert list(so_far["algorithms"]["ga"]["genome"].values()) == ga["best"]["genome"]  # by group, in order
    assert so_far["algorithms"]["ga"]["fitness"] == ga["best"]["fitness"]
    assert (tmp_path / "r" / "filmstrip.png").exists()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing written there
    # the killed run left its lock free; a run being written says who writes it
    from evohum.fileio import directory_lock

    with directory_lock(out):
        assert replay_main([str(out), "--out", str(tmp_path / "r1"), "--algorithm", "ga"]) == 0
    assert f"{out} is running now (pid {os.getpid()} " in capsys.readouterr().out
    # finished, the directory replays its best.json
    assert main(["--resume", str(out), "--no-progress"]) == 0
    assert replay_main([str(out), "--out", str(tmp_path / "r2")]) == 0
    assert "is unfinished" not in capsys.readouterr().out and not (tmp_path / "r2" / "best-so-far.json").exists()
    # a directory with no run in it, and a study's, which names one of its runs
    (tmp_path / "empty").mkdir()
    assert replay_main([str(tmp_path / "empty")]) == 2
    assert "neither best.json nor checkpoint.json" in capsys.readouterr().err
    study = tmp_path / "study"
    (study / "runs" / "v" / "handstand-v3-seed0").mkdir(parents=True)
    (study / "runs" / "v" / "handstand-v3-seed0" / "config.json").write_text("{}")
    (study / "study.json").write_text("{}")
    assert replay_main([str(study)]) == 2
    assert f"is a study of 1 runs: replay one of them, e.g. {study / 'runs' / 'v' / 'handstand-v3-seed0'}" \
        in capsys.readouterr().err
