"""`evohum effort-scales`: success against the motors' effort scale over studies (V3-E)."""

import csv
from pathlib import Path

import numpy as np
import pytest

from evohum.analysis.effort import markdown, rows, smallest_sufficient, write
from evohum.analysis.study import StudySpec, run_study
from evohum.analysis.stats import success_rate


def _row(scale, k, n=10, task="handstand-v3"):
    return {"study": "s", "variant": f"x{scale}", "task": task, "effort_scale": scale, "seeds": list(range(n)),
            "planned_seeds": n,
            "verdict": "handstand", "success": success_rate([True] * k + [False] * (n - k)),
            "torque_feasible": success_rate([True] * n), "fitness_median": 40.0 + k, "fitness_ci95": [40.0, 41.0 + k]}


def test_the_answer_is_the_smallest_scale_with_the_verdict_in_8_of_10_whatever_the_order():
    table = [_row(3.0, 10), _row(1.5, 7), _row(2.0, 8), _row(1.0, 0)]
    assert smallest_sufficient(table)["effort_scale"] == 2.0
    assert smallest_sufficient(table, at_least=7)["effort_scale"] == 1.5
    assert smallest_sufficient([_row(1.0, 0), _row(1.5, 7)]) is None
    assert smallest_sufficient([_row(2.0, 4, n=5)])["effort_scale"] == 2.0  # the share, 8 of 10, with 5 seeds
    assert smallest_sufficient([_row(2.0, 3, n=5)]) is None
    text = markdown(sorted(table, key=lambda r: r["effort_scale"]))
    assert "the smallest measured scale with the verdict in at least 8 of 10 seeds is **x2**" in text
    assert "handstand 8/10 [49, 94] %" in text  # the Wilson interval beside the count
    assert "no scale measured to the end (x1, x1.5) gives the verdict" in markdown([_row(1.0, 0), _row(1.5, 7)])


def test_an_unfinished_study_or_a_failed_repeat_does_not_give_the_answer():
    early = dict(_row(1.5, 1, n=1), planned_seeds=10)  # 1 of 1 finished seeds: a share of 100 %
    assert smallest_sufficient([early, _row(2.0, 9)])["effort_scale"] == 2.0
    assert "1 of 10 (provisional)" in markdown([early])
    assert "x1.5 (provisional)" in markdown([early])
    repeat = dict(_row(1.5, 5), study="other")  # the same scale measured again, and failing there
    assert smallest_sufficient([_row(1.5, 9), repeat, _row(3.0, 10)])["effort_scale"] == 3.0


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    """A GA-only handstand-v3 study of two seeds at two effort scales (variants)."""
    spec = {"name": "tiny-effort", "tasks": ["handstand-v3"], "algorithms": "ga", "seeds": "0-1",
            "population": 4, "generations": 1,
            "base": {"task": {"duration": 1.0, "hold_seconds": 0.2}, "ga": {"chromosome_length": 4}},
            "variants": {"x1": {}, "x2": {"physics": {"effort_scale": 2.0}}}}
    study = tmp_path_factory.mktemp("effort") / "study"
    run_study(StudySpec.from_dict(spec), study, jobs=1, progress=False)
    return study


def test_the_scales_are_read_from_the_runs_physics_and_the_files_are_written(tiny_study, tmp_path):
    table = rows([tiny_study])
    assert [(r["variant"], r["effort_scale"], r["seeds"]) for r in table] == [("x1", 1.0, [0, 1]), ("x2", 2.0, [0, 1])]
    assert all(r["success"]["n"] == 2 and r["verdict"] == "handstand" for r in table)
    out = write([tiny_study], tmp_path / "out")
    assert set(out["smallest_sufficient"]) == {"handstand-v3"}
    with open(tmp_path / "out" / "effort.csv") as f:
        got = list(csv.DictReader(f))
    assert [(r["effort_scale"], r["n"]) for r in got] == [("1", "2"), ("2", "2")]
    assert (tmp_path / "out" / "effort.png").stat().st_size > 0
    assert "| handstand-v3 | x2 | tiny-effort / x2 | 2 |" in (tmp_path / "out" / "effort.md").read_text()


def test_an_algorithm_that_did_not_run_is_a_clear_error_and_writes_nothing(tiny_study, tmp_path, capsys):
    from evohum.cli.effort import main

    assert main([str(tiny_study), "--out", str(tmp_path / "out"), "--algorithm", "hillclimb"]) == 2
    assert "no finished hillclimb run in" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_with_exact_each_best_is_replayed_without_welds_and_counted(tiny_study, tmp_path, capsys):
    from evohum.analysis.claims import exact_replay
    from evohum.cli.effort import main

    assert main([str(tiny_study), "--out", str(tmp_path / "out"), "--exact"]) == 0
    assert capsys.readouterr().out.count("exact solution: ") == 4  # a line per best replayed
    with open(tmp_path / "out" / "effort.csv") as f:
        got = list(csv.DictReader(f))
    assert [int(r["exact_k"]) <= int(r["n"]) for r in got] == [True, True]
    assert "verdict in the exact capped solution" in (tmp_path / "out" / "effort.md").read_text()
    # the exact replay is the file's physics with no welds: a best that never leaves its
    # efforts' welds falls, or not, as it did
    best = next(tiny_study.glob("runs/x2/*/best.json"))
    again = exact_replay(best, "ga", "handstand")
    assert isinstance(again["fell"], bool) and np.isfinite(again["fitness"])


def test_a_scale_whose_rule_holds_only_with_the_welds_is_named():
    passes = dict(_row(1.5, 9), exact=success_rate([True] * 6 + [False] * 4))
    text = markdown([_row(1.0, 0), passes])
    assert "is **x1.5**" in text and "**It rests on the welds within effort**" in text and "6/10" in text
    holds = dict(_row(1.5, 9), exact=success_rate([True] * 8 + [False] * 2))
    assert "It holds in the exact capped solution too (8/10" in markdown([holds])
    assert "exact capped" not in markdown([_row(1.5, 9)])  # not asked: not said


def test_exact_refuses_a_file_whose_motors_are_not_capped(tmp_path):
    from evohum.analysis.claims import exact_replay
    with pytest.raises(ValueError, match="not capped at their efforts"):
        exact_replay(Path(__file__).resolve().parents[1] / "examples" / "limbo-v2-ga.json", "ga", "limbo_posture")
