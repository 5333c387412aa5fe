"""Every shipped genome in examples/ replays to the fitness stored with it."""

import json
from pathlib import Path

import pytest

import evohum
from evohum.run.replay import replay

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.json"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_replays_to_its_stored_fitness(path, tmp_path):
    stored = json.loads(path.read_text())["algorithms"]
    report = replay(path, tmp_path, progress=False)
    assert set(report) == set(stored)
    for name, r in report.items():
        assert r["fitness"] == stored[name]["fitness"], name
        assert r["fell"] == stored[name]["fell"], name
    assert (tmp_path / "trajectory.csv").exists() and (tmp_path / "replay.html").exists()


def test_the_evolved_handstand_rests_on_head_and_forearms_with_the_legs_up(tmp_path):
    report = replay(EXAMPLES[0].parent / "handstand-v2-ga.json", tmp_path, progress=False)
    metrics = report["ga"]["metrics"]
    assert metrics["handstand"] and metrics["ankle_alt_cm"] > metrics["waist_alt_cm"] + 10
    touching = {c.split("/")[0] for c in metrics["floor_contacts"]}
    assert "torso" in touching and touching <= {"torso", "left_forearm", "right_forearm", "left_hand", "right_hand"}
    assert {c for c in metrics["floor_contacts"] if c.startswith("torso/")} == {"torso/head"}
    assert report["ga"]["holds_final_pose"]["stays_up"]


def test_the_hold_check_sees_a_pose_caught_mid_fall(tmp_path):
    # The hill climber's best limbo scores as stable at t = 20 s but is falling then.
    report = replay(EXAMPLES[0].parent / "limbo.json", tmp_path, algorithms=["hillclimb"], progress=False)
    hold = report["hillclimb"]["holds_final_pose"]
    assert not report["hillclimb"]["fell"] and not hold["stays_up"] and 20.0 < hold["fall_time_s"] < 21.0
    bow = replay(EXAMPLES[0].parent / "limbo-v2-bow-ga.json", tmp_path / "bow", progress=False)
    assert bow["ga"]["holds_final_pose"]["stays_up"]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_is_self_contained_as_a_run_s_best_json(path, model):
    data = json.loads(path.read_text())
    # An example carries the physics of its task version: v1 pd servos, QuickStep, 1 ms;
    # v2 high-gain joints (Dantzig, 1 ms); the other settings at their defaults, but for
    # an effort scale (study V3-E's handstand, on motors 1.5 times the HOAP-1's).
    from evohum.tasks import get_task

    defaults = dict(get_task(data["task"]).physics_defaults)
    if "effort_scale" in data["physics"]:
        assert path.stem.startswith("handstand-v3-x1.5-") and data["physics"]["effort_scale"] == 1.5
        defaults["effort_scale"] = data["physics"]["effort_scale"]
    assert data["physics"] == evohum.PhysicsConfig.from_dict(defaults).to_dict()
    assert data["model"]["sha256"] == model.sha256
    assert data["versions"]["evohum"] and data["versions"]["ode"]["version"] and data["versions"]["ode"]["configuration"]
    assert data["episode"]["dt"] == data["physics"]["dt"]
