"""The prefix cache: episodes started from a stored state give the bits a full episode gives."""

import json
from pathlib import Path

import numpy as np
import pytest

from evohum.physics.decoding import GenomeDecoder
from evohum.physics.engines import make_engine
from evohum.physics.engines.ode import prefix_cache_entries
from evohum.physics.scenario import Scenario
from evohum.run.results import genome_from_best
from evohum.search.hillclimb import apply_move, neighbour_moves
from evohum.search.operators import crossover
from evohum.physics.config import PhysicsConfig
from evohum.tasks import HandstandV2

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_prefix_cache")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "handstand-v2-ga.json"
def _assert_same_bits(a, b):
    """Every result field of a BatchResult the same bits (all but the wall-clock time)."""
    assert a.first_difference(b) == ""


@pytest.fixture(scope="module")
def handstand():
    """The shipped GA handstand, its task and 1 ms high-gain physics, and some genomes
    that share prefixes with it: hill-climbing neighbours and crossover children."""
    best = json.loads(EXAMPLE.read_text())
    genome = genome_from_best(best["algorithms"]["ga"], best["episode"]["groups"])
    task = HandstandV2(best.get("task_options"))
    physics = PhysicsConfig.from_dict(HandstandV2.physics_defaults)
    spec = task.episode_spec(physics.dt)
    rng = np.random.default_rng(5)
    moves = neighbour_moves(genome, spec.n_slots, -5, 5)
    family = [genome] + [apply_move(genome, m, spec.n_slots) for m in moves[rng.permutation(len(moves))[:8]]]
    other = family[3]
    for _ in range(3):
        child = genome.copy()
        for g in range(len(genome)):
            child[g], _ = crossover(rng, genome[g], other[g], spec.n_slots)
        family.append(child)
    return task, physics, spec, family


def _run(model, task, physics, spec, refs, capacity):
    engine = make_engine(Scenario(model, spec, physics, tuple(task.points)))
    engine.core.prefix_cache_capacity = capacity
    return engine, [engine.run_references(r[None]) for r in refs]


@pytest.fixture(scope="module")
def limbo_v3():
    """The shipped GA limbo as limbo-v3 (motors capped at their efforts, welds held only
    within them): a 25 s posture whose welds are released and re-formed, and its
    neighbours and crossover children."""
    from evohum.tasks import LimboV3

    best = json.loads((EXAMPLE.parent / "limbo-v2-ga.json").read_text())
    genome = genome_from_best(best["algorithms"]["ga"], best["episode"]["groups"])
    task = LimboV3({**best["task_options"], "jump": "failure"})
    physics = PhysicsConfig.from_dict(LimboV3.physics_defaults)
    spec = task.episode_spec(physics.dt)
    rng = np.random.default_rng(7)
    moves = neighbour_moves(genome, spec.n_slots, -5, 5)
    family = [genome] + [apply_move(genome, m, spec.n_slots) for m in moves[rng.permutation(len(moves))[:5]]]
    for _ in range(2):
        child = genome.copy()
        for g in range(len(genome)):
            child[g], _ = crossover(rng, genome[g], family[2][g], spec.n_slots)
        family.append(child)
    return task, physics, spec, family


@pytest.mark.parametrize("relatives", ["handstand", "limbo_v3"])
def test_episodes_started_from_stored_states_equal_full_episodes(model, relatives, request):
    task, physics, spec, family = request.getfixturevalue(relatives)
    decoder = GenomeDecoder(Scenario(model, spec, physics))
    refs = [decoder(g) for g in family]
    _, full = _run(model, task, physics, spec, refs, 0)
    engine, cached = _run(model, task, physics, spec, refs, 10_000)
    stats = engine.core.prefix_cache_stats()
    assert stats["episodes"] == len(refs)
    # Every relative after the first shares a prefix with one simulated before it.
    assert stats["resumed"] >= len(refs) - 2 and stats["steps_skipped"] > 0.2 * len(refs) * spec.n_steps
    for a, b in zip(full, cached):
        _assert_same_bits(a, b)
    # The same references again: from the last stored state, the same result.
    again = engine.run_references(refs[1][None])
    _assert_same_bits(full[1], again)
    if relatives == "limbo_v3":  # the welds within effort were released and re-formed on the way
        assert engine.core.run_references(np.ascontiguousarray(refs[0][None]), engine.settings(0))["steps"][0] == spec.n_steps


