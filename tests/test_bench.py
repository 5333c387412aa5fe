"""The bench's MuJoCo counterpart of the high-gain mode follows its references."""

import json
from dataclasses import replace

import numpy as np
import pytest
from evohum.diagnostics.bench import FALL_RAMP_RATE, scenarios
from evohum.physics.config import PhysicsConfig
from evohum.physics.engines.mujoco_highgain import MujocoHighGain
from evohum.physics.simulator import Simulator
from evohum.tasks import Handstand

mujoco = pytest.importorskip("mujoco")


@pytest.mark.parametrize("dt", [0.001, 0.005])
def test_mujoco_high_gain_tracks_the_bench_references_within_1e_3_rad(model, dt):
    physics = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=dt)
    spec = replace(Handstand().episode_spec(dt), stop_at_fall=False, fall_on_contact=())
    steps = int(round(0.8 / dt))  # the ramp reaches its tipping angles after 0.57 s
    with Simulator(model, spec, physics, workers=1) as sim:
        refs = scenarios(model, sim, np.random.default_rng(0), steps, ramp_rate=FALL_RAMP_RATE)
        start = sim.initial_link_poses()
    assert list(refs) == ["standing", "random genome", "falling ramp"]
    assert np.max(np.abs(np.diff(refs["falling ramp"], axis=0))) == pytest.approx(FALL_RAMP_RATE * dt)

    mj = MujocoHighGain(model, physics, start)
    assert mj.m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert not mj.m.jnt_actfrclimited.any() and not mj.m.actuator_forcelimited.any()
    assert not mj.m.dof_armature.any()
    for label, ref in refs.items():
        state = mj.run(ref)
        assert np.all(np.isfinite(state)), label
        assert mj.tracking_error(state, ref) < 1e-3, label
    # Stable: the robot holding its standby pose stays where it was settled.
    standing = mj.run(refs["standing"])
    assert abs(standing[-1, 1 + 2] - start[0][2]) < 5e-3
    assert np.max(np.abs(standing[:, 1 + mj.m.nq:1 + mj.m.nq + 6])) < 0.05  # root speeds, m/s and rad/s


def test_the_props_bench_times_the_same_genomes_with_and_without_the_ball(model, monkeypatch):
    from evohum.diagnostics.bench import props_table

    monkeypatch.setenv("EVOHUM_PREFIX_CACHE", "")  # props_table turns the cache off itself
    lines = []
    report = props_table(batch=2, repeats=1, model=model, echo=lines.append)
    assert set(report) == {"with_ball", "without"}
    for r in report.values():
        assert r["us_per_step"] > 0 and r["steps"] > 0 and 0 <= r["falls"] <= 2
    assert lines[-1].startswith("the ball costs x")


def test_the_chunks_bench_times_both_cuts_on_the_same_neighbours():
    from evohum.diagnostics.bench import DEFAULT_CHUNKS_BEST, chunk_cuts_table, equal_quarter_bounds

    assert list(equal_quarter_bounds(16, 2)) == [0, 2, 4, 6, 8, 10, 12, 14, 16]
    lines = []
    report = chunk_cuts_table(DEFAULT_CHUNKS_BEST, batch=4, workers=2, rounds=1, echo=lines.append)
    assert report["identical"]  # the cut never changes a result
    for name in ("equal quarters", "guided"):
        rows = report[name]
        assert len(rows["wall_s"]) == 1 and rows["cpu_s"][0] > 0
        assert 0 < rows["median_busy_cores"] <= 2.2  # two workers' CPU over the wall time
    assert lines[-1] == "results identical: True"


def test_the_world_engines_bench_times_built_and_kept_engines_on_the_same_episodes(tmp_path, capsys, monkeypatch):
    from evohum.cli.bench import main

    monkeypatch.setenv("EVOHUM_WORLD_ENGINES", "3")  # restored afterwards, whatever the bench sets
    out = tmp_path / "worlds.json"
    assert main(["--world-engines", "--batch", "1", "--worlds", "2", "--repeats", "1", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["identical"] and report["episodes"] == 4 and report["worlds"] == 2
    assert report["stats"]["worlds"] == 2 and report["stats"]["episodes"] == 4  # the kept engines ran them all
    assert len(report["built_s"]) == len(report["kept_s"]) == 1
    assert "results identical: True" in capsys.readouterr().out
    import os

    assert os.environ["EVOHUM_WORLD_ENGINES"] == "3"
    assert main(["--world-engines", "--worlds", "0"]) == 2
