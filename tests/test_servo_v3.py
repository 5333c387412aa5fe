"""The v3 servos' physics options (docs/physics.md): capped efforts and speeds, held
joints welded while within effort. The mechanics are tested in tests/cpp/test_servo_v3.cpp."""

import numpy as np
import pytest

import evohum
from evohum.search.genome import random_genome
from evohum.physics.config import PhysicsConfig
from evohum.physics.simulator import Simulator
from evohum.tasks import LimboV2

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_servo_v3")

V2 = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.001)
V3 = V2.replace(high_gain_effort_limit=True, high_gain_velocity_limit=True, effort_weld="within_effort")


@pytest.fixture(scope="module")
def model():
    return evohum.load_model()


def test_the_options_are_left_out_at_their_defaults_and_checked():
    assert "effort_weld" not in V2.to_dict() and "high_gain_velocity_limit" not in V2.to_dict()
    assert V3.to_dict()["effort_weld"] == "within_effort" and V3.to_dict()["high_gain_velocity_limit"] is True
    core = V3.to_core(0.8)
    assert core.effort_weld == "within_effort" and core.high_gain_velocity_limit and core.high_gain_effort_limit
    assert V2.to_core(0.8).effort_weld == "never" and not V2.to_core(0.8).high_gain_velocity_limit
    with pytest.raises(ValueError, match="effort_weld"):
        V2.replace(effort_weld="within_effort")  # welds within effort need the effort cap
    with pytest.raises(ValueError, match="high_gain_velocity_limit"):
        PhysicsConfig(high_gain_velocity_limit=True)  # pd servos
    with pytest.raises(ValueError):
        V3.replace(effort_weld="sometimes")


def test_a_v3_episode_stays_within_the_efforts_and_repeats_its_bits(model):
    task = LimboV2()
    rng = np.random.default_rng(1)
    n_slots = task.episode_spec(0.001).n_slots
    genomes = np.stack([random_genome(rng, len(task.groups()), 30, n_slots) for _ in range(3)])
    with Simulator(model, task.episode_spec(0.001), V3, workers=1, points=task.points) as sim:
        a = sim.run_genomes(genomes)
        b = sim.run_genomes(genomes)
    assert np.all(a.peak_torque <= np.asarray(model.effort) * (1 + 1e-9))
    assert not a.over_effort_steps.any()
    assert np.array_equal(a.final_links, b.final_links) and np.array_equal(a.steps, b.steps)


def test_servo_accuracy_takes_genomes_evolved_by_v3_runs_onto_the_v2_tasks(tmp_path):
    """--evolved: a handstand-v3 run's best (the joint groups and slots of handstand-v2)
    joins the handstand's genome set as "evolved", and nothing joins the limbo's."""
    import json
    from pathlib import Path

    from evohum.diagnostics.servo_accuracy import genome_sets

    shipped = json.loads((Path(__file__).resolve().parents[1] / "examples" / "handstand-v2-ga.json").read_text())
    run = tmp_path / "study" / "runs" / "v3" / "handstand-v3-seed0"
    run.mkdir(parents=True)
    (run / "best.json").write_text(json.dumps({**shipped, "task": "handstand-v3"}))
    hand, limbo = genome_sets(n_random=1, n_quiet=1, n_mutants=0, evolved_from=[tmp_path / "study"])
    evolved = [g for g, k in zip(hand.genomes, hand.kinds) if k == "evolved"]
    assert len(evolved) == 1 and "evolved" not in limbo.kinds
    names = [g.name for g in hand.task.groups()]
    genome = shipped["algorithms"]["ga"]["genome"]
    assert evolved[0].tolist() == [genome[n] for n in names]


