"""Racing (``robust_race = q``, H-RR8): a batch is screened in the nominal world, only its
best ``ceil(q n)`` are scored in the other worlds, with exactly the ensemble's fitness
an unraced evaluation gives them, and every other genome ranks below every raced one;
which genomes are raced depends on the batch alone, so runs are byte-identical for any
worker count and after resume, and the best replays to its recorded fitness."""

import json

import numpy as np
import pytest

import evohum
from conftest import run_interrupted_then_resumed
from evohum.physics.config import PhysicsConfig
from evohum.physics.scenario import Scenario
from evohum.physics.simulator import Simulator
from evohum.run.evaluator import Evaluator
from evohum.run.experiment import Experiment
from evohum.tasks import HandstandV3, Kick
from evohum.tasks import evaluation

OPTIONS = {"duration": 1.0, "hold_seconds": 0.2, "robust": 2, "robust_draw": "run"}


def _genomes(spec, n):
    return [evohum.genome.random_genome(np.random.default_rng(i), len(spec.groups), 4, spec.n_slots)
            for i in range(n)]


@pytest.fixture
def kick_sim(model):
    task = Kick({**OPTIONS, "robust_race": 0.4})
    scenario = Scenario.of_task(model, task, PhysicsConfig(**task.physics_defaults))
    with Simulator(scenario, workers=1) as sim:
        yield task, scenario.spec, sim


def test_the_raced_count_is_the_ceiling_of_the_share_and_at_least_one():
    assert [evaluation.raced_count(0.1, n) for n in (1, 5, 10, 11, 100)] == [1, 1, 1, 2, 10]
    assert evaluation.raced_count(1.0, 7) == 7 and evaluation.raced_count(0.4, 5) == 2


def test_raced_genomes_get_the_ensembles_fitness_and_the_others_rank_below_them(model, kick_sim):
    task, spec, sim = kick_sim
    genomes = _genomes(spec, 5)
    full = Kick(OPTIONS)  # the same ensemble, every genome in every world
    everyone = evaluation.evaluate(full, model, sim, genomes, seed=3)
    nominal = evaluation.evaluate_nominal(task, model, sim, genomes)
    fitness, fell, metrics = Evaluator(task, model, sim, seed=3)(genomes)
    chosen = evaluation.screened(task, nominal.fitness)
    assert len(chosen) == 2 and set(chosen) == set(np.argsort(-nominal.fitness, kind="stable")[:2])
    for i in range(5):
        if i in chosen:  # the ensemble's score, reusing the screen's nominal episode
            assert fitness[i] == everyone.fitness[i] and fell[i] == everyone.fell[i]
            assert metrics[i]["robust"] == {**everyone.metrics[i]["robust"], "raced": True}
        else:
            assert fitness[i] < min(fitness[j] for j in chosen)
            assert fitness[i] <= nominal.fitness[i] and fell[i] == nominal.fell[i]
            assert metrics[i]["robust"] == {"worlds": 1, "raced": False, "fitness_nominal": nominal.fitness[i]}
    assert np.argmax(fitness) in chosen
    # The screened-out keep the screen's order and spacing below the raced ones.
    others = [i for i in range(5) if i not in chosen]
    assert np.allclose(np.diff(fitness[others]), np.diff(nominal.fitness[others]))


def test_duplicates_count_once_and_an_ensemble_fitness_above_the_screen_is_kept(model, kick_sim):
    """A batch's raced count is over its distinct genomes; a copy gets the same scores."""
    task, spec, sim = kick_sim
    genomes = _genomes(spec, 4)
    fitness, _, metrics = Evaluator(task, model, sim, seed=5)(genomes + genomes[:2])
    assert sum(m["robust"]["raced"] for m in metrics[:4]) == evaluation.raced_count(0.4, 4) == 2
    assert list(fitness[4:]) == list(fitness[:2]) and metrics[4:] == metrics[:2]
    nominal = evaluation.evaluate_nominal(task, model, sim, genomes)
    made_up = {0: (1e6, False, {"robust": {"worlds": 3}})}  # an ensemble above every screen score
    raced = evaluation.race(nominal, made_up)
    assert raced.fitness[0] == 1e6 and list(raced.fitness[1:]) == list(nominal.fitness[1:])
    with pytest.raises(ValueError, match="at least one raced genome"):
        evaluation.race(nominal, {})


