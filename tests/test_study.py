"""The multi-seed study tool on a tiny grid (handstand-v1, 2 seeds, population 4, one
generation, 2 s episodes, a physics variant and the default): its outputs, resuming a
study with finished, interrupted and unstarted runs to the same results, Ctrl-C, and
the errors for bad specs."""

import csv
import re
from concurrent.futures import ThreadPoolExecutor
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from evohum.analysis.stats import paired_comparison, wilson_interval
from evohum.analysis.study import StudySpec, load_spec, parse_seeds, plan_study, run_study
from evohum.cli.study import main

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_study")

SPEC = """\
name = "tiny"
description = "A tiny grid for the tests."
tasks = ["handstand-v1"]
algorithms = "both"
seeds = "0-1"
population = 4
generations = 1

[base.task]
duration = 2.0

[base.ga]
chromosome_length = 6

[base.hillclimb]
batch_size = 2

[variants.default]

[variants.iter10.physics]
iterations = 10
"""
RUNS = ["runs/default/handstand-v1-seed0", "runs/default/handstand-v1-seed1",
        "runs/iter10/handstand-v1-seed0", "runs/iter10/handstand-v1-seed1"]
OUTPUTS = ["study.json", "study.csv", "summary.json", "summary.md", "fig5-default-handstand-v1.png",
           "fig5-iter10-handstand-v1.png"]


def write_spec(directory: Path, text: str = SPEC, name: str = "tiny.toml") -> Path:
    path = directory / name
    path.write_text(text)
    return path


def without_wall_seconds(text: str) -> list[list[str]]:
    rows = list(csv.reader(io.StringIO(text)))
    col = rows[0].index("wall_seconds")
    return [r[:col] + r[col + 1:] for r in rows]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """One uninterrupted study of the tiny grid, on 2 processes."""
    root = tmp_path_factory.mktemp("study")
    spec = write_spec(root)
    out = root / "a"
    assert main([str(spec), "--out", str(out), "--jobs", "2", "--no-progress"]) == 0
    return spec, out


def test_a_study_writes_its_outputs_and_ordinary_run_directories(study):
    spec, out = study
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    for png in OUTPUTS[-2:]:
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for rel in RUNS:
        for name in ("config.json", "history.csv", "best.json", "checkpoint.json"):
            assert (out / rel / name).exists(), (rel, name)
        config = json.loads((out / rel / "config.json").read_text())
        assert config["workers"] == 1 and config["config"]["run"]["algorithm"] == "both"
    assert json.loads((out / RUNS[2] / "config.json").read_text())["config"]["physics"]["iterations"] == 10
    assert json.loads((out / RUNS[0] / "config.json").read_text())["config"]["physics"]["iterations"] != 10
    assert json.loads((out / RUNS[1] / "config.json").read_text())["config"]["run"]["seed"] == 1

    rows = list(csv.DictReader(io.StringIO((out / "study.csv").read_text())))
    assert list(rows[0]) == ["variant", "task", "algorithm", "seed", "best_fitness", "fell", "handstand",
                             "evaluations", "fall_rate", "wall_seconds", "run_dir"]
    assert [(r["variant"], r["seed"], r["algorithm"]) for r in rows] == [
        (v, s, a) for v in ("default", "iter10") for s in ("0", "1") for a in ("ga", "hillclimb")]
    for r in rows:
        best = json.loads((out / r["run_dir"] / "best.json").read_text())["algorithms"][r["algorithm"]]
        assert float(r["best_fitness"]) == best["fitness"]  # written to read back to the same bits
        assert r["fell"] == str(int(best["fell"])) and r["handstand"] == str(int(best["metrics"]["handstand"]))
        assert r["task"] == "handstand-v1" and r["evaluations"] == "8"
        history = list(csv.DictReader(io.StringIO((out / r["run_dir"] / "history.csv").read_text())))
        mine = [h for h in history if h["algorithm"] == r["algorithm"]]
        assert float(r["fall_rate"]) == pytest.approx(np.mean([float(h["fall_rate"]) for h in mine]))
        assert float(r["wall_seconds"]) > 0


