"""The v3 tasks (docs/guide/tasks.md): v2's tasks on the HOAP-1's own motors, capped at
their efforts and speed limits; their torque_feasible verdict; the torques a run and a
replay write (torques.csv, torques.png, the replay page's saturated links)."""

import json
import re
from pathlib import Path

import evohum
import numpy as np
import pytest
from evohum.physics.config import PhysicsConfig
from evohum.physics.simulator import Simulator
from evohum.physics.torques import (
    TorqueTrace,
    any_since_previous,
    read_torques_csv,
    write_torques_csv,
)
from evohum.search.genome import quiet_genome, random_genome
from evohum.tasks import HandstandV2, HandstandV3, LimboV2, LimboV3, get_task
from evohum.tasks.evaluation import evaluate

from conftest import with_joint_effort

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_tasks_v3")

ROOT = Path(__file__).parents[1]


@pytest.fixture(scope="module")
def model():
    return evohum.load_model()


def v3_physics(**changes) -> PhysicsConfig:
    return PhysicsConfig(**{**HandstandV3.physics_defaults, **changes})


def test_v3_tasks_are_v2s_on_capped_motors_with_a_jump_a_failure():
    for v2, v3 in ((HandstandV2, HandstandV3), (LimboV2, LimboV3)):
        assert get_task(v3.name) is v3 and v3.version == 3
        assert v3.physics_defaults == {**v2.physics_defaults, "high_gain_effort_limit": True,
                                       "high_gain_velocity_limit": True, "effort_weld": "within_effort"}
        assert v3().options.jump == "failure" and v2().options.jump == "verdict"
        assert v2().flight_failure_after() == np.inf and v3().flight_failure_after() == 0.1
        assert v3.verdicts == v2.verdicts + ("torque_feasible",)
        assert v3.search_defaults == v2.search_defaults
        # everything else is v2's: the same options, jump aside
        same = {k: v for k, v in v3().options.to_dict().items() if k != "jump"}
        assert same == {k: v for k, v in v2().options.to_dict().items() if k != "jump"}
    with pytest.raises(ValueError, match="handstand-v3 option 'groups' names 'arms'"):
        HandstandV3({"groups": ["arms"]})


@pytest.mark.parametrize("effort, scale, holds", [(0.5, 1.0, True), (0.12, 1.0, False), (0.12, 4.0, True)])
def test_a_horizontal_arm_holds_within_its_shoulder_effort_and_sags_beyond_it(model, effort, scale, holds):
    # The right arm raised to horizontal (shoulder pitch 0) while standing needs about
    # 0.24 N m at the shoulder; the motor gives at most its effort (times effort_scale).
    arm_model = with_joint_effort(model, "right_shoulder_pitch", effort)
    effort *= scale
    task = HandstandV3({"duration": 2.0, "hold_seconds": 0.0})
    spec = task.episode_spec(0.001)
    j = arm_model.joint_index("right_shoulder_pitch")
    refs = np.tile(arm_model.standby, (spec.n_steps, 1))
    refs[:, j] = 0.0
    with Simulator(arm_model, spec, v3_physics(effort_scale=scale), workers=1, points=task.points) as sim:
        rec = sim.run_references(refs, record_every=1).recordings[0]
    q_end, torque_end = rec["q"][-1, j], np.abs(rec["torque"][-500:, j])
    assert np.all(np.abs(rec["torque"][:, j]) <= effort * (1 + 1e-9))
    if holds:
        assert abs(q_end) < 1e-6 and 0.2 < torque_end.max() < effort  # held, with torque to spare
    else:
        assert q_end > 0.3 and np.allclose(torque_end, effort)  # sagged, the motor at its effort


@pytest.mark.parametrize("drop_height", [0.001, 0.3])
def test_no_joint_exceeds_its_effort_at_any_step_on_the_floor_or_in_the_air(model, drop_height):
    task = HandstandV3({"duration": 4.0, "hold_seconds": 1.0})
    spec = task.episode_spec(0.001)
    rng = np.random.default_rng(7)
    genomes = np.stack([random_genome(rng, 3, 15, spec.n_slots) for _ in range(3)])
    with Simulator(model, spec, v3_physics(drop_height=drop_height), workers=1, points=task.points) as sim:
        result = sim.run_genomes(genomes, record_every=1)
        scores = task.evaluate(result, model)
    effort = np.asarray(model.effort) * (1 + 1e-9)
    for rec in result.recordings:
        assert np.all(np.abs(rec["torque"]) <= effort)
        assert np.any(np.abs(rec["torque"]) >= effort * (1 - 1e-6) / (1 + 1e-9))  # the cap was reached
    assert all(m["torque_feasible"] for m in scores.metrics)


