"""``evohum compare``: algorithms of several studies paired on their common seeds, on
hand-made study.csv files whose counts are known."""

import csv
import io
import json

import pytest

from evohum.analysis.compare import compare_markdown, compare_rows, compare_table
from evohum.cli.compare import main

HEADER = "variant,task,algorithm,seed,best_fitness,fell,handstand,torque_feasible,evaluations,fall_rate,wall_seconds,run_dir\n"


def _study(directory, rows, histories=False):
    """A study.csv with ``rows`` (variant, algorithm, seed, fitness, handstand) and, with
    ``histories``, a history.csv per run whose best so far climbs to the fitness."""
    directory.mkdir(parents=True)
    lines = [HEADER]
    for variant, alg, seed, fitness, ok in rows:
        run_dir = f"runs/{variant}/handstand-v3-seed{seed}"
        lines.append(f"{variant},handstand-v3,{alg},{seed},{fitness},0,{ok},1,300,0.5,{60.0 * seed},{run_dir}\n")
        if histories:
            (directory / run_dir).mkdir(parents=True)
            (directory / run_dir / "history.csv").write_text(
                "algorithm,generation,evaluations,best_fitness,best_so_far,mean_fitness,fall_rate\n"
                + "".join(f"{alg},{g},{100 * (g + 1)},{fitness},{fitness * (g + 1) / 3},1.0,0.5\n" for g in range(3)))
    (directory / "study.csv").write_text("".join(lines))
    return directory


@pytest.fixture
def studies(tmp_path):
    old = _study(tmp_path / "old", [("v3", a, s, 40.5, 0) for a in ("ga", "hillclimb") for s in (1, 2, 3, 4)])
    new = _study(tmp_path / "new", [("x", "cmaes", 1, 47.0, 1), ("x", "cmaes", 2, 45.0, 1), ("x", "cmaes", 3, 40.0, 0),
                                    ("x", "cmaes", 5, 48.0, 1)], histories=True)
    return old, new


def test_algorithms_are_counted_and_paired_on_their_common_seeds(studies, tmp_path):
    old, new = studies
    rows = compare_rows([old / "study.csv", new], "handstand-v3")
    table = {t["algorithm"]: t for t in compare_table(rows)}
    assert table["cmaes"]["successes"] == 3 and table["cmaes"]["runs"] == 4 and table["ga"]["successes"] == 0
    assert table["cmaes"]["histories"] == 4 and table["ga"]["histories"] == 0
    assert table["cmaes"]["seeds"] == "1,2,3,5" and table["cmaes"]["wall_median_s"] == pytest.approx(150.0)
    md = compare_markdown(rows, "handstand-v3")
    # seeds 1-3 are common: CMA-ES alone succeeds on 2 of them, the exact sign test p = 0.5
    assert "| genetic algorithm | CMA-ES | 3 | 0 | 2 | 0.500 |" in md
    assert "the figure shows their final bests only: genetic algorithm, next-ascent" in md
    # the Wilcoxon test of the best fitness on the common seeds 1-3: GA - CMA-ES = -6.5, -4.5, 0.5
    pair = next(line for line in md.splitlines() if line.startswith("| genetic algorithm | CMA-ES |"))
    assert pair.endswith("| -4.50 | 0.500 |")
    out = tmp_path / "out"
    assert main([str(old), str(new), "--task", "handstand-v3", "--out", str(out)]) == 0
    assert (out / "evaluations-handstand-v3.png").stat().st_size > 0
    written = list(csv.DictReader(io.StringIO((out / "compare.csv").read_text())))
    assert [r["algorithm"] for r in written] == ["ga", "hillclimb", "cmaes"]


def test_an_algorithm_in_two_studies_or_no_run_of_the_task_is_an_error(studies, tmp_path, capsys):
    old, new = studies
    twice = _study(tmp_path / "twice", [("y", "cmaes", 1, 41.0, 0)])
    assert main([str(new), str(twice), "--task", "handstand-v3"]) == 2
    assert "pass one of the studies, or pick a variant with --variant cmaes=VARIANT" in capsys.readouterr().err
    assert main([str(new), str(twice), "--task", "handstand-v3", "--variant", "cmaes=y"]) == 0
    assert main([str(old), "--task", "limbo-v3"]) == 2
    assert "no run of task 'limbo-v3'" in capsys.readouterr().err
    assert main([str(tmp_path / "nowhere"), "--task", "handstand-v3"]) == 2
    assert main([str(old), "--task", "handstand-v3", "--variant", "cmaes"]) == 2
    assert main([str(old), "--task", "handstand-v3", "--variant", "ga=nosuch"]) == 2
    assert "--variant ga=nosuch: no run of handstand-v3" in capsys.readouterr().err
    # one study given twice (its directory and its study.csv) counts once
    rows = compare_rows([old, old / "study.csv"], "handstand-v3")
    assert len(rows) == 8
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "study.csv").write_text("variant,algorithm,seed\nv,ga,1\n")
    assert main([str(tmp_path / "bad"), "--task", "handstand-v3"]) == 2
    assert "lacks the column(s) task, best_fitness, wall_seconds, run_dir" in capsys.readouterr().err