def test_summary_holds_the_intervals_and_paired_comparisons(study):
    spec, out = study
    summary = json.loads((out / "summary.json").read_text())
    assert summary["spec"]["seeds"] == [0, 1] and summary["spec"]["tasks"] == ["handstand-v1"]
    assert summary["runs"] == {"planned": 4, "finished": 4, "failed": [], "missing": []}
    rows = list(csv.DictReader(io.StringIO((out / "study.csv").read_text())))
    md = (out / "summary.md").read_text()
    assert [(g["variant"], g["task"]) for g in summary["groups"]] == [("default", "handstand-v1"), ("iter10", "handstand-v1")]
    for g in summary["groups"]:
        mine = [r for r in rows if r["variant"] == g["variant"]]
        fitness = {a: [float(r["best_fitness"]) for r in mine if r["algorithm"] == a] for a in ("ga", "hillclimb")}
        for alg in ("ga", "hillclimb"):
            s = g["algorithms"][alg]
            assert s["best_fitness"]["median"] == pytest.approx(np.median(fitness[alg]))
            k = sum(int(r["handstand"]) for r in mine if r["algorithm"] == alg)
            assert s["success"]["handstand"]["k"] == k and s["success"]["handstand"]["n"] == 2
            assert s["success"]["handstand"]["wilson95"] == pytest.approx(list(wilson_interval(k, 2)))
        expected = paired_comparison(fitness["ga"], fitness["hillclimb"])
        got = g["paired"]["best_fitness"]
        assert got["effect"] == pytest.approx(expected.effect) and got["p_value"] == pytest.approx(expected.p_value)
        assert got["ci"] == pytest.approx(list(expected.ci)) and got["n"] == 2
        assert got["test"].startswith("Wilcoxon signed-rank")
        assert g["paired"]["success"]["handstand"]["test"] == "exact sign test"
        assert "mean_fall_rate" in g["paired"]
        assert f"![Fig. 5 of {g['variant']} / handstand-v1](fig5-{g['variant']}-handstand-v1.png)" in md
    for text in ("# Study: tiny", "## Overview", "## default / handstand-v1", "## iter10 / handstand-v1",
                 "best fitness, median [IQR]", "95 % Wilson", "Wilcoxon signed-rank (exact)", "## Spec"):
        assert text in md, text


def test_resume_after_a_lost_best_json_gives_the_same_bytes(study, tmp_path):
    spec, a = study
    b = tmp_path / "b"
    shutil.copytree(a, b)
    for name in OUTPUTS[1:]:
        (b / name).unlink()
    (b / RUNS[3] / "best.json").unlink()  # e.g. killed while writing its results
    # through the executor seam: any concurrent.futures executor (one thread: one world at a time)
    with ThreadPoolExecutor(max_workers=1) as executor:
        result = run_study(load_spec(spec), b, resume=True, progress=False, executor=executor)
    assert result["ran"] == 1 and result["finished"] == 4 and not result["failures"]
    for name in OUTPUTS[1:] + [f"{RUNS[3]}/best.json"]:
        assert (b / name).read_bytes() == (a / name).read_bytes(), name


def test_a_failed_run_is_reported_and_the_others_are_summarised(study, tmp_path, capsys):
    spec, a = study
    b = tmp_path / "b"
    shutil.copytree(a, b)
    broken = b / RUNS[1]
    (broken / "best.json").unlink()
    checkpoint = json.loads((broken / "checkpoint.json").read_text())
    checkpoint["format"] = 99
    (broken / "checkpoint.json").write_text(json.dumps(checkpoint))
    assert main(["--resume", str(b), "--no-progress", "--jobs", "1"]) == 1
    assert f"failed: {RUNS[1]}: ValueError" in capsys.readouterr().err
    summary = json.loads((b / "summary.json").read_text())
    assert summary["runs"] == {"planned": 4, "finished": 3, "failed": [RUNS[1]], "missing": []}
    assert summary["groups"][0]["algorithms"]["ga"]["best_fitness"]["n"] == 1
    assert summary["groups"][1]["algorithms"]["ga"]["best_fitness"]["n"] == 2
    assert len((b / "study.csv").read_text().splitlines()) == 1 + 6
    assert f"failed: {RUNS[1]}" in (b / "summary.md").read_text()


def interrupt_mid_run(job):
    """Run ``job`` in this process and stop it as Ctrl-C would, once the initial
    population of the GA is checkpointed."""
    exp = job.experiment()
    save, calls = exp.save_checkpoint, []

    def save_then_stop():
        save()
        calls.append(1)
        if len(calls) == 2:  # the run's first checkpoint, then the GA's generation 0
            raise KeyboardInterrupt

    exp.save_checkpoint = save_then_stop
    with pytest.raises(KeyboardInterrupt):
        exp.run(progress=False)


