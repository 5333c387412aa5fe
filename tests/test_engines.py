"""The engine option: ODE (the reference) and MuJoCo give the same results within the
stated tolerances on a free fall, standing, and ramp tracking, in both servo modes; a
run on MuJoCo is deterministic across worker counts; a bad engine choice says why.

The MuJoCo comparisons are skipped when the mujoco package is missing
(pip install 'evohum[mujoco]'); the engine-choice errors are tested either way."""

import importlib.util
import json
import sys
from pathlib import Path
from dataclasses import replace

import numpy as np
import pytest

import evohum
from evohum.physics.engines import EngineUnavailable
from evohum.cli.run import main
from evohum.physics.config import PhysicsConfig
from evohum.physics.simulator import Simulator
from evohum.tasks import Handstand

from conftest import with_joint_effort

needs_mujoco = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None,
                                  reason="mujoco is not installed: pip install 'evohum[mujoco]'")
TASK = Handstand({"duration": 4.0})
SPEC = replace(TASK.episode_spec(0.001), stop_at_fall=False)  # fall: the torso on the floor
SERVOS = ("pd", "high_gain")


def physics(engine: str, servo: str, **changes) -> PhysicsConfig:
    return PhysicsConfig(engine=engine, servo=servo, stepper="dantzig" if servo == "high_gain" else "quickstep",
                         **changes)


def both(model, servo, refs, **changes):
    """The episode of references ``refs`` in ODE and in MuJoCo, every step recorded."""
    out = []
    for engine in ("ode", "mujoco"):
        with Simulator(model, SPEC, physics(engine, servo, **changes), workers=1, points=TASK.points) as sim:
            out.append(sim.run_references(refs, record_every=1))
    return out


def lifted_by_upward_gravity(model, spec):
    """400 steps standing in standby with gravity pointing up, pd servos, no settling:
    the robot leaves the floor at once. The episode of ``spec`` in ODE and in MuJoCo."""
    out = []
    for engine in ("ode", "mujoco"):
        with Simulator(model, spec, physics(engine, "pd", gravity=-9.81, settle_time=0.0), workers=1,
                       points=TASK.points) as sim:
            out.append(sim.run_references(np.tile(model.standby, (400, 1))))
    return out


# -- the engine choice ------------------------------------------------------------------


def test_an_unknown_engine_is_a_clear_error_with_the_close_match():
    with pytest.raises(ValueError, match=r"'engine' should be one of \['ode', 'mujoco'\].*did you mean 'mujoco'"):
        PhysicsConfig.from_dict({"engine": "mujoko"})


@needs_mujoco
def test_mujoco_refuses_a_speed_cap_on_motors_without_an_effort_cap(model):
    from evohum.physics.engines.mujoco import mujoco_model

    fast = physics("mujoco", "high_gain", high_gain_velocity_limit=True)
    for build in (lambda: Simulator(model, SPEC, fast, workers=1), lambda: mujoco_model(model, fast)):
        with pytest.raises(EngineUnavailable, match="high_gain_velocity_limit without high_gain_effort_limit"):
            build()


# -- the v3 servos: motors capped at their efforts -----------------------------------------

V3 = {"high_gain_effort_limit": True, "high_gain_velocity_limit": True, "effort_weld": "within_effort"}


def _capped(engine: str, **changes) -> PhysicsConfig:
    return physics(engine, "high_gain", **{**(V3 if engine == "ode" else {k: v for k, v in V3.items()
                                                                           if k != "effort_weld"}), **changes})


@needs_mujoco
@pytest.mark.parametrize("drop_height", [0.001, 0.3])
def test_mujocos_capped_servos_keep_every_joint_within_its_effort_on_the_floor_and_in_the_air(model, drop_height):
    from evohum.search.genome import random_genome

    rng = np.random.default_rng(4)
    genomes = np.stack([random_genome(rng, 3, 15, SPEC.n_slots) for _ in range(3)])
    with Simulator(model, SPEC, _capped("mujoco", drop_height=drop_height), workers=1, points=TASK.points) as sim:
        result = sim.run_genomes(genomes, record_every=1)
    effort = np.asarray(model.effort)
    for rec in result.recordings:
        torque = np.abs(rec["torque"])
        assert np.all(torque <= effort * (1 + 1e-9)) and np.any(torque >= effort * (1 - 1e-6))  # capped, and reached
    assert not result.over_effort_steps.any() and not result.unstable.any()


