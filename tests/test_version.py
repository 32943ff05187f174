"""One version: the facade's ``__version__``, the installed metadata (pyproject.toml) and what a
run's summary records agree."""

from importlib.metadata import version

import ltlabs
from ltlabs.report.summary import dependency_versions


def test_one_version():
    assert ltlabs.__version__ == version("ltlabs") == dependency_versions()["ltlabs"]