def test_a_study_with_finished_interrupted_and_unstarted_runs_resumes_to_the_same_results(study, tmp_path, capsys):
    spec, a = study
    c = tmp_path / "c"
    assert main([str(spec), "--out", str(c), "--seeds", "0", "--jobs", "1", "--no-progress"]) == 0
    planned = {r.rel_dir: r for r in plan_study(load_spec(spec), c)}
    assert {k: r.status for k, r in planned.items()} == dict.fromkeys(RUNS, "finished") | {
        RUNS[1]: "new", RUNS[3]: "new"}
    interrupt_mid_run(planned[RUNS[1]].job)
    tracks = json.loads((c / RUNS[1] / "checkpoint.json").read_text())["tracks"]
    assert tracks["ga"]["evaluations"] == 4 and not tracks["ga"]["done"]  # one GA generation of two
    assert tracks["hillclimb"]["evaluations"] == 0 and not (c / RUNS[1] / "best.json").exists()
    capsys.readouterr()
    assert main(["--resume", str(c), "--seeds", "0-1", "--dry-run"]) == 0
    grid = capsys.readouterr().out
    assert "interrupted" in grid and " new " in grid and "finished" in grid
    line = next(x for x in grid.splitlines() if RUNS[1] in x)
    # The interrupted run's progress, from its checkpoint: one GA generation of two.
    assert "ga 4/" in line and "hillclimb 0/" in line and " best " in line
    assert main(["--resume", str(c), "--seeds", "0-1", "--jobs", "2", "--no-progress"]) == 0
    assert without_wall_seconds((c / "study.csv").read_text()) == without_wall_seconds((a / "study.csv").read_text())
    for name in ("summary.json", "summary.md", *OUTPUTS[-2:], *(f"{r}/history.csv" for r in RUNS),
                 *(f"{r}/best.json" for r in RUNS)):
        assert (c / name).read_bytes() == (a / name).read_bytes(), name


