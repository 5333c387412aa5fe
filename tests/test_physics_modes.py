"""Servo modes and physics options: v1 keeps its bits, v2 runs high-gain, bad settings
name themselves, torques reach best.json, and resume refuses other physics."""

import json
from pathlib import Path

import numpy as np
import pytest

import evohum
from evohum.run.experiment import Experiment
from evohum.cli.run import main
from evohum.physics.config import PhysicsConfig
from evohum.physics.simulator import Simulator
from evohum.tasks import (Handstand, HandstandV2, HandstandV3, Limbo, LimboV2, LimboV3, Task, get_task, parse_task_id,
                          register)

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_physics_modes")

GOLDEN = Path(__file__).parent / "data" / "v1-golden"


@pytest.fixture(scope="module")
def model():
    return evohum.load_model()


@pytest.mark.parametrize("task", ["handstand", "limbo"])
def test_v1_runs_reproduce_the_stored_history_byte_for_byte(tmp_path, task):
    # Made by the evohum before the high-gain mode existed: pd servos at 1 ms.
    code = main([f"{task}-v1", "--population", "6", "--generations", "2", "--seed", "3", "--workers", "2",
                 "--out", str(tmp_path / task), "--no-progress"])
    assert code == 0
    assert (tmp_path / task / "history.csv").read_bytes() == (GOLDEN / f"{task}-history.csv").read_bytes()
    now = json.loads((tmp_path / task / "best.json").read_text())["algorithms"]
    then = json.loads((GOLDEN / f"{task}-best.json").read_text())["algorithms"]
    for name in then:
        assert now[name]["genome"] == then[name]["genome"] and now[name]["fitness"] == then[name]["fitness"]


def test_task_ids_parse_once_and_the_newest_version_is_the_default():
    assert parse_task_id("handstand-v2") == ("handstand", 2)
    assert parse_task_id("handstand") == ("handstand", None)
    assert parse_task_id("my-vault-v3") == ("my-vault", 3)
    assert get_task("handstand") is HandstandV3 and get_task("limbo") is LimboV3
    assert get_task("handstand-v2") is HandstandV2 and get_task("limbo-v2") is LimboV2
    assert get_task("handstand-v1") is Handstand and get_task("limbo-v1") is Limbo
    with pytest.raises(ValueError, match="handstand-v1, handstand-v2, handstand-v3"):
        get_task("handstand-v9")

    class Vault(Task):
        name = "pole-vault"  # a name with '-v' in it
        version = 1

    register(Vault)
    assert get_task("pole-vault") is Vault and get_task("pole-vault-v1") is Vault


def test_v2_tasks_run_high_gain_and_v1_tasks_pd():
    exp1 = Experiment("handstand-v1", out="unused")
    exp2 = Experiment("handstand", out="unused")
    assert exp1.physics.servo == "pd" and exp1.physics.dt == 0.001
    assert exp2.physics.servo == "high_gain" and exp2.physics.stepper == "dantzig"
    # A configuration file may still choose other physics for a v2 task.
    exp3 = Experiment("handstand", {"physics": {"dt": 0.005}}, out="unused")
    assert exp3.physics.dt == 0.005 and exp3.physics.servo == "high_gain"


@pytest.mark.parametrize("changes, name", [
    ({"dt": 0.0}, "dt"), ({"dt": -1e-3}, "dt"), ({"dt": float("nan")}, "dt"), ({"dt": float("inf")}, "dt"),
    ({"iterations": 0}, "iterations"), ({"servo": "high-gain"}, "servo"), ({"stepper": "dantzigg"}, "stepper"),
    ({"max_contacts": 0}, "max_contacts"), ({"high_gain_max_torque": 0.0}, "high_gain_max_torque"),
])
def test_bad_physics_settings_name_the_setting(changes, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        PhysicsConfig.from_dict(changes)


def test_an_unknown_servo_suggests_the_close_match():
    with pytest.raises(ValueError, match="did you mean 'high_gain'"):
        PhysicsConfig.from_dict({"servo": "high-gain"})


def test_a_slot_that_is_no_whole_number_of_steps_is_refused():
    with pytest.raises(ValueError, match="slot_seconds"):
        Handstand().episode_spec(0.003)
    with pytest.raises(ValueError, match="hold_seconds"):
        HandstandV2({"hold_seconds": 0.0005}).episode_spec(0.001)


def test_high_gain_results_are_identical_for_one_and_two_workers(model):
    task = HandstandV2({"duration": 2.0, "hold_seconds": 0.4})
    physics = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.005)
    spec = task.episode_spec(physics.dt)
    genomes = np.stack([evohum.genome.random_genome(np.random.default_rng(i), 3, 5, spec.n_slots) for i in range(6)])
    out = []
    for workers in (1, 2):
        with Simulator(model, spec, physics, workers=workers, points=task.points) as sim:
            out.append(sim.run_genomes(genomes))
    for key in ("final_points", "final_links", "peak_torque", "over_effort_steps", "steps"):
        assert np.array_equal(getattr(out[0], key), getattr(out[1], key)), key


