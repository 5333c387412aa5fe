"""The robustness report (python -m evohum.robustness) calls a genome caught mid-fall
fragile and a standing-still genome robust, and writes its table, JSON and plot."""

import importlib.util
import json
from pathlib import Path

import numpy as np

from evohum.search.genome import to_json
from evohum.run.results import best_json
from evohum.cli.robustness import main as report_main
from evohum.analysis.robustness import format_report, robustness
from evohum.physics.config import PhysicsConfig
from evohum.physics.simulator import Simulator
from evohum.tasks import Limbo

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


# -- the report ----------------------------------------------------------------------------


def test_the_report_calls_a_pose_caught_mid_fall_fragile(tmp_path, capsys):
    # The hill climber's best limbo is stable at 20 s under its v1 physics but falling.
    report = robustness(EXAMPLES / "limbo.json", worlds=3, algorithms=["hillclimb"], workers=2)
    a = report["algorithms"]["hillclimb"]
    assert a["verdict"] == "fragile" and not a["sendable"]
    assert not a["nominal"]["fell"] and not a["nominal"]["survived"]  # scored stable, but does not hold
    assert a["nominal"]["fitness"] == a["stored_fitness"]
    assert len(a["worlds"]) == 3 and set(a["success_rates"]) == {"clears_bar"}
    assert a["worst"]["fitness"] == a["fitness"]["min"] and set(a["worst"]["sizes"]) == set(report["kinds"])
    if importlib.util.find_spec("mujoco") is not None:
        assert a["other_engine"]["engine"] == "mujoco" and "fitness" in a["other_engine"]


