"""Property tests (hypothesis) of the invariants evohum's readers rely on (issue #22):
a genome that validates decodes to references inside the joint ranges and on the slot
grid; a valid configuration round-trips through config.json unchanged; a best.json
written and read back rebuilds the same task, physics and genomes."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import evohum
from evohum.physics.config import PhysicsConfig
from evohum.physics.decoding import GenomeDecoder
from evohum.run.options import config_dict, resolve_config
from evohum.run.replay import open_best
from evohum.run.results import best_json, write_best_json
from evohum.search.genome import to_json, validate_genome
from evohum.tasks import get_task

# its module-scoped fixtures are built once: the whole module runs on one test worker
pytestmark = pytest.mark.xdist_group("test_properties")

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
N_SLOTS, STEPS_PER_SLOT, SPEED, DT = 12, 7, 40.0, 0.001  # fast enough to reach the joint limits within a slot


@pytest.fixture(scope="module")
def decoder(model):
    spec = evohum.EpisodeSpec(groups=(evohum.JointGroup("knee", ("right_knee", "left_knee")),
                                      evohum.JointGroup("elbow", ("right_elbow", "left_elbow"), signs=(1, -1))),
                              n_slots=N_SLOTS, steps_per_slot=STEPS_PER_SLOT, speed=SPEED, hold_steps=3)
    return GenomeDecoder(evohum.Scenario(model, spec, evohum.PhysicsConfig(dt=DT))), spec


@st.composite
def valid_genomes(draw):
    length = draw(st.integers(1, N_SLOTS))
    chromosomes = []
    for _ in range(2):
        later = draw(st.lists(st.integers(1, N_SLOTS - 1), min_size=length - 1, max_size=length - 1, unique=True))
        times = draw(st.permutations([0, *later]))
        chromosomes.append([[t, draw(st.integers(0, 1))] for t in times])
    return np.array(chromosomes, dtype=np.int64)


def _check_decoded(refs, model, spec):
    n_steps = N_SLOTS * STEPS_PER_SLOT + spec.hold_steps
    assert refs.shape == (n_steps, len(model.joint_names)) and np.all(np.isfinite(refs))
    assert np.all(refs >= model.lower - 1e-12) and np.all(refs <= model.upper + 1e-12)
    steps = np.diff(refs[: N_SLOTS * STEPS_PER_SLOT + 1], axis=0)
    assert np.all(np.abs(steps) <= SPEED * DT * (1 + 1e-9))
    for s in range(N_SLOTS):  # a slot moves one way (or holds): the direction changes only on the grid
        signs = np.sign(np.round(steps[s * STEPS_PER_SLOT:(s + 1) * STEPS_PER_SLOT] / (SPEED * DT), 9))
        assert np.all((signs.max(axis=0) <= 0) | (signs.min(axis=0) >= 0))
    assert np.all(refs[-spec.hold_steps:] == refs[-1])
    moved = {model.joint_index(j) for g in spec.groups for j in g.joints}
    still = [j for j in range(len(model.joint_names)) if j not in moved]
    assert np.all(refs[:, still] == model.standby[still])


@SETTINGS
@given(genome=valid_genomes())
def test_a_valid_genome_decodes_inside_the_joint_ranges_and_on_the_slot_grid(model, decoder, genome):
    decode, spec = decoder
    validate_genome(genome, N_SLOTS, n_groups=2)
    _check_decoded(decode(genome), model, spec)


@SETTINGS
@given(values=st.lists(st.integers(-3, N_SLOTS + 2), min_size=4, max_size=4 * N_SLOTS).filter(lambda v: len(v) % 4 == 0))
def test_any_genome_that_validates_decodes_inside_the_ranges(model, decoder, values):
    decode, spec = decoder
    genome = np.array(values, dtype=np.int64).reshape(2, -1, 2)
    genome[..., 1] = np.clip(genome[..., 1], -1, 2)
    try:
        validate_genome(genome, N_SLOTS, n_groups=2)
    except ValueError:
        return
    _check_decoded(decode(genome), model, spec)


config_tables = st.fixed_dictionaries({
    "ga": st.fixed_dictionaries({}, optional={
        "population": st.integers(2, 400), "generations": st.integers(0, 200), "chromosome_length": st.integers(1, 60),
        "p_mut": st.floats(0, 1), "p_crossover": st.floats(0, 1), "selection": st.sampled_from(["roulette", "tournament"]),
        "elitism": st.integers(0, 1), "initial_change_prob": st.none() | st.floats(0, 1)}),
    "hillclimb": st.fixed_dictionaries({}, optional={"batch_size": st.integers(1, 50), "population": st.integers(1, 400)}),
    "run": st.fixed_dictionaries({}, optional={"seed": st.integers(0, 2**31), "algorithm": st.sampled_from(["ga", "hillclimb", "both"]),
                                               "motion_hz": st.floats(1, 1000)}),
    "physics": st.fixed_dictionaries({}, optional={"dt": st.sampled_from([0.0005, 0.001, 0.002]),
                                                   "settle_time": st.floats(0, 2), "seed": st.integers(0, 1000)}),
})


@SETTINGS
@given(task=st.sampled_from(["handstand-v1", "handstand-v2", "limbo-v1", "limbo-v2"]), data=config_tables)
def test_a_valid_configuration_round_trips_through_config_json_unchanged(task, data):
    task_cls = get_task(task)
    try:
        resolved = resolve_config(task_cls, data)
    except ValueError:
        return  # a combination the tables refuse (e.g. elitism with a tournament): not a valid configuration
    written = json.loads(json.dumps(config_dict(resolved), indent=2))  # as config.json holds it
    again = resolve_config(task_cls, written)
    assert config_dict(again) == config_dict(resolved) == written
    assert again == resolved


@SETTINGS
@given(task=st.sampled_from(["handstand-v2", "limbo-v2", "limbo-v1"]), seed=st.integers(0, 2**32 - 1),
       fitness=st.floats(-1e6, 1e6), duration=st.sampled_from([1.0, 2.0, 4.0]))
def test_a_best_json_written_and_read_back_rebuilds_the_same_task_physics_and_genomes(tmp_path_factory, model, task,
                                                                                      seed, fitness, duration):
    task_cls = get_task(task)
    config = resolve_config(task_cls, {"task": {"duration": duration}})
    task_obj, physics = task_cls(config["task"]), config["physics"]
    spec = task_obj.episode_spec(physics.dt)
    rng = np.random.default_rng(seed)
    genomes = {name: evohum.search.genome.random_genome(rng, len(spec.groups), min(8, spec.n_slots), spec.n_slots) for name in ("ga", "hillclimb")}
    entries = {name: {"genome": to_json(g), "fitness": fitness, "fell": False, "metrics": {}} for name, g in genomes.items()}
    path = tmp_path_factory.mktemp("best") / "best.json"
    write_best_json(path, best_json(task_obj, spec, physics, model, entries))
    opened = open_best(path)
    assert opened.task.id == task_obj.id and opened.task.options == task_obj.options
    assert opened.physics == physics and isinstance(opened.physics, PhysicsConfig)
    assert opened.task.episode_spec(opened.physics.dt) == spec
    for name, g in genomes.items():
        assert opened.genome(name).tolist() == g.tolist()
