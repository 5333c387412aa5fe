"""The claims report (C1-C6) on a tiny study of both v2 tasks."""

import json

import numpy as np

from evohum.analysis.claims import last_improvement, analyse, markdown
from evohum.analysis.study import StudySpec, run_study

SPEC = {
    "name": "tiny-claims", "tasks": ["handstand-v2", "limbo-v2"], "algorithms": "both", "seeds": "0-1",
    "population": 4, "generations": 2,
    "base": {"task": {"duration": 2.0, "hold_seconds": 0.2}, "ga": {"chromosome_length": 6},
             "hillclimb": {"batch_size": 2}, "physics": {"dt": 0.005}},
    "variants": {"default": {}},
}


def test_last_improvement_is_the_last_generation_whose_best_rose():
    assert last_improvement(np.array([1.0, 2.0, 2.0, 3.0, 3.0])) == 3
    assert last_improvement(np.array([1.0, 1.0])) == 0


def test_the_claims_report_covers_every_claim_of_a_study(tmp_path):
    run_study(StudySpec.from_dict(SPEC), tmp_path, jobs=1, progress=False)
    report = analyse(tmp_path)
    groups = {g["task"]: g for g in report["groups"]}
    assert set(groups) == {"handstand-v2", "limbo-v2"}
    hand, limbo = groups["handstand-v2"], groups["limbo-v2"]
    assert hand["success"]["verdict"] == "handstand" and hand["success"]["ga"]["n"] == 2
    assert len(hand["C3_hillclimb"]["last_improvement_generation"]) == 2
    assert limbo["success"]["verdict"] == "limbo_posture"
    assert limbo["C4_ga_minus_hc"]["generation"] == 2  # the last generation of a 3-generation history
    # C6 looks only at GA bests that stay up
    assert len(limbo["C6_course"]) == limbo["C6_stable_bests"] <= 2
    assert all("most_forward_deg" in c for c in limbo["C6_course"])
    for g in report["groups"]:
        assert 0.0 <= g["C5_fall_rate"]["ga_mean"] <= 1.0
    text = markdown(json.loads(json.dumps(report, default=float)))
    for claim in ("C1", "C2", "C3", "C4", "C5", "C6"):
        assert f"| {claim}" in text, claim


def test_c1_s_course_reads_the_knees_of_the_shipped_handstand_while_its_legs_rise():
    from pathlib import Path

    from evohum.analysis.claims import KNEE_MARGIN_DEG, knee_course

    example = Path(__file__).resolve().parents[1] / "examples" / "handstand-v2-ga.json"
    c = knee_course(example, "ga")
    t0, t1 = c["rise_s"]
    assert 0.0 < t0 < t1 < 25.0  # the legs go up within the motion
    assert abs(c["knee_start_deg"] - 40.0) < 0.01  # HOAP-1's standby knee
    assert c["bends"] == (c["knee_bend_during_rise_deg"] > c["knee_start_deg"] + KNEE_MARGIN_DEG)
    assert c["stretches"] == (c["knee_bend_final_deg"] < c["knee_bend_during_rise_deg"] - KNEE_MARGIN_DEG)
    # This handstand ends with its knees straighter (21°) than in the rise (37°), which
    # never bends them beyond standby: it stretches, it does not bend.
    assert c["stretches"] and not c["bends"] and not c["bend_then_stretch"]


def test_a_direction_needs_both_the_interval_and_the_test():
    from evohum.analysis.claims import direction_verdict

    one_pair = {"effect": 8.8, "ci95": [8.8, 8.8], "p": 1.0}  # a single seed: a zero-width interval
    assert direction_verdict(one_pair, "GA leads", "HC leads") == "inconclusive"
    assert direction_verdict({"effect": 3.0, "ci95": [1.0, 5.0], "p": 0.004}, "GA leads", "HC leads") == "GA leads"
    assert direction_verdict({"effect": -3.0, "ci95": [-5.0, -1.0], "p": 0.004}, "GA leads", "HC leads") == "HC leads"
    assert direction_verdict({"effect": 1.0, "ci95": [-1.0, 3.0], "p": 0.01}, "GA leads", "HC leads") == "inconclusive"


