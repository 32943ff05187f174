"""ltlabs.sim: goal configurations, closed-loop dynamics, hybrid execution of a plan, monitors,
and the :class:`Trace` of a run.

Names are imported on first use: ``ltlabs.sim.trace`` (what the report reads) does not load the
integrator (scipy.integrate), the controller or numba.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ltlabs.robots.team import Team, build_team
    from ltlabs.sim.execute import Execution, execute, raise_on_violation, schedule
    from ltlabs.sim.goals import GoalError, goal_configurations
    from ltlabs.sim.trace import RoundRecord, Trace, Violation

#: name → the module that defines it.
_NAMES = {
    "Execution": "ltlabs.sim.execute",
    "GoalError": "ltlabs.sim.goals",
    "RoundRecord": "ltlabs.sim.trace",
    "Team": "ltlabs.robots.team",
    "Trace": "ltlabs.sim.trace",
    "Violation": "ltlabs.sim.trace",
    "build_team": "ltlabs.robots.team",
    "execute": "ltlabs.sim.execute",
    "goal_configurations": "ltlabs.sim.goals",
    "raise_on_violation": "ltlabs.sim.execute",
    "schedule": "ltlabs.sim.execute",
}

__all__ = [
    "Execution",
    "GoalError",
    "RoundRecord",
    "Team",
    "Trace",
    "Violation",
    "build_team",
    "execute",
    "goal_configurations",
    "raise_on_violation",
    "schedule",
]


def __getattr__(name: str) -> Any:
    if name not in _NAMES:
        raise AttributeError(f"module 'ltlabs.sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(_NAMES[name]), name)
    globals()[name] = value
    return value


class _Package(types.ModuleType):
    """``ltlabs.sim.execute`` is a submodule and a function: the import system binds the
    submodule on the package once it is loaded, and ``from ltlabs.sim import execute`` must keep
    giving the function (as when the package imported it eagerly)."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "execute" and isinstance(value, types.ModuleType):
            value = value.execute
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __dir__() -> list[str]:
    return sorted({*globals(), *_NAMES})