def test_the_hold_appends_the_last_reference(model):
    task = HandstandV2({"duration": 1.0, "hold_seconds": 0.5})
    physics = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.005)
    spec = task.episode_spec(physics.dt)
    assert spec.n_steps == 300 and spec.hold_steps == 100
    genome = evohum.genome.random_genome(np.random.default_rng(0), 3, 4, spec.n_slots)
    with Simulator(model, spec, physics, workers=1, points=task.points) as sim:
        ref = sim.reference(genome)
    assert ref.shape == (300, 20)
    assert np.array_equal(ref[200:], np.repeat(ref[199:200], 100, axis=0))
    assert not np.array_equal(ref[0], ref[199])


def test_torques_and_physics_reach_best_json_and_replay(tmp_path):
    from evohum.run.replay import replay

    out = tmp_path / "run"
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"task": {"duration": 2.0, "hold_seconds": 0.5}, "physics": {"dt": 0.005},
                               "ga": {"chromosome_length": 6}, "hillclimb": {"batch_size": 2}}))
    assert main(["handstand", "--population", "4", "--generations", "1", "--workers", "1", "--config", str(cfg),
                 "--out", str(out), "--no-progress"]) == 0
    best = json.loads((out / "best.json").read_text())
    assert best["task"] == "handstand-v3" and best["physics"]["servo"] == "high_gain" and best["physics"]["dt"] == 0.005
    assert best["physics"]["high_gain_effort_limit"] is True and best["physics"]["effort_weld"] == "within_effort"
    torque = best["algorithms"]["ga"]["metrics"]["torque"]
    assert set(torque["peak_nm"]) == set(evohum.load_model().joint_names)
    assert torque["within_limits"] is True and best["algorithms"]["ga"]["metrics"]["torque_feasible"] is True
    # Replay rebuilds the physics the file names, so the fitness comes back exactly.
    report = replay(out / "best.json", tmp_path / "replay", progress=False)
    for name, r in report.items():
        assert r["fitness"] == best["algorithms"][name]["fitness"]
        assert r["physics"]["dt"] == 0.005


def test_resume_refuses_other_physics_and_names_the_setting(tmp_path):
    out = tmp_path / "run"
    config = {"task": {"duration": 1.0, "hold_seconds": 0.0}, "physics": {"dt": 0.005}, "ga": {"chromosome_length": 4}}
    Experiment("handstand", config, out=out, workers=1, population=4, generations=0, algorithm="ga").run(progress=False)
    other = {**config, "physics": {"dt": 0.002}}
    with pytest.raises(ValueError, match=r"physics differs: dt = 0.005 there, 0.002 here"):
        Experiment("handstand", other, out=out, workers=1, population=4, generations=0, algorithm="ga").run(
            resume=True, progress=False)


def test_limbo_v2_calls_a_forward_bow_no_limbo_posture(model, tmp_path):
    # The GA's forward bow under eq. (4) clears the bar but leans forward: no limbo posture.
    from evohum.search.genome import from_json

    data = json.loads((Path(__file__).parents[1] / "examples" / "limbo-v2-bow-ga.json").read_text())
    entry = next(iter(data["algorithms"].values()))
    task = LimboV2()
    genome = from_json([entry["genome"][g.name] for g in task.groups()])
    physics = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.005)
    with Simulator(model, task.episode_spec(physics.dt), physics, workers=1, points=task.points) as sim:
        scores = task.evaluate(sim.run_genomes(genome), model)
    m = scores.metrics[0]
    assert m["trunk_lean_back_deg"] < 0  # leaning forward
    assert not m["limbo_posture"]


