"""The robot-ready run (evohum.analysis.robot): stages chained by warm starts, the whole
course in one run directory, the report of the best in worlds the search never saw,
and a resume that gives the uninterrupted run's bytes."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from evohum.analysis.robot import PLANS, Plan, RobotReadyRun, Stage, plan_for, sendable_lines
from evohum.cli.run import main as run_main
from evohum.physics.model import load_model
from evohum.physics.perturb import draw, robust_worlds
from evohum.tasks import get_task

# The kick's episode is 9 s (the handstand's 25 s): the cheapest task with a ball to move.
TINY = Plan("kick-v1", (
    Stage("strong", 4, 1, effort_scale=1.5),
    Stage("robust", 4, 1, task={"robust": 1, "robust_draw": "run"}),
), report_worlds=2)

FILES = ("best.json", "history.csv", "stages.csv", "trajectory.csv", "robustness.json", "summary.json")


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("robot") / "run"
    lines: list[str] = []
    summary = RobotReadyRun(TINY, seed=5, out=out, workers=1).run(progress=False, say=lines.append)
    return out, summary, lines


def test_the_stages_chain_by_warm_starts_and_the_last_one_is_on_the_robots_motors(finished):
    out, summary, _ = finished
    first = json.loads((out / "stages/1-strong/config.json").read_text())
    second = json.loads((out / "stages/2-robust/config.json").read_text())
    assert first["config"]["physics"]["effort_scale"] == 1.5
    assert second["config"]["physics"].get("effort_scale", 1.0) == 1.0
    assert second["start"]["path"] == str(out / "stages/1-strong/best.json")
    assert second["config"]["task"]["robust"] == 1
    # each stage draws its own random stream
    assert first["config"]["run"]["seed"] == 5 and second["config"]["run"]["seed"] == 1005
    # the run directory's best is the last stage's
    assert (out / "best.json").read_bytes() == (out / "stages/2-robust/best.json").read_bytes()
    assert summary["best_fitness"] == json.loads((out / "best.json").read_text())["algorithms"]["ga"]["fitness"]


def test_the_course_continues_the_generations_and_evaluations_across_stages(finished):
    out, _, _ = finished
    rows = (out / "history.csv").read_text().splitlines()
    assert rows[0] == "algorithm,generation,evaluations,best_fitness,best_so_far,mean_fitness,fall_rate"
    body = [r.split(",") for r in rows[1:]]
    assert [int(r[1]) for r in body] == [0, 1, 2, 3]
    assert [int(r[2]) for r in body] == [4, 8, 12, 16]
    stages = (out / "stages.csv").read_text().splitlines()
    assert stages[0].startswith("stage,name,effort_scale,robust_worlds")
    assert [s.split(",")[1] for s in stages[1:]] == ["strong", "robust"]
    for name in FILES + ("fitness.png", "robustness.png"):
        assert (out / name).stat().st_size > 0, name


def test_the_report_judges_the_best_in_worlds_the_search_never_scored_in(finished):
    out, summary, lines = finished
    report = json.loads((out / "robustness.json").read_text())
    assert report["worlds"] == 2 and report["seed"] == 0
    assert isinstance(summary["sendable"], bool)
    assert summary["sendable"] == report["algorithms"]["ga"]["sendable"]
    assert any("perturbed worlds" in line for line in lines)
    # The search's common worlds (run seed 1005, the last stage's) are not the report's.
    task = get_task(TINY.task)(TINY.stages[-1].task)
    model = load_model()
    from evohum.physics.config import PhysicsConfig

    physics = PhysicsConfig.from_dict(task.physics_defaults)
    spec = task.episode_spec(physics.dt)
    genome = np.zeros((len(spec.groups), 30, 2), dtype=np.int64)
    searched = robust_worlds(1005, genome, 1, model, spec, physics, task.options.robust_perturb, common=True)
    reported = [draw([0, k], model, spec, physics, report["kinds"]) for k in range(report["worlds"])]
    assert {tuple(w.seed) for w in searched}.isdisjoint({tuple(w.seed) for w in reported})


def test_the_last_lines_say_whether_it_is_sendable_and_why_not(finished):
    _, summary, _ = finished
    lines = sendable_lines(summary)
    assert lines[-1].startswith("  SENDABLE") or lines[-1].startswith("  NOT SENDABLE")
    if not summary["sendable"]:
        assert "NOT SENDABLE: " in lines[-1] and len(lines[-1]) > len("  NOT SENDABLE: ")


def test_a_run_interrupted_between_stages_resumes_to_the_same_bytes(finished, tmp_path):
    whole, _, _ = finished
    out = tmp_path / "run"

    def stop_at_second_stage(line: str) -> None:
        if line.startswith("stage 2/2"):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        RobotReadyRun(TINY, seed=5, out=out, workers=1).run(progress=False, say=stop_at_second_stage)
    assert (out / "stages/1-strong/stage.json").exists() and not (out / "best.json").exists()
    with pytest.raises(FileExistsError, match="resume"):
        RobotReadyRun(TINY, seed=5, out=out, workers=1).run(progress=False, say=lambda s: None)
    RobotReadyRun.from_dir(out, workers=2).run(resume=True, progress=False, say=lambda s: None)
    for name in ("best.json", "history.csv", "trajectory.csv", "stages/2-robust/history.csv"):
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name


def test_a_stage_resumed_mid_search_counts_its_seconds_before_the_interruption(finished, tmp_path, monkeypatch):
    """A stage's clock (stage.json's stage_seconds) and the run's summary wall_seconds
    add the seconds the stage's search ran before it was interrupted: the cost of a run cut
    by a session's end is the whole run's, not the resuming process's."""
    import evohum.run.experiment as experiment

    evaluate, calls = experiment.Evaluator.__call__, {"n": 0}

    def interrupted_after_one_generation(self, genomes, **kwargs):
        calls["n"] += 1
        if calls["n"] > 1:
            raise KeyboardInterrupt
        return evaluate(self, genomes, **kwargs)

    out = tmp_path / "run"
    monkeypatch.setattr(experiment.Evaluator, "__call__", interrupted_after_one_generation)
    with pytest.raises(KeyboardInterrupt):
        RobotReadyRun(TINY, seed=5, out=out, workers=1).run(progress=False, say=lambda s: None)
    monkeypatch.setattr(experiment.Evaluator, "__call__", evaluate)
    checkpoint = out / "stages/1-strong/checkpoint.json"
    state = json.loads(checkpoint.read_text())
    state["tracks"]["ga"]["seconds"] = 1000.0  # as if the first process had run 1,000 s
    checkpoint.write_text(json.dumps(state))
    summary = RobotReadyRun.from_dir(out, workers=1).run(resume=True, progress=False, say=lambda s: None)
    row = json.loads((out / "stages/1-strong/stage.json").read_text())
    assert row["wall_seconds"] >= 1000 and row["stage_seconds"] >= row["wall_seconds"]
    assert summary["wall_seconds"] >= 1000
    assert (out / "best.json").read_bytes() == (finished[0] / "best.json").read_bytes()


