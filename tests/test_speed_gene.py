"""The speed gene: a chromosome's evolved primitive speed (kick-v1's ``speed_gene``).
Its contract in the genome, the operators and the neighbourhood, the decoder, and that
a search with speed genes resumes bit for bit while a search without them is unchanged."""

import json

import numpy as np
import pytest

from evohum.physics import EpisodeSpec, JointGroup
from evohum.physics.decoding import GenomeDecoder
from evohum.physics.scenario import Scenario
from evohum.search.ga import GeneticAlgorithm
from evohum.search.genome import SPEED_TYPE, genome_key, postprocess, random_genome, speed_rows, validate_genome
from evohum.search.hillclimb import NextAscentHillClimber, apply_move, neighbour_moves
from evohum.search.operators import crossover, flip_mutation, range_mutation

N_GROUPS, LENGTH, N_SLOTS, LEVELS = 3, 5, 20, 4


def genomes(seed, n=1):
    rng = np.random.default_rng(seed)
    return [random_genome(rng, N_GROUPS, LENGTH, N_SLOTS, speed_levels=LEVELS) for _ in range(n)]


def test_a_genome_with_speed_genes_carries_one_per_chromosome_and_validates_only_with_levels():
    g = genomes(1)[0]
    assert g.shape == (N_GROUPS, LENGTH + 1, 2)
    assert (speed_rows(g).sum(axis=1) == 1).all() and (g[speed_rows(g), 0] < LEVELS).all()
    validate_genome(g, N_SLOTS, N_GROUPS, LENGTH, speed_levels=LEVELS)
    with pytest.raises(ValueError, match="a speed gene, but this search evolves no speed"):
        validate_genome(g, N_SLOTS)
    two = g.copy()
    two[0, 0, 1] = SPEED_TYPE
    with pytest.raises(ValueError, match="group 0 has 2 speed genes"):
        validate_genome(two, N_SLOTS, speed_levels=LEVELS)
    high = g.copy()
    high[speed_rows(high)] = (LEVELS, SPEED_TYPE)
    with pytest.raises(ValueError, match=r"speed level of group 0 is 4, should be in \[0, 4\)"):
        validate_genome(high, N_SLOTS, speed_levels=LEVELS)
    # without speed levels the draws are the paper's, bit for bit
    a = random_genome(np.random.default_rng(3), N_GROUPS, LENGTH, N_SLOTS)
    b = random_genome(np.random.default_rng(3), N_GROUPS, LENGTH, N_SLOTS, speed_levels=LEVELS)
    assert np.array_equal(b[~speed_rows(b)].reshape(a.shape), a)


def test_post_processing_and_the_genome_key_leave_a_speed_gene_alone():
    g = genomes(2)[0]
    shifted = g.copy()
    shifted[~speed_rows(g), 0] = (shifted[~speed_rows(g), 0] + 3) % N_SLOTS
    out = postprocess(shifted, N_SLOTS)
    assert np.array_equal(out[speed_rows(out)], g[speed_rows(g)])  # a level of 0..3 is never "the first time"
    validate_genome(out, N_SLOTS, speed_levels=LEVELS)
    # a speed level never reads as a transition: two genomes that differ only in it differ
    other = g.copy()
    other[0][speed_rows(other[0])] = ((g[0][speed_rows(g[0])][0, 0] + 1) % LEVELS, SPEED_TYPE)
    assert genome_key(other) != genome_key(g)
    assert genome_key(g[:, ::-1]) == genome_key(g)  # gene order still carries no meaning


def test_mutation_moves_a_speed_level_by_one_and_flips_never_touch_it():
    rng = np.random.default_rng(5)
    chrom = genomes(3)[0][0]
    level = chrom[speed_rows(chrom)][0, 0]
    seen = set()
    for _ in range(200):
        child = range_mutation(rng, chrom, 1.0, -3, 3, N_SLOTS, speed_levels=LEVELS)
        validate_genome(child[None], N_SLOTS, speed_levels=LEVELS)
        seen.add(int(child[speed_rows(child)][0, 0]))
        flipped = flip_mutation(rng, child, 1.0)
        assert np.array_equal(flipped[speed_rows(flipped)], child[speed_rows(child)])
    assert seen <= {max(level - 1, 0), min(level + 1, LEVELS - 1)} and len(seen) >= 1