def test_the_accuracy_tool_agrees_with_itself_and_sees_a_changed_step(model):
    from evohum.diagnostics.accuracy import compare, genome_set

    task = get_task("handstand-v1")({"duration": 2.0})
    gs = genome_set(task, n_random=3, n_quiet=3, n_mutants=0, length=6)
    assert gs.kinds.count("random") == 3 and gs.kinds.count("quiet") == 3
    ref = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.005)
    report = compare(model, [gs], ref, {"same": ref, "dt 10 ms": ref.replace(dt=0.01)}, workers=1, log=None)
    same = report["settings"]["same"]
    assert same["verdict_agreement"] == 1.0
    assert same["stable"] == 0 or same["final_point_error_cm"]["max"] == 0.0
    assert report["settings"]["dt 10 ms"]["physics"]["dt"] == 0.01


@pytest.fixture(scope="module")
def thrown_into_the_air(model):
    """(result, scores) of a genome whose rigid high-gain joints, pushing the lying
    robot against the floor at 5 ms, throw it metres up."""
    from evohum.search.genome import from_json

    data = json.loads((Path(__file__).parent / "data" / "thrown-into-the-air.json").read_text())
    task = get_task(data["task"])(data["task_options"])
    physics = PhysicsConfig.from_dict(data["physics"])
    genome = from_json([data["genome"][g.name] for g in task.groups()])
    with Simulator(model, task.episode_spec(physics.dt), physics, workers=1, points=task.points) as sim:
        result = sim.run_genomes(genome)
    return result, task.evaluate(result, model)


def test_a_robot_thrown_into_the_air_is_a_physics_failure_scored_zero(thrown_into_the_air):
    # v2 flags the episode unstable (max_height) and never rewards it.
    result, scores = thrown_into_the_air
    assert result.unstable[0] and "thrown" in result.unstable_reason[0]
    assert scores.fitness[0] == 0.0 and scores.fell[0]
    assert result.final_points[0, :, 2].max() < 1.5  # the last sane state, not the flight


def test_an_unstable_episode_is_never_a_success(thrown_into_the_air):
    _, scores = thrown_into_the_air
    assert scores.metrics[0]["unstable"] and scores.metrics[0]["handstand"] is False


# -- high-gain motors capped at the joints' efforts ----------------------------------------


def test_high_gain_effort_limit_is_for_high_gain_servos_and_leaves_older_physics_tables_alone():
    with pytest.raises(ValueError, match="high_gain_effort_limit applies to servo 'high_gain'"):
        PhysicsConfig.from_dict({"servo": "pd", "high_gain_effort_limit": True})
    assert "high_gain_effort_limit" not in PhysicsConfig(servo="high_gain").to_dict()
    assert PhysicsConfig(servo="high_gain", high_gain_effort_limit=True).to_dict()["high_gain_effort_limit"] is True


