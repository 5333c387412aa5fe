"""Range mutation, time-cut crossover, roulette and tournament selection."""

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import evohum.search.operators as ops
from evohum.search.genome import random_genome, validate_genome
from evohum.search.operators import crossover, flip_mutation, nonzero_offsets, range_mutation, roulette_select, tournament_select

seeds = st.integers(0, 2**32 - 1)


@st.composite
def mutation_case(draw):
    n_slots = draw(st.integers(1, 50))
    length = draw(st.integers(1, n_slots))
    lower = draw(st.integers(-12, 3))
    upper = draw(st.integers(max(lower, -3), 12))
    if lower == upper == 0:
        upper = 1
    p_mut = draw(st.floats(0.0, 1.0))
    return n_slots, length, lower, upper, p_mut


def _valid_chromosome(chrom, length, n_slots):
    validate_genome(chrom[None], n_slots, n_groups=1, length=length)


def test_doctests():
    assert doctest.testmod(ops).failed == 0


def test_nonzero_offsets():
    assert nonzero_offsets(-2, 2, 10).tolist() == [-2, -1, 1, 2]
    # a shift by a whole turn does not move a time either
    assert nonzero_offsets(-5, 5, 5).tolist() == [-4, -3, -2, -1, 1, 2, 3, 4]
    assert nonzero_offsets(1, 3, 10).tolist() == [1, 2, 3]
    assert nonzero_offsets(5, 5, 5).size == 0 and nonzero_offsets(-2, 2, 1).size == 0
    with pytest.raises(ValueError, match="no non-zero offset"):
        nonzero_offsets(0, 0, 10)
    with pytest.raises(ValueError, match="lower <= upper"):
        nonzero_offsets(3, -3, 10)


# -- range mutation --------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(mutation_case(), seeds)
def test_range_mutation_keeps_a_valid_chromosome(case, seed):
    n_slots, length, lower, upper, p_mut = case
    rng = np.random.default_rng(seed)
    chrom = random_genome(rng, 1, length, n_slots)[0]
    before = chrom.copy()
    out = range_mutation(rng, chrom, p_mut, lower, upper, n_slots)
    _valid_chromosome(out, length, n_slots)  # distinct, in range, smallest 0
    assert out.shape == (length, 2) and out.dtype == np.int64
    assert np.array_equal(chrom, before)  # a copy
    assert np.array_equal(out[:, 1], chrom[:, 1])  # types untouched


@given(seeds)
def test_range_mutation_moves_by_a_nonzero_offset_in_range(seed):
    rng = np.random.default_rng(seed)
    n_slots, lower, upper = 40, -3, 4
    chrom = random_genome(rng, 1, 8, n_slots)[0]
    out = range_mutation(rng, chrom, 1.0, lower, upper, n_slots)
    allowed = {d % n_slots for d in range(lower, upper + 1) if d}
    zero = int(np.flatnonzero(chrom[:, 0] == 0)[0])
    reset = int(np.flatnonzero(out[:, 0] == 0)[0])
    for k in range(len(chrom)):
        if k in (zero, reset):  # post-processing may move these two
            continue
        assert (out[k, 0] - chrom[k, 0]) % n_slots in allowed


def test_range_mutation_rate_follows_the_text_not_the_pseudocode():
    """Per-gene rate p_mut (binomial bound), not 1 - p_mut as `prob > pmut` would give."""
    rng = np.random.default_rng(2024)
    n_slots, length, p_mut = 200, 10, 0.1
    changed = trials = 0
    for _ in range(2000):
        # sparse, so every gene always has a free slot to move to
        chrom = random_genome(rng, 1, length, n_slots)[0]
        chrom = chrom[np.argsort(chrom[:, 0])]  # gene 0 holds time 0
        out = range_mutation(rng, chrom, p_mut, -5, 5, n_slots)
        if out[0, 0] != 0:
            continue  # gene 0 moved and pulled another gene to 0: skip (independent draw)
        changed += int((out[1:, 0] != chrom[1:, 0]).sum())
        trials += length - 1
    sd = math.sqrt(trials * p_mut * (1 - p_mut))
    assert trials > 15000
    assert abs(changed - trials * p_mut) < 5 * sd


