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


#: Modules whose docstrings must hold examples (the reference examples of the API docs); the
#: per-package doctest files that asked for this are folded in here.
WITH_EXAMPLES = {
    "ltlabs.spec",
    "ltlabs.abstraction.system",
    "ltlabs.abstraction.feasibility",
    "ltlabs.abstraction.placement",
    "ltlabs.logic.buchi",
    "ltlabs.logic.product",
    "ltlabs.planning.solve",
    "ltlabs.planning.alignment",
    "ltlabs.logic.groups",
    "ltlabs.geometry.barriers",
    "ltlabs.geometry.distance",
    "ltlabs.geometry.ellipsoid",
}


def test_every_module_is_listed():
    assert {"ltlabs.spec.loader", "ltlabs.abstraction.assumptions", "ltlabs.cli"} <= set(MODULES)
    assert set(MODULES) >= WITH_EXAMPLES


@pytest.mark.parametrize("name", MODULES)
def test_module_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0 or name not in WITH_EXAMPLES