def test_ctrl_c_stops_the_study_and_resume_finishes_it(tmp_path):
    spec = write_spec(tmp_path, SPEC.replace("generations = 1", "generations = 6").replace(
        "\n[variants.default]\n\n[variants.iter10.physics]\niterations = 10\n", ""))
    out = tmp_path / "k"
    # As from a terminal: SIGINT not ignored (a test run started in the background by a
    # shell without job control inherits it ignored, and Python then keeps it so).
    proc = subprocess.Popen([sys.executable, "-m", "evohum.study", str(spec), "--out", str(out), "--jobs", "2",
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    histories = [out / "runs/default/handstand-v1-seed0/history.csv", out / "runs/default/handstand-v1-seed1/history.csv"]
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:  # Ctrl-C once a run has a few generations
        if any(h.exists() and len(h.read_text().splitlines()) >= 3 for h in histories):
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the study ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)  # as the terminal does: the study and its workers
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert f"--resume {out}" in err and "Traceback" not in err
    assert not (out / "study.csv").exists() or len((out / "study.csv").read_text().splitlines()) < 5
    assert not all((h.parent / "best.json").exists() for h in histories), "no run was interrupted"
    assert main(["--resume", str(out), "--no-progress"]) == 0
    rows = list(csv.DictReader(io.StringIO((out / "study.csv").read_text())))
    assert len(rows) == 4 and all(r["evaluations"] == "28" for r in rows)


@pytest.mark.parametrize("change, message", [
    ({"seed": [0]}, "unknown key 'seed' in the study spec; did you mean 'seeds'?"),
    ({"variants": {"v": {"physic": {"iterations": 3}}}}, "unknown section 'physic' in variant 'v'; did you mean 'physics'?"),
    ({"variants": {"v": {"physics": {"iteratons": 3}}}}, "variant 'v', task handstand-v1: unknown key 'iteratons' in physics options; did you mean 'iterations'?"),
    ({"variants": {"ok": {}, "bad": {"ga": {"p_mut": 2.0}}}}, "variant 'bad', task handstand-v1: ga option 'p_mut' should be in [0, 1]"),
    ({"variants": {"v": {"run": {"seed": 3}}}}, "a study sets 'seeds' at the top of the spec"),
    ({"variants": {"v": {"ga": {"population": 8}}}}, "set the budget with 'population' and 'generations'"),
    ({"variants": {"a/b": {}}}, "variant name 'a/b'"),
    ({"tasks": ["handstnd"]}, "did you mean 'handstand'?"),
    ({"algorithms": "gaa"}, "unknown algorithm 'gaa'"),
    ({"seeds": "0-x"}, "expected numbers and ranges"),
    ({"seeds": [1, 1]}, "seeds lists 1 more than once"),
    ({"base": {"task": {"duration": 2.1}}}, "duration"),
])
def test_bad_specs_fail_before_any_run_starts(tmp_path, capsys, change, message):
    data = {"tasks": ["handstand-v1"], "seeds": [0], "population": 4, "generations": 0,
            "base": {"task": {"duration": 2.0}, "ga": {"chromosome_length": 6}}, **change}
    spec = tmp_path / "bad.json"
    spec.write_text(json.dumps(data))
    out = tmp_path / "bad"
    assert main([str(spec), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert not (out / "runs").exists()


def test_dry_run_counts_a_robust_runs_perturbed_episodes(tmp_path, capsys):
    """With ``robust = K`` an evaluation costs up to K + 1 episodes (the nominal world and
    K perturbed ones): a GA run of 4 x 2 evaluations with K = 2 is 24 episodes."""
    spec = write_spec(tmp_path, """\
tasks = ["limbo-v2"]
algorithms = ["ga"]
seeds = "0"
population = 4
generations = 1

[variants.plain]

[variants.robust2]
task = {robust = 2}
""")
    assert main([str(spec), "--out", str(tmp_path / "dry"), "--dry-run"]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()
            if line.strip().startswith(("plain ", "robust2 "))}
    assert rows["plain"][4] == "8" and rows["robust2"][4] == "24"


def test_dry_run_prints_the_grid_and_writes_nothing(tmp_path, capsys):
    spec = write_spec(tmp_path)
    out = tmp_path / "dry"
    assert main([str(spec), "--out", str(out), "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "2 variant(s), 1 task(s), 2 seed(s): 4 runs" in text
    assert "iter10: physics.iterations = 10" in text and "default: (the base configuration)" in text
    for rel in RUNS:
        assert rel in text
    assert not out.exists()


def test_resume_and_restart_guard_rails(study, tmp_path, capsys):
    spec, a = study
    assert main([str(spec), "--out", str(a), "--no-progress"]) == 2
    assert f"already holds a study; continue it with --resume {a}" in capsys.readouterr().err
    other = write_spec(tmp_path, SPEC.replace("population = 4", "population = 6"), "other.toml")
    assert main([str(other), "--resume", str(a), "--no-progress"]) == 2
    assert "differs from the spec" in capsys.readouterr().err
    assert main(["--resume", str(tmp_path / "nothing"), "--no-progress"]) == 2
    assert "no study.json" in capsys.readouterr().err
    # a run directory of another configuration is refused, not overwritten
    d = tmp_path / "d"
    shutil.copytree(a / RUNS[0], d / RUNS[2])
    assert main([str(spec), "--out", str(d), "--no-progress"]) == 2
    assert "holds a run of another configuration" in capsys.readouterr().err


def test_spec_parsing_details(tmp_path):
    assert parse_seeds("0-2, 5,7-8") == (0, 1, 2, 5, 7, 8)
    spec = load_spec(write_spec(tmp_path))
    assert spec.seeds == (0, 1) and spec.algorithms == ("ga", "hillclimb") and spec.algorithm == "both"
    assert list(spec.variants) == ["default", "iter10"]
    merged = spec.variant_config("iter10")
    assert merged == {"task": {"duration": 2.0}, "ga": {"chromosome_length": 6}, "hillclimb": {"batch_size": 2},
                      "physics": {"iterations": 10}}
    assert StudySpec.from_dict(spec.to_dict()) == spec
    assert spec.with_seeds("3-4").seeds == (3, 4)
    only = StudySpec.from_dict({"tasks": ["handstand-v1", "limbo-v1"], "seeds": [0], "algorithms": ["hillclimb"],
                                "variants": {"all": {}, "bar": {"tasks": ["limbo-v1"], "task": {"bar_height": 0.35}}}})
    assert only.variant_tasks("bar") == ("limbo-v1",) and only.variant_tasks("all") == ("handstand-v1", "limbo-v1")
    assert only.algorithm == "hillclimb"
    task_file = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "reach_up.py"
    spec_here = tmp_path / "s"
    spec_here.mkdir()
    shutil.copy(task_file, spec_here / "reach_up.py")
    local = StudySpec.from_dict({"tasks": ["reach_up.py"], "seeds": [0]}, base_dir=spec_here)
    assert local.tasks == (str((spec_here / "reach_up.py").resolve()),)
    with pytest.raises(FileNotFoundError):
        StudySpec.from_dict({"tasks": ["nowhere.py"], "seeds": [0]}, base_dir=spec_here)


def test_the_spec_in_docs_is_valid_and_is_the_shipped_studies_servo_toml(tmp_path, capsys):
    root = Path(__file__).resolve().parents[1]
    block = re.search(r"```toml\n(.*?)```", (root / "docs" / "study.md").read_text(), re.S).group(1)
    assert (root / "studies" / "servo.toml").read_text() == block  # the doc's commands run it
    spec = write_spec(tmp_path, block, "servo.toml")
    assert main([str(spec), "--out", str(tmp_path / "servo"), "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "3 variant(s), 2 task(s), 6 seed(s): 30 runs" in text and "only for limbo-v1" in text


def test_docstring_examples():
    import doctest

    import evohum.analysis.study.spec

    result = doctest.testmod(evohum.analysis.study.spec, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[1] / "studies").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_every_shipped_study_spec_checks(path, tmp_path, capsys, monkeypatch):
    # --dry-run checks every variant's configuration, as a study would before its first run.
    spec = load_spec(path)
    start = spec.base.get("run", {}).get("start_from")
    if start:  # a warm-started study: give it the start files it names (the shipped examples)
        examples = Path(__file__).resolve().parents[1] / "examples"
        monkeypatch.chdir(tmp_path)
        for task in spec.tasks:
            for seed in spec.seeds:
                target = tmp_path / start.format(task=task, seed=seed)
                target.parent.mkdir(parents=True, exist_ok=True)
                # a task's GA example, or one of its variants' (handstand-v3 ships x1.5's)
                example = examples / f"{task}-ga.json"
                if not example.exists():
                    example = sorted(examples.glob(f"{task}-*ga.json"))[0]
                shutil.copy(example, target)
                algorithm = spec.base["run"].get("start_algorithm")
                if algorithm:  # a start from another algorithm's best: the example's genome under its name
                    best = json.loads(target.read_text())
                    best["algorithms"] = {algorithm: next(iter(best["algorithms"].values()))}
                    target.write_text(json.dumps(best))
    assert main([str(path), "--out", str(tmp_path / path.stem), "--dry-run"]) == 0
    assert "run(s) to do" in capsys.readouterr().out


def test_start_from_may_name_the_task_and_seed_of_each_cell(tmp_path, capsys):
    """A warm-started study: ``run.start_from`` is filled in per cell ({task}, {seed});
    a placeholder other than those, or a missing start file, fails before any run."""
    from evohum.analysis.study import cell_config

    config = {"task": {"robust": 3}, "run": {"start_from": "runs/c-{task}/runs/v2/{task}-seed{seed}/best.json"}}
    cell = cell_config(config, "limbo-v2", 4)
    assert cell["run"]["start_from"] == "runs/c-limbo-v2/runs/v2/limbo-v2-seed4/best.json"
    assert config["run"]["start_from"].endswith("{seed}/best.json") and cell["task"] == {"robust": 3}
    assert cell_config({"task": {}}, "limbo-v2", 4) == {"task": {}}
    with pytest.raises(ValueError, match=r"only \{task\} and \{seed\}"):
        cell_config({"run": {"start_from": "runs/{variant}/best.json"}}, "limbo-v2", 4)
    spec = tmp_path / "warm.toml"
    spec.write_text('name = "warm"\ntasks = ["limbo-v2"]\nalgorithms = ["ga"]\nseeds = "0-1"\npopulation = 4\n'
                    'generations = 1\n[base.run]\nstart_from = "' + str(tmp_path) + '/none-seed{seed}.json"\n'
                    '[variants.a]\n')
    assert main([str(spec), "--out", str(tmp_path / "warm"), "--dry-run"]) == 2
    assert "none-seed0.json does not exist" in capsys.readouterr().err


def test_a_study_continued_from_its_records_gives_the_same_results(study, tmp_path, capsys):
    """--copy-records keeps study.json, study.csv and each finished run's config, best
    and history (no checkpoint, no run under way); a study directory restored from them keeps those
    runs and runs the rest to the bytes of the uninterrupted study."""
    spec, a = study
    c = tmp_path / "c"
    assert main([str(spec), "--out", str(c), "--seeds", "0", "--jobs", "1", "--no-progress"]) == 0
    planned = {r.rel_dir: r for r in plan_study(load_spec(spec), c)}
    interrupt_mid_run(planned[RUNS[1]].job)
    records = tmp_path / "records"
    capsys.readouterr()
    assert main(["--copy-records", str(c), str(records)]) == 0
    assert "records of 2 finished runs" in capsys.readouterr().out  # seed 1 is not in c's spec yet
    kept = sorted(str(p.relative_to(records)) for p in records.rglob("*") if p.is_file())
    assert kept == sorted(["study.json", "study.csv", *(f"{r.removeprefix('runs/')}/{f}" for r in (RUNS[0], RUNS[2])
                                           for f in ("config.json", "best.json", "history.csv"))])
    d = tmp_path / "d"
    assert main(["--restore-records", str(records), str(d)]) == 0
    assert "restored 2 finished runs" in capsys.readouterr().out
    statuses = {r.rel_dir: r.status for r in plan_study(load_spec(spec).with_seeds("0-1"), d)}
    assert statuses == {RUNS[0]: "finished", RUNS[1]: "new", RUNS[2]: "finished", RUNS[3]: "new"}
    assert main(["--resume", str(d), "--seeds", "0-1", "--jobs", "2", "--no-progress"]) == 0
    assert without_wall_seconds((d / "study.csv").read_text()) == without_wall_seconds((a / "study.csv").read_text())
    for name in ("summary.json", *(f"{r}/history.csv" for r in RUNS), *(f"{r}/best.json" for r in RUNS)):
        assert (d / name).read_bytes() == (a / name).read_bytes(), name
    # the records brought up to date from the finished study, and restored into it again: nothing to do
    assert main(["--copy-records", str(d), str(records)]) == 2  # d's spec now has seeds 0-1: another study
    assert "holds another study" in capsys.readouterr().err
    assert main(["--copy-records", str(d), str(tmp_path / "records2")]) == 0
    assert main(["--restore-records", str(tmp_path / "records2"), str(d)]) == 0
    assert "(4 were there already)" in capsys.readouterr().out
    # refused: the study itself, a folder of something else, no study, records given as a study
    assert main(["--copy-records", str(c), str(c)]) == 2
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    assert main(["--copy-records", str(c), str(tmp_path / "other")]) == 2
    assert "not empty and holds no study" in capsys.readouterr().err
    assert main(["--copy-records", str(tmp_path / "nowhere"), str(tmp_path / "x")]) == 2
    assert main(["--restore-records", str(c), str(tmp_path / "x")]) == 2
    assert "is a study directory, not records" in capsys.readouterr().err
    assert main(["--copy-records", str(c), str(tmp_path / "x"), "--dry-run"]) == 2
    (records / "default" / "handstand-v1-seed0" / "history.csv").unlink()
    assert main(["--restore-records", str(records), str(tmp_path / "e")]) == 2
    assert "lack history.csv" in capsys.readouterr().err


def test_the_records_of_a_running_study_are_its_finished_runs(study, tmp_path):
    """A running study's records can be taken: its finished runs' files no longer change."""
    from evohum.analysis.study.records import copy_records
    from evohum.fileio import directory_lock

    _, a = study
    with directory_lock(a, "study"):
        got = copy_records(a, tmp_path / "r")
    assert got["finished"] == 4 and got["interrupted"] == 0
    assert (tmp_path / "r" / RUNS[3].removeprefix("runs/") / "best.json").read_bytes() == (a / RUNS[3] / "best.json").read_bytes()


def test_the_records_of_a_study_given_by_a_relative_path(study, tmp_path, monkeypatch):
    from evohum.analysis.study.records import copy_records

    _, a = study
    monkeypatch.chdir(a.parent)
    got = copy_records(a.name, tmp_path / "r")
    assert got["finished"] == 4
    assert (tmp_path / "r" / RUNS[3].removeprefix("runs/") / "best.json").read_bytes() == (a / RUNS[3] / "best.json").read_bytes()
