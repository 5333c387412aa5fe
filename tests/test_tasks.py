"""Tasks: the paper's fitness equations on simulated episodes, and user task files."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import evohum
from evohum.tasks import Handstand, Limbo, get_task, load_task_file

REPO = Path(__file__).resolve().parents[1]


def standing_result(task, model, seconds=1.0):
    spec = dataclasses.replace(task.episode_spec(0.001), n_slots=int(seconds / task.options.slot_seconds))
    with evohum.Simulator(model, spec, workers=1, points=task.points) as sim:
        refs = np.tile(model.standby, (spec.n_steps, 1))
        return sim.run_references(refs)


def test_handstand_scores_a_standing_robot_by_eq_1_and_2(model):
    task = Handstand()
    r = standing_result(task, model)
    s = task.evaluate(r, model)
    m = s.metrics[0]
    # Standing: the waist is above the ankles, so eq. (2) removes it: F = chest + ankle.
    assert m["waist_penalty"] and not s.fell[0]
    assert s.fitness[0] == pytest.approx(m["chest_alt_cm"] + m["ankle_alt_cm"])
    assert 20 < m["waist_alt_cm"] < 25 and 30 < m["chest_alt_cm"] < 40 and 2 < m["ankle_alt_cm"] < 6
    assert not m["handstand"]
    assert sorted(c.split("/")[0] for c in m["floor_contacts"]) == ["left_foot", "right_foot"]


def test_limbo_scores_stable_above_fallen_and_reports_the_bar(model):
    task = Limbo()
    r = standing_result(task, model)
    s = task.evaluate(r, model)
    m = s.metrics[0]
    assert not s.fell[0]
    assert s.fitness[0] == pytest.approx(100 - m["hand_target_distance_cm"] + 100)
    assert s.fitness[0] > task.options.duration * task.options.k3  # beats any fallen robot
    assert 44 < m["highest_point_cm"] < 49 and not m["clears_bar"]  # the standing robot is ~46 cm tall
    fallen = dataclasses.replace(r, fell=np.array([True]), elapsed=np.array([3.5]))
    assert task.evaluate(fallen, model).fitness[0] == pytest.approx(3.5)


def test_a_fall_of_the_handstand_is_scaled_by_the_time_survived(model):
    task = Handstand()
    r = standing_result(task, model)
    stable = task.evaluate(r, model).fitness[0]
    fallen = dataclasses.replace(r, fell=np.array([True]), elapsed=np.array([5.0]))
    assert task.evaluate(fallen, model).fitness[0] == pytest.approx(stable * 5.0 / 20.0)


def test_an_unstable_episode_counts_as_a_fall(model):
    task = Limbo()
    r = standing_result(task, model)
    blown = dataclasses.replace(r, unstable=np.array([True]), unstable_reason=["state became non-finite"])
    s = task.evaluate(blown, model)
    assert s.fell[0] and s.metrics[0]["unstable"] and "non-finite" in s.metrics[0]["unstable_reason"]


def test_a_nan_fitness_never_reaches_the_search(model):
    class Broken(Limbo):
        def score(self, result, model):
            s = super().score(result, model)
            s.fitness[:] = np.nan
            return s

    r = standing_result(Limbo(), model)
    with pytest.raises(ValueError, match="non-finite fitness"):
        Broken().evaluate(r, model)


def test_task_names_and_versions():
    assert get_task("handstand-v1") is Handstand and get_task("limbo-v1") is Limbo
    assert get_task("handstand").version == 3  # the newest version is the default
    with pytest.raises(ValueError, match="did you mean 'limbo'"):
        get_task("limob")
    with pytest.raises(ValueError, match="not available"):
        get_task("limbo-v9")


def test_the_example_task_file_loads_and_runs(tmp_path):
    cls = load_task_file(REPO / "examples" / "tasks" / "reach_up.py")
    assert cls(None).id == "reach-up-v1"
    from evohum.cli.run import main

    code = main([str(REPO / "examples" / "tasks" / "reach_up.py"), "--population", "4", "--generations", "1",
                 "--workers", "1", "--out", str(tmp_path / "r"), "--no-progress"])
    assert code == 0
    assert json.loads((tmp_path / "r" / "best.json").read_text())["task"] == "reach-up-v1"
    with pytest.raises(ValueError, match="must define TASK"):
        bad = tmp_path / "bad.py"
        bad.write_text("x = 1\n")
        load_task_file(bad)


def test_limbo_v2_s_limbo_reward_pays_k2_by_the_limbo_posture_reached(model):
    paper = get_task("limbo-v2")({"reward": "paper"})
    limbo = get_task("limbo-v2")()
    assert limbo.options.reward == "limbo" and limbo.to_dict()["reward"] == "limbo"  # the default, always recorded
    r = standing_result(paper, model)
    s_paper, s_limbo = paper.evaluate(r, model), limbo.evaluate(r, model)
    m = s_limbo.metrics[0]
    # Standing: no lean, no drop towards the bar, so g is ~0 and k2 / 2 is paid.
    assert m["limbo_progress"] < 0.1 and not m["limbo_posture"]
    k2 = limbo.options.k2
    assert s_limbo.fitness[0] == pytest.approx(s_paper.fitness[0] - k2 + k2 * 0.5 * (1 + m["limbo_progress"]))
    assert s_limbo.fitness[0] > limbo.episode_seconds * limbo.options.k3  # still beats any fall
    # g: the mean of the lean's share of min_lean_deg and the drop's share, each capped at 1.
    g = limbo.limbo_progress(np.array([10.0, 40.0, 40.0, -30.0]), np.array([0.47, 0.40, 0.30, 0.30]))
    assert g == pytest.approx([0.25, 1.0, 1.0, 0.5])
    # H14's progress = "min": the smaller share, so a bow under the bar (no lean) earns
    # nothing over standing; the default is omitted from the recorded options.
    strict = get_task("limbo-v2")({"progress": "min"})
    g = strict.limbo_progress(np.array([10.0, 40.0, 40.0, -30.0]), np.array([0.47, 0.40, 0.30, 0.30]))
    assert g == pytest.approx([0.0, 1.0, 1.0, 0.0])
    assert "progress" not in limbo.to_dict() and strict.to_dict()["progress"] == "min"
    with pytest.raises(ValueError, match="progress"):
        get_task("limbo-v2")({"progress": "max"})
    fallen = dataclasses.replace(r, fell=np.array([True]), elapsed=np.array([3.5]))
    assert limbo.evaluate(fallen, model).fitness[0] == pytest.approx(3.5)  # a fall scores eq. (5) alone
    with pytest.raises(ValueError, match="k2"):
        get_task("limbo-v2")({"reward": "limbo", "k2": 40.0})
    with pytest.raises(ValueError, match="reward"):
        get_task("limbo-v2")({"reward": "limb"})


def test_a_v2_success_reached_by_a_jump_is_no_success_and_keeps_its_fitness(model):
    """v2 reports the longest flight; beyond max_flight_seconds (a jump the real robot's
    servos cannot make) no verdict holds, and the fitness is what it was."""
    import json
    from pathlib import Path

    from evohum.run.replay import open_best

    opened = open_best(Path(__file__).resolve().parents[1] / "examples" / "handstand-v2-ga.json")
    task, physics = opened.task, opened.physics
    with evohum.Simulator(model, task.episode_spec(physics.dt), physics, workers=1, points=task.points) as sim:
        r = sim.run_genomes(opened.genome("ga")[None])
    s = task.evaluate(r, model)
    m = s.metrics[0]
    assert m["handstand"] and not m["jumped"] and 0 <= m["longest_flight_s"] <= task.max_flight_seconds
    assert s.fitness[0] == json.loads(opened.path.read_text())["algorithms"]["ga"]["fitness"]
    n_jump = int(round(0.5 / physics.dt))  # half a second in the air
    jumped = task.evaluate(dataclasses.replace(r, longest_flight_steps=np.array([n_jump])), model)
    assert jumped.metrics[0]["jumped"] and jumped.metrics[0]["longest_flight_s"] == pytest.approx(0.5)
    assert not jumped.metrics[0]["handstand"] and jumped.fitness[0] == s.fitness[0]
    # v1 neither reports nor checks flights (its results stay as they were).
    assert Handstand.max_flight_seconds is None
    assert "longest_flight_s" not in Handstand().evaluate(standing_result(Handstand(), model), model).metrics[0]


def test_v2_option_jump_failure_ends_a_long_flight_as_a_physics_failure(model):
    """H15's option: ``jump = "failure"`` gives the episode spec the task's flight limit;
    the default only reports flights (and is left out of the recorded options)."""
    import math

    for task_id in ("handstand-v2", "limbo-v2"):
        default, strict = get_task(task_id)(), get_task(task_id)({"jump": "failure"})
        assert math.isinf(default.episode_spec(0.001).max_flight_seconds) and "jump" not in default.to_dict()
        assert strict.episode_spec(0.001).max_flight_seconds == strict.max_flight_seconds == 0.1
        assert evohum.Scenario.of_task(evohum.load_model(), strict).max_flight_steps == 100
        with pytest.raises(ValueError, match="jump"):
            get_task(task_id)({"jump": "hop"})
    assert math.isinf(Handstand().episode_spec(0.001).max_flight_seconds)  # v1: never


def test_the_hill_climbers_launch_into_a_handstand_is_a_jump_and_with_jump_failure_a_failure(model):
    """Study C's seed-5 hill-climbing best (tests/data/jump-handstand-v2.json) flies
    0.68 s and lands in the handstand pose: v2 denies it the verdict, keeps its
    fitness, and with ``jump = "failure"`` (H15) the episode ends mid-air as a physics
    failure, scored 0 (scored as a fall there, its height in the air would pay)."""
    import json
    from pathlib import Path

    from evohum.run.replay import open_best

    opened = open_best(Path(__file__).parent / "data" / "jump-handstand-v2.json")
    task, physics, genome = opened.task, opened.physics, opened.genome("hillclimb")
    stored = json.loads(opened.path.read_text())["algorithms"]["hillclimb"]["fitness"]
    strict = task.with_options(jump="failure")
    out = []
    for t in (task, strict):
        with evohum.Simulator(model, t.episode_spec(physics.dt), physics, workers=1, points=t.points) as sim:
            out.append(t.evaluate(sim.run_genomes(genome[None]), model))
    verdict, fall = out
    m = verdict.metrics[0]
    assert verdict.fitness[0] == stored and not verdict.fell[0]
    assert m["jumped"] and m["longest_flight_s"] > 0.5 and not m["handstand"]
    assert m["ankle_alt_cm"] > m["waist_alt_cm"]  # the pose it lands in would otherwise pass
    assert fall.fell[0] and fall.fitness[0] == 0.0 and fall.metrics[0]["unstable"]
    assert "flew" in fall.metrics[0]["unstable_reason"] and not fall.metrics[0]["handstand"]
    assert 18.0 < fall.metrics[0]["elapsed_s"] < 19.0  # it takes off at about 18.4 s


def test_trunk_clearance_counts_a_trunk_near_the_floor_as_a_fall_and_is_judged_without(model):
    """handstand-v2's ``trunk_clearance`` (H16): the shipped handstand (study C seed 9)
    dives with its chest 6 mm above the floor, so a 1 cm margin makes its dive a fall,
    and a 5 mm one does not. The option is search-only: left out of the recorded
    options at 0, and :meth:`Task.judged` (the robustness report's rule) resets it."""
    from evohum.run.replay import open_best

    opened = open_best(REPO / "examples" / "handstand-v2-ga.json")
    physics, genome = opened.physics, opened.genome("ga")
    out = {}
    for clearance in (0.0, 0.005, 0.01):
        task = opened.task.with_options(trunk_clearance=clearance)
        assert task.episode_spec(physics.dt).fall_clearance == clearance
        with evohum.Simulator(model, task.episode_spec(physics.dt), physics, workers=1, points=task.points) as sim:
            out[clearance] = task.evaluate(sim.run_genomes(genome[None]), model)
    assert not out[0.0].fell[0] and out[0.0].metrics[0]["handstand"]
    assert out[0.005].fitness[0] == out[0.0].fitness[0]  # the margin changes nothing it does not cross
    fell = out[0.01]
    assert fell.fell[0] and not fell.metrics[0]["handstand"]
    assert 1.5 < fell.metrics[0]["elapsed_s"] < 2.0  # at the dive onto the forearms
    assert fell.fitness[0] < 5  # scored as a fall there: the share of the episode survived

    strict = get_task("handstand-v2")({"trunk_clearance": 0.01, "robust": 2})
    assert "trunk_clearance" not in get_task("handstand-v2")().to_dict()
    judged = strict.judged()
    assert judged.options.trunk_clearance == 0.0 and judged.options.robust == 0
    assert judged.episode_spec(0.001).fall_clearance == 0.0
    plain = get_task("handstand-v2")()
    assert plain.judged() is plain
    with pytest.raises(ValueError, match="trunk_clearance"):
        get_task("handstand-v2")({"trunk_clearance": -0.01})
    with pytest.raises(ValueError, match="trunk_clearance"):
        get_task("limbo-v2")({"trunk_clearance": 0.01})  # a handstand-v2 option only


def test_limbo_search_margins_move_the_progress_target_and_are_judged_without():
    """limbo-v2's ``bar_margin`` and ``lean_margin_deg`` (H17): the progress's drop
    share reaches 1 only ``bar_margin`` under the bar, its lean share only
    ``lean_margin_deg`` past ``min_lean_deg``; the verdict's bar and lean do not move,
    and :meth:`Task.judged` resets both."""
    plain = get_task("limbo-v2")()
    strict = get_task("limbo-v2")({"bar_margin": 0.02, "lean_margin_deg": 5.0})
    lean, top = np.array([20.0, 25.0, 25.0]), np.array([0.40, 0.40, 0.38])
    assert np.allclose(plain.limbo_progress(lean, top), [1.0, 1.0, 1.0])
    # 20 of 25 degrees, and a drop of 7 of 9 cm; then the full lean with 7 of 9; then both
    assert np.allclose(strict.limbo_progress(lean, top), [0.5 * (20 / 25 + 7 / 9), 0.5 * (1 + 7 / 9), 1.0])
    assert "bar_margin" not in plain.to_dict() and "lean_margin_deg" not in plain.to_dict()
    judged = strict.judged()
    assert judged.options.bar_margin == 0.0 and judged.options.lean_margin_deg == 0.0
    assert np.allclose(judged.limbo_progress(lean, top), [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="bar_margin"):
        get_task("limbo-v2")({"bar_margin": 0.5})
    with pytest.raises(ValueError, match="lean_margin_deg"):
        get_task("limbo-v2")({"lean_margin_deg": -1.0})
