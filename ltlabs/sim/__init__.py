"""ltlabs.sim: goal configurations, closed-loop dynamics, hybrid execution of a plan, monitors,
and the :class:`Trace` of a run."""

from ltlabs.sim.execute import build_team, execute, raise_on_violation, schedule
from ltlabs.sim.goals import GoalError, goal_configurations
from ltlabs.sim.trace import RoundRecord, Trace, Violation

__all__ = [
    "GoalError",
    "RoundRecord",
    "Trace",
    "Violation",
    "build_team",
    "execute",
    "goal_configurations",
    "raise_on_violation",
    "schedule",
]