def test_a_run_from_stages_kept_as_records_replays_the_sent_best_for_its_motion_files(finished, tmp_path):
    """Stages taken from a study's records (REUSE in a fresh clone) hold each best but not
    its trajectory or torques; the run replays the sent best for them, so the run
    directory's trajectory.csv and the motors' duty are those of a run that ran the stages."""
    from evohum.analysis.robot_table import copy_records

    whole = finished[0]
    records = copy_records([whole], tmp_path / "records")[0]
    out = tmp_path / "run"
    out.mkdir()
    shutil.copytree(records / "stages", out / "stages")
    assert not (out / "stages/2-robust/trajectory.csv").exists()
    summary = RobotReadyRun(TINY, seed=5, out=out, workers=1).run(progress=False, say=lambda s: None)
    for name in ("best.json", "trajectory.csv", "torques.csv", "motion.csv"):
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name
    assert summary["motors_over_rated"] == finished[1]["motors_over_rated"]


def test_a_run_moved_mid_stage_resumes_from_its_new_place_to_the_same_bytes(finished, tmp_path, monkeypatch):
    """A stage under way recorded its start as a path in the run's folder; the run, moved
    (or named by another path) and resumed, continues that stage and ends with the bytes of
    the uninterrupted run."""
    import evohum.run.experiment as experiment

    evaluate, calls = experiment.Evaluator.__call__, {"n": 0}

    def interrupted_in_the_second_stage(self, genomes, **kwargs):
        calls["n"] += 1
        if calls["n"] > 3:  # stage 1's two generations, then stage 2's first
            raise KeyboardInterrupt
        return evaluate(self, genomes, **kwargs)

    monkeypatch.setattr(experiment.Evaluator, "__call__", interrupted_in_the_second_stage)
    with pytest.raises(KeyboardInterrupt):
        RobotReadyRun(TINY, seed=5, out=tmp_path / "here", workers=1).run(progress=False, say=lambda s: None)
    monkeypatch.setattr(experiment.Evaluator, "__call__", evaluate)
    assert (tmp_path / "here/stages/2-robust/checkpoint.json").exists()
    (tmp_path / "here").rename(tmp_path / "there")
    RobotReadyRun.from_dir(tmp_path / "there", workers=1).run(resume=True, progress=False, say=lambda s: None)
    for name in ("best.json", "history.csv", "trajectory.csv"):
        assert (tmp_path / "there" / name).read_bytes() == (finished[0] / name).read_bytes(), name


def test_a_finished_stage_the_plan_would_not_have_run_is_refused_by_what_differs(finished, tmp_path):
    """Finished stages copied in from another run (REUSE) are taken only if the plan would
    have run them: the same sizes, motors, stream and task options."""
    for seed, plan, named in ((6, TINY, "run.seed = 5 there, 6"),
                              (5, TINY.scaled(population=6), "population = 4 there, 6")):
        out = tmp_path / f"run-{seed}-{plan.stages[0].population}"
        out.mkdir()
        shutil.copytree(finished[0] / "stages", out / "stages")
        with pytest.raises(ValueError, match=named):
            RobotReadyRun(plan, seed=seed, out=out, workers=1).run(progress=False, say=lambda s: None)


def test_a_resume_with_another_plan_or_seed_is_refused(finished, tmp_path):
    whole, _, _ = finished
    other = RobotReadyRun(TINY.scaled(population=6), seed=5, out=whole, workers=1)
    with pytest.raises(ValueError, match="plan or seed differs"):
        other.run(resume=True, progress=False, say=lambda s: None)


def test_bad_plans_are_refused_by_name():
    with pytest.raises(ValueError, match="the motors the plan is for"):
        Plan("kick-v1", (Stage("a", 4, 1, effort_scale=1.5),))
    with pytest.raises(ValueError, match="distinct"):
        Plan("kick-v1", (Stage("a", 4, 1), Stage("a", 4, 1)))
    with pytest.raises(ValueError, match="did you mean 'generations'"):
        Plan.from_dict({"task": "kick-v1", "stages": [{"name": "a", "population": 4, "generation": 1}]})
    with pytest.raises(ValueError, match="did you mean 'stages'"):
        Plan.from_dict({"task": "kick-v1", "stage": []})
    with pytest.raises(ValueError, match="population should be >= 2"):
        Stage("a", 1, 1)
    with pytest.raises(ValueError, match="no robot-ready plan for task 'handstnd'; did you mean 'handstand'"):
        plan_for("handstnd")
    with pytest.raises(ValueError, match="unknown task"):
        Plan("nosuchtask", (Stage("a", 4, 1),))


def test_a_first_stage_may_run_another_algorithm_and_the_ga_continues_from_its_best(tmp_path):
    plan = Plan("kick-v1", (Stage("search", 4, 1, algorithm="cmaes", ga={"sigma0": 0.25}), Stage("robust", 4, 1)),
                report_worlds=1)
    assert Plan.from_dict(json.loads(json.dumps(plan.to_dict()))) == plan
    assert "algorithm" not in TINY.to_dict()["stages"][0]  # plans written before it read back the same
    # a GA stage's configuration (and so its hash, which a resume checks) is the one written before
    assert TINY.stages[1].config(7, "a/best.json") == {
        "run": {"algorithm": "ga", "seed": 7, "start_from": "a/best.json"}, "ga": {"population": 4, "generations": 1},
        "hillclimb": {"population": 4, "generations": 1}, "physics": {}, "task": {"robust": 1, "robust_draw": "run"}}
    RobotReadyRun(plan, seed=2, out=tmp_path / "r", workers=1).run(progress=False, say=lambda line: None)
    first = json.loads((tmp_path / "r/stages/1-search/config.json").read_text())
    assert first["config"]["run"]["algorithm"] == "cmaes" and first["config"]["cmaes"]["sigma0"] == 0.25
    second = json.loads((tmp_path / "r/stages/2-robust/config.json").read_text())
    assert second["config"]["run"]["start_from"].endswith("1-search/best.json")
    course = (tmp_path / "r/history.csv").read_text().splitlines()[1:]
    assert [line.split(",")[0] for line in course] == ["cmaes"] * 2 + ["ga"] * 2
    assert [int(line.split(",")[2]) for line in course] == [4, 8, 12, 16]
    with pytest.raises(ValueError, match="only the first stage may run it"):
        Plan("kick-v1", (Stage("a", 4, 1), Stage("b", 4, 1, algorithm="cmaes")))
    with pytest.raises(ValueError, match="did you mean 'cmaes'"):
        Stage("a", 4, 1, algorithm="cmaess")


