"""The generational GA on a cheap surrogate fitness (no physics)."""

import doctest
import json

import numpy as np
import pytest

import evohum.search.ga as ga_mod
from evohum.search.ga import HISTORY_FIELDS, GeneticAlgorithm, Summary
from evohum.search.genome import genome_key, random_genome, validate_genome

N_GROUPS, LENGTH, N_SLOTS = 2, 6, 24
TARGET = random_genome(np.random.default_rng(12345), N_GROUPS, LENGTH, N_SLOTS)
TARGET_TIMES = [set(TARGET[g, :, 0].tolist()) for g in range(N_GROUPS)]
OPTIMUM = N_GROUPS * LENGTH


def matches(genome):
    """Genes whose time is one of the hidden target's times, per group (max OPTIMUM)."""
    return sum(len(TARGET_TIMES[g] & set(genome[g, :, 0].tolist())) for g in range(N_GROUPS))


def evaluate(genomes):
    m = np.array([matches(g) for g in genomes], dtype=float)
    # exponential in the matches, so roulette has a usable selection pressure
    return 2.0 ** m, m < LENGTH  # "fell": fewer than half the genes right


def small(**kw):
    opts = dict(population=40, generations=100, chromosome_length=LENGTH,
                mutation_lower=-3, mutation_upper=3)
    opts.update(kw)
    return opts


def run(ga, until=None):
    while not ga.done and (until is None or ga.generation < until):
        ga.tell(*evaluate(ga.ask()))
    return ga


def test_doctests():
    assert doctest.testmod(ga_mod).failed == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reaches_the_known_optimum(seed):
    ga = GeneticAlgorithm(small(), N_GROUPS, N_SLOTS, np.random.default_rng(seed))
    while not ga.done:
        genomes = ga.ask()
        fitness, fell = evaluate(genomes)
        ga.tell(fitness, fell)
        if matches(ga.best[0]) == OPTIMUM:
            break
    assert matches(ga.best[0]) == OPTIMUM, f"not solved in {ga.generation} generations"
    assert ga.best[1] == 2.0 ** OPTIMUM
    # measured: 7-51 generations over seeds 0-9; bound leaves margin
    assert ga.generation <= 100


def test_generations_population_and_budget():
    ga = GeneticAlgorithm(small(population=11, generations=4), N_GROUPS, N_SLOTS,
                          np.random.default_rng(3))
    sizes = []
    while not ga.done:
        genomes = ga.ask()
        sizes.append(len(genomes))
        for g in genomes:
            validate_genome(g, N_SLOTS, N_GROUPS, LENGTH)
        ga.tell(*evaluate(genomes))
    assert sizes == [11] * 5  # generation 0 plus 4 bred
    assert ga.evaluations == 11 * 5
    assert [s.generation for s in ga.history] == [0, 1, 2, 3, 4]
    assert [s.evaluations for s in ga.history] == [11, 22, 33, 44, 55]
    with pytest.raises(RuntimeError, match="done"):
        ga.ask()
    with pytest.raises(RuntimeError):
        ga.tell(np.ones(11), np.zeros(11, bool))


def test_summary_and_best_so_far():
    ga = GeneticAlgorithm(small(generations=10), N_GROUPS, N_SLOTS, np.random.default_rng(4))
    seen = []
    while not ga.done:
        genomes = ga.ask()
        f, fell = evaluate(genomes)
        s = ga.tell(f, fell)
        seen.extend(f)
        assert isinstance(s, Summary) and ga.summary == s
        assert s.best_fitness == f.max() and s.mean_fitness == pytest.approx(f.mean())
        assert s.fall_rate == fell.mean()
        assert s.best_so_far == max(seen) == ga.best[1]
        assert type(s.best_fitness) is float and type(s.generation) is int
    best_so_far = [s.best_so_far for s in ga.history]
    assert best_so_far == sorted(best_so_far)
    # with one elite the generation best never drops either
    best = [s.best_fitness for s in ga.history]
    assert best == sorted(best)
    row = ga.history[-1].as_row("ga")
    assert len(row) == len(HISTORY_FIELDS) and row[0] == "ga" and row[1] == 10


