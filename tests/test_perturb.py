"""Perturbed worlds are deterministic (same seed, same worlds), and a robust run (the
v2 task option robust = K) scores each genome in K worlds besides the nominal one,
byte-identical for any worker count and after resume; a genome seen before costs
nothing."""

import importlib.util
import json
import math

import numpy as np
import pytest

import evohum
from conftest import run_interrupted_then_resumed
from evohum.physics import perturb
from evohum.tasks import evaluation
from evohum.run.evaluator import Evaluator
from evohum.run.experiment import Experiment
from evohum.physics.config import PhysicsConfig
from evohum.physics.simulator import Simulator
from evohum.physics.scenario import Scenario
from evohum.tasks import HandstandV2, Kick, Limbo, LimboV2

HIGH_GAIN = PhysicsConfig(servo="high_gain", stepper="dantzig", dt=0.005)
ROBUST = {"task": {"duration": 1.0, "hold_seconds": 0.2, "robust": 2}, "physics": {"dt": 0.005},
          "ga": {"chromosome_length": 4}, "hillclimb": {"batch_size": 2}}


# -- perturbed worlds --------------------------------------------------------------------


def test_the_same_seed_draws_the_same_world_and_builds_the_same_model(model):
    spec = Limbo().episode_spec(0.001)
    a, b = (perturb.draw([7, 1], model, spec, PhysicsConfig()) for _ in range(2))
    assert a == b and a != perturb.draw([7, 2], model, spec, PhysicsConfig())
    assert a.apply_model(model).sha256 == b.apply_model(model).sha256 != model.sha256
    # A world of fewer kinds holds the same values for them as the full world.
    only = perturb.draw([7, 1], model, spec, PhysicsConfig(), ["mass", "timing"])
    assert only.kinds == ("mass", "timing") and only.mass_scale == a.mass_scale and only.timing == a.timing
    assert only.mu is None and only.kp_scale is None and only.start_offset is None
    # High-gain joints have no gains to perturb.
    assert "gains" not in perturb.draw([7, 1], model, spec, HIGH_GAIN).kinds
    with pytest.raises(ValueError, match="did you mean 'mass'"):
        perturb.draw([0], model, spec, PhysicsConfig(), ["mas"])


def test_a_world_stays_within_the_stated_ranges(model):
    spec = Limbo().episode_spec(0.001)
    w = perturb.draw([3, 0], model, spec, PhysicsConfig(), full_range=True)
    assert dict(w.size)["mass"] == 1.0
    changed = w.apply_model(model)
    scale = np.asarray(changed.core.link_masses) / np.asarray(model.core.link_masses)
    assert np.allclose(scale, w.mass_scale, rtol=1e-12) and np.all(np.abs(scale - 1) <= 0.10)
    assert np.all(np.abs(np.asarray(w.com_shift)) <= 0.01)
    assert 0.5 <= changed.mu <= 1.2
    assert np.all(np.abs(changed.kp / model.kp - 1) <= 0.30 + 1e-12)
    assert np.all(np.abs(changed.standby - model.standby) <= math.radians(1.0) + 1e-12)
    # Timing moves the motion's inner slot boundaries only; a joint that does not move
    # keeps its exact reference (so high-gain welding still applies).
    refs = np.tile(model.standby, (spec.n_steps, 1))
    refs[:, 3] = model.standby[3] + 0.001 * np.arange(spec.n_steps)
    played = w.apply_references(refs, evohum.Scenario(model, spec)) - np.asarray(w.start_offset)
    assert np.allclose(played[0], refs[0]) and np.all(np.diff(played[:, 3]) >= -1e-12)
    held = w.apply_references(np.tile(model.standby, (spec.n_steps, 1)), evohum.Scenario(model, spec))
    assert np.array_equal(held, np.tile(changed.standby, (spec.n_steps, 1)))


def test_perturbed_episodes_are_identical_for_one_and_two_workers(model):
    task = HandstandV2({"duration": 1.0, "hold_seconds": 0.2})
    spec = task.episode_spec(HIGH_GAIN.dt)
    genome = evohum.genome.random_genome(np.random.default_rng(0), 3, 4, spec.n_slots)
    worlds = [None] + perturb.robust_worlds(5, genome, 3, model, spec, HIGH_GAIN)
    assert worlds[1:] == perturb.robust_worlds(5, genome[:, ::-1], 3, model, spec, HIGH_GAIN)  # gene order
    out = []
    for workers in (1, 2):
        with Simulator(model, spec, HIGH_GAIN, workers=workers, points=task.points) as sim:
            out.append(sim.run_genomes(np.stack([genome] * 4), worlds=worlds))
    for key in ("final_points", "final_links", "peak_torque", "steps", "fell"):
        assert np.array_equal(getattr(out[0], key), getattr(out[1], key)), key
    assert len({tuple(p.ravel()) for p in out[0].final_points}) == 4  # four different worlds