def test_every_built_in_plan_ends_on_the_robots_motors_and_round_trips():
    for name, plan in PLANS.items():
        assert plan_for(name) is plan and plan_for(plan.task) is plan
        assert plan.stages[-1].effort_scale == 1.0
        assert Plan.from_dict(json.loads(json.dumps(plan.to_dict()))) == plan
        task = get_task(plan.task)
        for stage in plan.stages:  # every stage's task options are the task's own
            task.Options.from_dict(stage.task)


def test_the_cli_refuses_what_the_robot_preset_does_not_take(tmp_path, capsys):
    assert run_main(["kick", "--preset", "robot", "--algorithm", "hillclimb", "--out", str(tmp_path / "x")]) == 2
    assert "--preset robot runs the stages of its plan, each with its own algorithm" in capsys.readouterr().err
    assert run_main(["handstnd", "--preset", "robot", "--out", str(tmp_path / "y")]) == 2
    assert "did you mean 'handstand'" in capsys.readouterr().err


@pytest.mark.parametrize("argv, preset", [
    (["handstand"], "robot"),                                  # the default run of a task with a plan
    (["kick", "--seed", "3", "--generations", "2"], "robot"),  # sizes scale the plan's stages
    (["limbo", "--preset", "paper"], "paper"),
    (["handstand-v3"], "paper"),                               # a version: the paper's search, as before
    (["handstand-v1"], "paper"),
    (["limbo", "--algorithm", "ga"], "paper"),                 # one algorithm: one search
    (["limbo", "--config", "c.json"], "paper"),
    (["examples/tasks/reach_up.py"], "paper"),
    (["handstand-v3", "--plan", "p.toml"], "robot"),           # a plan is a robot-ready run
    (["handstand-v1", "--preset", "robot"], "robot"),
])
def test_the_default_run_of_handstand_limbo_and_kick_is_the_robot_ready_run(argv, preset):
    from evohum.cli.run import _parser, resolved_preset

    assert resolved_preset(_parser().parse_args(argv)) == preset


def test_the_default_kick_run_writes_a_robot_ready_run_directory(tmp_path, monkeypatch, capsys):
    # `python -m evohum.experiment kick` with nothing else chosen runs the kick's plan (sizes
    # shrunk here, which --population/--generations do to every stage).
    import evohum.cli.run as cli

    monkeypatch.setitem(cli.PLANS, "kick", TINY)
    out = tmp_path / "kick"
    code = run_main(["kick", "--population", "4", "--generations", "1", "--seed", "5", "--workers", "1",
                     "--out", str(out), "--no-progress"])
    assert code in (0, 3)  # sendable or not: a finished robot-ready run
    printed = capsys.readouterr().out
    assert printed.splitlines()[0].startswith("kick-v1 robot-ready run into")
    assert "SENDABLE" in printed
    assert json.loads((out / "robot-ready.json").read_text())["plan"]["task"] == "kick-v1"
    assert (out / "summary.json").exists() and (out / "robustness.json").exists()


def test_motor_duty_is_the_rms_torque_of_the_hold_against_the_probable_rated_torque():
    from evohum.analysis.robot import motor_duty, rated_torque
    from evohum.physics.torques import TorqueTrace

    assert rated_torque(3.0) == 1.5 and rated_torque(4.5) == 2.0 and rated_torque(8.0) == 4.0
    time = np.arange(1, 3001) * 0.001  # 3 s at 1 ms
    torque = np.zeros((3000, 2))
    torque[2000:, 0] = 3.0                       # held at its effort for the last second
    torque[:, 1] = np.where(np.arange(3000) % 2, 1.0, -1.0)  # chatter of +-1 N·m throughout
    duty = motor_duty(TorqueTrace(time, ["shoulder", "knee"], torque, np.array([3.0, 4.5])), hold_seconds=1.0)
    assert duty["shoulder"]["rms_hold_nm"] == pytest.approx(3.0)
    assert duty["shoulder"]["rms_nm"] == pytest.approx(3.0 / np.sqrt(3), rel=1e-3)
    assert duty["shoulder"]["rated_nm"] == 1.5
    assert duty["knee"]["rms_hold_nm"] == pytest.approx(1.0) and duty["knee"]["rated_nm"] == 2.0
    # The chatter is told apart from a steady load: the held shoulder keeps its sign and its
    # 20 ms means; the chattering knee flips every step and averages out to nothing.
    assert duty["shoulder"]["sign_flips_hold"] == 0.0
    assert duty["shoulder"]["rms_hold_smoothed_nm"] == pytest.approx(3.0)
    assert duty["knee"]["sign_flips_hold"] == pytest.approx(1.0)
    assert duty["knee"]["rms_hold_smoothed_nm"] == pytest.approx(0.0, abs=1e-9)


def test_the_summary_names_the_motors_held_above_their_rated_torque(finished):
    out, summary, _ = finished
    over = summary["motors_over_rated"]
    assert isinstance(over, dict)
    for joint, d in over.items():
        assert d["rms_hold_nm"] > d["rated_nm"]
    held = {**summary, "verdicts": {"kick": True}, "motors_over_rated": {"right_knee": {"rms_hold_nm": 3.0,
                                                                                     "rated_nm": 2.0}}}
    assert sum("motor duty: right knee" in line for line in sendable_lines(held)) == 1
    assert not any("chatter" in line for line in sendable_lines(held))  # a steady load: no chatter line
    chattering = {**held, "motors_over_rated": {"right_knee": {"rms_hold_nm": 3.8, "rated_nm": 3.0,
                                                               "sign_flips_hold": 0.81, "rms_hold_smoothed_nm": 1.9}}}
    chatter = [line for line in sendable_lines(chattering) if "chatter" in line]
    assert len(chatter) == 1 and "81 %" in chatter[0] and "1.90 N·m" in chatter[0]
    lost = {**held, "verdicts": {"kick": False}}  # no pose worth holding: no duty lines
    assert not any("motor duty" in line for line in sendable_lines(lost))


def test_a_stages_episodes_count_its_engines_and_only_the_raced_genomes_extra_worlds():
    assert Stage("s", 30, 5, task={"robust": 6}).episodes == 6 * 30 * 7
    assert Stage("s", 30, 5, task={"robust": 6, "robust_engines": ["mujoco"]}).episodes == 6 * 30 * 8
    raced = Stage("s", 100, 50, task={"robust": 6, "robust_engines": ["mujoco"], "robust_race": 0.1})
    assert raced.episodes == 51 * (100 + 10 * 7) == 8670