def test_a_state_stored_under_other_settings_is_not_used(model, handstand):
    task, physics, spec, family = handstand
    decoder = GenomeDecoder(Scenario(model, spec, physics))
    refs = decoder(family[0])
    engine = make_engine(Scenario(model, spec, physics, tuple(task.points)))
    engine.run_references(refs[None])
    stored = engine.core.prefix_cache_stats()["stored"]
    assert stored > 0
    strict = engine.settings(0)
    strict.max_torso_tilt = 0.3  # rad: the handstand's inversion is a fall now
    raw = engine.core.run_references(np.ascontiguousarray(refs[None]), strict)
    assert engine.core.prefix_cache_stats()["resumed"] == 0
    fresh = make_engine(Scenario(model, spec, physics, tuple(task.points)))
    fresh.core.prefix_cache_capacity = 0
    expected = fresh.core.run_references(np.ascontiguousarray(refs[None]), strict)
    assert raw["fell"][0] and np.array_equal(raw["final_links"], expected["final_links"])
    assert raw["fall_step"][0] == expected["fall_step"][0]


def test_quickstep_high_gain_restores_ode_s_random_seed(model, handstand):
    # QuickStep shuffles its rows with ODE's process-wide random numbers: a resumed
    # episode must draw the ones the full episode drew.
    task, _, _, family = handstand
    physics = PhysicsConfig.from_dict({**HandstandV2.physics_defaults, "stepper": "quickstep"})
    spec = task.episode_spec(physics.dt)
    decoder = GenomeDecoder(Scenario(model, spec, physics))
    refs = [decoder(g) for g in family[:4]]
    _, full = _run(model, task, physics, spec, refs, 0)
    engine, cached = _run(model, task, physics, spec, refs, 10_000)
    assert engine.core.prefix_cache_stats()["resumed"] > 0
    for a, b in zip(full, cached):
        _assert_same_bits(a, b)


def test_the_cache_keeps_at_most_its_capacity_and_zero_turns_it_off(model, handstand):
    task, physics, spec, family = handstand
    decoder = GenomeDecoder(Scenario(model, spec, physics))
    refs = decoder(family[0])
    engine, _ = _run(model, task, physics, spec, [refs], 5)
    assert engine.core.prefix_cache_stats()["entries"] == 5
    engine.core.prefix_cache_capacity = 2
    assert engine.core.prefix_cache_stats()["entries"] == 2
    engine.core.clear_prefix_cache()
    assert engine.core.prefix_cache_stats() == {"episodes": 0, "resumed": 0, "steps_skipped": 0, "stored": 0,
                                                "entries": 0}
    off, _ = _run(model, task, physics, spec, [refs, refs], 0)
    assert off.core.prefix_cache_stats()["stored"] == 0 and off.core.prefix_cache_stats()["episodes"] == 0


def test_the_environment_sets_the_capacity_and_a_bad_value_is_named(monkeypatch):
    monkeypatch.setenv("EVOHUM_PREFIX_CACHE", "123")
    assert prefix_cache_entries() == 123
    monkeypatch.setenv("EVOHUM_PREFIX_CACHE", "lots")
    with pytest.raises(ValueError, match="EVOHUM_PREFIX_CACHE.*'lots'"):
        prefix_cache_entries()
    monkeypatch.delenv("EVOHUM_PREFIX_CACHE")
    assert prefix_cache_entries() > 0