def test_success_rates_are_compared_by_their_difference_and_the_sign_test():
    """GA 8/10 against hill climbing 2/10, the GA succeeding wherever hill climbing does:
    6 seeds differ, all for the GA, so the exact sign test gives 2 / 2**6."""
    from evohum.analysis.claims import paired, direction_verdict

    ga = [1, 1, 1, 1, 1, 1, 1, 1, 0, 0]
    hc = [1, 1, 0, 0, 0, 0, 0, 0, 0, 0]
    d = paired(ga, hc, successes=True)
    assert d["effect"] == 0.6 and d["n"] == 10 and "sign" in d["test"].lower()
    assert d["p"] == 2 / 2 ** 6
    assert direction_verdict(d, "reproduced", "reversed") == "reproduced"
    assert direction_verdict(paired(hc, ga, successes=True), "reproduced", "reversed") == "reversed"
    # Two seeds apart is no evidence (p = 0.5).
    assert direction_verdict(paired([1, 1, 0], [0, 0, 0], successes=True), "reproduced", "reversed") == "inconclusive"


def test_a_study_of_the_ga_alone_reports_the_ga_s_claims_and_says_the_comparisons_are_not_tested(tmp_path):
    """Study V3-E runs the GA alone: its C1 is reported (with its course), C3-C5 are not."""
    spec = dict(SPEC, name="tiny-claims-ga", tasks=["handstand-v2"], algorithms="ga", seeds="0-1")
    run_study(StudySpec.from_dict(spec), tmp_path, jobs=1, progress=False)
    report = analyse(tmp_path)
    (g,) = report["groups"]
    assert g["algorithms"] == ["ga"] and g["seeds"] == [0, 1]
    assert set(g["success"]) == {"verdict", "ga"} and g["success"]["ga"]["n"] == 2
    assert "C1_course" in g
    assert not {"C3_hillclimb", "C5_fall_rate"} & set(g)
    text = markdown(json.loads(json.dumps(report, default=float)))
    assert "| C1 (ga)" in text and "| C1 (hillclimb)" not in text and "| C5" not in text
    assert "(C3-C5, K2) are not tested" in text


def test_the_claims_of_a_study_without_the_ga_are_refused(tmp_path):
    import pytest

    spec = dict(SPEC, name="tiny-claims-hc", tasks=["handstand-v2"], algorithms="hillclimb", seeds="0")
    run_study(StudySpec.from_dict(spec), tmp_path, jobs=1, progress=False)
    with pytest.raises(ValueError, match="hillclimb only"):
        analyse(tmp_path)
    from evohum.cli.claims import main

    assert main([str(tmp_path)]) == 2 and not (tmp_path / "claims.md").exists()


def test_publish_copies_a_study_s_summaries_and_exports_its_median_seed_s_best_under_the_name_given(tmp_path):
    """``evohum publish``: the summaries into docs/studies/<name>/, the median seed's GA
    best (the lower median of 3 seeds) into examples/<NAME>.json, replay-checked, with
    its filmstrip and GIF in docs/media/; ``--no-example`` publishes the summaries only."""
    from evohum.analysis.publish import _budget, report

    spec = dict(SPEC, name="tiny-publish", tasks=["limbo-v2"], algorithms="ga", seeds="0-2")
    study = tmp_path / "study"
    run_study(StudySpec.from_dict(spec), study, jobs=1, progress=False)
    root = tmp_path / "checkout"
    root.mkdir()
    out = report(study, robustness=False, root=root, example=None)
    assert "example" not in out and not (root / "examples").exists()
    docs = root / "docs" / "studies" / "tiny-publish"
    assert {"study.csv", "summary.md", "claims.md", "claims.json"} <= {p.name for p in docs.iterdir()}
    assert str(study) not in (docs / "claims.md").read_text()  # named as runs/<study name>

    out = report(study, robustness=False, root=root, example="limbo-tiny-ga", how="a test")
    fitness = sorted(json.loads((d / "best.json").read_text())["algorithms"]["ga"]["fitness"]
                     for d in sorted(study.glob("runs/*/*")))
    assert out["example"] == "examples/limbo-tiny-ga.json"
    shipped = json.loads((root / out["example"]).read_text())
    assert shipped["algorithms"]["ga"]["fitness"] == fitness[1]  # the median of three
    assert "study tiny-publish (a test)" in json.dumps(shipped)
    assert "the median GA best of seeds 0, 1, 2" in json.dumps(shipped)  # odd: a middle run
    assert (root / "docs" / "media" / "limbo-tiny-filmstrip.png").stat().st_size > 0
    assert (root / "docs" / "media" / "limbo-tiny.gif").stat().st_size > 0
    assert _budget({"ga": (4, 2)}) == "population 4, 2 generations (12 evaluations)"
    assert _budget({"ga": (100, 50), "hillclimb": (100, 50)}).endswith("per algorithm), the paper's Table 3")


