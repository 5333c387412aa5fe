"""The fuzz harnesses (evohum.fuzz, docs/guide/fuzzing.md) replayed without atheris:
every saved input of every target (its shipped seeds, the saved corpus and each input
that once crashed it) works or is refused with an error evohum raised on purpose."""

import json

import pytest

from evohum.cli import main as evohum_main
from evohum.fuzz import TARGETS, Finding, deliberate, replay_inputs, saved_inputs, seed_inputs


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_every_saved_input_of_a_target_works_or_is_refused_clearly(target):
    assert seed_inputs(target), f"{target} has no shipped seed in this checkout"
    assert replay_inputs(target) == len(saved_inputs(target))


def test_a_bare_exception_from_deep_inside_is_a_finding_and_a_deliberate_error_is_not(tmp_path):
    from evohum.fileio import read_json_file

    try:
        {}["missing"]
    except KeyError as e:
        assert not deliberate(e)
    try:
        float(None)
    except TypeError as e:
        assert not deliberate(e)
    bad = tmp_path / "bad.json"
    bad.write_text("[")
    with pytest.raises(ValueError) as info:
        read_json_file(bad)
    assert deliberate(info.value)
    TARGETS["genome"].one_input(b"\x00" + json.dumps([[[0, 0]]] * 3).encode())  # a valid genome works


def test_a_nan_or_a_reference_outside_the_joint_ranges_is_a_finding():
    import numpy as np

    from evohum.fuzz.targets import _check_references, _decoder

    decoder, spec = _decoder()
    refs = decoder(np.zeros((len(spec.groups), 1, 2), dtype=np.int64))
    _check_references(refs, spec)
    for bad in (np.nan, 100.0):
        changed = refs.copy()
        changed[5, 3] = bad
        with pytest.raises(Finding):
            _check_references(changed, spec)


def test_the_fuzz_command_replays_the_saved_inputs(capsys):
    assert evohum_main(["fuzz", "genome", "--replay"]) == 0
    assert "genome: " in capsys.readouterr().out
    assert evohum_main(["fuzz", "nonsense", "--replay"]) == 2
