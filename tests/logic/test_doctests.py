"""The docstring examples of the discrete layer run as tests."""

import doctest
import importlib

import pytest

MODULES = [
    "ltlabs.abstraction.transition_system",
    "ltlabs.abstraction.feasibility",
    "ltlabs.logic.buchi",
    "ltlabs.logic.product",
    "ltlabs.planning.planner",
]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
