"""The examples in every module's docstrings run (doctest), one test per module of ``ltlabs``.

(Not ``pytest --doctest-modules``: it would import the tests' several ``conftest.py`` as modules
of one name.)
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import ltlabs

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(ltlabs.__path__, "ltlabs.")
    if not m.name.endswith("__main__")
)


def test_every_module_is_listed():
    assert {"ltlabs.spec.loader", "ltlabs.abstraction.assumptions", "ltlabs.cli"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_module_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