@needs_mujoco
@pytest.mark.parametrize("shoulder_effort, holds", [(0.5, True), (0.12, False)])
def test_a_capped_horizontal_arm_holds_or_sags_alike_in_both_engines(model, shoulder_effort, holds):
    # The right arm raised to horizontal while standing needs about 0.24 N m at the
    # shoulder; a motor with more holds it, one with less sags until gravity's torque
    # on the arm falls to its effort, in either engine.
    arm_model = with_joint_effort(model, "right_shoulder_pitch", shoulder_effort)
    j = arm_model.joint_index("right_shoulder_pitch")
    refs = np.tile(arm_model.standby, (2500, 1))
    refs[:, j] = arm_model.standby[j] - np.clip(np.arange(2500) * 0.001, 0.0, arm_model.standby[j])  # 1 rad/s down to 0
    final = {}
    for engine in ("ode", "mujoco"):
        with Simulator(arm_model, SPEC, _capped(engine), workers=1, points=TASK.points) as sim:
            r = sim.run_references(refs, record_every=1)
        rec = r.recordings[0]
        assert not r.fell[0] and np.all(np.abs(rec["torque"][:, j]) <= shoulder_effort * (1 + 1e-9))
        final[engine] = rec["q"][-1, j]
    if holds:
        assert abs(final["ode"]) < 1e-6 and abs(final["mujoco"]) < 0.01
    else:
        # static balance at 0.24 cos(q) = 0.12, q = 1.05 rad; each engine is still swinging
        # about it at 2.5 s (ODE 1.18, MuJoCo 0.90: its servo's damping), far below horizontal
        assert final["ode"] > 0.5 and final["mujoco"] > 0.5, final


@needs_mujoco
def test_the_shipped_limbo_keeps_its_posture_on_capped_motors_in_both_engines(model):
    from evohum.run.replay import open_best
    from evohum.tasks import LimboV3
    from evohum.tasks.evaluation import evaluate

    opened = open_best(evohum_root() / "examples" / "limbo-v2-ga.json")
    task = LimboV3({**opened.task.options.to_dict(), "jump": "failure"})
    out = {}
    for engine in ("ode", "mujoco"):
        with Simulator(model, task.episode_spec(0.001), PhysicsConfig(**{**task.physics_defaults, "engine": engine}),
                       workers=1, points=task.points) as sim:
            out[engine] = evaluate(task, model, sim, [opened.genome("ga")])
    for engine, scores in out.items():
        m = scores.metrics[0]
        assert m["limbo_posture"] and m["torque_feasible"], engine
    assert abs(out["ode"].fitness[0] - out["mujoco"].fitness[0]) < 1.0  # cm


def evohum_root():
    from pathlib import Path

    return Path(__file__).parents[1]


def test_a_missing_mujoco_says_which_extra_to_install(model, monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    with pytest.raises(EngineUnavailable, match=r"pip install 'evohum\[mujoco\]'"):
        Simulator(model, SPEC, PhysicsConfig(engine="mujoco"), workers=1)
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"physics": {"engine": "mujoco"}}))
    code = main(["handstand", "--population", "2", "--generations", "0", "--workers", "1", "--config", str(cfg),
                 "--out", str(tmp_path / "run"), "--no-progress"])
    assert code == 2 and "pip install 'evohum[mujoco]'" in capsys.readouterr().err


def test_the_default_engine_leaves_older_physics_tables_as_they_were():
    # Files written before the option existed (the examples, running studies) keep
    # their physics table and configuration hashes.
    assert "engine" not in PhysicsConfig().to_dict() and "drop_height" not in PhysicsConfig().to_dict()
    table = PhysicsConfig(engine="mujoco").to_dict()
    assert table["engine"] == "mujoco" and PhysicsConfig.from_dict(table) == PhysicsConfig(engine="mujoco")


# -- ODE and MuJoCo side by side --------------------------------------------------------


@needs_mujoco
@pytest.mark.parametrize("servo", SERVOS)
def test_a_free_fall_is_the_same_in_both_engines(model, servo):
    # Dropped from 0.5 m at rest, in standby, for 0.25 s (0.31 m: no contact yet). Both
    # integrate semi-implicitly: z_n = z_0 - g dt^2 n (n + 1) / 2, to rounding.
    ode, mj = both(model, servo, np.tile(model.standby, (250, 1)), settle_time=0.0, drop_height=0.5)
    z = [r.recordings[0]["links"][:, 0, 2] for r in (ode, mj)]
    n = np.arange(251)
    exact = z[0][0] - 9.81 * 0.001 ** 2 * n * (n + 1) / 2
    assert np.max(np.abs(z[0] - exact)) < 1e-9 and np.max(np.abs(z[1] - exact)) < 1e-9
    for r in (ode, mj):
        assert not r.fell[0] and not r.final_ground_contact.any()
        assert np.max(np.abs(r.final_q[0] - model.standby)) < 1e-9  # nothing loads the joints in free fall
        assert r.longest_flight_steps[0] == 250  # no geom on the floor after any step