def test_a_plan_for_stronger_motors_ends_on_them_and_says_so(tmp_path):
    """A plan's effort_scale (the issue's fallback: what a stronger robot could do): its
    last stage runs on those motors, the report judges them, the last lines say so."""
    with pytest.raises(ValueError, match="the motors the plan is for"):
        Plan("kick-v1", (Stage("only", 4, 0, effort_scale=1.5),))
    plan = Plan("kick-v1", (Stage("strong", 4, 0, effort_scale=1.5), Stage("last", 4, 0, effort_scale=1.5)),
                report_worlds=1, effort_scale=1.5)
    assert Plan.from_dict(plan.to_dict()) == plan and plan.to_dict()["effort_scale"] == 1.5
    assert "effort_scale" not in PLANS["kick"].to_dict()
    summary = RobotReadyRun(plan, seed=1, out=tmp_path / "run", workers=1).run(progress=False, say=lambda s: None)
    best = json.loads((tmp_path / "run" / "best.json").read_text())
    assert summary["effort_scale"] == 1.5 and best["physics"]["effort_scale"] == 1.5
    lines = sendable_lines(summary)
    assert sum("every effort x1.5 the HOAP-1's (shoulders 4.5 N·m)" in line for line in lines) == 1
    assert not any("x1.5" in line for line in sendable_lines({**summary, "effort_scale": 1.0}))
    from evohum.analysis.robot_table import robot_ready_markdown, robot_ready_rows

    table = robot_ready_markdown(robot_ready_rows([tmp_path / "run"]))
    assert "kick-v1 on motors x1.5 the HOAP-1's" in table
    raced = Stage("s", 10, 0, task={"robust": 2, "robust_race": 0.1}, algorithm="mapelites")
    assert raced.episodes == 10 * 3  # MAP-Elites is not raced: every genome in every world


def test_restarts_run_the_curriculum_again_and_the_last_stage_continues_the_better_chain(tmp_path):
    plan = Plan("kick-v1", (Stage("strong", 4, 1, effort_scale=1.5), Stage("mid", 4, 1, effort_scale=1.25),
                            Stage("last", 4, 0)), report_worlds=1, restarts=2)
    assert plan.episodes == 8 + 2 * 8 + 4
    out = tmp_path / "run"
    summary = RobotReadyRun(plan, seed=3, out=out, workers=1).run(progress=False, say=lambda s: None)
    first = json.loads((out / "stages/2-mid/config.json").read_text())
    second = json.loads((out / "stages/2-mid-r1/config.json").read_text())
    assert first["config"]["run"]["seed"] == 1003 and second["config"]["run"]["seed"] == 101003
    assert first["start"]["path"] == second["start"]["path"] == str(out / "stages/1-strong/best.json")
    rows = {(r["name"], r["restart"]): r for r in summary["stages"]}
    chosen = 0 if rows[("mid", 0)]["chosen"] else 1
    assert rows[("mid", 1 - chosen)]["chosen"] is False and rows[("last", 0)]["chosen"]
    mids = [rows[("mid", c)] for c in (0, 1)]
    key = [(m["verdicts"].get("kick", False), m["best_fitness"]) for m in mids]
    assert key[chosen] >= key[1 - chosen]
    last = json.loads((out / "stages/3-last/config.json").read_text())
    assert last["start"]["path"] == str(out / ("stages/2-mid/best.json" if chosen == 0 else "stages/2-mid-r1/best.json"))
    assert "restart,chosen" in (out / "stages.csv").read_text().splitlines()[0]
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 2 + 2 + 1  # the chosen path's generations
    with pytest.raises(ValueError, match="restarts"):
        Plan("kick-v1", (Stage("a", 4, 1),), restarts=2)
    assert "restarts" not in TINY.to_dict() and Plan.from_dict(plan.to_dict()) == plan


def test_runs_over_seeds_are_counted_with_wilson_intervals(finished, tmp_path, capsys):
    from evohum.analysis.robot_table import robot_ready_rows
    from evohum.cli.robot import main as robot_main

    out, summary, _ = finished
    rows = robot_ready_rows([out])
    assert rows[0]["seed"] == 5 and rows[0]["sendable"] == summary["sendable"]
    assert robot_main([str(out), "--out", str(tmp_path / "table")]) == 0
    text = capsys.readouterr().out
    assert f"sendable {int(summary['sendable'])}/1 [" in text
    assert (tmp_path / "table/robot-ready.csv").read_text().startswith("run,task,seed,")
    assert robot_main([str(tmp_path)]) == 2
    assert "no summary.json" in capsys.readouterr().err


def test_a_run_without_the_behaviour_ends_with_the_plans_measured_advice(finished):
    _, summary, _ = finished
    missing = {**summary, "verdicts": {"kick": False}, "sendable": False, "when_missing": "try x1.25"}
    assert sendable_lines(missing)[-1] == "  try x1.25"
    found = {**summary, "verdicts": {"kick": True}, "when_missing": "try x1.25"}
    assert "try x1.25" not in "\n".join(sendable_lines(found))
    assert PLANS["handstand"].when_missing and Plan.from_dict(PLANS["handstand"].to_dict()) == PLANS["handstand"]


def test_a_search_that_saw_the_other_engine_is_sendable_only_on_its_held_out_worlds(finished):
    """With MuJoCo in the last stage's ensemble (robust_engines), the report's nominal MuJoCo
    replay is no longer held out: the last lines give the behaviour's share of the perturbed
    worlds run there too, and NOT SENDABLE names it when it is under 90 %."""
    _, summary, _ = finished
    report = {**summary["report"], "other_engine": {"engine": "mujoco", "survived": True, "kick": True},
              "success_rates": {"kick": 1.0}, "torque_feasible": True,
              "other_engine_worlds": {"success_rate": 0.55, "survival_rate": 0.9}}
    lost = {**summary, "verdicts": {"kick": True}, "sendable": False, "report": report}
    text = "\n".join(sendable_lines(lost))
    assert "scored in mujoco's nominal world: there, kick in 55 % of the same perturbed worlds" in text
    assert "NOT SENDABLE: it holds in 55 % of the worlds in mujoco (needs 90 %)" in text


def test_the_records_of_robot_ready_runs_recompute_their_table(tmp_path):
    from evohum.cli.robot import main as robot_main

    plan = Plan("kick-v1", (Stage("a", 4, 0), Stage("b", 4, 0, task={"robust": 1, "robust_draw": "run"})),
                report_worlds=1)
    RobotReadyRun(plan, seed=2, out=tmp_path / "runs" / "kick-seed2", workers=1).run(progress=False, say=lambda s: None)
    assert robot_main([str(tmp_path / "runs" / "kick-seed2"), "--copy-records", str(tmp_path / "rec")]) == 0
    kept = tmp_path / "rec" / "kick-seed2"
    assert sorted(p.name for p in (kept / "stages").iterdir()) == ["1-a", "2-b"]
    assert not list(kept.rglob("checkpoint.json")) and (kept / "stages" / "2-b" / "config.json").exists()
    from evohum.analysis.robot_table import robot_ready_markdown, robot_ready_rows

    table = robot_ready_markdown(robot_ready_rows([kept]))
    assert table.replace(str(kept), "X") == robot_ready_markdown(
        robot_ready_rows([tmp_path / "runs" / "kick-seed2"])).replace(str(tmp_path / "runs" / "kick-seed2"), "X")
    assert robot_main([str(tmp_path), "--copy-records", str(tmp_path / "rec2")]) == 2  # not a robot-ready run
    # --exact: the best replayed without the welds, a column and a count (R2)
    assert robot_main([str(kept), "--exact", "--out", str(tmp_path / "table")]) == 0
    text = (tmp_path / "table" / "robot-ready.md").read_text()
    assert "exact solution" in text and "the behaviour in the exact capped solution" in text
    assert (tmp_path / "table" / "robot-ready.csv").read_text().splitlines()[0].endswith(",exact_behaviour")