def test_a_study_of_several_tasks_counts_each_tasks_own_verdicts(tmp_path):
    """A study of two tasks leaves the other task's verdict columns empty; success is the
    task's own verdicts (handstand-v3's: handstand and torque_feasible), and a wall time
    the study could not read is left out of the quartiles."""
    directory = tmp_path / "two"
    directory.mkdir()
    (directory / "study.csv").write_text(
        "variant,task,algorithm,seed,best_fitness,fell,handstand,torque_feasible,limbo_posture,clears_bar,"
        "evaluations,fall_rate,wall_seconds,run_dir\n"
        "v,handstand-v3,ga,0,80.0,0,1,1,,,100,0.5,60,runs/v/h0\n"
        "v,handstand-v3,ga,1,82.0,0,1,0,,,100,0.5,,runs/v/h1\n"
        "v,limbo-v3,ga,0,170.0,0,,1,1,1,100,0.5,60,runs/v/l0\n")
    table = {t["algorithm"]: t for t in compare_table(compare_rows([directory], "handstand-v3"))}
    assert table["ga"]["successes"] == 1 and table["ga"]["wall_median_s"] == 60.0
    assert compare_table(compare_rows([directory], "limbo-v3"))[0]["successes"] == 1
    (directory / "study.csv").write_text("variant,task,algorithm,seed,best_fitness,fell,handstand,evaluations,"
                                         "fall_rate,wall_seconds,run_dir\nv,handstand-v3,ga,0,80,0,1,100,0.5,6,r\n")
    with pytest.raises(ValueError, match="lacks the verdict column"):
        compare_rows([directory], "handstand-v3")


def test_runs_scored_under_different_task_options_are_flagged(studies, tmp_path):
    old, new = studies
    for directory, options in ((new, {"robust": 6, "robust_score": "min"}), (old, {})):
        for run in (directory / "runs").glob("*/*"):
            (run / "config.json").write_text(json.dumps({"task": "handstand-v3", "config": {"task": options}}))
    md = compare_markdown(compare_rows([old, new], "handstand-v3"), "handstand-v3")
    assert "not checked (no config.json at hand): genetic algorithm, next-ascent hill climbing" in md
    assert "do not compare" not in md  # only CMA-ES's runs are at hand: one scoring
    for seed in (1, 2):
        run = old / "runs" / "v3" / f"handstand-v3-seed{seed}"
        run.mkdir(parents=True)
        (run / "config.json").write_text(json.dumps({"task": "handstand-v3", "config": {"task": {}}}))
    md = compare_markdown(compare_rows([old, new], "handstand-v3"), "handstand-v3")
    assert "**The runs were scored under different task options or physics" in md

def test_exact_replays_the_bests_at_hand_in_the_exact_capped_solution(tmp_path):
    """With ``exact``, a run whose best.json is at hand (here the shipped limbo-v3 GA
    example, which holds its posture without the welds too) is counted in the exact
    capped solution; a run without one is not replayed."""
    import shutil
    from pathlib import Path

    directory = tmp_path / "s"
    (directory / "runs/v/limbo-v3-seed108").mkdir(parents=True)
    shutil.copy(Path(__file__).resolve().parents[1] / "examples/limbo-v3-ga.json",
                directory / "runs/v/limbo-v3-seed108/best.json")
    (directory / "study.csv").write_text(
        "variant,task,algorithm,seed,best_fitness,fell,limbo_posture,clears_bar,torque_feasible,evaluations,"
        "fall_rate,wall_seconds,run_dir\n"
        "v,limbo-v3,ga,108,176.73,0,1,1,1,5100,0.3,1800,runs/v/limbo-v3-seed108\n"
        "v,limbo-v3,hillclimb,108,170.0,0,1,1,1,5100,0.4,700,runs/v/limbo-v3-seed999\n")
    rows = compare_rows([directory], "limbo-v3", exact=True)
    assert [r["success_exact"] for r in rows] == [True, None]
    table = {t["algorithm"]: t for t in compare_table(rows)}
    assert (table["ga"]["exact_runs"], table["ga"]["exact_successes"]) == (1, 1)
    assert table["hillclimb"]["exact_runs"] == 0
    assert "| not replayed |" in compare_markdown(rows, "limbo-v3")
