"""The examples in the geometry docstrings run."""

import doctest
import importlib

import pytest


@pytest.mark.parametrize("name", ["barriers", "distance", "ellipsoid"])
def test_docstring_examples(name):
    module = importlib.import_module(f"ltlabs.geometry.{name}")
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
