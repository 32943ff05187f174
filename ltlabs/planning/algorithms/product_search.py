"""The product search: the group's product automaton (connectivity-feasible joint regions ×
the Büchi automaton of its tasks), its optimal lasso, certified by the exact pass
(:func:`ltlabs.planning.solve.solve`). Complete; for groups small enough to build."""

from __future__ import annotations

import time

from ltlabs.errors import LtlabsError
from ltlabs.logic.groups import group_product
from ltlabs.planning.algorithms import GroupProblem, NotApplicable, register
from ltlabs.planning.diagnosis import diagnose_group
from ltlabs.planning.replan import sub_history
from ltlabs.planning.results import GroupPlan
from ltlabs.planning.solve import group_plan, solve


def small(p: GroupProblem) -> bool:
    """A team task, or within :data:`ltlabs.planning.planner.EXACT_MAX_JOINT` feasible joint
    regions and :data:`~ltlabs.planning.planner.EXACT_MAX_TASKED` tasked agents."""
    from ltlabs.planning import planner  # the limits live there (tests and users set them)

    return p.team or (
        p.joint <= planner.EXACT_MAX_JOINT and len(p.tasked) <= planner.EXACT_MAX_TASKED
    )


@register("product", order=10, applies=small, summary="optimal lasso of the group's product")
def plan_on_product(p: GroupProblem) -> GroupPlan:
    left = p.deadline - time.perf_counter()
    # the conjunction's automaton may blow up: leave the anytime search time when it does
    spot_time = max(1.0, left if p.team else left / 4)
    try:
        prod = group_product(
            p.mission,
            p.agents,
            p.tss,
            p.d_bars,
            history=sub_history(p.hist, p.agents),
            time_limit=spot_time,
        )
    except LtlabsError as exc:
        if p.team:
            raise LtlabsError(
                f"the group {', '.join(p.agents)} has a team task, which only the product "
                f"search handles, and its product cannot be built: {exc}"
            ) from None
        raise NotApplicable(str(exc)) from None
    res = solve(prod, p.w, exact=True, deadline=p.deadline)
    if res is None:
        diagnose_group(p.mission, p.agents, p.tss, p.d_bars)
    return group_plan(p.agents, prod, res, "product", p.relaxed)