def test_elite_survives_unchanged():
    ga = GeneticAlgorithm(small(elitism=2), N_GROUPS, N_SLOTS, np.random.default_rng(5))
    genomes = ga.ask()
    f, fell = evaluate(genomes)
    f = f + np.arange(len(f)) * 1e-3  # break ties
    ga.tell(f, fell)
    order = np.argsort(-f)
    nxt = ga.ask()
    assert np.array_equal(nxt[0], genomes[order[0]])
    assert np.array_equal(nxt[1], genomes[order[1]])


def test_no_elitism_and_tournament_and_flip():
    for opts in (small(elitism=0, generations=3), small(selection="tournament", generations=3),
                 small(p_flip=0.1, generations=3), small(p_crossover=0.0, p_mut=0.0, generations=1)):
        ga = run(GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(6)))
        assert ga.done and ga.evaluations == 40 * (opts["generations"] + 1)


def test_without_variation_children_are_copies_of_parents():
    ga = GeneticAlgorithm(small(p_crossover=0.0, p_mut=0.0), N_GROUPS, N_SLOTS,
                          np.random.default_rng(7))
    genomes = ga.ask()
    ga.tell(*evaluate(genomes))
    parents = {genome_key(g) for g in genomes}
    assert all(genome_key(g) in parents for g in ga.ask())


def test_ask_is_idempotent_and_returns_copies():
    ga = GeneticAlgorithm(small(), N_GROUPS, N_SLOTS, np.random.default_rng(8))
    a = ga.ask()
    a[0][:] = -1  # tampering with the copy does not reach the GA
    b = ga.ask()
    assert all(np.array_equal(x, y) for x, y in zip(ga.ask(), b))
    assert b[0].min() >= 0


def test_tell_rejects_bad_results():
    ga = GeneticAlgorithm(small(population=5), N_GROUPS, N_SLOTS, np.random.default_rng(9))
    with pytest.raises(RuntimeError, match="without a pending ask"):
        ga.tell(np.ones(5), np.zeros(5, bool))
    ga.ask()
    ok_fell = np.zeros(5, bool)
    for bad in (np.nan, np.inf, -np.inf):
        f = np.ones(5)
        f[2] = bad
        with pytest.raises(ValueError, match=r"fitness\[2\] is .*must be finite"):
            ga.tell(f, ok_fell)
    with pytest.raises(ValueError, match="fitness.size should be 5"):
        ga.tell(np.ones(4), ok_fell)
    with pytest.raises(ValueError, match="fell should have shape"):
        ga.tell(np.ones(5), np.zeros(3, bool))
    with pytest.raises(ValueError, match="fell should be booleans"):
        ga.tell(np.ones(5), np.array([0, 1, 2, 0, 0]))
    assert ga.generation == 0 and ga.history == []  # nothing recorded
    ga.tell(np.ones(5), [0, 1, 0, 0, 1])  # 0/1 is fine
    assert ga.summary.fall_rate == 0.4


def test_constructor_checks():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="chromosome_length .* should be <= n_slots"):
        GeneticAlgorithm(small(chromosome_length=30), N_GROUPS, 20, rng)
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        GeneticAlgorithm(small(), N_GROUPS, N_SLOTS, np.random.RandomState(0))
    with pytest.raises(ValueError, match="did you mean 'population'"):
        GeneticAlgorithm({"poplation": 3}, N_GROUPS, N_SLOTS, rng)
    with pytest.raises(RuntimeError, match="no generation"):
        GeneticAlgorithm(None, N_GROUPS, 100, rng).best


def _fingerprint(ga):
    best_genome, best_fitness = ga.best
    return ([s.to_dict() for s in ga.history], best_genome.tolist(), best_fitness,
            ga.rng.bit_generator.state)


def test_same_seed_same_results():
    a = run(GeneticAlgorithm(small(generations=15), N_GROUPS, N_SLOTS, np.random.default_rng(42)))
    b = run(GeneticAlgorithm(small(generations=15), N_GROUPS, N_SLOTS, np.random.default_rng(42)))
    c = run(GeneticAlgorithm(small(generations=15), N_GROUPS, N_SLOTS, np.random.default_rng(43)))
    assert _fingerprint(a) == _fingerprint(b)
    assert _fingerprint(a) != _fingerprint(c)


