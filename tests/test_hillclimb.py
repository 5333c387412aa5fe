"""Next-ascent hill climbing: strict acceptance, restarts, budget, batching, resume."""

import doctest
import hashlib
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import evohum.search.hillclimb as hc_mod
from evohum.search.genome import genome_key, random_genome, validate_genome
from evohum.search.hillclimb import NextAscentHillClimber, apply_move, neighbour_moves

N_GROUPS, LENGTH, N_SLOTS = 2, 5, 20


def hashed(genome, levels=5):
    """A rugged fitness with many ties: a hash of the genome's identity."""
    return float(hashlib.sha256(genome_key(genome)).digest()[0] % levels)


def evaluate(genomes, f=hashed):
    fit = np.array([f(g) for g in genomes])
    return fit, fit == 0


def opts(**kw):
    o = dict(population=10, generations=20, chromosome_length=LENGTH,
             mutation_lower=-3, mutation_upper=3)
    o.update(kw)
    return o


def climber(seed=0, n_groups=N_GROUPS, n_slots=N_SLOTS, **kw):
    return NextAscentHillClimber(opts(**kw), n_groups, n_slots, np.random.default_rng(seed))


def run(hc, f=hashed, until=None):
    while not hc.done and (until is None or hc.generation < until):
        hc.tell(*evaluate(hc.ask(), f))
    return hc


def test_doctests():
    assert doctest.testmod(hc_mod).failed == 0


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 30), st.data(), st.integers(0, 2**32 - 1))
def test_neighbours_are_valid_distinct_single_gene_changes(n_slots, data, seed):
    length = data.draw(st.integers(1, n_slots))
    lower = data.draw(st.integers(-6, 0))
    upper = data.draw(st.integers(0 if lower else 1, 6))
    g = random_genome(np.random.default_rng(seed), 2, length, n_slots)
    moves = neighbour_moves(g, n_slots, lower, upper)
    assert moves.shape[1] == 3 and moves.dtype == np.int64
    keys = {genome_key(g)}
    for move in moves:
        nb = apply_move(g, move, n_slots)
        validate_genome(nb, n_slots, 2, length)
        keys.add(genome_key(nb))
        diff = nb != g
        assert diff[1 - move[0]].sum() == 0  # only one group changes
        if move[2] < 0:
            assert diff.sum() == 1 and diff[move[0], move[1], 1]
        else:
            assert not diff[..., 1].any() and diff[..., 0].sum() in (1, 2)  # 2: the 0 gene moved
    assert len(keys) == len(moves) + 1  # all distinct and none equals g
    assert (moves[:, 2] == -1).sum() == 2 * length  # every type flip is a neighbour


def test_neighbourhood_of_a_small_chromosome():
    g = np.array([[[0, 1], [3, 0]]])
    moves = {tuple(m) for m in neighbour_moves(g, 6, -1, 1).tolist()}
    # gene 1 (t=3) -> 2 or 4; gene 0 (t=0) -> 5 (wraps; 1 would be undone by post-processing)
    assert moves == {(0, 1, 2), (0, 1, 4), (0, 0, 5), (0, 0, -1), (0, 1, -1)}
    assert apply_move(g, (0, 0, 5), 6).tolist() == [[[5, 1], [0, 0]]]


def test_never_accepts_a_worse_or_equal_neighbour():
    hc = climber(seed=1, generations=60, batch_size=7)
    while not hc.done:
        before_genome, before_fit = hc.current or (None, None)
        restarts, accepted = hc.restarts, hc.accepted
        hc.tell(*evaluate(hc.ask()))
        genome, fit = hc.current
        if hc.restarts == restarts and before_fit is not None:
            if hc.accepted == accepted + 1:
                assert fit > before_fit  # strictly better
                nbs = {genome_key(apply_move(before_genome, m, N_SLOTS))
                       for m in neighbour_moves(before_genome, N_SLOTS, -3, 3)}
                assert genome_key(genome) in nbs  # a single-gene neighbour
            else:
                assert hc.accepted == accepted and np.array_equal(genome, before_genome)
                assert fit == before_fit
    assert hc.accepted > 5 and hc.restarts > 0  # the test saw both


def test_accepts_the_first_strict_improvement_in_batch_order():
    hc = climber(seed=2, batch_size=9)
    hc.tell(*evaluate(hc.ask()))  # the start and its first neighbours
    for _ in range(15):
        genome, fit = hc.current
        batch = hc.ask()
        f, fell = evaluate(batch)
        restarts = hc.restarts
        hc.tell(f, fell)
        if hc.restarts != restarts:
            break
        better = np.flatnonzero(f > fit)
        if better.size:
            assert np.array_equal(hc.current[0], batch[better[0]])
            assert hc.current[1] == f[better[0]]
        else:
            assert np.array_equal(hc.current[0], genome)


def test_restarts_when_stuck():
    """Flat fitness: every neighbour is tried once, then a new random start."""
    hc = climber(seed=3, n_groups=1, n_slots=6, chromosome_length=2, mutation_lower=-1,
                 mutation_upper=1, batch_size=1, generations=60)
    starts = []  # (genome, evaluations when it was asked)
    while not hc.done:
        restarts = hc.restarts
        (g,) = hc.ask()
        hc.tell([1.0], [False])
        if hc.restarts != restarts or not starts:
            starts.append((g, hc.evaluations))
    assert hc.accepted == 0 and hc.restarts == len(starts) - 1 >= 5
    for (g, at), (_, next_at) in zip(starts, starts[1:]):
        assert next_at - at == len(neighbour_moves(g, 6, -1, 1)) + 1


