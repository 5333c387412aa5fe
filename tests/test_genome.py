"""Genome representation: random genomes, post-processing, validation, keys, JSON."""

import doctest
import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import evohum.search.genome as genome_mod
from evohum.search.genome import from_json, genome_key, initial_genome, postprocess, quiet_genome, random_genome, to_json, validate_genome


@st.composite
def sizes(draw):
    n_slots = draw(st.integers(1, 60))
    length = draw(st.integers(1, n_slots))
    n_groups = draw(st.integers(1, 4))
    return n_groups, length, n_slots


seeds = st.integers(0, 2**32 - 1)


def test_doctests():
    assert doctest.testmod(genome_mod).failed == 0


@given(sizes(), seeds)
def test_random_genome_is_valid(size, seed):
    n_groups, length, n_slots = size
    g = random_genome(np.random.default_rng(seed), n_groups, length, n_slots)
    assert g.shape == (n_groups, length, 2) and g.dtype == np.int64
    validate_genome(g, n_slots, n_groups, length)  # distinct, in range, min 0, types 0/1
    for chrom in g:
        assert 0 in chrom[:, 0]
        assert len(set(chrom[:, 0].tolist())) == length


def test_random_genome_is_random_and_seeded():
    a = random_genome(np.random.default_rng(5), 3, 10, 50)
    b = random_genome(np.random.default_rng(5), 3, 10, 50)
    c = random_genome(np.random.default_rng(6), 3, 10, 50)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    # gene order is shuffled: time 0 is not always gene 0
    zero_pos = [int(np.flatnonzero(ch[:, 0] == 0)[0])
                for ch in random_genome(np.random.default_rng(1), 200, 10, 50)]
    assert len(set(zero_pos)) > 5
    # both types occur
    assert set(np.unique(a[..., 1]).tolist()) == {0, 1}


def test_random_genome_rejects_bad_sizes():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="length should be <= n_slots"):
        random_genome(rng, 1, 11, 10)
    with pytest.raises(ValueError, match="n_groups should be >= 1"):
        random_genome(rng, 0, 3, 10)
    with pytest.raises(TypeError, match="length should be an int"):
        random_genome(rng, 1, 2.0, 10)


def test_postprocess_resets_smallest_time_per_chromosome():
    g = np.array([[[4, 1], [2, 0], [9, 1]],
                  [[0, 0], [5, 1], [3, 1]]], dtype=np.int64)
    out = postprocess(g, 10)
    assert out[0].tolist() == [[4, 1], [0, 0], [9, 1]]
    assert out[1].tolist() == g[1].tolist()  # already has 0
    assert g[0, 1, 0] == 2  # input untouched: a new array
    assert out is not g


def test_postprocess_wraps_times_and_accepts_a_chromosome():
    chrom = np.array([[12, 1], [3, 0], [-1, 1]])
    out = postprocess(chrom, 10)
    # 12 -> 2, -1 -> 9, then the smallest (2) -> 0
    assert out.tolist() == [[0, 1], [3, 0], [9, 1]]
    assert out.dtype == np.int64


@given(sizes(), seeds)
def test_postprocess_is_idempotent_and_keeps_validity(size, seed):
    n_groups, length, n_slots = size
    rng = np.random.default_rng(seed)
    g = random_genome(rng, n_groups, length, n_slots)
    shifted = g.copy()
    shifted[..., 0] = (shifted[..., 0] + rng.integers(0, n_slots)) % n_slots
    once = postprocess(shifted, n_slots)
    validate_genome(once, n_slots)
    assert np.array_equal(postprocess(once, n_slots), once)
    assert np.array_equal(postprocess(g, n_slots), g)


def _valid():
    return np.array([[[0, 1], [3, 0], [6, 1], [9, 0]]], dtype=np.int64)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda g: g[0], r"shape \(n_groups, L, 2\), got shape \(4, 2\)"),
        (lambda g: np.concatenate([g, g[..., :1]], axis=2), r"got shape \(1, 4, 3\)"),
        (lambda g: g.astype(float), "dtype should be an integer type"),
        (lambda g: _set(g, (0, 2, 0), 10), r"time out of range in group 0 gene 2: 10 not in \[0, 10\)"),
        (lambda g: _set(g, (0, 1, 0), -1), "time out of range in group 0 gene 1"),
        (lambda g: _set(g, (0, 3, 0), 6), r"duplicate transition times in group 0: \[6\]"),
        (lambda g: _set(g, (0, 0, 0), 1), "smallest transition time in group 0 is 1, should be 0"),
        (lambda g: _set(g, (0, 2, 1), 2), "type of group 0 gene 2 is 2, should be 0 or 1"),
    ],
)
def test_validate_genome_names_the_problem(mutate, message):
    validate_genome(_valid(), 10)
    with pytest.raises(ValueError, match=message):
        validate_genome(mutate(_valid()), 10)


