"""The tools that read stored results: ``evohum limbo-bests``, ``evohum select`` and
``evohum torques``, their library functions and their command lines."""

import json
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _best_json(entry: dict) -> str:
    """A limbo-v2 best.json holding ``entry`` as the GA's (the fields a best.json is
    checked for when read, evohum.rundir.read_best)."""
    return json.dumps({"task": "limbo-v2", "episode": {"groups": [], "dt": 0.001},
                       "algorithms": {"ga": {"genome": {}, **entry}}})


def _load(name):
    """A tool's library functions and its CLI ``main`` in one namespace."""
    import evohum.analysis.limbo
    import evohum.analysis.selection
    import evohum.cli.limbo
    import evohum.cli.select
    import evohum.cli.torques
    import evohum.diagnostics.torques

    library, cli = {"limbo_bests": (evohum.analysis.limbo, evohum.cli.limbo),
                    "select_by_validation": (evohum.analysis.selection, evohum.cli.select),
                    "torque_limited": (evohum.diagnostics.torques, evohum.cli.torques)}[name]
    return types.SimpleNamespace(**vars(library), main=cli.main)


def test_limbo_bests_tells_a_posture_from_a_bow_seed_by_seed(tmp_path, capsys):
    limbo_bests = _load("limbo_bests")
    kinds = {0: ({"limbo_posture": True, "clears_bar": True, "trunk_lean_back_deg": 45.0}, False),
             1: ({"limbo_posture": False, "clears_bar": True, "trunk_lean_back_deg": -70.0}, False),
             2: ({"limbo_posture": False, "clears_bar": False, "trunk_lean_back_deg": 10.0}, False),
             3: ({"limbo_posture": False, "clears_bar": False, "trunk_lean_back_deg": 5.0}, True)}
    for seed, (metrics, fell) in kinds.items():
        run = tmp_path / "study" / "runs" / "v2" / f"limbo-v2-seed{seed}"
        run.mkdir(parents=True)
        entry = {"fitness": 170.0 + seed, "fell": fell, "metrics": {**metrics, "highest_point_cm": 39.0}}
        (run / "best.json").write_text(_best_json(entry))
    assert [limbo_bests.classify(m, f) for m, f in kinds.values()] == ["posture", "bow", "standing", "fell"]
    assert limbo_bests.main([str(tmp_path / "study")]) == 0
    text = capsys.readouterr().out
    assert "| 1 | bow: F 171.0, lean -70°, top 39.0 cm |" in text
    assert "bow 1, fell 1, posture 1, standing 1" in text


def test_limbo_bests_reads_a_robust_best_as_the_nominal_world_says(tmp_path, capsys):
    limbo_bests = _load("limbo_bests")
    run = tmp_path / "study" / "runs" / "robust" / "limbo-v2-seed0"
    run.mkdir(parents=True)
    entry = {"fitness": 160.8, "fell": True,   # any of the 13 worlds
             "metrics": {"fell": False, "limbo_posture": True, "clears_bar": True, "trunk_lean_back_deg": 62.0,
                         "highest_point_cm": 38.0, "robust": {"worlds": 13, "fell_worlds": 1}}}
    (run / "best.json").write_text(_best_json(entry))
    assert limbo_bests.main([str(tmp_path / "study")]) == 0
    assert "| 0 | posture: F 160.8, lean 62°, top 38.0 cm, falls in 1 of 13 worlds |" in capsys.readouterr().out
    # An unstable nominal episode is a fall, as the task's scores count it.
    entry["metrics"].update(unstable=True, limbo_posture=False)
    (run / "best.json").write_text(_best_json(entry))
    assert limbo_bests.main([str(tmp_path / "study")]) == 0
    assert "| 0 | fell: F 160.8" in capsys.readouterr().out


def _study_with_reports(root, name, reports):
    """A study directory with one variant ("v") and robustness CSVs: ``reports`` is
    {worlds seed: {run seed: (nominal_verdict, success_rate, survival_rate, other_verdict)}}."""
    from evohum.analysis.robustness import STUDY_COLUMNS, study_report_name, study_robustness_csv

    study = root / name
    study.mkdir()
    seeds = sorted({s for runs in reports.values() for s in runs})
    (study / "study.csv").write_text("variant,task,algorithm,seed,run_dir\n" + "".join(
        f"v,limbo-v2,ga,{s},runs/v/limbo-v2-seed{s}\n" for s in seeds))
    for worlds_seed, runs in reports.items():
        rows = []
        for s, (held, success, survival, other) in runs.items():
            row = dict.fromkeys(STUDY_COLUMNS, 0)
            row.update(variant="v", task="limbo-v2", algorithm="ga", seed=s, nominal_verdict=held, success_rate=success,
                       survival_rate=survival, other_engine="mujoco", other_verdict=other,
                       sendable=held and other and success >= 0.9)
            rows.append(row)
        (study / f"{study_report_name(worlds_seed)}.csv").write_text(study_robustness_csv(rows))
    return study


