"""The examples in the public docstrings run and give what they show."""

import doctest
import importlib

import pytest

MODULES = ["evohum.encoding", "evohum.search.genome", "evohum.physics.decoding", "evohum.physics.model", "evohum.physics.simulator", "evohum.search.options", "evohum.search.ga", "evohum.search.hillclimb"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
    assert result.attempted > 0