def _set(g, index, value):
    g = g.copy()
    g[index] = value
    return g


def test_validate_genome_checks_expected_sizes():
    g = np.concatenate([_valid(), _valid()])
    assert validate_genome(g, 10, n_groups=2, length=4).dtype == np.int64
    with pytest.raises(ValueError, match="should have 3 groups, got 2"):
        validate_genome(g, 10, n_groups=3)
    with pytest.raises(ValueError, match="chromosome length should be 5, got 4"):
        validate_genome(g, 10, length=5)
    # the duplicate is reported for the right group
    g[1, 2, 0] = 3
    with pytest.raises(ValueError, match="group 1"):
        validate_genome(g, 10)
    # any integer dtype is accepted and returned as int64
    assert validate_genome(_valid().astype(np.int32), 10).dtype == np.int64


@given(sizes(), seeds)
def test_genome_key_ignores_gene_order(size, seed):
    n_groups, length, n_slots = size
    rng = np.random.default_rng(seed)
    g = random_genome(rng, n_groups, length, n_slots)
    shuffled = np.stack([ch[rng.permutation(length)] for ch in g])
    assert genome_key(shuffled) == genome_key(g)
    assert isinstance(genome_key(g), bytes)


def test_genome_key_tells_different_genomes_apart():
    g = _valid()
    flipped = _set(g, (0, 1, 1), 1)
    moved = _set(g, (0, 1, 0), 4)
    keys = {genome_key(g), genome_key(flipped), genome_key(moved)}
    assert len(keys) == 3
    # shape is part of the identity: one group of 4 genes vs two groups of 2
    a = np.array([[[0, 1], [1, 0], [0, 0], [2, 1]]])
    b = a.reshape(2, 2, 2)
    assert a.tobytes() == b.tobytes() and genome_key(a) != genome_key(b)


@given(sizes(), seeds)
def test_json_round_trip(size, seed):
    n_groups, length, n_slots = size
    g = random_genome(np.random.default_rng(seed), n_groups, length, n_slots)
    obj = json.loads(json.dumps(to_json(g)))
    assert obj[0][0] == g[0, 0].tolist()  # per group a list of [t, p] pairs, order kept
    back = from_json(obj, n_slots)
    assert back.dtype == np.int64 and np.array_equal(back, g)


def test_from_json_rejects_malformed_input():
    with pytest.raises(ValueError, match="should be integers"):
        from_json([[[0, 1], [2.5, 0]]])
    with pytest.raises(ValueError, match="should be integers"):
        from_json([[[0, True]]])
    with pytest.raises(ValueError, match="not rectangular"):
        from_json([[[0, 1], [2, 0]], [[0, 1]]])
    with pytest.raises(ValueError, match="shape"):
        from_json([[[0, 1, 1]]])
    with pytest.raises(ValueError, match="list of"):
        from_json({"t": 0})
    with pytest.raises(ValueError, match="duplicate"):
        from_json([[[0, 1], [0, 0]]], n_slots=5)


def _direction_changes(genome):
    """Per chromosome, how many genes after the first change the motion (decoding
    contract: a gene whose type differs from the previous one in time order)."""
    out = []
    for chrom in genome:
        types = chrom[np.argsort(chrom[:, 0]), 1]
        out.append(int(np.sum(types[1:] != types[:-1])))
    return out


def test_quiet_genomes_are_valid_and_change_as_often_as_asked():
    rng = np.random.default_rng(3)
    for p in (0.0, 0.05, 0.5, 1.0):
        genomes = [quiet_genome(rng, 3, 30, 100, p) for _ in range(200)]
        for g in genomes:
            validate_genome(g, 100, 3, 30)
        changes = np.array([_direction_changes(g) for g in genomes])
        # 29 genes after the first, each a change with probability p (a binomial mean)
        assert changes.mean() == pytest.approx(29 * p, abs=0.6)
    with pytest.raises(ValueError, match="p_change"):
        quiet_genome(rng, 1, 3, 10, 1.5)


def test_the_initial_genome_is_the_paper_s_random_one_unless_asked():
    a = initial_genome(np.random.default_rng(7), 3, 30, 100, None)
    assert np.array_equal(a, random_genome(np.random.default_rng(7), 3, 30, 100))
    b = initial_genome(np.random.default_rng(7), 3, 30, 100, 0.0)
    assert _direction_changes(b) == [0, 0, 0]  # every joint moves once, then stays still