def test_weld_within_effort_moves_as_the_unwelded_capped_motors_do_on_a_genome_that_never_saturates(model):
    task = LimboV3({"duration": 6.0, "hold_seconds": 1.0})
    spec = task.episode_spec(0.001)
    rng = np.random.default_rng(0)
    runs = {}
    for genome in (quiet_genome(rng, 3, 30, spec.n_slots, 0.02) for _ in range(20)):
        for weld in ("within_effort", "never"):
            with Simulator(model, spec, v3_physics(effort_weld=weld), workers=1, points=task.points) as sim:
                runs[weld] = sim.run_genomes(genome[None], record_every=1)
        torque = np.abs(runs["never"].recordings[0]["torque"])
        if not np.any(torque >= np.asarray(model.effort) * (1 - 1e-6)) and not runs["never"].fell[0]:
            break
    else:
        pytest.fail("no quiet genome of 20 stayed below every effort")
    a, b = (runs[w].recordings[0] for w in ("within_effort", "never"))
    assert a["q"].shape == b["q"].shape
    # the accuracy table's tolerance (docs/research/benchmark-history.md, "The v3 servos"): final points within 1 cm
    assert np.max(np.abs(runs["within_effort"].final_points - runs["never"].final_points)) < 0.01
    assert np.max(np.abs(a["q"] - b["q"])) < 0.01


def test_torque_trace_flags_saturation_and_round_trips_its_csv(tmp_path):
    time = np.arange(1, 11) * 0.001
    torque = np.zeros((10, 2))
    torque[2:4, 0] = 3.0          # at the effort: a capped motor saturated
    torque[7, 1] = -4.5000000001  # round-off past it is still "at", not "over"
    torque[9, 1] = 9.0            # over: what an uncapped servo asks for
    trace = TorqueTrace(time=time, joint_names=["a", "b"], torque=torque, effort=[3.0, 4.5])
    assert np.flatnonzero(trace.saturated[:, 0]).tolist() == [2, 3] and np.flatnonzero(trace.saturated[:, 1]).tolist() == [7, 9]
    assert trace.over_effort[:, 1].tolist() == [False] * 9 + [True] and not trace.over_effort[:, 0].any()
    assert trace.peak().tolist() == [3.0, 9.0]
    # sampled every 5 steps, no saturated step is lost
    assert any_since_previous(time, trace.saturated, [0.001, 0.005, 0.010]).tolist() == \
        [[False, False], [True, False], [False, True]]
    assert any_since_previous(time, trace.saturated, [0.0035]).tolist() == [[True, False]]
    path = write_torques_csv(tmp_path / "torques.csv", trace)
    back = read_torques_csv(path, effort=[3.0, 4.5])
    assert back.joint_names == ["a", "b"] and np.allclose(back.torque, np.round(torque, 4)) and np.allclose(back.time, time)
    with pytest.raises(ValueError, match="torque should be"):
        TorqueTrace(time=time, joint_names=["a"], torque=torque, effort=[3.0])
    (tmp_path / "bad.csv").write_text("t,x\n1,2\n")
    with pytest.raises(ValueError, match="not a torques.csv"):
        read_torques_csv(tmp_path / "bad.csv", effort=[1.0])


def test_a_v3_run_writes_its_torques_within_the_efforts_and_lights_saturated_joints(tmp_path, model):
    from evohum.cli import main

    out = tmp_path / "run"
    assert main(["run", "handstand", "--algorithm", "ga", "--population", "4", "--generations", "1", "--seed", "5",
                 "--out", str(out), "--no-progress"]) == 0
    best = json.loads((out / "best.json").read_text())
    assert best["task"] == "handstand-v3" and best["algorithms"]["ga"]["metrics"]["torque_feasible"] is True
    trace = read_torques_csv(out / "torques.csv", effort=model.effort)
    assert trace.joint_names == list(model.joint_names) and len(trace.time) == 25_000
    assert np.all(np.abs(trace.torque) <= np.asarray(model.effort) + 1e-4)  # the CSV's 4 decimals
    assert (out / "torques.png").stat().st_size > 10_000
    page = (out / "replay.html").read_text()
    data = json.loads(re.search(r'<script type="application/json" id="evohum-data">(.*?)</script>', page, re.S)[1]
                      .replace("<\\/", "</"))
    hl = data["tracks"][0]["highlight"]
    assert sorted(data["links"][i] for i in hl["links"]) == sorted(set(model.joint_links))


def test_the_shipped_v2_handstand_is_not_torque_feasible_and_so_not_sendable(model):
    from evohum.run.replay import open_best

    opened = open_best(ROOT / "examples" / "handstand-v2-sendable.json")
    with Simulator(model, opened.task.episode_spec(opened.physics.dt), opened.physics, workers=1,
                   points=opened.task.points) as sim:
        m = evaluate(opened.task, model, sim, [opened.genome("ga")]).metrics[0]
    assert m["handstand"] and not m["torque"]["within_limits"]
    assert "torque_feasible" not in m  # a v2 metric set is what it was