def test_validation_worlds_are_neither_the_searchs_nor_the_reports_and_are_reproducible():
    from evohum.analysis.validation import validation_worlds
    from evohum.physics.config import PhysicsConfig
    from evohum.physics.scenario import Scenario

    model, task = load_model(), get_task("kick-v1")()
    scenario = Scenario.of_task(model, task, PhysicsConfig())
    spec, physics = scenario.spec, scenario.physics
    held = validation_worlds(7, 3, model, spec, physics)
    assert held == validation_worlds(7, 3, model, spec, physics)  # a pure function of the seed
    assert held != validation_worlds(8, 3, model, spec, physics)
    search = robust_worlds(7, np.zeros(4), 3, model, spec, physics, common=True)
    report = [draw([s, k], model, spec, physics) for s in (0, 7) for k in range(3)]
    assert not {w.seed for w in held} & {w.seed for w in search + report}
    with pytest.raises(ValueError, match="validation worlds"):
        validation_worlds(7, 0, model, spec, physics)


def test_the_choice_ranks_eligible_candidates_by_their_weaker_engine_then_the_later_one():
    from evohum.analysis.validation import choose

    def entry(nominal=True, feasible=True, **shares):
        return {"nominal": nominal, "torque_feasible": feasible, "shares": shares}

    assert choose([entry(ode=1.0, mujoco=0.2), entry(ode=0.9, mujoco=0.8)]) == 1  # the weaker engine decides
    assert choose([entry(ode=0.9, mujoco=0.7), entry(ode=1.0, mujoco=1.0, feasible=False)]) == 0  # over effort
    assert choose([entry(ode=0.8, mujoco=0.8), entry(nominal=False, ode=1.0, mujoco=1.0)]) == 0  # lost nominally
    assert choose([entry(ode=1.0, mujoco=0.7), entry(ode=0.7, mujoco=0.7)]) == 0  # then the mean
    assert choose([entry(ode=1.0, mujoco=1.0), entry(ode=1.0, mujoco=1.0)]) == 1  # then the later stage
    with pytest.raises(ValueError, match="at least one"):
        choose([])


def test_a_plan_with_validation_worlds_sends_the_refinement_they_choose(tmp_path):
    """select_worlds (H-RR13): the best is chosen among the refinements' bests in
    validation worlds; the run directory's best, trajectory and report are that stage's."""
    from evohum.analysis.validation import choose

    plan = Plan("kick-v1", (Stage("search", 4, 1), Stage("robust", 4, 1, task={"robust": 1, "robust_draw": "run"}),
                            Stage("robust2", 4, 1, task={"robust": 2, "robust_draw": "run"})),
                report_worlds=1, select_worlds=2)
    assert plan.candidates == (1, 2) and plan.episodes == 8 + 16 + 24 + 2 * (1 + 2 * 2)
    assert Plan.from_dict(plan.to_dict()) == plan and "select_worlds" not in TINY.to_dict()
    with pytest.raises(ValueError, match="two or more refinement"):
        Plan("kick-v1", TINY.stages, select_worlds=2)
    out = tmp_path / "run"
    lines: list[str] = []
    summary = RobotReadyRun(plan, seed=2, out=out, workers=1).run(progress=False, say=lines.append)
    selection = json.loads((out / "selection.json").read_text())
    assert [c["stage"] for c in selection["candidates"]] == ["robust", "robust2"] and selection["worlds"] == 2
    chosen = ["robust", "robust2"][choose(selection["candidates"])]
    assert selection["chosen"] == chosen == summary["selection"]["chosen"]
    stage = out / "stages" / ("2-robust" if chosen == "robust" else "3-robust2")
    assert (out / "best.json").read_bytes() == (stage / "best.json").read_bytes()
    assert (out / "trajectory.csv").read_bytes() == (stage / "trajectory.csv").read_bytes()
    assert summary["best_fitness"] == json.loads((stage / "stage.json").read_text())["best_fitness"]
    # the course is the sent best's lineage: a refinement after it is not on it
    assert [r["chosen"] for r in summary["stages"]] == [True, True, chosen == "robust2"]
    assert len((out / "history.csv").read_text().splitlines()) == 1 + {"robust": 4, "robust2": 6}[chosen]
    assert any("choosing the best of robust, robust2 in 2 validation worlds" in line for line in lines)
    assert sum(f"the best is stage {chosen}'s" in line for line in sendable_lines(summary)) == 1
    again = RobotReadyRun(plan, seed=2, out=out, workers=1).run(resume=True, progress=False, say=lambda s: None)
    assert again["selection"] == summary["selection"] and again["sendable"] == summary["sendable"]
    from evohum.analysis.robot_table import copy_records, robot_ready_markdown, robot_ready_rows

    row = robot_ready_rows([out], other_worlds=True)[0]
    report = json.loads((out / "robustness-other-worlds.json").read_text())
    entry = report["algorithms"]["ga"]
    assert row["sendable_held_out"] == entry["sendable_held_out"] and "other_engine_seen_by_search" not in report
    assert row["sendable"] == summary["sendable"]  # R1's count is the plain one; the stricter is beside it
    records = copy_records([out], tmp_path / "records")[0]
    assert (records / "selection.json").exists() and robot_ready_rows([records], other_worlds=True)[0] == {
        **row, "run": str(records)}  # recomputed from the records, without a simulation
    assert "sendable there too" in robot_ready_markdown([row])


def test_a_branch_starts_from_its_start_stages_algorithm(tmp_path):
    """A branch from a CMA-ES search, placed after a GA refinement, warm-starts from the
    search's CMA-ES best (the only one its best.json holds), not from a GA best."""
    robust = {"robust": 1, "robust_draw": "run"}
    plan = Plan("kick-v1", (Stage("search", 4, 1, algorithm="cmaes"), Stage("robust", 4, 0, task=robust),
                            Stage("other", 4, 0, task=robust, start="search")), report_worlds=1, select_worlds=1)
    out = tmp_path / "run"
    RobotReadyRun(plan, seed=3, out=out, workers=1).run(progress=False, say=lambda s: None)
    for stage in ("2-robust", "3-other"):
        start = json.loads((out / "stages" / stage / "config.json").read_text())["start"]
        assert start["path"] == str(out / "stages/1-search/best.json") and start["algorithm"] == "cmaes", stage


