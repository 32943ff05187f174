"""ltlabs.sim: goal configurations, closed-loop dynamics, hybrid execution of a plan, monitors,
and the :class:`Trace` of a run."""

from ltlabs.robots.team import Team, build_team
from ltlabs.sim.execute import Execution, execute, raise_on_violation, schedule
from ltlabs.sim.goals import GoalError, goal_configurations
from ltlabs.sim.trace import RoundRecord, Trace, Violation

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