def test_crossover_children_keep_the_speed_of_the_parent_their_motion_starts_with():
    rng = np.random.default_rng(6)
    a, b = genomes(4, 2)
    for _ in range(50):
        c1, c2 = crossover(rng, a[0], b[0], N_SLOTS)
        for child, parent in ((c1, a[0]), (c2, b[0])):
            validate_genome(child[None], N_SLOTS, speed_levels=LEVELS)
            assert np.array_equal(child[speed_rows(child)], parent[speed_rows(parent)])


def test_the_neighbourhood_moves_each_speed_level_up_and_down_and_never_flips_it():
    g = genomes(7)[0]
    moves = neighbour_moves(g, N_SLOTS, -2, 2, speed_levels=LEVELS)
    for group in range(N_GROUPS):
        k = int(np.flatnonzero(speed_rows(g[group]))[0])
        level = int(g[group, k, 0])
        mine = moves[(moves[:, 0] == group) & (moves[:, 1] == k)]
        assert sorted(mine[:, 2].tolist()) == [lv for lv in (level - 1, level + 1) if 0 <= lv < LEVELS]
    for m in moves:
        n = apply_move(g, m, N_SLOTS)
        validate_genome(n, N_SLOTS, speed_levels=LEVELS)
        assert genome_key(n) != genome_key(g)


def test_the_decoder_drives_each_chromosome_at_its_speed_level(model):
    levels = (0.2, 0.5, 1.0, 2.0)
    spec = EpisodeSpec(groups=(JointGroup("rk", ("right_knee",)), JointGroup("lk", ("left_knee",))),
                       n_slots=4, steps_per_slot=100, speed=0.27, speed_levels=levels)
    decoder = GenomeDecoder(Scenario(model, spec))
    genome = np.array([[[0, 1], [2, 1], [1, SPEED_TYPE]], [[0, 1], [2, 1], [3, SPEED_TYPE]]], dtype=np.int64)
    refs = decoder(genome)
    rk, lk = model.joint_index("right_knee"), model.joint_index("left_knee")
    dt = Scenario(model, spec).dt
    # both bend for every slot (a still gene after the first), at 0.5 and 2 rad/s, until their ranges end
    assert refs[10, rk] - refs[9, rk] == pytest.approx(0.5 * dt)
    assert refs[10, lk] - refs[9, lk] == pytest.approx(2.0 * dt)
    plain = GenomeDecoder(Scenario(model, EpisodeSpec(groups=spec.groups, n_slots=4, steps_per_slot=100, speed=0.27)))
    with pytest.raises(ValueError, match="speed gene"):
        plain(genome)
    with pytest.raises(ValueError, match="one speed gene"):
        decoder(genome[:, :2])


def _fitness(genome):
    """A deterministic score that depends on the speed levels and the times."""
    return float(np.sum(genome[..., 0] * (1 + genome[..., 1])) % 97)


@pytest.mark.parametrize("algorithm", ["ga", "hillclimb"])
def test_a_search_with_speed_genes_resumes_bit_for_bit(algorithm):
    def make(seed):
        if algorithm == "ga":
            return GeneticAlgorithm({"population": 8, "generations": 6, "chromosome_length": LENGTH}, N_GROUPS,
                                    N_SLOTS, np.random.default_rng(seed), speed_levels=LEVELS)
        return NextAscentHillClimber({"population": 8, "generations": 6, "chromosome_length": LENGTH, "batch_size": 4},
                                     N_GROUPS, N_SLOTS, np.random.default_rng(seed), speed_levels=LEVELS)

    def run(search, until=None):
        while not search.done and (until is None or search.generation < until):
            asked = search.ask()
            for g in asked:
                validate_genome(g, N_SLOTS, speed_levels=LEVELS)
            search.tell([_fitness(g) for g in asked], [False] * len(asked))
        return search

    whole = run(make(11))
    half = run(make(11), until=3)
    text = json.dumps(half.state_dict())
    resumed = make(0)
    resumed.load_state_dict(json.loads(text))
    run(resumed)
    assert resumed.best[1] == whole.best[1] and np.array_equal(resumed.best[0], whole.best[0])
    assert [s.to_dict() for s in resumed.history] == [s.to_dict() for s in whole.history]
    # a state with speed genes is refused by a search without them
    plain = GeneticAlgorithm({"population": 8, "generations": 6, "chromosome_length": LENGTH}, N_GROUPS, N_SLOTS,
                             np.random.default_rng(0)) if algorithm == "ga" else \
        NextAscentHillClimber({"population": 8, "generations": 6, "chromosome_length": LENGTH, "batch_size": 4},
                              N_GROUPS, N_SLOTS, np.random.default_rng(0))
    with pytest.raises(ValueError, match="speed_levels"):
        plain.load_state_dict(json.loads(text))