def test_high_gain_motors_capped_at_their_efforts_lag_a_fast_ramp_and_still_hold_the_pose(model):
    # Both arms swung forward by 1 rad at 20 rad/s from standing, then held: the start
    # of the ramp asks ~60 N m of an exact servo, 20 times the shoulders' 3 N m.
    task = Handstand({"duration": 1.6})
    spec = task.episode_spec(0.001)
    n = spec.n_steps
    arms = [model.joint_index(j) for j in ("right_shoulder_pitch", "left_shoulder_pitch")]
    refs = np.tile(model.standby, (n, 1))
    refs[:, arms] = model.standby[arms] - np.clip(0.02 * (np.arange(n)[:, None] - 100), 0.0, 1.0)
    target = refs[np.minimum(np.arange(n) + 1, n - 1)][:, arms]   # a high-gain joint ends step i at ref i + 1
    runs = {}
    exact = PhysicsConfig(servo="high_gain", stepper="dantzig")
    # the capped motors unwelded, and the v3 servos (held joints welded while within effort:
    # a weld that would carry more is released, and the joint lags as a capped motor)
    for name, physics in (("exact", exact), ("capped", exact.replace(high_gain_effort_limit=True)),
                          ("v3", PhysicsConfig(**HandstandV3.physics_defaults))):
        with Simulator(model, spec, physics, workers=1, points=task.points) as sim:
            runs[name] = sim.run_references(refs, record_every=1)
    effort = model.effort[arms]
    for name, r in runs.items():
        q = r.recordings[0]["q"][1:, arms]
        torque = np.abs(r.recordings[0]["torque"][:, arms])
        assert not r.fell[0]
        if name != "exact":
            assert np.all(torque <= effort * (1 + 1e-9))             # never above the effort
            assert np.max(np.abs(q - target)) > 0.01                 # so it lags the ramp's start...
            assert np.max(np.abs(q[-500:] - target[-500:])) < 1e-6   # ...and holds the pose it reaches
        else:
            assert np.max(torque) > 10 * np.max(effort)
            assert np.max(np.abs(q - target)) < 1e-6


def test_capped_high_gain_motors_keep_every_joint_within_its_effort_held_joints_too(model):
    # The shipped sendable handstand: its shoulders need 400 N m of an exact servo. Capped,
    # no joint exceeds its effort, not even those held still all episode (not welded
    # then), and the handstand is lost.
    from dataclasses import replace

    from evohum.tasks.evaluation import evaluate
    from evohum.run.replay import open_best

    opened = open_best(Path(__file__).parents[1] / "examples" / "handstand-v2-sendable.json")
    physics = replace(opened.physics, high_gain_effort_limit=True)
    with Simulator(model, opened.task.episode_spec(physics.dt), physics, workers=1, points=opened.task.points) as sim:
        scores = evaluate(opened.task, model, sim, [opened.genome("ga")])
    peak = scores.metrics[0]["torque"]["peak_nm"]
    assert all(peak[j] <= model.effort[model.joint_index(j)] * (1 + 1e-9) for j in peak)
    assert len(peak) == len(model.joint_names) and not scores.metrics[0]["handstand"]


def test_the_physics_settings_are_declared_once_in_the_core_table():
    """PhysicsConfig is built from the C++ table (its binding's settings()), plus the
    settings only Python takes; every core setting reaches the core through to_core."""
    import dataclasses
    import math

    from evohum import _core
    from evohum.physics import config

    core = _core.PhysicsParams.settings()
    fields = {f.name: f.default for f in dataclasses.fields(PhysicsConfig)}
    python_only = [s.name for _, s in config.PYTHON_SETTINGS]
    assert [n for n in fields if n not in python_only] == [name for name, *_ in core]
    for name, default, choices, doc in core:
        assert fields[name] == (None if isinstance(default, float) and math.isinf(default) else default), name
        assert doc and (choices is None or default in choices)
    changed = {"servo": "high_gain", "stepper": "dantzig", "dt": 0.002, "iterations": 7, "gravity": 9.0,
               "contact_erp": 0.3, "contact_cfm": 2e-5, "world_erp": 0.1, "world_cfm": 1e-8, "max_contacts": 4,
               "self_collision_min_hops": 2, "high_gain_max_torque": 50.0, "high_gain_effort_limit": True,
               "weld_held_joints": True, "contact_max_correcting_vel": 0.5, "high_gain_velocity_limit": True,
               "effort_weld": "within_effort", "effort_weld_rejoin_steps": 5, "effort_weld_rejoin_ratio": 0.8,
               "effort_weld_rejoin_tolerance": 1e-5, "effort_scale": 2.0, "contacts_reversed": True,
               "high_gain_time_constant": 0.02}
    assert set(changed) == {name for name, *_ in core}
    p = PhysicsConfig(**changed).to_core(mu=0.6)
    assert {k: getattr(p, k) for k in changed} == changed and p.mu == 0.6
    with pytest.raises(ValueError, match="did you mean 'servo'"):
        PhysicsConfig.from_dict({"srvo": "pd"})
    assert "contact_max_correcting_vel (default None)" in PhysicsConfig.__doc__