def test_a_refinement_sent_before_the_last_ends_the_course_of_a_linear_plan(tmp_path, monkeypatch):
    """A validation that sends a refinement other than the last (here forced to the first)
    ends the run's course there: history.csv and the stages marked chosen are the sent
    best's lineage, not the later refinement's too."""
    import evohum.analysis.validation as validation

    monkeypatch.setattr(validation, "choose", lambda entries: 0)
    robust = {"robust": 1, "robust_draw": "run"}
    plan = Plan("kick-v1", (Stage("search", 4, 1), Stage("robust", 4, 1, task=robust),
                            Stage("robust2", 4, 1, task=robust)), report_worlds=1, select_worlds=1)
    out = tmp_path / "run"
    summary = RobotReadyRun(plan, seed=2, out=out, workers=1).run(progress=False, say=lambda s: None)
    assert summary["selection"]["chosen"] == "robust"
    assert [r["chosen"] for r in summary["stages"]] == [True, True, False]
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 2 + 2  # search's and robust's generations
    assert (out / "best.json").read_bytes() == (out / "stages/2-robust/best.json").read_bytes()


def test_a_branch_starts_from_the_named_stages_best_and_the_course_is_the_chosen_ones_lineage(tmp_path):
    """Stage.start (H-RR20): two refinements of one search's best, chosen between in
    validation worlds; history.csv holds the stages that led to the best, not every stage."""
    robust = {"robust": 1, "robust_draw": "run"}
    plan = Plan("kick-v1", (Stage("search", 4, 1), Stage("robust", 4, 1, task=robust),
                            Stage("robust2", 4, 0, task=robust), Stage("other", 4, 2, task=robust, start="search")),
                report_worlds=1, select_worlds=1)
    assert plan.branches and [plan.start_of(k) for k in range(4)] == [None, 0, 1, 0]
    assert plan.lineage(3) == [0, 3] and plan.lineage(2) == [0, 1, 2] and plan.candidates == (1, 2, 3)
    assert Plan.from_dict(plan.to_dict()) == plan and plan.to_dict()["stages"][3]["start"] == "search"
    assert "start" not in plan.to_dict()["stages"][1] and not TINY.branches
    assert plan.scaled(population=3).stages[3].start == "search"
    out = tmp_path / "run"
    lines: list[str] = []
    summary = RobotReadyRun(plan, seed=4, out=out, workers=1).run(progress=False, say=lines.append)
    configs = [json.loads((out / f"stages/{d}/config.json").read_text())
               for d in ("2-robust", "3-robust2", "4-other")]
    assert [c["start"]["path"] for c in configs] == [str(out / "stages" / d / "best.json")
                                                     for d in ("1-search", "2-robust", "1-search")]
    assert any("stage 4/4 other" in line and "from stage search's best" in line for line in lines)
    chosen = summary["selection"]["chosen"]
    generations = {"robust": 2 + 2, "robust2": 2 + 2 + 1, "other": 2 + 3}[chosen]
    assert len((out / "history.csv").read_text().splitlines()) == 1 + generations
    assert [r["chosen"] for r in summary["stages"]] == [
        k in plan.lineage(["search", "robust", "robust2", "other"].index(chosen)) for k in range(4)]
    with pytest.raises(ValueError, match="not an earlier stage"):
        Plan("kick-v1", (Stage("search", 4, 1), Stage("robust", 4, 1, task=robust, start="later"),
                         Stage("later", 4, 1, task=robust)))
    with pytest.raises(ValueError, match="do not mix"):
        Plan("kick-v1", (Stage("search", 4, 1), Stage("mid", 4, 1), Stage("last", 4, 1, start="search")),
             restarts=2)


RETRIED = Plan("kick-v1", (Stage("search", 4, 0), Stage("robust", 4, 0, task={"robust": 1, "robust_draw": "run"}),
                           Stage("robust2", 4, 0, task={"robust": 1, "robust_draw": "run"})),
               report_worlds=1, select_worlds=1, retries=1)


@pytest.fixture(scope="module")
def retried(tmp_path_factory):
    """RETRIED run at seed 4: a tiny search's best kicks in no world, so attempt 0 fails."""
    out = tmp_path_factory.mktemp("retried") / "run"
    return out, RobotReadyRun(RETRIED, seed=4, out=out, workers=1).run(progress=False, say=lambda s: None)


@pytest.mark.xdist_group("retried")
def test_retries_run_the_stages_again_while_the_validation_choice_fails_and_choose_among_every_attempt(retried):
    """retries (H-RR15): a choice that fails the validation's bar (a tiny search's best
    kicks in no world) sends every stage round again with new streams, at most retries
    times; the best is chosen among every attempt's candidates."""
    from evohum.analysis.validation import passes

    plan, (out, summary) = RETRIED, retried
    assert plan.episodes == 2 * (4 + 8 + 8 + 2 * 3) and Plan.from_dict(plan.to_dict()) == plan
    with pytest.raises(ValueError, match="only with select_worlds"):
        Plan("kick-v1", plan.stages, retries=1)
    selection = json.loads((out / "selection.json").read_text())
    assert not passes(selection["candidates"][0]) and not passes(selection["candidates"][1])  # attempt 0 failed
    assert [c["stage"] for c in selection["candidates"]] == ["robust", "robust2", "robust-a1", "robust2-a1"]
    assert summary["attempts"] == 2
    again = json.loads((out / "stages/1-search-a1/config.json").read_text())
    assert again["config"]["run"]["seed"] == 4 + 10_000_000
    assert json.loads((out / "stages/2-robust-a1/config.json").read_text())["start"]["path"] == str(
        out / "stages/1-search-a1/best.json")
    chosen = selection["chosen"]
    stage = {"robust": "2-robust", "robust2": "3-robust2", "robust-a1": "2-robust-a1", "robust2-a1": "3-robust2-a1"}
    assert (out / "best.json").read_bytes() == (out / "stages" / stage[chosen] / "best.json").read_bytes()
    assert "attempt,chosen" in (out / "stages.csv").read_text().splitlines()[0]
    from evohum.analysis.robot_table import robot_ready_markdown, robot_ready_rows

    row = robot_ready_rows([out])[0]
    sent_in = 1 + int(chosen.endswith("-a1"))  # the attempt the sent best comes from
    assert (row["attempts"], row["chosen"], row["chosen_attempt"]) == (2, chosen, sent_in)
    assert f"| {chosen} ({sent_in} of 2) |" in robot_ready_markdown([row]).splitlines()[2]
    said: list[str] = []
    resumed = RobotReadyRun(plan, seed=4, out=out, workers=1).run(resume=True, progress=False, say=said.append)
    assert resumed == summary
    assert not any("choosing the best" in line for line in said)  # no candidate validated again on resume