def test_contact_softness_is_an_extra_kind_that_leaves_the_default_kinds_alone(model):
    spec = LimboV2().episode_spec(0.001)
    physics = PhysicsConfig.from_dict(LimboV2.physics_defaults)
    default = perturb.draw([9, 4], model, spec, physics)
    both = perturb.draw([9, 4], model, spec, physics, perturb.ALL_KINDS)
    assert "contact" not in default.kinds and default.contact_cfm_scale is None
    assert default.apply_physics(physics) is physics
    # The default kinds hold the same values with the extra kind drawn too.
    assert both.mass_scale == default.mass_scale and both.timing == default.timing and both.mu == default.mu
    full = perturb.draw([9, 4], model, spec, physics, ["contact"], full_range=True)
    assert full.kinds == ("contact",) and 0.1 <= full.contact_cfm_scale <= 10.0
    assert 0.5 <= full.contact_erp_scale <= 1.5
    changed = full.apply_physics(physics)
    assert changed.contact_cfm == physics.contact_cfm * full.contact_cfm_scale
    assert changed.contact_erp == min(1.0, physics.contact_erp * full.contact_erp_scale)
    assert {k: v for k, v in changed.to_dict().items() if k not in ("contact_cfm", "contact_erp")} == {
        k: v for k, v in physics.to_dict().items() if k not in ("contact_cfm", "contact_erp")}


def test_a_contact_world_reaches_the_engine(model):
    # Only the contact softness differs, so a different episode shows that the world's
    # physics, not the nominal one, built its engine.
    task = HandstandV2({"duration": 1.0, "hold_seconds": 0.2})
    spec = task.episode_spec(HIGH_GAIN.dt)
    genome = evohum.genome.random_genome(np.random.default_rng(3), 3, 4, spec.n_slots)
    world = perturb.draw([2], model, spec, HIGH_GAIN, ["contact"], full_range=True)
    with Simulator(model, spec, HIGH_GAIN, workers=1, points=task.points) as sim:
        out = sim.run_genomes(np.stack([genome] * 2), worlds=[None, world])
    assert not np.array_equal(out.final_links[0], out.final_links[1])


def test_robust_perturb_is_checked_and_left_out_at_its_default():
    assert "robust_perturb" not in HandstandV2({"robust": 2}).options.to_dict()
    options = LimboV2({"robust": 2, "robust_perturb": ["mass", "contact"]}).options
    assert options.robust_perturb == ("mass", "contact") and options.to_dict()["robust_perturb"] == ["mass", "contact"]
    with pytest.raises(ValueError, match="'robust_perturb'.*contact"):
        HandstandV2({"robust_perturb": ["contakt"]})


# -- robust = K ---------------------------------------------------------------------------


def test_the_robust_option_is_checked_and_left_out_at_its_default():
    assert "robust" not in HandstandV2().options.to_dict() and "robust" not in LimboV2().options.to_dict()
    assert LimboV2({"robust": 3}).options.to_dict()["robust"] == 3
    with pytest.raises(ValueError, match="'robust'"):
        HandstandV2({"robust": -1})


def test_robust_scores_are_the_mean_over_the_worlds_and_a_seen_genome_costs_nothing(model):
    task = HandstandV2({"duration": 1.0, "hold_seconds": 0.2, "robust": 2})
    spec = task.episode_spec(HIGH_GAIN.dt)
    genomes = [evohum.genome.random_genome(np.random.default_rng(i), 3, 4, spec.n_slots) for i in range(2)]
    with Simulator(model, spec, HIGH_GAIN, workers=1, points=task.points) as sim:
        evaluate = Evaluator(task, model, sim, seed=4)
        fitness, fell, metrics = evaluate([genomes[0], genomes[1], genomes[0]])
        assert evaluate.simulated == 2
        evaluate([genomes[1]])
        assert evaluate.simulated == 2  # cached: nothing simulated
        worlds = [None, *perturb.robust_worlds(4, genomes[0], 2, model, spec, HIGH_GAIN)]
        each = task.evaluate(sim.run_genomes(np.stack([genomes[0]] * 3), worlds=worlds), model)
    assert fitness[0] == fitness[2] == each.fitness.mean() and fell[0] == each.fell.any()
    assert metrics[0]["robust"] == {"worlds": 3, "fitness_nominal": each.fitness[0], "fitness_mean": fitness[0],
                                    "fitness_min": each.fitness.min(), "fell_worlds": int(each.fell.sum())}


