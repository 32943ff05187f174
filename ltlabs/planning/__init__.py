"""ltlabs.planning: optimal connectivity-feasible team lasso plans, and diagnosis when none.

The package exports the plan and its parts; the search internals (``optimal_lasso``,
``exact_lasso``, ``align``, ``must_stay_pairs``, …) are imported from their modules
(``ltlabs.planning.lasso``, ``.exact``, ``.planner``).
"""

from ltlabs.planning.planner import (
    AgentPlan,
    GroupPlan,
    PlanCost,
    TeamPlan,
    d_bars_of,
    group_product,
    groups_of,
    mission_products,
    plan_cost,
    plan_mission,
)

__all__ = [
    "AgentPlan",
    "GroupPlan",
    "PlanCost",
    "TeamPlan",
    "d_bars_of",
    "group_product",
    "groups_of",
    "mission_products",
    "plan_cost",
    "plan_mission",
]
