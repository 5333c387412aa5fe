"""Props in the scene (a ball) and the kick-v1 task: the ball's physics in both engines,
determinism with a prop (workers, prefix cache, resume), clear errors for bad props,
the kick's score and its perturbed worlds."""

import json
import signal
import subprocess
import sys

import numpy as np
import pytest
from conftest import short_kick_batch, wait_for_history_rows

from evohum.cli.run import main
from evohum.physics import EpisodeSpec, JointGroup, Prop, Simulator
from evohum.physics.config import PhysicsConfig
from evohum.physics.perturb import default_kinds, draw
from evohum.tasks import get_task
from evohum.tasks.kick import TENNIS_BALL

pytestmark = pytest.mark.xdist_group("test_kick")

ENGINES = ["ode", "mujoco"]
BEFORE_RIGHT_FOOT = (0.10, -0.039, 0.0335)  # 1 cm ahead of the right foot's toe


def ball(position, **changes) -> Prop:
    return Prop(name="ball", position=position, **{**TENNIS_BALL, **changes})


def swing_spec(props, speed=3.0) -> EpisodeSpec:
    """The right hip pitch alone, 10 slots of 0.1 s at ``speed`` rad/s."""
    return EpisodeSpec(groups=(JointGroup("swing", ("right_hip_pitch",)),), n_slots=10, steps_per_slot=100,
                       speed=speed, props=tuple(props))


def physics(engine: str) -> PhysicsConfig:
    if engine == "mujoco":
        pytest.importorskip("mujoco")
    return PhysicsConfig(servo="high_gain", engine=engine)


# On unbounded high-gain servos. Type 0 lowers the hip pitch, which swings the leg
# forward: the right leg swings forward 0.2 s (0.6 rad at 3 rad/s) and back; or swings
# back 0.1 s and holds (the robot rocks, and its foot comes to the ball later).
SWING = np.array([[[0, 0], [2, 1], [4, 1]]], dtype=np.int64)
STILL = np.array([[[0, 1], [1, 1], [4, 1]]], dtype=np.int64)


def _episode(result, e):
    """Episode e of a batch, as a batch of one."""
    from types import SimpleNamespace

    return SimpleNamespace(**{k: getattr(result, k)[e:e + 1] for k in ("final_props", "prop_peak_speed",
                                                                     "prop_first_contact_step",
                                                                     "prop_first_contact_link")})


@pytest.mark.parametrize("engine", ENGINES)
def test_a_dropped_ball_bounces_and_comes_to_rest_in_both_engines(model, engine):
    spec = EpisodeSpec(groups=(JointGroup("knee", ("right_knee",)),), n_slots=6, steps_per_slot=500, speed=0.0001,
                       props=(ball((0.3, 0.3, 0.3)),))
    with Simulator(model, spec, physics(engine), workers=1) as sim:
        r = sim.run_genomes(np.array([[[0, 1], [1, 1]]]), record_every=5)
    z = r.recordings[0]["props"][:, 0, 2]
    landed = int(np.argmax(z < 0.0335 + 0.002))
    assert z[landed:].max() > 0.0335 + 0.04, "no bounce"       # tennis ball: e 0.745 from 0.27 m
    assert z[landed:].max() < 0.3, "a bounce gained energy"
    assert r.final_props[0, 0, 2] == pytest.approx(0.0335, abs=2e-3)  # resting on the floor
    np.testing.assert_allclose(r.final_props[0, 0, :2], (0.3, 0.3), atol=1e-4)
    assert r.prop_peak_speed[0, 0] == pytest.approx(np.sqrt(2 * 9.81 * (0.3 - 0.0335)), rel=0.03)
    assert r.prop_first_contact_step[0, 0] == -1 and r.prop_first_contact_link[0, 0] == -1


@pytest.mark.parametrize("engine", ENGINES)
def test_a_ball_hit_by_a_swinging_foot_gains_momentum_in_its_direction(model, engine):
    with Simulator(model, swing_spec([ball(BEFORE_RIGHT_FOOT)]), physics(engine), workers=1) as sim:
        result = sim.run_genomes(np.stack([SWING, STILL]))
    hit, still = (_episode(result, e) for e in (0, 1))
    # kicked: the right foot touched it first, and it went forward, about straight
    assert model.link_names[hit.prop_first_contact_link[0, 0]] == "right_foot"
    dx, dy = hit.final_props[0, 0, :2] - np.array(BEFORE_RIGHT_FOOT[:2])
    assert dx > 0.1 and abs(dy) < 0.5 * dx
    assert hit.prop_peak_speed[0, 0] > 0.3
    # the leg swung back first: the ball was touched later or never, and travelled less
    assert still.prop_first_contact_step[0, 0] in range(-1, 0) or \
        still.prop_first_contact_step[0, 0] > hit.prop_first_contact_step[0, 0]
    assert still.final_props[0, 0, 0] < hit.final_props[0, 0, 0]