def test_robust_score_min_is_the_worst_worlds_fitness_and_a_search_only_option(model):
    """``robust_score = "min"`` (H-RR6): the fitness is the worst of the genome's worlds,
    the same worlds and falls as the mean's; the report judges without it."""
    options = {"duration": 1.0, "hold_seconds": 0.2, "robust": 3, "robust_draw": "run"}
    mean_task, min_task = Kick(options), Kick({**options, "robust_score": "min"})
    scenario = Scenario.of_task(model, min_task, PhysicsConfig(**min_task.physics_defaults))
    spec = scenario.spec
    genomes = [evohum.genome.random_genome(np.random.default_rng(i), len(spec.groups), 4, spec.n_slots)
               for i in range(3)]
    with Simulator(scenario, workers=1) as sim:
        mean = evaluation.evaluate(mean_task, model, sim, genomes, seed=2)
        worst = evaluation.evaluate(min_task, model, sim, genomes, seed=2)
    assert [m["robust"] for m in worst.metrics] == [m["robust"] for m in mean.metrics]
    assert list(worst.fitness) == [m["robust"]["fitness_min"] for m in mean.metrics]
    assert list(mean.fitness) == [m["robust"]["fitness_mean"] for m in mean.metrics]
    assert list(worst.fell) == list(mean.fell)
    assert "robust_score" not in mean_task.options.to_dict()
    assert min_task.options.to_dict()["robust_score"] == "min"
    assert min_task.judged().options.robust_score == "mean"
    with pytest.raises(ValueError, match="robust_score"):
        HandstandV2({"robust_score": "median"})
    with pytest.raises(ValueError, match="without robust worlds or engines"):
        HandstandV2({"robust_score": "min"})


def test_a_robust_run_is_byte_identical_with_one_and_two_workers_and_after_resume(tmp_path, monkeypatch):
    from evohum.run.replay import replay

    def run(out, workers, **kw):
        return Experiment("handstand", ROBUST, out=out, workers=workers, population=4, generations=2, **kw)

    run(tmp_path / "w1", 1).run(progress=False)
    run(tmp_path / "w2", 2).run(progress=False)
    # Interrupted after its second checkpoint (generation 0 told), then resumed.
    run_interrupted_then_resumed(lambda: run(tmp_path / "r", 1), monkeypatch, after_saves=2)
    for name in ("history.csv", "best.json"):
        whole = (tmp_path / "w1" / name).read_bytes()
        assert whole == (tmp_path / "w2" / name).read_bytes() == (tmp_path / "r" / name).read_bytes(), name
    best = json.loads((tmp_path / "w1" / "best.json").read_text())
    assert best["robust"] == {"worlds": 2, "seed": 0, "aggregate": "mean"}
    assert best["algorithms"]["ga"]["metrics"]["robust"]["worlds"] == 3
    # The replay scores the genomes in the same worlds: the stored fitness, bit for bit.
    report = replay(tmp_path / "w1" / "best.json", tmp_path / "replay", progress=False)
    assert all(r["fitness"] == best["algorithms"][k]["fitness"] for k, r in report.items())


def test_common_worlds_are_the_same_for_every_genome_and_never_the_reports(model):
    """``robust_draw = "run"`` (H18): every genome of a run meets the same worlds, drawn
    from the run seed alone; other seeds draw others, and none is a world of the
    robustness report (drawn from ``[seed, k]``). The default draws per genome."""
    task = HandstandV2({"duration": 1.0, "hold_seconds": 0.2, "robust": 3, "robust_draw": "run"})
    spec = task.episode_spec(HIGH_GAIN.dt)
    a, b = (evohum.genome.random_genome(np.random.default_rng(i), 3, 4, spec.n_slots) for i in range(2))

    def worlds(seed, genome, common):
        return [w.to_json() for w in perturb.robust_worlds(seed, genome, 3, model, spec, HIGH_GAIN, common=common)]

    assert worlds(4, a, True) == worlds(4, b, True)
    assert worlds(4, a, True) != worlds(5, a, True)
    assert worlds(4, a, False) != worlds(4, b, False)
    report = [perturb.draw([4, k], model, spec, HIGH_GAIN).to_json() for k in range(3)]
    assert all(w not in report for w in worlds(4, a, True))
    assert "robust_draw" not in HandstandV2({"robust": 2}).options.to_dict()
    assert task.options.to_dict()["robust_draw"] == "run" and task.judged().options.robust_draw == "genome"
    with Simulator(model, spec, HIGH_GAIN, workers=1, points=task.points) as sim:
        scores = evaluation.evaluate(task, model, sim, [a, b], seed=4)
        common = [None, *perturb.robust_worlds(4, b, 3, model, spec, HIGH_GAIN, common=True)]
        each = task.evaluate(sim.run_genomes(np.stack([b] * 4), worlds=common), model)
    assert scores.fitness[1] == each.fitness.mean()
    with pytest.raises(ValueError, match="robust_draw"):
        HandstandV2({"robust_draw": "batch"})