@pytest.mark.parametrize("task", ["handstand-v2", "handstand-v3"])
def test_a_hill_climbing_run_is_byte_identical_with_the_cache_off(tmp_path, monkeypatch, task):
    from evohum.cli.run import main

    outs = []
    for entries in ("0", "8192"):
        monkeypatch.setenv("EVOHUM_PREFIX_CACHE", entries)
        out = tmp_path / f"cache{entries}"
        config = tmp_path / "config.json"
        config.write_text(json.dumps({"task": {"duration": 4.0, "hold_seconds": 1.0}, "hillclimb": {"chromosome_length": 8}}))
        assert main([task, "--algorithm", "hillclimb", "--population", "8", "--generations", "3",
                     "--workers", "2", "--config", str(config), "--out", str(out), "--no-progress"]) == 0
        outs.append(out)
    for name in ("history.csv", "best.json"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


def test_the_prefix_cache_bench_reports_identical_results_and_names_a_bad_file(tmp_path, capsys):
    """``python -m evohum.bench --prefix-cache FILE``: the incumbent and two neighbours,
    off then on; a missing file is an error that names it (exit 2)."""
    from evohum.cli.bench import main as bench_main

    out = tmp_path / "cache.json"
    assert bench_main(["--prefix-cache", str(EXAMPLE.with_name("limbo-v2-ga.json")), "--batch", "2", "--repeats", "1",
                       "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["task"] == "limbo-v2" and report["episodes"] == 3 and report["identical"] is True
    assert report["stats"]["resumed"] >= 1  # the neighbours share the incumbent's early rebuilds
    assert bench_main(["--prefix-cache", str(tmp_path / "nowhere.json")]) == 2
    assert "nowhere.json" in capsys.readouterr().err


def test_a_kept_worlds_engine_serves_its_prefixes_and_gives_the_bits_of_a_fresh_one(model, limbo_v3, monkeypatch):
    """A perturbed world's engine is kept for the next episodes in an equal world
    (EpisodeRunner, EVOHUM_WORLD_ENGINES), so a refinement's common worlds are served by
    their own prefix caches: the relatives in two common worlds, interleaved as a robust
    batch is, give the bits of engines built per episode, and the kept engines resumed."""
    from evohum.physics.perturb import robust_worlds
    from evohum.physics.simulator import EpisodeRunner

    task, physics, spec, family = limbo_v3
    scenario = Scenario(model, spec, physics, tuple(task.points))
    worlds = robust_worlds(3, family[0], 2, model, spec, physics, ("mass", "friction", "timing"), common=True)
    batch = np.stack([g for g in family[:5] for _ in worlds])
    per_episode = [w for _ in family[:5] for w in worlds]
    monkeypatch.setenv("EVOHUM_WORLD_ENGINES", "0")
    fresh = EpisodeRunner(scenario).run("genomes", batch, 0, per_episode)
    monkeypatch.setenv("EVOHUM_WORLD_ENGINES", "1")  # fewer kept than worlds met: each is dropped and rebuilt
    one = EpisodeRunner(scenario)
    rebuilt = one.run("genomes", batch, 0, per_episode)
    monkeypatch.delenv("EVOHUM_WORLD_ENGINES")
    runner = EpisodeRunner(scenario)
    kept = runner.run("genomes", batch, 0, per_episode)
    for got in (rebuilt, kept):
        _assert_same_bits(fresh, got)
    from dataclasses import replace as changed

    assert fresh.first_difference(changed(fresh, wall_seconds=fresh.wall_seconds + 1)) == ""  # timing only
    nudged = fresh.final_q.copy()
    nudged[0, 0] = np.nextafter(nudged[0, 0], np.inf)  # one bit of one angle
    assert fresh.first_difference(changed(fresh, final_q=nudged)) == "final_q"
    assert one.world_cache_stats()["worlds"] == 1 and one.world_cache_stats()["resumed"] == 0  # never met again
    stats = runner.world_cache_stats()
    assert stats["worlds"] == len(worlds) and stats["episodes"] == 5 * len(worlds) and stats["resumed"] >= 3 * len(worlds)
    monkeypatch.setenv("EVOHUM_WORLD_ENGINES", "-1")
    with pytest.raises(ValueError, match="EVOHUM_WORLD_ENGINES"):
        EpisodeRunner(scenario)
    # a world that changes only the references (timing) runs in the nominal engine
    timing_only = robust_worlds(3, family[0], 1, model, spec, physics, ("timing",), common=True)
    monkeypatch.delenv("EVOHUM_WORLD_ENGINES")
    runner = EpisodeRunner(scenario)
    runner.run("genomes", batch[:1], 0, timing_only)
    assert runner.world_cache_stats()["worlds"] == 0


def test_a_robust_run_is_byte_identical_with_world_engines_built_or_kept(tmp_path, monkeypatch):
    """A whole robust refinement (common worlds, one process, where the variable is read)
    writes the same best.json and history with every world's engine built per episode
    and with them kept."""
    from evohum.run.experiment import Experiment
    from evohum.tasks import get_task

    config = {"run": {"seed": 3, "algorithm": "ga"}, "ga": {"population": 4, "generations": 1},
              "task": {"robust": 2, "robust_draw": "run"}}
    for keep in ("0", "24"):
        monkeypatch.setenv("EVOHUM_WORLD_ENGINES", keep)
        Experiment(get_task("kick-v1"), config, out=tmp_path / keep, figures=False, workers=1).run(progress=False)
    for name in ("best.json", "history.csv"):
        assert (tmp_path / "0" / name).read_bytes() == (tmp_path / "24" / name).read_bytes()
