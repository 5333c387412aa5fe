"""Option tables: unknown keys with suggestions, type checks, nested sections."""

import dataclasses
import doctest
import json
from typing import ClassVar, Literal

import pytest

import evohum.options as config_mod
from evohum.search.options import GAOptions, HillClimbOptions
from evohum.options import Options


@dataclasses.dataclass(frozen=True)
class RunOptions(Options):
    section: ClassVar[str] = "experiment"
    seed: int = 0
    name: str = "run"
    verbose: bool = False
    mode: Literal["fast", "exact"] = "fast"
    limit: float | None = None
    ga: GAOptions = dataclasses.field(default_factory=GAOptions)


def test_doctests():
    assert doctest.testmod(config_mod).failed == 0


def test_defaults_are_the_papers_table_3():
    o = GAOptions()
    assert (o.population, o.generations, o.chromosome_length) == (100, 50, 30)
    assert (o.p_mut, o.p_crossover, o.selection) == (0.1, 0.9, "roulette")
    assert (o.mutation_lower, o.mutation_upper, o.elitism, o.p_flip) == (-5, 5, 1, 0.0)
    h = HillClimbOptions()
    assert h.budget == 100 * 51 and h.batch_size is None


def test_unknown_key_suggests_the_closest():
    with pytest.raises(ValueError) as info:
        GAOptions.from_dict({"poplation": 20})
    assert str(info.value) == "unknown key 'poplation' in ga options; did you mean 'population'?"
    with pytest.raises(ValueError, match="did you mean 'p_mut'"):
        GAOptions.from_dict({"pmut": 0.2})
    with pytest.raises(ValueError, match="did you mean 'batch_size'"):
        HillClimbOptions.from_dict(batchsize=4)
    # nothing close: list the valid keys
    with pytest.raises(ValueError, match=r"unknown key 'zzz' in ga options; valid: chromosome_length, elitism"):
        GAOptions.from_dict({"zzz": 1})


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("population", "100", "ga option 'population' should be int, got str '100'"),
        ("population", 100.0, "ga option 'population' should be int, got float 100.0"),
        ("population", True, "ga option 'population' should be int, got bool True"),
        ("p_mut", "0.1", "ga option 'p_mut' should be float, got str"),
        ("p_mut", None, "ga option 'p_mut' should be float, got NoneType None"),
        ("elitism", [1], "ga option 'elitism' should be int, got list"),
    ],
)
def test_type_errors(key, value, message):
    with pytest.raises(TypeError) as info:
        GAOptions.from_dict({key: value})
    assert str(info.value).startswith(message)
    with pytest.raises(TypeError):
        GAOptions(**{key: value})  # direct construction is checked too


def test_ints_become_floats_where_floats_are_expected():
    o = GAOptions.from_dict({"p_mut": 1, "p_crossover": 0})
    assert o.p_mut == 1.0 and type(o.p_mut) is float and type(o.p_crossover) is float


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"p_mut": 1.5}, r"'p_mut' should be in \[0, 1\], got 1.5"),
        ({"p_crossover": -0.1}, "'p_crossover' should be in"),
        ({"population": 1}, "'population' should be >= 2"),
        ({"generations": -1}, "'generations' should be >= 0"),
        ({"elitism": 100}, r"'elitism' should be in \[0, population\)"),
        ({"mutation_lower": 3, "mutation_upper": 2}, "mutation_lower <= mutation_upper"),
        ({"mutation_lower": 0, "mutation_upper": 0}, "no non-zero offset"),
        ({"selection": "roulete"}, "did you mean 'roulette'"),
        ({"selection": "rank"}, r"should be one of \['roulette', 'tournament'\]"),
    ],
)
def test_value_errors(changes, message):
    with pytest.raises(ValueError, match=message):
        GAOptions.from_dict(changes)


def test_optional_values():
    assert HillClimbOptions(batch_size=None).batch_size is None
    assert HillClimbOptions.from_dict({"batch_size": 7}).batch_size == 7
    with pytest.raises(TypeError, match=r"'batch_size' should be int \| None, got str"):
        HillClimbOptions.from_dict({"batch_size": "7"})
    with pytest.raises(ValueError, match="'batch_size' should be >= 1 or None"):
        HillClimbOptions(batch_size=0)
    assert RunOptions(limit=2).limit == 2.0


def test_nested_sections():
    o = RunOptions.from_dict({"seed": 3, "ga": {"population": 10, "elitism": 2}})
    assert isinstance(o.ga, GAOptions) and o.ga.population == 10 and o.ga.elitism == 2
    assert o.to_dict()["ga"]["population"] == 10
    assert RunOptions.from_dict(json.loads(json.dumps(o.to_dict()))) == o
    with pytest.raises(ValueError) as info:
        RunOptions.from_dict({"ga": {"generatons": 5}})
    assert str(info.value) == (
        "unknown key 'generatons' in experiment.ga options; did you mean 'generations'?"
    )
    with pytest.raises(TypeError, match="experiment.ga option 'population' should be int"):
        RunOptions.from_dict({"ga": {"population": "x"}})
    with pytest.raises(ValueError, match="experiment.ga option 'p_mut' should be in"):
        RunOptions.from_dict({"ga": {"p_mut": 2.0}})
    with pytest.raises(TypeError, match="'ga' should be a ga options table"):
        RunOptions.from_dict({"ga": 5})
    with pytest.raises(ValueError, match="did you mean 'verbose'"):
        RunOptions.from_dict({"verbos": True})
    with pytest.raises(TypeError, match="'verbose' should be bool, got int"):
        RunOptions.from_dict({"verbose": 1})


def test_json_replace_frozen_coerce():
    o = GAOptions.from_json('{"population": 12, "generations": 3}')
    assert (o.population, o.generations) == (12, 3)
    with pytest.raises(ValueError, match="should be an object"):
        GAOptions.from_json("[1, 2]")
    r = o.replace(p_mut=0.3)
    assert r.p_mut == 0.3 and o.p_mut == 0.1 and r.population == 12
    with pytest.raises(ValueError, match="did you mean 'p_mut'"):
        o.replace(p_mutt=0.3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.population = 5
    assert GAOptions.coerce(None) == GAOptions()
    assert GAOptions.coerce(o) is o
    assert GAOptions.coerce({"population": 12, "generations": 3}) == o
    with pytest.raises(TypeError, match="should be GAOptions or a dict"):
        GAOptions.coerce(3)
    assert GAOptions.from_dict(o.to_dict()) == o
