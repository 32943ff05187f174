"""ltlabs.planning: optimal connectivity-feasible team lasso plans, and diagnosis when none."""

from ltlabs.planning.exact import ExactResult, exact_lasso
from ltlabs.planning.lasso import Lasso, optimal_lasso
from ltlabs.planning.planner import (
    AgentPlan,
    GroupPlan,
    PlanCost,
    TeamPlan,
    align,
    d_bars_of,
    group_formula,
    group_product,
    groups_of,
    must_stay_pairs,
    plan_cost,
    plan_mission,
    team_task_agents,
)

__all__ = [
    "AgentPlan",
    "ExactResult",
    "GroupPlan",
    "Lasso",
    "PlanCost",
    "TeamPlan",
    "align",
    "d_bars_of",
    "exact_lasso",
    "group_formula",
    "group_product",
    "groups_of",
    "must_stay_pairs",
    "optimal_lasso",
    "plan_cost",
    "plan_mission",
    "team_task_agents",
]