def test_stratified_worlds_cover_each_range_one_world_per_stratum(model):
    """``robust_draw = "stratified"`` (H21): common worlds whose sizes and friction are
    Latin-hypercube strata. Over K worlds each kind's size, and the friction's place in
    its range, falls once in each of K equal strata; the rest of a world is the common
    world's (the per-link draws scaled to the new size); the strata are the run seed's."""
    task = LimboV2({"duration": 1.0, "hold_seconds": 0.2, "robust": 5, "robust_draw": "stratified"})
    spec = task.episode_spec(HIGH_GAIN.dt)
    a, b = (evohum.genome.random_genome(np.random.default_rng(i), 3, 4, spec.n_slots) for i in range(2))
    K = 5
    layers = perturb.strata(7, K)
    assert layers == perturb.strata(7, K) and layers != perturb.strata(8, K)
    for kind in perturb.ALL_KINDS:
        assert sorted(int(layer[kind] * K) for layer in layers) == list(range(K)), kind
    stratified = perturb.robust_worlds(7, a, K, model, spec, HIGH_GAIN, stratified=True)
    assert [w.to_json() for w in stratified] == [
        w.to_json() for w in perturb.robust_worlds(7, b, K, model, spec, HIGH_GAIN, stratified=True)]
    common = perturb.robust_worlds(7, a, K, model, spec, HIGH_GAIN, common=True)
    lo, hi = perturb.RANGES["friction"]
    assert sorted(int((w.mu - lo) / (hi - lo) * K) for w in stratified) == list(range(K))
    for s, c, layer in zip(stratified, common, layers):
        u_common = dict(c.size)["mass"]
        assert dict(s.size)["mass"] == layer["mass"]
        assert np.allclose(np.array(s.mass_scale) - 1, (np.array(c.mass_scale) - 1) * layer["mass"] / u_common)
        assert s.seed == c.seed
    with Simulator(model, spec, HIGH_GAIN, workers=1, points=task.points) as sim:
        scores = evaluation.evaluate(task, model, sim, [a], seed=7)
        each = task.evaluate(sim.run_genomes(np.stack([a] * (K + 1)), worlds=[None, *stratified]), model)
    assert scores.fitness[0] == each.fitness.mean()
    assert task.judged().options.robust_draw == "genome"
    with pytest.raises(ValueError, match="quantiles"):
        perturb.draw([0], model, spec, HIGH_GAIN, strata={"mass": 1.0})
    with pytest.raises(ValueError, match="not both"):
        perturb.draw([0], model, spec, HIGH_GAIN, full_range=True, strata={"mass": 0.5})


def test_worlds_per_genome_counts_the_nominal_world_and_the_robust_ones():
    from evohum.tasks.evaluation import worlds_per_genome
    from evohum.tasks import get_task

    assert worlds_per_genome(get_task("limbo-v2")()) == 1
    assert worlds_per_genome(get_task("limbo-v2")({"robust": 12})) == 13


needs_mujoco = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs evohum[mujoco]")


def test_robust_engines_is_checked_left_out_at_its_default_and_counted_per_genome():
    from evohum.tasks import get_task
    from evohum.tasks.evaluation import worlds_per_genome

    assert "robust_engines" not in HandstandV2().options.to_dict()
    assert worlds_per_genome(get_task("handstand-v3")({"robust": 6, "robust_engines": ["mujoco"]})) == 8
    assert worlds_per_genome(get_task("kick-v1")({"robust_engines": ["mujoco"]})) == 2
    for bad in (["mujocoo"], ["mujoco", "mujoco"]):
        with pytest.raises(ValueError, match="'robust_engines'.*distinct physics engines"):
            LimboV2({"robust_engines": bad})
    with pytest.raises(ValueError, match="unknown physics engine 'bullet'"):
        perturb.World.in_engine("bullet")