@pytest.mark.xdist_group("retried")
def test_an_attempt_whose_search_has_the_plans_retry_verdicts_is_retried_at_once_to_the_ungated_runs_bytes(
        retried, tmp_path):
    """retry_when (H-RR27): attempt 0's search best kicks not even nominally, so with
    ``retry_when = {kick = false}`` its refinements are skipped and attempt 1 runs at once;
    each attempt's streams are its own, so attempt 1's stages and the sent best are the bytes
    of the ungated run's, which refined attempt 0 for nothing. The last attempt is refined
    whatever its search holds."""
    out, summary = retried
    assert not summary["stages"][0]["verdicts"]["kick"]  # the gate's condition, in the ungated run
    gated = replace(RETRIED, retry_when={"kick": False})
    assert Plan.from_dict(gated.to_dict()) == gated and "retry_when" not in RETRIED.to_dict()
    with pytest.raises(ValueError, match="only with retries"):
        Plan("kick-v1", RETRIED.stages, select_worlds=1, retry_when={"kick": False})
    with pytest.raises(ValueError, match="did you mean 'kick'"):
        replace(RETRIED, retry_when={"kicks": False})
    with pytest.raises(ValueError, match="true or false"):
        replace(RETRIED, retry_when={"kick": 0})
    for bad in ("kick", [("kick", False)], True):  # not a table
        with pytest.raises(ValueError, match="a table of verdicts"):
            Plan.from_dict({**gated.to_dict(), "retry_when": bad})
    # a verdict at the other value does not skip: the ungated run's first search kicks no more than this
    other = RobotReadyRun(replace(RETRIED, retry_when={"kick": True}), seed=4, out=tmp_path / "x")
    assert not other.skips_refinements(0, summary["stages"][0])
    lines: list[str] = []
    there = tmp_path / "gated"
    result = RobotReadyRun(gated, seed=4, out=there, workers=1).run(progress=False, say=lines.append)
    assert sorted(p.name for p in (there / "stages").iterdir()) == ["1-search", "1-search-a1", "2-robust-a1",
                                                                    "3-robust2-a1"]
    assert result["skipped_attempts"] == [0] and result["attempts"] == 2
    assert any("refinements are skipped" in line for line in lines)
    for stage in ("1-search", "1-search-a1", "2-robust-a1", "3-robust2-a1"):
        kept = (there / "stages" / stage / "best.json").read_bytes()
        assert kept == (out / "stages" / stage / "best.json").read_bytes()
    selection = json.loads((there / "selection.json").read_text())
    assert [c["stage"] for c in selection["candidates"]] == ["robust-a1", "robust2-a1"]
    assert selection["chosen"] == summary["selection"]["chosen"]  # attempt 0's candidates passed nothing
    for name in ("best.json", "trajectory.csv"):
        assert (there / name).read_bytes() == (out / name).read_bytes()
    assert any("1 of the attempts skipped their refinements" in line for line in sendable_lines(result))
    from evohum.analysis.robot_table import robot_ready_markdown, robot_ready_rows

    row = robot_ready_rows([there])[0]
    assert (row["attempts"], row["skipped_attempts"]) == (2, 1)
    assert f"({row['chosen_attempt']} of 2, 1 skipped) |" in robot_ready_markdown([row]).splitlines()[2]
    said: list[str] = []  # a resume takes every stage as finished, the skip too, and replays no candidate
    again = RobotReadyRun(gated, seed=4, out=there, workers=1).run(resume=True, progress=False, say=said.append)
    assert again == result
    assert not any(line.startswith(("stage ", "choosing the best")) for line in said)
    assert sorted(p.name for p in (there / "stages").iterdir()) == ["1-search", "1-search-a1", "2-robust-a1",
                                                                    "3-robust2-a1"]


def test_the_validation_bar_is_the_plans_and_a_share_of_each_engines_worlds():
    """select_bar (H-RR16): the bar a chosen best must pass before no retry runs; the
    report's 90 % by default and left out of the plan's dict there, so older plans read
    back the same; a bar without validation worlds, or outside (0, 1], is refused."""
    from evohum.analysis.validation import passes

    edge = {"nominal": True, "torque_feasible": True, "shares": {"ode": 9 / 10, "mujoco": 19 / 20}}
    assert passes(edge) and not passes(edge, 0.95)  # 9 of 10 ODE worlds: the report's bar, not a stricter one
    assert passes({**edge, "shares": {"ode": 19 / 20, "mujoco": 1.0}}, 0.95)
    assert not passes({**edge, "nominal": False, "shares": {"ode": 1.0, "mujoco": 1.0}}, 0.5)
    stages = (Stage("search", 4, 0), Stage("robust", 4, 0, task={"robust": 1, "robust_draw": "run"}),
              Stage("robust2", 4, 0, task={"robust": 1, "robust_draw": "run"}))
    default = Plan("kick-v1", stages, select_worlds=20, retries=2)
    assert default.select_bar == 0.9 and "select_bar" not in default.to_dict()
    strict = Plan.from_dict({**default.to_dict(), "select_bar": 0.95})
    assert strict.select_bar == 0.95 and Plan.from_dict(strict.to_dict()) == strict
    assert strict.scaled(population=4).select_bar == 0.95
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="select_bar"):
            Plan("kick-v1", stages, select_worlds=20, select_bar=bad)
    with pytest.raises(ValueError, match="only with select_worlds"):
        Plan("kick-v1", stages, select_bar=0.95)
    with pytest.raises(ValueError, match="select_ba"):
        Plan.from_dict({**default.to_dict(), "select_barr": 0.95})  # a misspelt key names the close match


def test_the_duty_a_candidate_is_judged_by_is_the_one_its_runs_torques_record(finished):
    """over_rated (H-RR22) replays the best's nominal episode with every step's torque:
    the same duty that the summary's motors_over_rated reads from the run's torques.csv.
    Motors rated at 1 % of the HOAP-1's put every loaded joint over, so all are compared."""
    from evohum.analysis.duty import motor_duty
    from evohum.analysis.validation import over_rated
    from evohum.physics.torques import read_torques_csv

    out, _, _ = finished
    model = load_model()
    recorded = motor_duty(read_torques_csv(out / "torques.csv", model.effort), 1.0, 0.01)
    replayed = over_rated(out / "best.json", "ga", hold_seconds=1.0, effort_scale=0.01, model=model)
    assert replayed == {j: d for j, d in recorded.items() if d["rms_hold_nm"] > d["rated_nm"]} and len(replayed) > 3
    run = RobotReadyRun.from_dir(out)
    assert over_rated(out / "best.json", "ga", hold_seconds=run.duty_hold_seconds, model=model) == run.motors_over_rated()