def test_publish_refuses_a_bad_example_name_and_a_study_of_several_groups(tmp_path, capsys):
    import pytest

    from evohum.analysis.publish import check_example_name, report
    from evohum.cli.publish import main

    assert check_example_name("handstand-v3-x1.5-ga.json") == "handstand-v3-x1.5-ga"
    for bad in ("handstand-v3", "../x-ga", "a b-ga", "-ga"):
        with pytest.raises(ValueError, match="ending in '-ga'"):
            check_example_name(bad)
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--example", "handstand-v3"])  # argparse's error, before any work
    assert "ending in '-ga'" in capsys.readouterr().err
    spec = dict(SPEC, name="tiny-two", tasks=["limbo-v2"], algorithms="ga", seeds="0",
                variants={"a": {}, "b": {"ga": {"p_crossover": 0.5}}})
    run_study(StudySpec.from_dict(spec), tmp_path / "study", jobs=1, progress=False)
    root = tmp_path / "checkout"
    root.mkdir()
    with pytest.raises(ValueError, match="holds 2 variant/task groups .*publish a study of one"):
        report(tmp_path / "study", robustness=False, root=root)
    assert not (root / "docs").exists()  # refused before anything was written


def test_with_exact_the_bests_are_counted_again_in_the_exact_capped_solution(tmp_path):
    """Study V3's verdicts are also stated on the bests replayed with no welds."""
    import pytest

    from evohum.run.replay import exact_scores

    spec = dict(SPEC, name="tiny-claims-v3", tasks=["handstand-v3"], seeds="0-1",
                base={**SPEC["base"], "physics": {}})
    run_study(StudySpec.from_dict(spec), tmp_path, jobs=1, progress=False)
    report = analyse(tmp_path, course=False, exact=True)
    (g,) = report["groups"]
    ex = g["success_exact"]
    assert set(ex) == {"ga", "hillclimb", "paired"} and ex["ga"]["rate"]["n"] == 2
    for alg in ("ga", "hillclimb"):  # "differs" names exactly the seeds whose verdict or fall moved
        for seed, ok in zip(g["seeds"], ex[alg]["ok"]):
            best = tmp_path / "runs" / "default" / f"handstand-v3-seed{seed}" / "best.json"
            again = exact_scores(best, alg)
            stored = json.loads(best.read_text())["algorithms"][alg]
            assert ok == (bool(again["metrics"]["handstand"]) and not again["fell"])
            moved = ok != (bool(stored["metrics"]["handstand"]) and not stored["fell"]) or again["fell"] != stored["fell"]
            assert moved == any(d["seed"] == seed for d in ex[alg]["differs"])
    text = markdown(json.loads(json.dumps(report, default=float)))
    assert "| C1 (ga, exact capped solution)" in text and "| C1 (GA - HC, exact capped solution)" in text
    v2 = tmp_path / "v2"
    run_study(StudySpec.from_dict(dict(SPEC, tasks=["handstand-v2"], seeds="0")), v2, jobs=1, progress=False)
    with pytest.raises(ValueError, match="not capped at their efforts"):
        analyse(v2, course=False, exact=True)