def test_select_by_validation_chooses_on_the_validation_worlds_only_and_reports_the_test(tmp_path, capsys):
    select = _load("select_by_validation")
    # Validation (seed 2) per run seed: (held nominally, success, survival, other engine held).
    a = _study_with_reports(tmp_path, "a", {
        2: {0: (True, 0.85, 0.9, True), 1: (True, 0.9, 0.9, True), 2: (True, 1.0, 1.0, True),
            3: (False, 1.0, 1.0, True), 4: (False, 1.0, 1.0, True), 5: (True, 1.0, 1.0, False)},
        3: {0: (True, 1.0, 1.0, True), 1: (True, 1.0, 1.0, True), 2: (True, 0.95, 1.0, True),
            3: (True, 1.0, 1.0, True), 4: (True, 1.0, 1.0, True), 5: (True, 1.0, 1.0, False)}})
    b = _study_with_reports(tmp_path, "b", {
        2: {0: (True, 0.95, 1.0, True), 1: (True, 0.9, 1.0, True), 2: (True, 1.0, 1.0, True),
            3: (True, 0.5, 0.8, True), 4: (False, 1.0, 1.0, True), 5: (True, 0.95, 1.0, True)},
        3: {0: (True, 0.8, 0.9, True), 1: (True, 0.85, 0.9, True), 2: (True, 1.0, 1.0, True),
            3: (True, 0.9, 0.9, True), 4: (True, 1.0, 1.0, True), 5: (True, 1.0, 1.0, True)}})
    rows = {r["seed"]: r for r in select.select([a, b], 2, [3], "ga")}
    chosen = {s: r["chosen"] for s, r in rows.items()}
    A, B = f"{a}/v", f"{b}/v"
    assert chosen == {0: B,      # higher validation success
                      1: B,      # tie in success: higher survival
                      2: A,      # full tie: the study named first
                      3: B,      # a's 100 % does not count: the posture is not held nominally
                      4: None,   # neither holds it nominally
                      5: A}      # the other engine plays no part in the choice
    # Judged by the chosen candidate's own report in the test worlds, never the other's.
    assert [bool(rows[s]["test"][3] and rows[s]["test"][3]["sendable"]) for s in range(6)] == \
        [False, False, True, True, False, False]
    assert rows[2]["best"] == str(a / "runs/v/limbo-v2-seed2/best.json")
    out = tmp_path / "chosen.csv"
    assert select.main([str(a), str(b), "--validation-seed", "2", "--test-seed", "3", "--test-seed", "3",
                        "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| 2/6 [" in text and text.count("sendable, seed 3's worlds") == 1   # a repeated test seed counts once
    assert "| 5 | 100 % | 95 % | " + A + " | no (100 %, other engine lost) |" in text
    assert out.read_text().splitlines()[1] == f"0,{B},{b / 'runs/v/limbo-v2-seed0/best.json'},0"
    import pytest
    with pytest.raises(SystemExit):   # a validation seed is not a test seed
        select.main([str(a), "--validation-seed", "2", "--test-seed", "2"])
    with pytest.raises(SystemExit, match="robustness-seed7.csv does not exist"):
        select.main([str(a), "--validation-seed", "7", "--test-seed", "3"])


def test_select_by_validation_keeps_studies_of_the_same_name_apart_and_refuses_what_does_not_compare(tmp_path):
    select = _load("select_by_validation")
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    # Two studies both called "s": y's candidate wins, and y's own file and test row are used.
    x = _study_with_reports(tmp_path / "x", "s", {2: {0: (True, 0.8, 0.9, True)}, 3: {0: (True, 1.0, 1.0, True)}})
    y = _study_with_reports(tmp_path / "y", "s", {2: {0: (True, 0.9, 0.9, None)}, 3: {0: (True, 1.0, 1.0, None)}})
    (row,) = select.select([x, y], 2, [3], "ga")
    assert row["chosen"] == f"{y}/v" and row["best"] == str(y / "runs/v/limbo-v2-seed0/best.json")
    assert row["test"][3]["other_verdict"] is None and not row["test"][3]["sendable"]
    assert "other engine not replayed" in select.markdown([row], 2, [3])
    # Validation reports of different sizes do not compare.
    (x / "robustness-seed2.md").write_text("Each run's best, replayed open loop in 20 perturbed worlds (seed 2)\n")
    (y / "robustness-seed2.md").write_text("Each run's best, replayed open loop in 100 perturbed worlds (seed 2)\n")
    import pytest
    with pytest.raises(SystemExit, match="differ in their number of worlds"):
        select.select([x, y], 2, [3], "ga")
    # A report of a run its study.csv does not list.
    (x / "study.csv").write_text("variant,task,algorithm,seed,run_dir\n")
    with pytest.raises(SystemExit, match="does not list"):
        select.select([x], 2, [3], "ga")


def test_torque_limited_replays_the_shipped_limbo_within_its_efforts():
    torque_limited = _load("torque_limited")
    r = torque_limited.replay_variants(str(ROOT / "examples" / "limbo-v2-ga.json"))
    assert set(r) == {"as evolved", "capped", "pd"}
    # Exact servos hold it with 3.7 times the knees' effort; capped ones hold it within
    # the efforts; the model's soft PD servos lag and it falls as the motion ends.
    assert r["as evolved"]["verdict"] and r["as evolved"]["peak_over_effort"] > 3
    assert r["capped"]["verdict"] and r["capped"]["peak_over_effort"] <= 1 + 1e-9
    assert not r["pd"]["stays_up"] and 15 < r["pd"]["fall_s"] < 20
    # --cap N: every motor at N N m instead (here 2 N m, two thirds of the weakest
    # joints' 3 N m effort), whatever the file's own physics.
    capped = torque_limited.replay_variants(str(ROOT / "examples" / "limbo-v2-ga.json"), cap=2.0)["capped"]
    assert capped["peak_over_effort"] <= 2.0 / 3.0 + 1e-9


def test_torque_limited_refuses_a_cap_that_is_no_torque():
    import pytest

    torque_limited = _load("torque_limited")
    with pytest.raises(SystemExit):
        torque_limited.main(["--cap", "0", str(ROOT / "examples" / "limbo-v2-ga.json")])