def test_a_prop_changes_no_bit_with_workers_or_the_prefix_cache(model, monkeypatch):
    task, phys, spec, genomes = short_kick_batch(6)
    genomes = np.concatenate([genomes, genomes[:2]])  # repeats: served from the prefix cache
    with Simulator(model, spec, phys, workers=1, points=task.points) as sim:
        one = sim.run_genomes(genomes)
    with Simulator(model, spec, phys, workers=2, points=task.points) as sim:
        two = sim.run_genomes(genomes)
    monkeypatch.setenv("EVOHUM_PREFIX_CACHE", "0")
    with Simulator(model, spec, phys, workers=1, points=task.points) as sim:
        uncached = sim.run_genomes(genomes)
    for other in (two, uncached):
        for key in ("final_props", "prop_peak_speed", "prop_first_contact_step", "final_links", "steps", "fell"):
            assert np.array_equal(getattr(one, key), getattr(other, key)), key
    assert (one.prop_first_contact_step[:, 0] >= 0).any(), "no genome touched the ball: the test tests nothing"


def test_an_unknown_prop_key_names_the_close_match():
    with pytest.raises(ValueError, match="unknown key 'radus' in prop options; did you mean 'radius'"):
        Prop.from_dict({"name": "ball", "radus": 0.03, "mass": 0.05})
    with pytest.raises(ValueError, match="unknown key 'mas' in task.ball options; did you mean 'mass'"):
        get_task("kick")({"ball": {"mas": 0.06}})
    with pytest.raises(ValueError, match="prop option 'radius' should be > 0 m"):
        Prop(name="ball", radius=-0.01, mass=0.05)
    with pytest.raises(ValueError, match="names should differ"):
        swing_spec([ball((1, 0, 0.1)), ball((2, 0, 0.1))])


def test_kick_scores_the_ball_forward_and_a_fall_below_any_stand(model):
    task = get_task("kick")({"hold_seconds": 1.0})
    assert task.id == "kick-v1" and task.episode_spec(0.001).props[0].position == pytest.approx(BEFORE_RIGHT_FOOT)
    # the legs are not mirrored, and only the kicking leg's hip pitch swings fast
    groups = task.groups()
    assert all(len(g.joints) == 1 for g in groups) and len(groups) == 10
    assert {g.name for g in groups if g.speed} == {"right_hip_pitch"}
    phys = PhysicsConfig.from_dict(task.physics_defaults)
    spec = task.episode_spec(phys.dt)
    standby = np.tile(model.standby, (spec.n_steps, 1))
    # the right leg swings forward 0.8 rad in 0.3 s and back, then stands: on the v3
    # motors (3 N m at the hip) the foot drags, but it reaches the ball as it comes back
    kick = standby.copy()
    j = model.joint_index("right_hip_pitch")
    t = np.arange(spec.n_steps) * phys.dt
    kick[:, j] += -0.8 * np.clip(np.minimum(t, 0.6 - t) / 0.3, 0, 1)
    with Simulator(model, spec, phys, workers=1, points=task.points) as sim:
        result = sim.run_references(np.stack([standby, kick]))
    scores = task.evaluate(result, model)
    still, kicked = scores.metrics
    assert not still["fell"] and scores.fitness[0] == pytest.approx(task.options.k2, abs=0.05)  # the ball untouched
    assert still["ball_first_touch_link"] is None and not still["kick"]
    assert kicked["ball_first_touch_link"] == "right_foot" and kicked["ball_forward_cm"] > 10
    if not kicked["fell"]:
        expected = task.options.k2 + max(0.0, kicked["ball_forward_cm"] - abs(kicked["ball_sideways_cm"]))
        assert scores.fitness[1] == pytest.approx(expected)
        assert kicked["kick"] == (kicked["ball_forward_cm"] >= 100 and kicked["ball_angle_deg"] <= 20)
    assert still["torque_feasible"] and kicked["torque_feasible"]
    # a fall scores its seconds survived: below any standing robot
    assert task.options.k2 > task.episode_seconds * task.options.k3
    # ball_reward_cap (H-RR10), a search margin: the reward stops at the cap, the verdicts stay
    capped_task = get_task("kick")({"hold_seconds": 1.0, "success_distance": 0.05, "ball_reward_cap": 0.06})
    capped = capped_task.evaluate(result, model)
    uncapped = get_task("kick")({"hold_seconds": 1.0, "success_distance": 0.05}).evaluate(result, model)
    assert capped.fitness[0] == uncapped.fitness[0]  # the untouched ball: under the cap
    assert not kicked["fell"]  # this swing stays up (so the cap is what is tested)
    assert capped.fitness[1] == pytest.approx(task.options.k2 + 6.0) and capped.fitness[1] < uncapped.fitness[1]
    assert [m["kick"] for m in capped.metrics] == [m["kick"] for m in uncapped.metrics]
    assert capped_task.judged().options.ball_reward_cap == 0.0 and "ball_reward_cap" not in task.options.to_dict()
    with pytest.raises(ValueError, match="ball_reward_cap"):
        get_task("kick")({"ball_reward_cap": 0.5})  # below the 1 m verdict