@needs_mujoco
@pytest.mark.parametrize("servo", SERVOS)
def test_standing_is_the_same_in_both_engines(model, servo):
    # 4 s standing in standby (the C++ suite stands 20 s in ODE alone).
    ode, mj = both(model, servo, np.tile(model.standby, (4000, 1)))
    feet = {"right_foot/right_foot_box", "left_foot/left_foot_box"}
    names = evohum.tasks.common.geom_names(model)
    for r in (ode, mj):
        assert not r.fell[0] and not r.unstable[0] and r.steps[0] == 4000
        assert {names[g] for g in np.flatnonzero(r.final_ground_contact[0])} == feet
        assert r.max_torso_tilt[0] < np.radians(1.0)
        assert r.longest_flight_steps[0] == 0  # the feet never leave the floor
    assert np.max(np.abs(ode.final_links[0, 0, :3] - mj.final_links[0, 0, :3])) < 5e-3    # root, m
    assert np.max(np.abs(ode.final_points - mj.final_points)) < 5e-3                     # reference points, m
    assert np.max(np.abs(ode.final_q - mj.final_q)) < 2e-3                               # joints, rad
    arms = [model.joint_index(j) for j in ("right_shoulder_pitch", "left_shoulder_pitch")]
    t_ode, t_mj = ode.recordings[0]["torque"][-1], mj.recordings[0]["torque"][-1]
    if servo == "pd":
        # The PD torques that hold the legs: the same within 10 % (or 0.02 N m).
        legs = [model.joint_index(j) for j in ("right_knee", "left_knee", "right_ankle_pitch", "left_ankle_pitch")]
        assert np.all(np.abs(t_ode[legs] - t_mj[legs]) < np.maximum(0.02, 0.1 * np.abs(t_ode[legs])))
    else:
        # Rigid joints on two feet close a chain through the floor, so the legs' torques
        # are not determined by statics (each solver picks its own split); the arms hang
        # as open chains and hold the same torque to 1e-3 N m.
        assert np.max(np.abs(model.standby - mj.final_q[0])) < 1e-6
        assert np.all(np.abs(t_ode[arms] - t_mj[arms]) < 1e-3)


@needs_mujoco
@pytest.mark.parametrize("servo", SERVOS)
def test_ramp_tracking_is_the_same_in_both_engines(model, servo):
    # Both arms raised at 1 rad/s from hanging down to horizontal, standing, then held.
    n = 2500
    refs = np.tile(model.standby, (n, 1))
    arms = [model.joint_index(j) for j in ("right_shoulder_pitch", "left_shoulder_pitch")]
    refs[:, arms] = np.maximum(0.0, model.standby[arms][None, :] - 1.0 * 0.001 * np.arange(n)[:, None])
    ode, mj = both(model, servo, refs)
    q = [r.recordings[0]["q"][1:, arms] for r in (ode, mj)]  # after each step
    torque = [r.recordings[0]["torque"][-1][arms] for r in (ode, mj)]
    if servo == "high_gain":
        target = refs[np.minimum(np.arange(n) + 1, n - 1)][:, arms]
        assert np.max(np.abs(q[0] - target)) < 1e-6 and np.max(np.abs(q[1] - target)) < 1e-6
        # the horizontal arm's m g r, to 1e-4 relative
        assert np.all(np.abs(torque[0] - torque[1]) < 1e-4 * np.abs(torque[0]))
    else:
        # PD lags its ramp by 0.017 rad in both; the trajectories agree within 2e-3 rad
        # and the held arm's torque within 10 %.
        assert np.max(np.abs(q[0] - q[1])) < 2e-3
        assert np.all(np.abs(torque[0] - torque[1]) < 0.1 * np.abs(torque[0]))
    for r in (ode, mj):
        assert not r.fell[0]


@needs_mujoco
@pytest.mark.parametrize("servo", SERVOS)
def test_a_ramp_that_topples_the_robot_falls_the_same_in_both_engines(model, servo):
    # The bench's falling ramp: ankles and hips driven at 2 rad/s to tipping angles.
    n = 1500
    refs = np.tile(model.standby, (n, 1))
    for joint, angle in (("right_ankle_pitch", 0.8), ("left_ankle_pitch", 0.8), ("right_hip_pitch", 0.6),
                         ("left_hip_pitch", 0.6)):
        j = model.joint_index(joint)
        delta = angle - model.standby[j]
        refs[:, j] = model.standby[j] + np.sign(delta) * np.minimum(abs(delta), 2.0 * 0.001 * np.arange(n))
    ode, mj = both(model, servo, refs)
    assert ode.fell[0] and mj.fell[0]
    assert abs(int(ode.fall_step[0]) - int(mj.fall_step[0])) <= 20                  # 20 ms
    assert abs(ode.final_links[0, 0, 2] - mj.final_links[0, 0, 2]) < 5e-3            # root height lying down, m
    assert np.array_equal(ode.final_ground_contact, mj.final_ground_contact)