def test_only_algorithms_that_rank_within_a_batch_race_and_elites_must_be_raced(tmp_path, model, kick_sim):
    from evohum.search import get_algorithm

    assert get_algorithm("ga").races and get_algorithm("cmaes").races
    assert not get_algorithm("hillclimb").races and not get_algorithm("mapelites").races
    task, spec, sim = kick_sim
    genomes = _genomes(spec, 5)
    full = evaluation.evaluate(Kick(OPTIONS), model, sim, genomes, seed=2)
    fitness, _, metrics = Evaluator(task, model, sim, seed=2)(genomes, race=False)
    assert list(fitness) == list(full.fitness) and all("raced" not in m["robust"] for m in metrics)
    config = {"task": {**OPTIONS, "robust_race": 0.1}, "ga": {"chromosome_length": 4, "elitism": 2}}
    with pytest.raises(ValueError, match="fewer than the 2 it keeps"):
        Experiment("kick", config, out=tmp_path / "x", population=10, generations=1, algorithm="ga")


def test_which_genomes_are_raced_depends_on_the_batch_not_on_the_cache(model, kick_sim):
    """A genome raced in one batch and screened out in the next ranks below that batch's
    raced ones, as a fresh evaluator (a resumed run, its cache empty) would rank it."""
    task, spec, sim = kick_sim
    genomes = _genomes(spec, 8)
    warm = Evaluator(task, model, sim, seed=1)
    warm(genomes[:3])
    later = warm(genomes[1:8])
    fresh = Evaluator(task, model, sim, seed=1)(genomes[1:8])
    assert np.array_equal(later[0], fresh[0]) and np.array_equal(later[1], fresh[1]) and later[2] == fresh[2]
    assert sum(m["robust"]["raced"] for m in later[2]) == evaluation.raced_count(0.4, 7) == 3


def test_robust_race_is_checked_left_out_at_its_default_and_a_search_only_option():
    assert "robust_race" not in HandstandV3({"robust": 2}).options.to_dict()
    task = HandstandV3({"robust": 2, "robust_race": 0.1})
    assert task.options.to_dict()["robust_race"] == 0.1 and task.robust_scoring().race == 0.1
    assert task.judged().options.robust_race == 1.0
    assert evaluation.worlds_per_genome(task) == pytest.approx(1.2)
    for bad in (0, 1.5, -0.1):
        with pytest.raises(ValueError, match="robust_race"):
            HandstandV3({"robust": 2, "robust_race": bad})
    with pytest.raises(ValueError, match="without robust worlds or engines to race in"):
        Kick({"robust_race": 0.5})


def test_a_raced_run_is_byte_identical_with_one_and_two_workers_and_after_resume_and_replays(tmp_path, monkeypatch):
    from evohum.run.replay import replay

    config = {"task": {**OPTIONS, "robust_race": 0.25}, "ga": {"chromosome_length": 4}}

    def run(out, workers):
        return Experiment("kick", config, out=out, workers=workers, population=8, generations=2, algorithm="ga")

    run(tmp_path / "w1", 1).run(progress=False)
    run(tmp_path / "w2", 2).run(progress=False)
    run_interrupted_then_resumed(lambda: run(tmp_path / "r", 1), monkeypatch, after_saves=3)
    for name in ("history.csv", "best.json"):
        whole = (tmp_path / "w1" / name).read_bytes()
        assert whole == (tmp_path / "w2" / name).read_bytes() == (tmp_path / "r" / name).read_bytes(), name
    best = json.loads((tmp_path / "w1" / "best.json").read_text())
    assert best["robust"]["race"] == 0.25 and best["robust"]["worlds"] == 2
    replayed = replay(tmp_path / "w1" / "best.json", tmp_path / "replay", progress=False)
    assert replayed["ga"]["fitness"] == replayed["ga"]["stored"]