@pytest.mark.parametrize("stop_at", [0, 1, 7])
def test_resume_through_json_is_bit_exact(stop_at):
    opts = small(generations=12)
    whole = run(GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(77)))

    first = run(GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(77)), until=stop_at)
    text = json.dumps(first.state_dict())
    del first
    # a fresh generator with another seed: everything must come from the state
    resumed = GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(0))
    resumed.load_state_dict(json.loads(text))
    assert resumed.generation == stop_at
    assert resumed.state_dict() == json.loads(text)  # nothing lost in the round trip
    run(resumed)
    assert _fingerprint(resumed) == _fingerprint(whole)
    assert resumed.evaluations == whole.evaluations


def test_resume_between_ask_and_tell():
    opts = small(generations=5)
    whole = run(GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(5)))
    part = run(GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(5)), until=2)
    asked = part.ask()
    resumed = GeneticAlgorithm(opts, N_GROUPS, N_SLOTS, np.random.default_rng(1))
    resumed.load_state_dict(json.loads(json.dumps(part.state_dict())))
    assert all(np.array_equal(x, y) for x, y in zip(resumed.ask(), asked))
    run(resumed)
    assert _fingerprint(resumed) == _fingerprint(whole)


def test_load_state_dict_checks_the_run():
    ga = run(GeneticAlgorithm(small(generations=2), N_GROUPS, N_SLOTS, np.random.default_rng(1)), until=1)
    state = json.loads(json.dumps(ga.state_dict()))
    with pytest.raises(ValueError, match="state options"):
        GeneticAlgorithm(small(generations=3), N_GROUPS, N_SLOTS,
                         np.random.default_rng(0)).load_state_dict(state)
    with pytest.raises(ValueError, match="state n_slots"):
        GeneticAlgorithm(small(generations=2), N_GROUPS, N_SLOTS + 1,
                         np.random.default_rng(0)).load_state_dict(state)
    with pytest.raises(ValueError, match="not 'ga'"):
        GeneticAlgorithm(small(generations=2), N_GROUPS, N_SLOTS,
                         np.random.default_rng(0)).load_state_dict({**state, "algorithm": "hillclimb"})
    with pytest.raises(ValueError, match="rng is PCG64"):
        GeneticAlgorithm(small(generations=2), N_GROUPS, N_SLOTS,
                         np.random.Generator(np.random.MT19937(0))).load_state_dict(state)
    state["population"][0][0][0][0] = 999  # a corrupted genome
    with pytest.raises(ValueError, match="time out of range"):
        GeneticAlgorithm(small(generations=2), N_GROUPS, N_SLOTS,
                         np.random.default_rng(0)).load_state_dict(state)


def test_no_global_random_state_is_used():
    import random

    np_state, py_state = np.random.get_state(), random.getstate()
    run(GeneticAlgorithm(small(generations=3, p_flip=0.1), N_GROUPS, N_SLOTS, np.random.default_rng(2)))
    after = np.random.get_state()
    assert random.getstate() == py_state
    assert all(np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y
               for x, y in zip(np_state, after))


def test_a_warm_start_is_generation_0_with_the_start_genome_and_its_mutants():
    """``start``: generation 0 is the start genome, unchanged, then ``population - 1``
    mutants of it (the GA's range mutation), the same for the same generator; a start
    of the wrong shape or with times outside the slots is refused."""
    from evohum.search.ga import GeneticAlgorithm

    opts = {"population": 8, "generations": 1, "chromosome_length": 20}
    start = GeneticAlgorithm(opts, n_groups=2, n_slots=40, rng=np.random.default_rng(1)).ask()[0]
    pops = [GeneticAlgorithm(opts, 2, 40, np.random.default_rng(7), start=start).ask() for _ in range(2)]
    first = pops[0]
    assert np.array_equal(first[0], start)
    assert all(g.shape == start.shape for g in first)
    # mutants: with p_mut 0.1 over 40 genes, a copy is left unchanged with probability 1.5 %
    assert sum(not np.array_equal(g, start) for g in first[1:]) >= 6
    assert all(np.array_equal(a, b) for a, b in zip(*pops))
    for g in first[1:]:
        validate_genome(g, 40)  # valid genomes, as any child is
    with pytest.raises(ValueError, match="shape"):
        GeneticAlgorithm(opts, 2, 40, np.random.default_rng(0), start=start[:, :3])
    bad = start.copy()
    bad[0, 0, 0] = 40
    with pytest.raises(ValueError, match=r"\[0, 40\)"):
        GeneticAlgorithm(opts, 2, 40, np.random.default_rng(0), start=bad)