# -- MuJoCo runs ---------------------------------------------------------------------------


@needs_mujoco
def test_mujoco_episodes_are_bit_identical_for_any_worker_count_and_chunking(model):
    from evohum.physics.engines.mujoco import MujocoEngine

    task = Handstand({"duration": 1.0})
    spec = task.episode_spec(0.001)
    genomes = np.stack([evohum.genome.random_genome(np.random.default_rng(i), 3, 5, spec.n_slots) for i in range(4)])
    out = []
    for workers in (1, 2):
        with Simulator(model, spec, physics("mujoco", "pd"), workers=workers, points=task.points) as sim:
            out.append(sim.run_genomes(genomes))
    scenario = evohum.Scenario(model, spec, physics("mujoco", "pd"), tuple(task.points))
    engine = MujocoEngine(scenario)
    engine.CHUNK = 77  # the rollout's chunks carry the solver's warm start: no trace in the result
    decoder = evohum.physics.GenomeDecoder(scenario)
    out.append(engine.run_references(np.stack([decoder(g) for g in genomes])))
    for key in ("final_points", "final_links", "final_q", "peak_torque", "over_effort_steps", "steps", "fall_step",
                "min_point_z", "max_torso_tilt", "final_ground_contact"):
        assert np.array_equal(getattr(out[0], key), getattr(out[1], key)), key
        assert np.array_equal(getattr(out[0], key), getattr(out[2], key)), key


@needs_mujoco
def test_an_evolution_run_on_mujoco_is_byte_identical_with_one_and_two_workers(tmp_path):
    from evohum.run.replay import replay

    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"task": {"duration": 1.0, "hold_seconds": 0.2}, "physics": {"engine": "mujoco"},
                               "ga": {"chromosome_length": 4}, "hillclimb": {"batch_size": 2}}))
    for workers in (1, 2):
        assert main(["handstand-v2", "--population", "4", "--generations", "1", "--workers", str(workers),
                     "--config", str(cfg), "--out", str(tmp_path / f"w{workers}"), "--no-progress"]) == 0
    for name in ("history.csv", "best.json"):
        assert (tmp_path / "w1" / name).read_bytes() == (tmp_path / "w2" / name).read_bytes(), name
    best = json.loads((tmp_path / "w1" / "best.json").read_text())
    assert best["physics"]["engine"] == "mujoco" and best["physics"]["servo"] == "high_gain"
    assert best["versions"]["mujoco"]
    # The replay rebuilds the MuJoCo world the file names: the same fitness, bit for bit.
    report = replay(tmp_path / "w1" / "best.json", tmp_path / "replay", progress=False)
    assert all(r["fitness"] == best["algorithms"][k]["fitness"] for k, r in report.items())


@needs_mujoco
def test_a_mujoco_episode_that_breaks_its_speed_bounds_reports_its_last_sane_state(model):
    from evohum.physics.engines.mujoco import MujocoEngine

    engine = MujocoEngine(evohum.Scenario(model, SPEC, physics("mujoco", "pd"), tuple(TASK.points)))
    engine.max_angular_speed = 0.5  # rad/s: a joint driven faster breaks it
    refs = np.tile(model.standby, (600, 1))
    refs[:, model.joint_index("right_shoulder_pitch")] = model.standby[6] - 2.0 * 0.001 * np.arange(600)
    r = engine.run_references(refs[None], record_every=50)
    assert r.unstable[0] and "speed bounds" in r.unstable_reason[0] and 0 < r.steps[0] < 600
    assert all(np.all(np.isfinite(getattr(r, k))) for k in ("final_points", "final_links", "final_q", "peak_torque"))
    assert r.recordings[0]["time"][-1] == pytest.approx(r.steps[0] * 0.001)


