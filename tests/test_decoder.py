"""evohum.decode_chromosome against the contract (docs/guide/decoding.md)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import evohum


def reference_decode(times, types, n_slots, steps_per_slot, dt, speed, q0, lower, upper):
    """The contract written out in plain Python, operation for operation."""
    genes = sorted(zip(times, types))
    direction = [0] * n_slots
    for k, (t, p) in enumerate(genes):
        if k == 0:
            d = 1 if p == 1 else -1
        else:
            d = 0 if p == genes[k - 1][1] else (1 if p == 1 else -1)
        end = genes[k + 1][0] if k + 1 < len(genes) else n_slots
        for s in range(t, end):
            direction[s] = d
    step = speed * dt
    q = min(max(q0, lower), upper)
    out = []
    for i in range(n_slots * steps_per_slot):
        out.append(q)
        q = min(max(q + step * direction[i // steps_per_slot], lower), upper)
    return np.array(out)


@st.composite
def chromosomes(draw):
    n_slots = draw(st.integers(1, 40))
    length = draw(st.integers(1, n_slots))
    others = draw(st.lists(st.integers(1, n_slots - 1), min_size=length - 1, max_size=length - 1, unique=True)) if n_slots > 1 else []
    times = [0] + others
    order = draw(st.permutations(range(len(times))))
    times = [times[i] for i in order]
    types = draw(st.lists(st.integers(0, 1), min_size=len(times), max_size=len(times)))
    return times, types, n_slots


def test_paper_example_decodes_to_up3_down3_up3_down1():
    q = evohum.decode_chromosome([0, 3, 6, 9], [1, 0, 1, 0], n_slots=10, steps_per_slot=1, dt=1.0, speed=1.0)
    assert q.tolist() == [0, 1, 2, 3, 2, 1, 0, 1, 2, 3]
    assert q.dtype == np.float64


@settings(max_examples=200, deadline=None)
@given(chromosomes(), st.integers(1, 20), st.floats(-1, 1), st.floats(0.05, 2.0), st.floats(0.0, 1.5))
def test_matches_the_contract_bit_for_bit(chromosome, steps_per_slot, q0, half_range, speed):
    times, types, n_slots = chromosome
    kwargs = dict(n_slots=n_slots, steps_per_slot=steps_per_slot, dt=0.001 * 7, speed=speed, q0=q0,
                  lower=-half_range, upper=half_range * 0.5)
    got = evohum.decode_chromosome(times, types, **kwargs)
    want = reference_decode(times, types, **kwargs)
    assert got.shape == (n_slots * steps_per_slot,)
    assert np.array_equal(got, want)
    assert np.all(got >= -half_range) and np.all(got <= half_range * 0.5)


@settings(max_examples=100, deadline=None)
@given(chromosomes(), st.randoms())
def test_gene_order_carries_no_meaning(chromosome, random):
    times, types, n_slots = chromosome
    pairs = list(zip(times, types))
    random.shuffle(pairs)
    kw = dict(n_slots=n_slots, steps_per_slot=3, dt=0.01, speed=0.27)
    a = evohum.decode_chromosome(times, types, **kw)
    b = evohum.decode_chromosome([t for t, _ in pairs], [p for _, p in pairs], **kw)
    assert np.array_equal(a, b)


@settings(max_examples=100, deadline=None)
@given(chromosomes())
def test_first_slot_always_moves_and_steps_are_speed_dt(chromosome):
    times, types, n_slots = chromosome
    q = evohum.decode_chromosome(times, types, n_slots=n_slots, steps_per_slot=4, dt=0.5, speed=0.25)
    first_type = types[times.index(0)]
    assert q[1] - q[0] == (0.125 if first_type == 1 else -0.125)
    assert set(np.round(np.abs(np.diff(q)), 12)) <= {0.0, 0.125}


KW = dict(n_slots=10, steps_per_slot=5, dt=0.001, speed=0.27)


@pytest.mark.parametrize(
    "times, types, kwargs, message",
    [
        ([0, 3, 3], [1, 0, 1], {}, "duplicate time 3"),
        ([0, 10], [1, 0], {}, r"outside \[0, 10\)"),
        ([0, -2], [1, 0], {}, r"outside \[0, 10\)"),
        ([2, 5], [1, 0], {}, "smallest time must be 0"),
        ([0, 5], [1, 2], {}, "type must be 0 or 1"),
        ([0, 5], [1], {}, "same length"),
        ([0, 2.5], [1, 0], {}, "must be integers"),
        ([0, 5], [1, 0], {"steps_per_slot": 2.5}, "steps_per_slot must be a positive integer"),
        ([0, 5], [1, 0], {"n_slots": 0}, "n_slots must be a positive integer"),
        ([0, 5], [1, 0], {"dt": math.nan}, "dt must be finite"),
        ([0, 5], [1, 0], {"q0": math.inf}, "q0 must be finite"),
        ([0, 5], [1, 0], {"lower": 1.0, "upper": 0.0}, "lower <= upper"),
        ([[0, 5]], [[1, 0]], {}, "1-D"),
        (["a", "b"], [1, 0], {}, "must hold integers"),
    ],
)
def test_every_violation_raises_a_value_error_naming_it(times, types, kwargs, message):
    with pytest.raises(ValueError, match=message):
        evohum.decode_chromosome(times, types, **{**KW, **kwargs})
