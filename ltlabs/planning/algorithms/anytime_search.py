"""The anytime search of a large group (:func:`ltlabs.planning.large.anytime_group`): bounds,
time-expanded programmes, rollouts and large-neighbourhood search on the agents' own products,
never the joint one; the product search as its fallback when nothing is found and the group
fits."""

from __future__ import annotations

from ltlabs.planning.algorithms import GroupProblem, register
from ltlabs.planning.large import anytime_group
from ltlabs.planning.results import GroupPlan


@register(
    "anytime",
    order=20,
    applies=lambda p: not p.team,
    summary="anytime search on the agents' own products (bounded)",
)
def plan_anytime(p: GroupProblem) -> GroupPlan:
    return anytime_group(p)