def test_perturbed_worlds_move_and_change_the_ball_and_only_then(model):
    task = get_task("kick")()
    phys = PhysicsConfig.from_dict(task.physics_defaults)
    spec = task.episode_spec(phys.dt)
    assert default_kinds(spec)[-1] == "prop"
    world = draw([0, 1], model, spec, phys, default_kinds(spec), full_range=True)
    changed = world.apply_spec(spec).props[0]
    nominal = spec.props[0]
    m, f, r, dx, dy = world.prop_change[0]
    assert changed.mass == pytest.approx(nominal.mass * m) and 0.9 <= m <= 1.1
    assert changed.friction == pytest.approx(nominal.friction * f) and 0.7 <= f <= 1.3
    assert changed.position[0] == pytest.approx(nominal.position[0] + dx) and abs(dx) <= 0.01 and abs(dy) <= 0.01
    assert changed.position[2] == nominal.position[2]
    # the other kinds draw the values they drew before props existed
    plain = draw([0, 1], model, spec, phys, ("mass", "timing"), full_range=True)
    assert plain.prop_change is None and plain.apply_spec(spec) is spec
    assert plain.mass_scale == world.mass_scale and plain.timing == world.timing
    handstand = get_task("handstand")()
    hspec = handstand.episode_spec(phys.dt)
    assert "prop" not in default_kinds(hspec) and draw([0, 1], model, hspec, phys, ("prop",)).prop_change is None


def test_a_killed_kick_run_resumes_to_the_bytes_of_an_uninterrupted_one(tmp_path):
    config = {"task": {"duration": 2.0, "hold_seconds": 0.5}, "ga": {"chromosome_length": 6},
              "hillclimb": {"chromosome_length": 6, "batch_size": 3}}
    cfg = tmp_path / "kick.json"
    cfg.write_text(json.dumps(config))
    args = ["kick", "--population", "8", "--generations", "8", "--workers", "1", "--seed", "3", "--config", str(cfg),
            "--no-progress"]
    whole = tmp_path / "whole"
    assert main([*args, "--out", str(whole)]) == 0
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "evohum.experiment", *args, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_history_rows(out, rows=3)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rows_at_kill = len((out / "history.csv").read_text().splitlines())
    assert rows_at_kill < len((whole / "history.csv").read_text().splitlines()), "the run was not interrupted"
    assert main(["--resume", str(out), "--no-progress"]) == 0
    for name in ("history.csv", "best.json", "motion.csv"):
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name


def test_a_kick_run_with_speed_genes_gives_the_same_bytes_on_one_and_two_workers_and_replays(tmp_path):
    from evohum.run.replay import replay

    config = {"task": {"duration": 2.0, "hold_seconds": 0.5, "speed_gene": True}, "ga": {"chromosome_length": 6},
              "hillclimb": {"chromosome_length": 6, "batch_size": 3}}
    cfg = tmp_path / "kick.json"
    cfg.write_text(json.dumps(config))
    outs = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        assert main(["kick", "--population", "6", "--generations", "2", "--workers", workers, "--seed", "8",
                     "--config", str(cfg), "--out", str(out), "--no-progress"]) == 0
        outs.append(out)
    for name in ("history.csv", "best.json", "motion.csv"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    best = json.loads((outs[0] / "best.json").read_text())["algorithms"]["ga"]
    speeds = [genes[-1] for genes in best["genome"].values()]
    assert all(p == 2 and 0 <= level < 5 for level, p in speeds)  # one speed gene per chromosome, last
    replayed = replay(outs[0] / "best.json", tmp_path / "replay", algorithms=["ga"], progress=False)
    assert replayed["ga"]["fitness"] == best["fitness"]  # the same bits, speed genes decoded alike