def test_a_plan_with_the_duty_in_its_bar_ranks_a_motor_above_its_rating_below_every_other(tmp_path):
    """select_duty (H-RR22): a candidate whose hold asks a joint for more than its rated
    torque is not eligible, so it is chosen only when every one is over, and fails the bar;
    each entry of the selection names its joints, and a selection recorded without them
    (a run reused from a plan without the duty) gets them on resume, no worlds replayed."""
    from evohum.analysis.validation import choose, over_rated, passes

    def entry(over=(), **shares):
        return {"nominal": True, "torque_feasible": True, "shares": shares, "over_rated": list(over)}

    assert choose([entry(ode=0.9, mujoco=0.9), entry(["left_knee"], ode=1.0, mujoco=1.0)]) == 0
    assert choose([entry(["left_knee"], ode=0.5, mujoco=0.5), entry(["left_knee"], ode=1.0, mujoco=1.0)]) == 1
    assert passes(entry(ode=1.0, mujoco=1.0)) and not passes(entry(["right_hip_pitch"], ode=1.0, mujoco=1.0))
    robust = {"robust": 1, "robust_draw": "run"}
    plan = Plan("kick-v1", (Stage("search", 4, 0), Stage("robust", 4, 0, task=robust),
                            Stage("robust2", 4, 0, task=robust)), report_worlds=1, select_worlds=1, select_duty=True)
    assert Plan.from_dict(plan.to_dict()) == plan and "select_duty" not in replace(plan, select_duty=False).to_dict()
    # the duty costs each candidate one nominal episode more than the validation's worlds
    assert plan.episodes == replace(plan, select_duty=False).episodes + len(plan.candidates) == 4 + 8 + 8 + 2 * 4
    with pytest.raises(ValueError, match="select_duty"):
        Plan("kick-v1", plan.stages, select_duty=True)  # no validation to join
    with pytest.raises(ValueError, match="true or false"):
        Plan.from_dict({**plan.to_dict(), "select_duty": "yes"})
    out = tmp_path / "run"
    summary = RobotReadyRun(plan, seed=3, out=out, workers=1).run(progress=False, say=lambda s: None)
    selection = json.loads((out / "selection.json").read_text())
    model, hold = load_model(), RobotReadyRun.from_dir(out).duty_hold_seconds
    for c, d in zip(selection["candidates"], ("2-robust", "3-robust2")):
        assert c["over_rated"] == sorted(over_rated(out / "stages" / d / "best.json", "ga", hold_seconds=hold,
                                                    model=model))
    assert summary["select_duty"] and selection["chosen"] == ["robust", "robust2"][choose(selection["candidates"])]
    for c in selection["candidates"]:
        del c["over_rated"]
    (out / "selection.json").write_text(json.dumps(selection))
    resumed = RobotReadyRun(plan, seed=3, out=out, workers=1).run(resume=True, progress=False, say=lambda s: None)
    assert resumed == summary
    # the other way (H-RR24b reusing H-RR24's first attempt): a plan without the duty that
    # takes this run's stages and selection chooses, and passes, as one that ran them itself
    without = replace(plan, select_duty=False)
    fresh = RobotReadyRun(without, seed=3, out=tmp_path / "fresh", workers=1).run(progress=False, say=lambda s: None)
    reused = tmp_path / "reused"
    reused.mkdir()
    shutil.copytree(out / "stages", reused / "stages")
    shutil.copy(out / "selection.json", reused / "selection.json")
    taken = RobotReadyRun(without, seed=3, out=reused, workers=1).run(progress=False, say=lambda s: None)
    assert json.loads((reused / "selection.json").read_text()) == json.loads((tmp_path / "fresh" / "selection.json").read_text())
    same = ("best_fitness", "sendable", "verdicts")
    assert {k: taken[k] for k in same} == {k: fresh[k] for k in same}
    assert (reused / "best.json").read_bytes() == (tmp_path / "fresh" / "best.json").read_bytes()


@pytest.mark.parametrize("path", sorted((__import__("pathlib").Path(__file__).parents[1] / "studies" / "plans")
                                        .glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_study_plan_loads_and_ends_on_the_motors_it_names(path):
    """A study's plan (studies/plans/) is read as a user's --plan is: a misspelt key or a
    bad value fails here, not an hour into the study."""
    from evohum.analysis.robot import load_plan

    plan = load_plan(path)
    assert plan.stages[-1].effort_scale == plan.effort_scale and Plan.from_dict(plan.to_dict()) == plan


def test_a_first_stage_taken_from_a_studys_run_of_its_configuration_gives_the_runs_own_bytes(finished, tmp_path):
    """studies/scripts/stage_from_study.py: a study's run of the first stage's configuration
    at the seed stands for the stage (its result is a function of it), and another seed's
    study run is refused by the key that differs."""
    import subprocess
    import sys
    from pathlib import Path

    whole, _, _ = finished
    root = Path(__file__).resolve().parents[1]
    plan_file = tmp_path / "tiny.json"
    plan_file.write_text(json.dumps(TINY.to_dict()))
    spec = tmp_path / "tiny-study.toml"  # the first stage's settings as a study writes them
    spec.write_text('name = "tiny"\ntasks = ["kick-v1"]\nalgorithms = ["ga"]\nseeds = "4-5"\npopulation = 4\n'
                    'generations = 1\n[base.physics]\neffort_scale = 1.5\n[variants.strong]\n')
    study = tmp_path / "study"
    subprocess.run([sys.executable, "-m", "evohum.study", str(spec), "--out", str(study), "--jobs", "1",
                    "--no-progress"], check=True, capture_output=True)
    script = [sys.executable, str(root / "studies" / "scripts" / "stage_from_study.py"), str(plan_file)]
    wrong = subprocess.run(script + ["5", str(tmp_path / "no"), str(study / "runs/strong/kick-v1-seed4")],
                           capture_output=True, text=True)
    assert wrong.returncode == 1 and "run.seed: study 4, plan 5" in wrong.stderr
    assert not (tmp_path / "no").exists()
    out = tmp_path / "run"
    subprocess.run(script + ["5", str(out), str(study / "runs/strong/kick-v1-seed5")], check=True, capture_output=True)
    taken, ran = (json.loads((d / "stages/1-strong/stage.json").read_text()) for d in (out, whole))
    assert taken["from_study"].endswith("kick-v1-seed5")
    assert {k: taken[k] for k in ("evaluations", "best_fitness", "verdicts")} == \
        {k: ran[k] for k in ("evaluations", "best_fitness", "verdicts")}
    RobotReadyRun(TINY, seed=5, out=out, workers=1).run(progress=False, say=lambda s: None)
    for name in ("best.json", "history.csv", "trajectory.csv", "stages/2-robust/history.csv"):
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name