def test_the_report_calls_a_standing_still_genome_robust_and_writes_its_files(tmp_path, capsys, model):
    # speed 0: every reference stays at standby for the whole episode.
    task = Limbo({"duration": 2.0, "speed": 0.0})
    physics = PhysicsConfig()
    spec = task.episode_spec(physics.dt)
    genome = np.array([[[0, 1], [1, 0]]] * 3)
    with Simulator(model, spec, physics, workers=1, points=task.points) as sim:
        scores = task.evaluate(sim.run_genomes(genome), model)
    entry = {"genome": to_json(genome), "fitness": float(scores.fitness[0]), "fell": False, "metrics": {}}
    path = tmp_path / "standing.json"
    path.write_text(json.dumps(best_json(task, spec, physics, model, {"reference": entry})))
    out = tmp_path / "report"
    assert report_main([str(path), "--worlds", "6", "--seed", "1", "--full-range", "--workers", "2",
                        "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "reference" in text and "robust" in text and "100 %" in text
    report = json.loads((out / "robustness.json").read_text())
    a = report["algorithms"]["reference"]
    assert a["verdict"] == "robust" and a["survival_rate"] == 1.0 and a["nominal"]["survived"]
    # Robust, but standing is not the limbo's behaviour (it does not clear the bar): not sendable.
    assert not a["nominal"]["clears_bar"] and not a["sendable"] and "sendable" in text
    assert report["full_range"] and all(w["sizes"]["mass"] == 10.0 for w in a["worlds"])
    assert (out / "robustness.png").stat().st_size > 10_000
    if importlib.util.find_spec("mujoco") is not None:
        assert a["other_engine"]["survived"]


def test_sendable_asks_that_the_behaviour_itself_survive_everywhere():
    from evohum.analysis.robustness import sendable

    ok = {"torque_feasible": True}
    assert sendable(True, True, 0.9, **ok) and sendable(True, True, 1.0, **ok)
    assert not sendable(True, True, 0.85, **ok)   # lost in too many perturbed worlds
    assert not sendable(True, False, 1.0, **ok)   # lost in the other engine
    assert not sendable(True, None, 1.0, **ok)    # the other engine not replayed: not shown
    assert not sendable(False, True, 1.0, **ok)   # never had it
    assert not sendable(True, True, 1.0, torque_feasible=False)  # beyond the motors


# -- a whole study -------------------------------------------------------------------------

TINY_STUDY = """\
name = "tiny-robust"
tasks = ["handstand-v1"]
algorithms = "both"
seeds = [0]
population = 4
generations = 0

[base.task]
duration = 2.0

[base.ga]
chromosome_length = 6

[variants.default]
"""


def test_the_study_report_covers_every_run_and_reuses_its_reports(tmp_path, capsys):
    import csv
    import io

    from evohum.cli.study import main as study_main

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY_STUDY)
    out = tmp_path / "study"
    assert study_main([str(spec), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    args = ["--study", str(out), "--worlds", "2", "--no-other-engine", "--workers", "1"]
    assert report_main(args) == 0
    rows = list(csv.DictReader(io.StringIO((out / "robustness.csv").read_text())))
    assert [(r["variant"], r["task"], r["algorithm"], r["seed"]) for r in rows] == [
        ("default", "handstand-v1", "ga", "0"), ("default", "handstand-v1", "hillclimb", "0")]
    # The per-run report is the single-file report of that best.json, without its world list.
    per_run = out / "robustness" / "default" / "handstand-v1-seed0.json"
    direct = robustness(out / "runs/default/handstand-v1-seed0/best.json", worlds=2, other=False, workers=1)
    stored = json.loads(per_run.read_text())
    for name in ("ga", "hillclimb"):
        assert stored["algorithms"][name]["survival_rate"] == direct["algorithms"][name]["survival_rate"]
        row = next(r for r in rows if r["algorithm"] == name)
        assert float(row["survival_rate"]) == direct["algorithms"][name]["survival_rate"]
        assert row["robust"] == str(int(direct["algorithms"][name]["verdict"] == "robust"))
        assert row["other_survived"] == ""  # the other engine was skipped
        assert row["stays_up"] == "0" and row["sendable"] == "0"  # both need the other engine's replay
    md = (out / "robustness.md").read_text()
    assert "| default | handstand-v1 | ga | 1 |" in md
    # A second pass reuses the reports (same worlds and seed); other worlds redo them.
    mtime = per_run.stat().st_mtime_ns
    assert report_main(args) == 0 and per_run.stat().st_mtime_ns == mtime
    assert report_main(["--study", str(out), "--worlds", "3", "--no-other-engine", "--workers", "1"]) == 0
    assert per_run.stat().st_mtime_ns != mtime
    # Worlds of another seed (a second held-out set) are kept beside the default's.
    mtime, table = per_run.stat().st_mtime_ns, (out / "robustness.csv").read_text()
    assert report_main(["--study", str(out), "--worlds", "3", "--seed", "1", "--no-other-engine", "--workers", "1"]) == 0
    assert per_run.stat().st_mtime_ns == mtime and (out / "robustness.csv").read_text() == table
    second = json.loads((out / "robustness-seed1" / "default" / "handstand-v1-seed0.json").read_text())
    assert second["seed"] == 1 and (out / "robustness-seed1.csv").exists() and (out / "robustness-seed1.md").exists()
    if importlib.util.find_spec("mujoco") is not None:  # asking for the other engine now redoes the reports
        mtime = per_run.stat().st_mtime_ns
        assert report_main(["--study", str(out), "--worlds", "3", "--workers", "1"]) == 0
        assert per_run.stat().st_mtime_ns != mtime
        rows = list(csv.DictReader(io.StringIO((out / "robustness.csv").read_text())))
        assert {r["other_engine"] for r in rows} == {"mujoco"} and all(r["other_survived"] in ("0", "1") for r in rows)
    assert report_main(["--study", str(tmp_path / "nothing")]) == 2
    assert "study.csv" in capsys.readouterr().err


def test_the_report_judges_a_stored_file_without_its_search_only_options(tmp_path):
    """A best.json evolved with search-only options (here handstand-v2's 1 cm
    ``trunk_clearance`` and ``robust = 3``) is judged by the task's own rule: its report
    equals the report of the same genome stored without them. With the clearance, the
    shipped handstand's dive would be a fall (tests/test_tasks.py)."""
    stored = json.loads((EXAMPLES / "handstand-v2-ga.json").read_text())
    searched = json.loads(json.dumps(stored))
    searched["task_options"].update(trunk_clearance=0.01, robust=3, robust_draw="run")
    paths = {}
    for name, content in (("plain", stored), ("searched", searched)):
        paths[name] = tmp_path / f"{name}.json"
        paths[name].write_text(json.dumps(content))
    reports = {name: robustness(path, worlds=2, other=False, workers=1)["algorithms"]["ga"]
               for name, path in paths.items()}
    plain, searched_report = reports["plain"], reports["searched"]
    assert plain["nominal"]["handstand"] and not plain["nominal"]["fell"]
    assert searched_report["nominal"] == plain["nominal"]
    assert searched_report["worlds"] == plain["worlds"]


def test_a_search_that_saw_the_other_engine_gets_that_engines_perturbed_worlds_held_out(tmp_path, model):
    """With MuJoCo in the search's ensemble (robust_engines), the report's nominal MuJoCo
    replay is no longer held out: the perturbed worlds run in MuJoCo too, and sendable is
    also counted on them (sendable_held_out)."""
    import pytest

    if importlib.util.find_spec("mujoco") is None:
        pytest.skip("needs evohum[mujoco]")
    from evohum.tasks import HandstandV2

    reports = {}
    for engines in ((), ("mujoco",)):
        task = HandstandV2({"duration": 1.0, "hold_seconds": 0.2, "speed": 0.0, "robust_engines": list(engines)})
        physics = PhysicsConfig.from_dict(HandstandV2.physics_defaults)
        spec = task.episode_spec(physics.dt)
        genome = np.array([[[0, 1], [1, 0]]] * len(spec.groups))
        with Simulator(model, spec, physics, workers=1, points=task.points) as sim:
            scores = task.evaluate(sim.run_genomes(genome), model)
        entry = {"genome": to_json(genome), "fitness": float(scores.fitness[0]), "fell": False, "metrics": {}}
        path = tmp_path / f"standing-{len(engines)}.json"
        path.write_text(json.dumps(best_json(task, spec, physics, model, {"reference": entry})))
        reports[engines] = robustness(path, worlds=2, hold_seconds=0.2, workers=1)
    plain, seen = reports[()]["algorithms"]["reference"], reports[("mujoco",)]["algorithms"]["reference"]
    assert "other_engine_seen_by_search" not in reports[()] and "sendable_held_out" not in plain
    assert reports[("mujoco",)]["other_engine_seen_by_search"] is True
    assert set(seen["other_engine_worlds"]) == {"success_rate", "survival_rate"}
    assert seen["other_engine_worlds"]["survival_rate"] == 1.0  # standing holds in MuJoCo's perturbed worlds
    assert seen["sendable_held_out"] is False and seen["sendable"] is False  # standing is no handstand
    assert seen["other_engine"] == plain["other_engine"]  # the nominal replay is the same either way
    # --other-worlds: the same worlds in MuJoCo for a search that did not see it, not flagged as seen
    asked = robustness(tmp_path / "standing-0.json", worlds=2, hold_seconds=0.2, workers=1, other_worlds=True)
    assert "other_engine_seen_by_search" not in asked
    assert asked["algorithms"]["reference"]["other_engine_worlds"] == seen["other_engine_worlds"]
    assert "in the 2 perturbed worlds run in mujoco too:" in format_report(asked)