def test_range_mutation_extremes():
    rng = np.random.default_rng(0)
    chrom = random_genome(rng, 1, 6, 100)[0]
    assert np.array_equal(range_mutation(rng, chrom, 0.0, -5, 5, 100), chrom)
    out = range_mutation(rng, chrom, 1.0, 1, 1, 100)
    nonzero = chrom[:, 0] != 0
    # every gene moved one slot forward; gene at 0 moved to 1 and was reset (smallest)
    if chrom[nonzero, 0].min() > 1:
        assert np.array_equal(out[nonzero, 0], chrom[nonzero, 0] + 1)


def test_range_mutation_full_neighbourhood_keeps_the_gene():
    # every slot taken: no gene can move, and the result stays valid
    rng = np.random.default_rng(1)
    chrom = random_genome(rng, 1, 7, 7)[0]
    out = range_mutation(rng, chrom, 1.0, -3, 3, 7)
    assert np.array_equal(out, chrom)
    # only one free slot (5): genes that can reach it move there one at a time
    chrom = np.array([[0, 1], [1, 0], [2, 1], [3, 0], [4, 1], [6, 0]])
    out = range_mutation(np.random.default_rng(3), chrom, 1.0, -1, 1, 7)
    _valid_chromosome(out, 6, 7)


def test_range_mutation_rejects_bad_arguments():
    rng = np.random.default_rng(0)
    chrom = random_genome(rng, 1, 4, 20)[0]
    with pytest.raises(ValueError, match="p_mut"):
        range_mutation(rng, chrom, 1.5, -5, 5, 20)
    with pytest.raises(ValueError, match="shape"):
        range_mutation(rng, chrom[None], 0.1, -5, 5, 20)
    with pytest.raises(ValueError, match="no non-zero offset"):
        range_mutation(rng, chrom, 0.1, 0, 0, 20)


def test_flip_mutation_rate():
    rng = np.random.default_rng(7)
    chrom = random_genome(rng, 1, 50, 100)[0]
    flips = sum(int((flip_mutation(rng, chrom, 0.2)[:, 1] != chrom[:, 1]).sum()) for _ in range(400))
    n = 400 * 50
    assert abs(flips - 0.2 * n) < 5 * math.sqrt(n * 0.2 * 0.8)
    assert np.array_equal(flip_mutation(rng, chrom, 0.0), chrom)
    assert np.array_equal(flip_mutation(rng, chrom, 1.0)[:, 1], 1 - chrom[:, 1])


# -- crossover ---------------------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 50), st.data(), seeds)
def test_crossover_keeps_valid_children_of_parent_genes(n_slots, data, seed):
    length = data.draw(st.integers(1, n_slots))
    rng = np.random.default_rng(seed)
    a, b = random_genome(rng, 2, length, n_slots)
    c1, c2 = crossover(rng, a, b, n_slots)
    parent_genes = set(map(tuple, a.tolist())) | set(map(tuple, b.tolist()))
    for child in (c1, c2):
        _valid_chromosome(child, length, n_slots)
        assert child.shape == (length, 2) and child.dtype == np.int64
        # no gene is invented (post-processing never has to move one: time 0 is kept)
        assert set(map(tuple, child.tolist())) <= parent_genes


@given(seeds)
def test_crossover_splices_in_time(seed):
    """Same times, types 0 in a and 1 in b: child 1 is a's genes up to the cut, b's after."""
    rng = np.random.default_rng(seed)
    a = random_genome(rng, 1, 10, 30)[0]
    a[:, 1] = 0
    b = a.copy()
    b[:, 1] = 1
    c1, c2 = crossover(rng, a, b, 30)
    t1 = c1[np.argsort(c1[:, 0]), 1]
    t2 = c2[np.argsort(c2[:, 0]), 1]
    assert np.array_equal(c1[:, 0], np.sort(a[:, 0]))
    cut = int(np.argmax(t1)) if t1.any() else len(t1)
    assert (t1[:cut] == 0).all() and (t1[cut:] == 1).all()
    assert np.array_equal(t2, 1 - t1)