@needs_mujoco
def test_a_robot_thrown_into_the_air_is_unstable_at_the_same_step_in_both_engines(model):
    # Gravity pointing up lifts the robot off the floor; the v2 tasks' max_height (here
    # 0.5 m for a centre of mass) then ends the episode at its last sane state.
    out = lifted_by_upward_gravity(model, replace(SPEC, max_height=0.5))
    for r in out:
        assert r.unstable[0] and "thrown" in r.unstable_reason[0] and 100 < r.steps[0] < 400
    assert abs(int(out[0].steps[0]) - int(out[1].steps[0])) <= 1


@needs_mujoco
def test_a_flight_longer_than_the_limit_is_unstable_at_the_same_step_in_both_engines(model):
    # Gravity pointing up lifts the robot off the floor: with max_flight_seconds 0.05 s
    # the episode ends unstable at the 51st step with nothing on the floor.
    out = lifted_by_upward_gravity(model, replace(SPEC, max_flight_seconds=0.05))
    for r in out:
        assert r.unstable[0] and "flew" in r.unstable_reason[0] and 50 <= r.steps[0] < 400
        assert r.longest_flight_steps[0] == 50  # the steps up to the limit; the next one ends it
    assert abs(int(out[0].steps[0]) - int(out[1].steps[0])) <= 1


@pytest.mark.parametrize("engine", ["ode", pytest.param("mujoco", marks=needs_mujoco)])
def test_fall_clearance_is_a_fall_within_that_distance_of_the_floor(model, engine):
    """The fall clearance, in both engines: standing in standby, the torso's body box
    rests about 20 cm above the floor (its lowest corner, from the settled link poses),
    so a clearance above that height is a fall at the first step, one below it none.
    A negative clearance is refused."""
    from evohum.physics.geometry import box_world_vertices

    spec = replace(SPEC, fall_on_contact=("torso/body",), stop_at_fall=True)
    with Simulator(model, spec, physics(engine, "pd"), workers=1, points=TASK.points) as sim:
        poses = sim.initial_link_poses()
    body = [b for b in model.boxes if (b.link, b.name) == ("torso", "body")]
    lowest = float(box_world_vertices(poses[None], model.link_names, body)[..., 2].min())
    assert 0.15 < lowest < 0.3
    refs = np.tile(model.standby, (200, 1))
    for clearance, falls in ((lowest - 0.01, False), (lowest + 0.01, True)):
        with Simulator(model, replace(spec, fall_clearance=clearance), physics(engine, "pd"), workers=1,
                       points=TASK.points) as sim:
            r = sim.run_references(refs)
        assert bool(r.fell[0]) is falls, clearance
        if falls:
            assert r.fall_step[0] == 1 and r.steps[0] == 1
    with pytest.raises(ValueError, match="fall_clearance"):
        with Simulator(model, replace(spec, fall_clearance=-0.01), physics(engine, "pd"), workers=1,
                       points=TASK.points) as sim:
            sim.run_references(refs)


def test_the_outcome_rules_are_the_cores_and_both_engines_apply_them():
    """A fall, a flight and the torso's tilt are defined once (cpp/outcome.hpp): the ODE
    episode applies them per step, the MuJoCo engine per chunk through these bindings."""
    import math

    from evohum import _core

    tilt = np.array([0.1, 0.6, 0.2, 0.2])
    contact = np.array([[0, 0], [0, 0], [0, 1], [1, 0]], dtype=bool)
    # the tilt beyond 0.5 rad, or a fall geom (only the first) touching the floor
    assert _core.fall_mask(tilt, contact, np.empty((0, 0)), [True, False], 0.5, 0.0).tolist() == [False, True, False, True]
    # with a 1 cm clearance, a fall geom's lowest point within it is a fall too (the second geom is no fall geom)
    lowest = np.array([[0.02, 0.0], [0.005, 0.0], [np.inf, 0.0], [0.5, 0.0]])
    assert _core.fall_mask(np.zeros(4), np.zeros((4, 2), bool), lowest, [True, False], 0.5, 0.01).tolist() == \
        [False, True, False, False]
    with pytest.raises(ValueError, match="lowest_z should be"):
        _core.fall_mask(np.zeros(4), np.zeros((4, 2), bool), np.empty((0, 0)), [True, False], 0.5, 0.01)
    # a flight run grows while nothing touches the floor and restarts at 0 on a touch
    assert _core.flight_runs(np.array([1, 1, 0, 1, 1, 1], dtype=bool), 2).tolist() == [3, 4, 0, 1, 2, 3]
    assert _core.torso_tilt(np.array([1.0, 0.0, -1.0, 1.5])).tolist() == [0.0, math.acos(0.0), math.pi, 0.0]
    source = (Path(evohum.__file__).parent / "physics" / "engines" / "mujoco.py").read_text()
    assert "np.arccos" not in source and "max_torso_tilt) |" not in source  # no definition of its own