def test_batched_flat_run_equals_the_sequential_one():
    """With nothing to accept, batching (restarts inside a batch included) changes nothing."""
    streams = []
    for batch_size in (1, 4, 13):
        hc = climber(seed=4, n_groups=1, n_slots=8, chromosome_length=3, batch_size=batch_size,
                     generations=10)
        stream = []
        while not hc.done:
            batch = hc.ask()
            stream += [g.tolist() for g in batch]
            hc.tell(np.zeros(len(batch)), np.zeros(len(batch), bool))
        streams.append((stream, hc.restarts))
    assert streams[0] == streams[1] == streams[2]
    assert streams[0][1] > 3


def test_batched_search_path_follows_the_sequential_one():
    """Without restarts, a batched climber accepts the same genomes as the sequential one."""

    def smooth(genome):  # strictly improving by moving times later
        return float(genome[..., 0].sum())

    paths = []
    for batch_size in (1, 8):
        hc = climber(seed=5, batch_size=batch_size, generations=8, n_slots=60,
                     chromosome_length=8)
        path = []
        while not hc.done:
            accepted = hc.accepted
            hc.tell(*evaluate(hc.ask(), smooth))
            if hc.accepted != accepted:
                path.append(hc.current[0].tolist())
        assert hc.restarts == 0
        paths.append(path)
    seq, batched = paths
    assert len(batched) > 3 and batched == seq[: len(batched)]


@pytest.mark.parametrize("population, generations, batch_size", [(10, 20, None), (10, 4, 7), (3, 2, 50)])
def test_budget_is_the_gas(population, generations, batch_size):
    hc = climber(seed=6, population=population, generations=generations, batch_size=batch_size)
    sizes = []
    while not hc.done:
        batch = hc.ask()
        sizes.append(len(batch))
        hc.tell(*evaluate(batch))
    budget = population * (generations + 1)
    size = batch_size or population
    assert sum(sizes) == hc.evaluations == budget
    assert all(s == size for s in sizes[:-1]) and 0 < sizes[-1] <= size
    if batch_size is None:  # one batch per GA generation: history rows line up
        assert [s.generation for s in hc.history] == list(range(generations + 1))
    with pytest.raises(RuntimeError, match="budget"):
        hc.ask()


def test_best_so_far_across_restarts_and_summary():
    hc = climber(seed=7, generations=40)
    told = []
    while not hc.done:
        batch = hc.ask()
        f, fell = evaluate(batch)
        s = hc.tell(f, fell)
        told.extend(f)
        assert s.best_fitness == f.max() and s.fall_rate == fell.mean()
        assert s.mean_fitness == pytest.approx(f.mean()) and s.evaluations == len(told)
        assert s.best_so_far == max(told) == hc.best[1]
    assert hc.restarts > 0
    assert hashed(hc.best[0]) == hc.best[1]
    bsf = [s.best_so_far for s in hc.history]
    assert bsf == sorted(bsf)


def test_tell_checks():
    hc = climber(seed=8)
    with pytest.raises(RuntimeError, match="without a pending ask"):
        hc.tell([1.0], [False])
    n = len(hc.ask())
    with pytest.raises(ValueError, match="must be finite"):
        hc.tell(np.full(n, np.nan), np.zeros(n, bool))
    with pytest.raises(ValueError, match=f"fitness.size should be {n}"):
        hc.tell(np.ones(n + 1), np.zeros(n + 1, bool))
    assert hc.evaluations == 0
    with pytest.raises(ValueError, match="chromosome_length"):
        climber(chromosome_length=30)


def _fingerprint(hc):
    return ([s.to_dict() for s in hc.history], hc.best[0].tolist(), hc.best[1],
            hc.restarts, hc.accepted, hc.rng.bit_generator.state)


def test_same_seed_same_results():
    assert _fingerprint(run(climber(seed=9, batch_size=6))) == _fingerprint(run(climber(seed=9, batch_size=6)))
    assert _fingerprint(run(climber(seed=9))) != _fingerprint(run(climber(seed=10)))


@pytest.mark.parametrize("stop_at", [0, 3, 11])
def test_resume_through_json_is_bit_exact(stop_at):
    kw = dict(batch_size=6, generations=25)
    whole = run(climber(seed=11, **kw))
    part = run(climber(seed=11, **kw), until=stop_at)
    resumed = climber(seed=0, **kw)
    text = json.dumps(part.state_dict())
    resumed.load_state_dict(json.loads(text))
    assert resumed.state_dict() == json.loads(text)  # nothing lost in the round trip
    run(resumed)
    assert _fingerprint(resumed) == _fingerprint(whole)
    assert whole.restarts > 0


def test_resume_between_ask_and_tell():
    whole = run(climber(seed=12, batch_size=5))
    part = run(climber(seed=12, batch_size=5), until=4)
    asked = part.ask()
    resumed = climber(seed=1, batch_size=5)
    resumed.load_state_dict(json.loads(json.dumps(part.state_dict())))
    assert all(np.array_equal(x, y) for x, y in zip(resumed.ask(), asked))
    run(resumed)
    assert _fingerprint(resumed) == _fingerprint(whole)
    with pytest.raises(ValueError, match="not 'hillclimb'"):
        climber().load_state_dict({**part.state_dict(), "algorithm": "ga"})
