"""The Python API over the core: models, batches, workers, determinism and bad inputs."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import evohum
import evohum.parallel.local
from conftest import random_genomes

HOAP_ORDER = [
    f"{side}_{j}"
    for side in ("right", "left")
    for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
]
HOAP_ORDER = HOAP_ORDER[:6] + [f"right_{j}" for j in ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow")] \
    + HOAP_ORDER[6:] + [f"left_{j}" for j in ("shoulder_pitch", "shoulder_roll", "upper_arm_yaw", "elbow")]


def test_packaged_model_is_the_hoap1(model):
    assert model.joint_names == HOAP_ORDER
    assert abs(model.total_mass - 6.0) <= 0.12
    assert model.standby.shape == (20,) and model.kp.shape == (20,)
    assert {"waist", "chest", "right_ankle", "left_ankle", "right_hand", "left_hand"} <= set(model.reference_points)
    assert len(model.boxes) >= 21
    assert np.all(model.lower <= model.standby) and np.all(model.standby <= model.upper)


def test_ode_info_names_a_double_precision_build():
    info = evohum.ode_info()
    assert info["version"] == "0.16.2" or info["version"]
    assert "ODE_double_precision" in info["configuration"]


def _bits(result):
    return b"".join(np.ascontiguousarray(getattr(result, k)).tobytes()
                    for k in ("steps", "fell", "final_points", "min_point_z", "max_point_z", "final_links", "final_q"))


def test_results_are_identical_for_one_and_two_workers_and_any_order(model, arm_spec):
    genomes = random_genomes(np.random.default_rng(1), 6)
    with evohum.Simulator(model, arm_spec, workers=1) as one, evohum.Simulator(model, arm_spec, workers=2) as two:
        a = one.run_genomes(genomes)
        b = two.run_genomes(genomes)
        c = two.run_genomes(genomes[::-1])
    assert _bits(a) == _bits(b)
    for e in range(len(genomes)):
        assert np.array_equal(a.final_links[e], c.final_links[len(genomes) - 1 - e])
        assert np.array_equal(a.final_q[e], c.final_q[len(genomes) - 1 - e])
    # The genomes differ, so the robots do: a real check, not a constant.
    assert not np.array_equal(a.final_q[0], a.final_q[1])


@pytest.mark.parametrize("n_items, workers", [(100, 2), (100, 1), (7, 2), (1, 4), (100, 64), (5100, 3)])
def test_a_batch_is_cut_into_shrinking_chunks_that_cover_it_once(n_items, workers):
    from evohum.parallel.local import chunk_bounds

    bounds = chunk_bounds(n_items, workers)
    sizes = np.diff(bounds)
    assert bounds[0] == 0 and bounds[-1] == n_items and (sizes >= 1).all()
    assert (np.diff(sizes) <= 0).all()  # long chunks first, the tail in single episodes
    assert sizes[0] == -(-n_items // (2 * workers)) and sizes[-1] == 1
    assert np.array_equal(bounds, chunk_bounds(n_items, workers))  # counts alone decide
    with pytest.raises(ValueError, match="workers >= 1"):
        chunk_bounds(n_items, 0)


def test_genome_drives_exactly_its_decoded_reference(model, arm_spec):
    genome = random_genomes(np.random.default_rng(2), 1)[0]
    with evohum.Simulator(model, arm_spec, workers=1) as sim:
        refs = sim.reference(genome)
        j = model.joint_index("right_shoulder_pitch")
        t, p = genome[0, :, 0], genome[0, :, 1]
        expected = evohum.decode_chromosome(t, p, n_slots=10, steps_per_slot=100, dt=0.001, speed=0.27 * 4,
                                            q0=model.standby[j], lower=model.lower[j], upper=model.upper[j])
        assert np.array_equal(refs[:, j], expected)
        assert np.array_equal(refs[:, model.joint_index("left_shoulder_pitch")], expected)
        hold = model.joint_index("right_hip_yaw")
        assert np.all(refs[:, hold] == model.standby[hold])
        by_genome = sim.run_genomes(genome)
        by_reference = sim.run_references(refs)
    assert _bits(by_genome) == _bits(by_reference)


def test_recording_has_the_documented_shapes(model, arm_spec):
    with evohum.Simulator(model, arm_spec, workers=1) as sim:
        r = sim.run_genomes(random_genomes(np.random.default_rng(3), 1), record_every=10)
    rec = r.recordings[0]
    assert rec["time"].shape == (101,) and rec["time"][-1] == pytest.approx(1.0)
    assert rec["q"].shape == (101, 20)
    assert rec["points"].shape == (101, len(r.point_names), 3)
    assert rec["links"].shape == (101, 21, 7)
    assert np.allclose(np.linalg.norm(rec["links"][..., 3:], axis=-1), 1.0)


@pytest.mark.parametrize(
    "genomes, message",
    [
        (np.zeros((2, 3, 4, 2), dtype=np.int64), r"genomes.shape should be \(episodes, 2, L, 2\)"),
        (np.zeros((1, 2, 4, 2)), "must hold integers"),
        (np.array([[[[0, 1], [0, 0]], [[0, 1], [1, 1]]]]), "joint group 0 .*duplicate time 0"),
        (np.array([[[[0, 1], [3, 0]], [[0, 1], [12, 1]]]]), r"joint group 1 .*outside \[0, 10\)"),
    ],
)
def test_bad_genomes_raise_value_errors_naming_the_problem(model, arm_spec, genomes, message):
    with evohum.Simulator(model, arm_spec, workers=1) as sim:
        with pytest.raises(ValueError, match=message):
            sim.run_genomes(genomes)


def test_bad_references_raise_value_errors(model, arm_spec):
    with evohum.Simulator(model, arm_spec, workers=1) as sim:
        with pytest.raises(ValueError, match=r"refs.shape should be \(episodes, steps, 20\)"):
            sim.run_references(np.zeros((1, 10, 19)))
        refs = np.tile(model.standby, (10, 1))
        refs[4, 3] = np.nan
        with pytest.raises(ValueError, match="non-finite angle: episode 0, step 4, joint 'right_knee'"):
            sim.run_references(refs)
        with pytest.raises(ValueError, match="empty batch"):
            sim.run_references(np.zeros((0, 10, 20)))


def test_bad_task_settings_suggest_close_matches(model, arm_spec):
    import dataclasses

    with pytest.raises(ValueError, match="did you mean 'torso'"):
        evohum.Simulator(model, dataclasses.replace(arm_spec, fall_on_contact=("torsoo",)), workers=1)
    with pytest.raises(ValueError, match="unknown joint 'right_kne'; did you mean 'right_knee'"):
        evohum.Simulator(model, dataclasses.replace(arm_spec, groups=(evohum.JointGroup("k", ("right_kne",)),)), workers=1)
    with pytest.raises(ValueError, match="unknown reference point 'wasit'"):
        evohum.Simulator(model, arm_spec, workers=1, points=["wasit"])


def test_model_errors_name_the_problem(tmp_path):
    with pytest.raises(FileNotFoundError, match="model file not found"):
        evohum.load_model(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'>")
    with pytest.raises(ValueError, match="not a valid URDF"):
        evohum.load_model(bad)
    sphere = tmp_path / "sphere.urdf"
    sphere.write_text(
        "<robot name='r'><link name='a'><inertial><mass value='1'/>"
        "<inertia ixx='1e-3' ixy='0' ixz='0' iyy='1e-3' iyz='0' izz='1e-3'/></inertial>"
        "<collision><geometry><sphere radius='0.1'/></geometry></collision></link></robot>"
    )
    with pytest.raises(ValueError, match="not a box"):
        evohum.load_model(sphere)
    companion = tmp_path / "robot.json"
    companion.write_text('{"urdf": "sphere.urdf", "standby_poze": {}}')
    with pytest.raises(ValueError, match="unknown key 'standby_poze'.*did you mean 'standby_pose'"):
        evohum.load_model(companion)


def _run_python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120)


def test_ode_errors_and_bad_inputs_never_abort_the_interpreter(tmp_path):
    # Each failure must surface as a Python exception; the process then exits normally.
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='a'></robot>")
    proc = _run_python(f"""
        import numpy as np, evohum
        from evohum import _core
        caught = []
        model = evohum.load_model()
        spec = evohum.EpisodeSpec(groups=(evohum.JointGroup("k", ("right_knee",)),), n_slots=2, steps_per_slot=5, speed=0.3)
        sim = evohum.Simulator(model, spec, workers=1)
        nan_refs = np.full((1, 10, 20), np.nan)
        for f in (lambda: _core._trigger_ode_debug_error("probe"),
                  lambda: evohum.load_model({str(bad)!r}),
                  lambda: evohum.decode_chromosome([0, 0], [1, 1], n_slots=4, steps_per_slot=1, dt=0.1, speed=1.0),
                  lambda: sim.run_references(nan_refs),
                  lambda: sim._local.engine.core.run_references(nan_refs, sim._local.engine.settings(0)),
                  lambda: _core.genome_to_reference(model.core, model.standby.tolist(), np.zeros((2, 1, 2), dtype=np.int64), [([3], [1.0], [0.0], 0.0)], 2, 5, 0.001, 0.3)):
            try:
                f()
            except Exception as e:
                caught.append(type(e).__name__)
        print(",".join(caught))
    """)
    assert proc.returncode == 0, proc.stderr
    # The last three reach the C++ core directly, past the Python checks.
    assert proc.stdout.strip() == "OdeError,ModelError,ValueError,ValueError,ValueError,ValueError"


def _kill_workers(sim, stop: threading.Event, delay: float, every: bool) -> None:
    """SIGKILL a worker of ``sim``'s pool ``delay`` s from now (``every``: each worker of
    each pool, again and again, until ``stop``)."""
    time.sleep(delay)
    while not stop.is_set():
        pool = sim._pool
        for pid in list(getattr(pool, "_processes", None) or {}):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            if not every:
                return
        time.sleep(0.05)


def _batch_bits(result) -> list[bytes]:
    return [np.ascontiguousarray(a).tobytes() for a in (result.steps, result.fell, result.final_q, result.final_links)]


def test_a_worker_killed_mid_batch_has_the_batch_rerun_to_the_same_bits(model):
    spec = evohum.EpisodeSpec(groups=(evohum.JointGroup("knee", ("right_knee", "left_knee")),),
                              n_slots=10, steps_per_slot=1000, speed=0.27)
    genomes = np.zeros((8, 1, 1, 2), dtype=np.int64)
    genomes[:, 0, 0, 1] = 1
    genomes[::2, 0, 0, 1] = 0
    with evohum.Simulator(model, spec, workers=1) as sim:
        expected = _batch_bits(sim.run_genomes(genomes))
    with evohum.Simulator(model, spec, workers=2) as sim:
        sim.run_genomes(genomes[:2])  # start the workers
        first = set(sim._pool._processes)
        stop = threading.Event()
        killer = threading.Thread(target=_kill_workers, args=(sim, stop, 0.5, False))
        killer.start()
        result = sim.run_genomes(genomes)
        killer.join()
        assert set(sim._pool._processes).isdisjoint(first), "the batch was not rerun in a fresh pool"
    assert _batch_bits(result) == expected


def test_workers_that_keep_dying_give_a_clear_error_not_a_hang(model):
    spec = evohum.EpisodeSpec(groups=(evohum.JointGroup("knee", ("right_knee", "left_knee")),),
                              n_slots=10, steps_per_slot=1000, speed=0.27)
    genomes = np.zeros((8, 1, 1, 2), dtype=np.int64)
    genomes[:, 0, 0, 1] = 1
    with evohum.Simulator(model, spec, workers=2) as sim:
        sim.run_genomes(genomes[:2])  # start the workers
        stop = threading.Event()
        killer = threading.Thread(target=_kill_workers, args=(sim, stop, 0.3, True))
        killer.start()
        try:
            with pytest.raises(evohum.WorkerError, match="worker process died .* 2 times"):
                sim.run_genomes(genomes)
        finally:
            stop.set()
            killer.join()


# -- the model travels with the work ------------------------------------------------------


def _stiffer(model):
    companion = model.companion
    companion["servo"]["default"] = {"kp": 45.0, "kd": 0.5}
    companion["standby_pose"]["right_knee"] = 0.9
    return model.with_companion(companion)


@pytest.mark.parametrize("start", ["fork", "forkserver"])
def test_a_model_changed_in_memory_gives_the_same_results_with_one_and_two_workers(model, arm_spec, start,
                                                                                   monkeypatch):
    changed = _stiffer(model)
    assert changed.sha256 != model.sha256 and changed.kp[0] == 45.0
    # The pool forks a single-threaded parent, else uses a forkserver; the model is sent pickled in both.
    monkeypatch.setattr(evohum.parallel.local.threading, "active_count", lambda: 1 if start == "fork" else 2)
    genomes = random_genomes(np.random.default_rng(4), 6)
    with evohum.Simulator(changed, arm_spec, workers=1) as one, evohum.Simulator(changed, arm_spec, workers=2) as two:
        a = one.run_genomes(genomes)
        b = two.run_genomes(genomes)
        assert two._pool._mp_context.get_start_method() == start
    with evohum.Simulator(model, arm_spec, workers=1) as packaged:
        c = packaged.run_genomes(genomes)
    assert _bits(a) == _bits(b)
    assert _bits(a) != _bits(c)


def test_a_model_pickles_as_its_content_and_keeps_its_hash(model):
    import pickle

    stored = json.loads((Path(__file__).parents[1] / "examples" / "handstand.json").read_text())["model"]["sha256"]
    assert model.sha256 == stored  # the packaged model's hash is that of its two files' bytes
    copy = pickle.loads(pickle.dumps(model))
    assert copy.sha256 == model.sha256 and copy.name == model.name
    assert np.array_equal(copy.kp, model.kp) and copy.joint_names == model.joint_names
    changed = _stiffer(model)
    again = pickle.loads(pickle.dumps(changed))
    assert again.sha256 == changed.sha256 and again.kp[0] == 45.0 and again.companion == changed.companion
    # The hash covers a companion given in memory; the unchanged companion keeps the file's hash.
    assert model.with_companion(model.companion).sha256 == model.sha256
    in_memory = evohum.Model(model.urdf_path, changed.companion)
    assert in_memory.sha256 == changed.sha256 != evohum.Model(model.urdf_path, model.companion).sha256
    # A pickle whose content was changed on the way is refused.
    rebuild, (urdf, companion, *rest) = changed.__reduce__()
    companion["servo"]["default"]["kp"] = 46.0
    with pytest.raises(ValueError, match="does not match its hash"):
        rebuild(urdf, companion, *rest)


def test_a_model_is_immutable(model):
    with pytest.raises(AttributeError, match="immutable"):
        model.kp = np.zeros(20)
    with pytest.raises(ValueError, match="read-only"):
        model.standby[0] = 0.1
    companion = model.companion
    companion["servo"]["default"]["kp"] = 1.0
    assert model.kp[0] != 1.0  # the copy is the caller's


def test_a_worker_refuses_a_model_that_does_not_match_its_hash(model, arm_spec):
    changed = _stiffer(model)
    object.__setattr__(changed, "sha256", "0" * 64)  # a model whose content no longer matches its hash
    with evohum.Simulator(changed, arm_spec, workers=2) as sim:
        with pytest.raises(ValueError, match="does not match its hash"):
            sim.run_genomes(random_genomes(np.random.default_rng(0), 4))


def test_a_dropped_robot_flies_until_it_lands(model):
    """The longest flight (steps with no geom on the floor): a robot dropped from 0.1 m
    flies sqrt(2 h / g) = 0.143 s, then stands on the floor and flies no more."""
    from dataclasses import replace

    from evohum.tasks import Handstand

    task = Handstand({"duration": 1.0})
    spec = replace(task.episode_spec(0.001), stop_at_fall=False)
    physics = evohum.PhysicsConfig(settle_time=0.0, drop_height=0.1)
    with evohum.Simulator(model, spec, physics, workers=1, points=task.points) as sim:
        r = sim.run_references(np.tile(model.standby, (600, 1)))
    assert abs(int(r.longest_flight_steps[0]) - 143) <= 3
    assert r.final_ground_contact[0].any()


def test_dt_is_the_physics_alone_and_the_scenario_lays_the_episode_out_in_it(model):
    """dt is one setting, the physics': the spec's layout is in steps (it has no dt of its
    own), and the scenario gives the times, so a layout cannot disagree with its step."""
    from evohum.tasks import Limbo

    physics = evohum.PhysicsConfig(dt=0.002)
    scenario = evohum.Scenario.of_task(model, Limbo(), physics)
    spec = scenario.spec
    assert not hasattr(spec, "dt") and "dt" not in {f.name for f in dataclasses.fields(spec)}
    assert scenario.dt == 0.002 and spec.steps_per_slot == 100 and scenario.seconds == pytest.approx(20.0)
    with evohum.Simulator(scenario, workers=1) as sim:
        assert sim.physics.dt == 0.002 and sim.spec is spec
    with pytest.raises(TypeError, match="give no others"):
        evohum.Simulator(scenario, spec, workers=1)
    # The decoder steps in the physics' dt: half the step, half the angle per step.
    genome = np.array([[[0, 1]]] * len(spec.groups), dtype=np.int64)
    fine = evohum.physics.GenomeDecoder(evohum.Scenario.of_task(model, Limbo(), evohum.PhysicsConfig()))(genome)
    coarse = evohum.physics.GenomeDecoder(scenario)(genome)
    assert len(fine) == 2 * len(coarse)
    assert np.allclose(fine[2::2][: len(coarse) - 1], coarse[1:], atol=1e-12)