def test_a_world_in_another_engine_changes_the_engine_and_nothing_else(model):
    world = perturb.World.in_engine("mujoco")
    assert world.only_engine and not world.kinds and world.to_json()["engine"] == "mujoco"
    scenario = evohum.Scenario(model, HandstandV2({"duration": 1.0}).episode_spec(HIGH_GAIN.dt), HIGH_GAIN)
    moved = world.apply(scenario)
    assert moved.physics == HIGH_GAIN.replace(engine="mujoco") and moved.model is model and moved.spec is scenario.spec
    assert perturb.World.in_engine("ode").apply(scenario) is scenario  # already the nominal's engine
    drawn = perturb.draw([0, 1], model, scenario.spec, HIGH_GAIN)
    assert not drawn.only_engine and drawn.engine is None
    genome = evohum.genome.random_genome(np.random.default_rng(0), 3, 4, scenario.spec.n_slots)
    with Simulator(scenario, workers=1) as sim:  # the nominal world's own engine: the nominal episode
        out = sim.run_genomes(np.stack([genome] * 2), worlds=[None, perturb.World.in_engine("ode")])
    assert np.array_equal(out.final_links[0], out.final_links[1]) and out.fell[0] == out.fell[1]


@needs_mujoco
def test_robust_engines_score_each_genome_in_the_nominal_world_of_each_engine_too(model):
    """The ensemble's MuJoCo world is the nominal one run in MuJoCo: its score is the one a
    MuJoCo simulator gives, and the fitness the mean over ODE's worlds and it."""
    task = HandstandV2({"duration": 1.0, "hold_seconds": 0.2, "robust": 1, "robust_engines": ["mujoco"]})
    plain = HandstandV2({"duration": 1.0, "hold_seconds": 0.2})
    spec = task.episode_spec(HIGH_GAIN.dt)
    genomes = [evohum.genome.random_genome(np.random.default_rng(i), 3, 4, spec.n_slots) for i in range(2)]
    with Simulator(model, spec, HIGH_GAIN, workers=1, points=task.points) as sim:
        fitness, fell, metrics = Evaluator(task, model, sim, seed=4)(genomes)
        ode = plain.evaluate(sim.run_genomes(np.stack(genomes)), model)
        drawn = [perturb.robust_worlds(4, g, 1, model, spec, HIGH_GAIN)[0] for g in genomes]
        perturbed = plain.evaluate(sim.run_genomes(np.stack(genomes), worlds=drawn), model)
    with Simulator(model, spec, HIGH_GAIN.replace(engine="mujoco"), workers=1, points=task.points) as other:
        mujoco = plain.evaluate(other.run_genomes(np.stack(genomes)), model)
    for i in range(2):
        assert fitness[i] == np.mean([ode.fitness[i], perturbed.fitness[i], mujoco.fitness[i]])
        assert fell[i] == (ode.fell[i] or perturbed.fell[i] or mujoco.fell[i])
        assert metrics[i]["robust"]["worlds"] == 3


def test_the_armature_kind_scales_mujocos_joint_armature_and_leaves_every_other_value(model):
    """The HOAP-1's rotor inertia is not known: the robustness report can perturb the
    armature MuJoCo's capped servos stand on (issue #20), drawn after every other kind."""
    from evohum.physics.config import PhysicsConfig
    from evohum.physics.perturb import KINDS, draw
    from evohum.tasks import get_task

    task = get_task("limbo")()
    physics = PhysicsConfig.from_dict(task.physics_defaults)
    spec = task.episode_spec(physics.dt)
    with_it = draw([3, 1], model, spec, physics, KINDS + ("armature",), full_range=True)
    without = draw([3, 1], model, spec, physics, KINDS, full_range=True)
    assert without.armature_scale is None and without.apply_physics(physics) == physics
    assert 10 ** -0.5 <= with_it.armature_scale <= 10 ** 0.5
    assert with_it.apply_physics(physics).armature == pytest.approx(0.01 * with_it.armature_scale)
    for field in ("mass_scale", "com_shift", "mu", "start_offset", "timing"):
        assert getattr(with_it, field) == getattr(without, field), field
    pytest.importorskip("mujoco")
    from evohum.physics.engines.mujoco import mujoco_model

    m, _ = mujoco_model(model, with_it.apply_physics(physics.replace(engine="mujoco")))
    knee = m.jnt_dofadr[m.joint("right_knee").id]
    assert m.dof_armature[knee] == pytest.approx(0.01 * with_it.armature_scale)