def test_crossover_fixes_the_length_both_ways():
    # a's genes are early, b's late: for most cuts one child gets a surplus, one a deficit
    rng = np.random.default_rng(11)
    a = np.array([[0, 1], [1, 1], [2, 1], [3, 1]])
    b = np.array([[0, 0], [7, 0], [8, 0], [9, 0]])
    seen = set()
    for _ in range(200):
        c1, c2 = crossover(rng, a, b, 10)
        for child in (c1, c2):
            _valid_chromosome(child, 4, 10)
        seen.add(tuple(map(tuple, c1.tolist())))
    assert len(seen) > 5  # cuts and fills vary


def test_crossover_is_seeded():
    a, b = random_genome(np.random.default_rng(0), 2, 12, 60)
    r1 = crossover(np.random.default_rng(9), a, b, 60)
    r2 = crossover(np.random.default_rng(9), a, b, 60)
    assert all(np.array_equal(x, y) for x, y in zip(r1, r2))
    with pytest.raises(ValueError, match="same shape"):
        crossover(np.random.default_rng(0), a, b[:5], 60)


# -- selection -----------------------------------------------------------------------


def _chi_square(counts, expected):
    return float(((counts - expected) ** 2 / expected).sum())


def test_roulette_frequencies_follow_fitness():
    rng = np.random.default_rng(3)
    fitness = np.array([1.0, 2.0, 3.0, 4.0, 10.0])
    k = 40000
    counts = np.bincount(roulette_select(rng, fitness, k), minlength=5)
    expected = k * fitness / fitness.sum()
    # 4 degrees of freedom: P(chi2 > 30) ~ 5e-6
    assert _chi_square(counts, expected) < 30


def test_roulette_negative_fitness_is_shifted_by_the_minimum():
    rng = np.random.default_rng(4)
    fitness = np.array([-3.0, -1.0, 0.0, 1.0])  # weights 0, 2, 3, 4
    k = 30000
    counts = np.bincount(roulette_select(rng, fitness, k), minlength=4)
    assert counts[0] == 0  # the worst is never chosen
    w = np.array([2.0, 3.0, 4.0])
    assert _chi_square(counts[1:], k * w / w.sum()) < 25


@pytest.mark.parametrize("value", [-2.0, 0.0, 5.0])
def test_roulette_all_equal_is_uniform(value):
    rng = np.random.default_rng(5)
    k = 20000
    counts = np.bincount(roulette_select(rng, np.full(4, value), k), minlength=4)
    assert _chi_square(counts, np.full(4, k / 4)) < 25


def test_roulette_zero_weight_never_chosen_and_bad_input():
    rng = np.random.default_rng(6)
    sel = roulette_select(rng, [0.0, 0.0, 2.0, 0.0], 1000)
    assert set(sel.tolist()) == {2} and sel.dtype == np.int64 and sel.shape == (1000,)
    for bad in ([1.0, np.nan], [np.inf, 1.0], [-np.inf]):
        with pytest.raises(ValueError, match="must be finite"):
            roulette_select(rng, bad, 3)
    with pytest.raises(ValueError, match="shape"):
        roulette_select(rng, [], 3)


def test_tournament_prefers_the_better():
    rng = np.random.default_rng(8)
    fitness = np.array([1.0, 5.0, 3.0])
    # size 1 is uniform; a huge tournament almost always includes and picks index 1
    counts = np.bincount(tournament_select(rng, fitness, 30000, size=1), minlength=3)
    assert _chi_square(counts, np.full(3, 10000.0)) < 25
    big = tournament_select(rng, fitness, 1000, size=40)
    assert (big == 1).mean() > 0.99
    # binary tournament: P(pick best of 3) = 1 - (2/3)^2
    pairs = tournament_select(rng, fitness, 30000, size=2)
    p = 1 - (2 / 3) ** 2
    assert abs((pairs == 1).sum() - 30000 * p) < 5 * math.sqrt(30000 * p * (1 - p))
    with pytest.raises(ValueError, match="finite"):
        tournament_select(rng, [np.nan], 1)