def test_servo_accuracy_takes_the_population_of_a_run_still_under_way(tmp_path):
    """A run killed mid-way has no best.json: its checkpoint's GA population (and its
    config.json's episode layout) still give evolved genomes."""
    import json
    import signal
    import subprocess
    import sys

    from conftest import wait_for_history_rows

    from evohum.diagnostics.servo_accuracy import genome_sets
    from evohum.search.genome import from_json

    out = tmp_path / "study" / "runs" / "v" / "handstand-v3-seed3"
    proc = subprocess.Popen([sys.executable, "-m", "evohum.experiment", "handstand", "--algorithm", "ga",
                             "--population", "6", "--generations", "40", "--workers", "1", "--seed", "3",
                             "--out", str(out), "--no-progress"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_history_rows(out, rows=2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "best.json").exists()
    population = [from_json(g) for g in json.loads((out / "checkpoint.json").read_text())["tracks"]["ga"]["search"]["population"]]
    hand, _ = genome_sets(n_random=0, n_quiet=0, n_mutants=0, evolved_from=[tmp_path / "study"], n_evolved=100)
    evolved = {g.tobytes() for g, k in zip(hand.genomes, hand.kinds) if k == "evolved"}
    assert evolved == {g.tobytes() for g in population} and len(evolved) > 1


def test_the_servo_accuracy_report_skips_the_genome_set_and_tests_flips_against_the_noise_floor(tmp_path):
    """report() reads every setting's .npz beside the genome set's and, with a noise
    floor, gives each setting's one-sided Fisher p of more flips than the floor's."""
    import numpy as np

    from evohum.diagnostics.servo_accuracy import report, report_markdown

    def setting(path, fell, verdict):
        n = len(fell)
        np.savez(path, **{"handstand/fell": np.array(fell), "handstand/verdict": np.array(verdict)[:, None],
                          "handstand/final_points": np.zeros((n, 2, 3)), "handstand/steps": np.full(n, 10),
                          "handstand/core_seconds": np.full(n, 1e-3), "physics": np.array("{}")})

    fell = [False] * 20 + [True] * 20
    setting(tmp_path / "exact.npz", fell, [True] * 10 + [False] * 30)
    setting(tmp_path / "noise.npz", fell, [True] * 10 + [False] * 30)  # no flip
    many = [not f for f in fell[:12]] + fell[12:]  # 12 fall flips (and the verdicts stay)
    setting(tmp_path / "within.npz", many, [True] * 10 + [False] * 30)
    np.savez(tmp_path / "genomes.npz", handstand=np.zeros((40, 2, 30, 2)))  # not a setting
    rows = report(tmp_path)
    assert set(rows) == {"exact", "noise", "within"}
    assert rows["within"]["fall_flips"] == 12 and rows["within"]["verdict_flips"] == 0
    p = rows["within"]["fisher_p_vs_noise"]
    assert p["fall_flips"] < 1e-3 and p["verdict_flips"] == 1.0
    assert "fisher_p_vs_noise" not in rows["noise"]
    assert "| within | 70.0 % | 100.0 % |" in report_markdown(rows)


def test_the_report_refuses_settings_run_on_different_genome_sets(tmp_path):
    import numpy as np
    import pytest

    from evohum.diagnostics.servo_accuracy import report

    def setting(path, n, sha):
        np.savez(path, **{"handstand/fell": np.zeros(n, bool), "handstand/verdict": np.zeros((n, 1), bool),
                          "handstand/final_points": np.zeros((n, 2, 3)), "handstand/steps": np.full(n, 10),
                          "handstand/core_seconds": np.full(n, 1e-3), "handstand/genomes_sha256": np.array(sha),
                          "physics": np.array("{}")})

    setting(tmp_path / "exact.npz", 4, "a")
    setting(tmp_path / "within.npz", 5, "a")  # an example added between the runs
    with pytest.raises(ValueError, match="ran different handstand genome sets \\(5 and 4 genomes\\)"):
        report(tmp_path)
    setting(tmp_path / "within.npz", 4, "b")
    with pytest.raises(ValueError, match="other genomes"):
        report(tmp_path)


def test_a_stored_genome_set_is_simulated_again_with_the_same_outcomes(model, tmp_path):
    """run() keeps its genome set in DATA/genomes.npz; the set read back from it gives the
    same outcomes bit for bit, and a folder already holding another set is refused."""
    from evohum.diagnostics.servo_accuracy import genome_sets, run, stored_genome_sets

    sets = genome_sets(n_random=2, n_quiet=1, n_mutants=0, seed=5)
    sets = [type(gs)(gs.task, gs.genomes[[0, 1, -1]], [gs.kinds[i] for i in (0, 1, -1)]) for gs in sets]
    first = np.load(run("within", sets, model, tmp_path / "a", echo=lambda *a, **k: None))
    again = stored_genome_sets(tmp_path / "a" / "genomes.npz")
    assert [gs.task.name for gs in again] == [gs.task.name for gs in sets]
    for gs, back in zip(sets, again):
        assert np.array_equal(gs.genomes, back.genomes) and gs.genomes.dtype == back.genomes.dtype
        assert back.kinds == gs.kinds
    second = np.load(run("within", again, model, tmp_path / "b", echo=lambda *a, **k: None))
    for key in first.files:
        if not key.endswith(("core_seconds", "wall")):
            assert np.array_equal(first[key], second[key]), key
    other = genome_sets(n_random=1, n_quiet=0, n_mutants=0, seed=6)
    with pytest.raises(ValueError, match="another genome set"):
        run("within", other, model, tmp_path / "a", echo=lambda *a, **k: None)


def test_a_stored_genome_set_that_is_not_one_is_named(tmp_path):
    from evohum.cli.servo_accuracy import main
    from evohum.diagnostics.servo_accuracy import stored_genome_sets

    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="junk.npz: not a genome set"):
        stored_genome_sets(tmp_path / "junk.npz")
    np.savez(tmp_path / "empty.npz", other=np.zeros(3))
    with pytest.raises(ValueError, match="no genomes of handstand-v2 or limbo-v2"):
        stored_genome_sets(tmp_path / "empty.npz")
    np.savez(tmp_path / "flat.npz", **{"limbo/genomes": np.zeros((4, 30, 2), dtype=np.int64)})
    with pytest.raises(ValueError, match=r"limbo/genomes has shape \(4, 30, 2\)"):
        stored_genome_sets(tmp_path / "flat.npz")
    assert main(["run", "exact", "--genomes", str(tmp_path / "flat.npz"), "--data", str(tmp_path / "d")]) == 2
    assert not (tmp_path / "d").exists()


def test_the_mujoco_setting_is_the_v3_servos_in_the_other_engine():
    from evohum.diagnostics.servo_accuracy import EXACT, physics_of

    m = physics_of("mujoco")
    assert m.engine == "mujoco" and m.replace(engine="ode") == EXACT


def test_reversing_each_pairs_contacts_keeps_the_physics(model):
    """contacts_reversed hands each colliding pair's contacts to the solver in reverse
    order: left out of a configuration when off; on, the shipped limbo (which holds its
    posture on its feet under v3) ends where it does with the rows in order (not to the
    bit: the solver met other rows), within the motors, and repeats its own bits."""
    import json
    from pathlib import Path

    assert "contacts_reversed" not in V3.to_dict()
    reversed_ = V3.replace(contacts_reversed=True)
    assert reversed_.to_dict()["contacts_reversed"] is True and reversed_.to_core(0.8).contacts_reversed
    task = LimboV2()
    spec = task.episode_spec(0.001)
    shipped = json.loads((Path(__file__).resolve().parents[1] / "examples" / "limbo-v2-ga.json").read_text())
    genome = shipped["algorithms"]["ga"]["genome"]
    genomes = np.array([[genome[g.name] for g in task.groups()]], dtype=np.int64)
    with Simulator(model, spec, V3, workers=1, points=task.points) as sim:
        forward = sim.run_genomes(genomes)
    with Simulator(model, spec, reversed_, workers=1, points=task.points) as sim:
        back = sim.run_genomes(genomes)
        again = sim.run_genomes(genomes)
    assert np.array_equal(back.final_links, again.final_links)
    assert np.array_equal(forward.steps, back.steps) and np.all(back.steps == spec.n_steps)
    assert np.abs(back.final_points - forward.final_points).max() < 1e-3  # m
    assert not np.array_equal(back.final_links, forward.final_links)  # other rows: other rounding
    assert np.all(back.peak_torque <= np.asarray(model.effort) * (1 + 1e-9))


def test_a_servo_time_constant_up_to_dt_is_the_one_step_servo_and_a_longer_one_smooths_the_torques(model):
    """``high_gain_time_constant`` (a finite servo bandwidth): at 0 or at most dt the motor
    closes the gap within one step, bit for bit the v3 servo; at 50 ms each step closes a
    share of it, so the torques change less from one step to the next."""
    task = LimboV2()
    n_slots = task.episode_spec(0.001).n_slots
    genomes = np.stack([random_genome(np.random.default_rng(s), len(task.groups()), 30, n_slots) for s in (2, 3)])
    runs = {}
    for tau in (0.0, 0.001, 0.05):
        with Simulator(model, task.episode_spec(0.001), V3.replace(high_gain_time_constant=tau), workers=1,
                       points=task.points) as sim:
            runs[tau] = sim.run_genomes(genomes, record_every=1)
    assert np.array_equal(runs[0.0].final_links, runs[0.001].final_links)
    assert not np.array_equal(runs[0.0].final_links, runs[0.05].final_links)

    def step_change(result):
        return np.mean([np.abs(np.diff(r["torque"], axis=0)).mean() for r in result.recordings])

    assert step_change(runs[0.05]) < 0.7 * step_change(runs[0.0])
    assert np.all(runs[0.05].peak_torque <= np.asarray(model.effort) * (1 + 1e-9))
    assert "high_gain_time_constant" not in V3.to_dict()
    assert V3.replace(high_gain_time_constant=0.02).to_dict()["high_gain_time_constant"] == 0.02
    with pytest.raises(ValueError, match="high_gain_time_constant"):
        V3.replace(high_gain_time_constant=-0.01)
    with pytest.raises(ValueError, match="high_gain_time_constant"):
        PhysicsConfig(high_gain_time_constant=0.02)  # pd servos
    with pytest.raises(ValueError, match="weld_held_joints"):
        V2.replace(high_gain_time_constant=0.02)  # uncapped welds would snap a lagging joint
    assert V2.replace(high_gain_time_constant=0.02, weld_held_joints=False).high_gain_time_constant == 0.02