@pytest.mark.parametrize("physics, feasible", [
    ({"servo": "pd", "high_gain_effort_limit": False, "high_gain_velocity_limit": False, "effort_weld": "never"}, True),  # clamped at the effort by the engine: a saturation, as the robot's servo has
    ({"high_gain_effort_limit": False, "high_gain_velocity_limit": False, "effort_weld": "never"}, False),  # unbounded high-gain: beyond the motor
    ({}, True),  # v3's capped motors
])
def test_the_task_and_the_robustness_report_judge_torque_feasibility_by_one_rule(model, physics, feasible):
    from evohum.analysis.robustness import assess_worlds

    # A raised arm on a shoulder weaker than it needs: a demand above its effort at most steps.
    arm_model = with_joint_effort(model, "right_shoulder_pitch", 0.12)
    task = HandstandV3({"duration": 2.0, "hold_seconds": 0.0})
    spec = task.episode_spec(0.001)
    j = arm_model.joint_index("right_shoulder_pitch")
    refs = np.tile(arm_model.standby, (spec.n_steps, 1))
    refs[:, j] = 0.0
    genome = random_genome(np.random.default_rng(3), len(task.groups()), 6, spec.n_slots)
    with Simulator(arm_model, spec, v3_physics(**physics), workers=1, points=task.points) as sim:
        result = sim.run_references(refs[None])
        m = task.evaluate(result, arm_model).metrics[0]
        on_genome = task.evaluate(sim.run_genomes(genome[None]), arm_model).metrics[0]["torque_feasible"]
        assessed = assess_worlds(sim, None, task, arm_model, genome, [None], 0)[0]["torque_feasible"]
    assert result.servo == sim.physics.servo
    assert m["torque_feasible"] is feasible
    if physics.get("servo") == "pd":
        assert m["torque"]["over_effort_share"]["right_shoulder_pitch"] > 0.5  # saturated, yet feasible
    assert assessed is on_genome  # the report says what the task says


def test_the_feasibility_rule_needs_the_servo_and_the_replay_line_follows_it():
    from evohum.cli.replay import _torque_line
    from evohum.physics.spec import BatchResult
    from evohum.tasks.base import torque_feasible

    saturated = {"peak_nm": {"right_knee": 4.5}, "over_effort_share": {"right_knee": 0.25}, "within_limits": False}
    assert torque_feasible("pd", saturated) and not torque_feasible("high_gain", saturated)
    with pytest.raises(ValueError, match="servo '' is none of"):
        torque_feasible("", saturated)
    assert "saturated at the effort limit in right_knee 25.0 %" in _torque_line(saturated, "pd")
    assert "not feasible as is on the real robot" in _torque_line(saturated, "high_gain")
    # one batch, one servo
    fields = {k: np.zeros(1) for k in BatchResult.__dataclass_fields__}
    fields.update(point_names=[], unstable_reason=[""], recordings=[])
    with pytest.raises(ValueError, match="the parts differ in servo"):
        BatchResult.concatenate([BatchResult(**{**fields, "servo": "pd"}), BatchResult(**{**fields, "servo": "high_gain"})])
    assert BatchResult.concatenate([BatchResult(**{**fields, "servo": "pd"})] * 2).servo == "pd"


@pytest.mark.parametrize("physics, at_stop", [
    ({}, True),  # v3: the weak elbow driven onto its straight stop reads above its effort only there
    ({"high_gain_effort_limit": False, "high_gain_velocity_limit": False, "effort_weld": "never"}, False),
])
def test_torque_above_an_effort_is_told_apart_at_a_range_stop(model, physics, at_stop):
    from evohum.cli.replay import _torque_line
    from evohum.physics.torques import at_range_stop

    joint = "right_elbow" if at_stop else "right_shoulder_pitch"
    weak = with_joint_effort(model, joint, 0.02)
    task = HandstandV3({"duration": 1.0, "hold_seconds": 0.0})
    spec = task.episode_spec(0.001)
    j = weak.joint_index(joint)
    refs = np.tile(weak.standby, (spec.n_steps, 1))
    refs[:, weak.joint_index("right_shoulder_pitch")] = 0.0  # the arm raised forward, horizontal
    if at_stop:
        refs[:, j] = weak.upper[j]  # the elbow straight, on its stop
    with Simulator(weak, spec, v3_physics(**physics), workers=1, points=task.points) as sim:
        rec = sim.run_references(refs, record_every=1).recordings[0]
    trace = TorqueTrace(time=rec["time"][1:], joint_names=list(weak.joint_names), torque=rec["torque"][1:],
                        effort=np.asarray(weak.effort), at_stop=at_range_stop(rec["q"][1:], weak.lower, weak.upper))
    counted = trace.over_effort_at_stop()[joint]
    assert counted["steps"] >= 1
    assert counted["at_stop"] == (counted["steps"] if at_stop else 0)
    torque = {"peak_nm": {joint: 1.0}, "over_effort_share": {joint: 0.01}, "within_limits": False}
    line = _torque_line(torque, "high_gain", {joint: counted})
    assert ("at a range stop" in line) is at_stop
    assert TorqueTrace(time=trace.time, joint_names=trace.joint_names, torque=trace.torque,
                       effort=trace.effort).over_effort_at_stop()[joint]["at_stop"] is None  # angles unknown
