"""ltlabs.logic: Spot Büchi automata, product automata (HOA/DOT/JSON export), and the groups of a
mission with the product each plans on (:func:`mission_products`, :func:`group_product`)."""

from ltlabs.logic.buchi import Buchi, parse_formula, rename_aps, translate
from ltlabs.logic.groups import (
    group_formula,
    group_product,
    groups_of,
    mission_products,
    must_stay_pairs,
    team_task_agents,
)
from ltlabs.logic.product import (
    Product,
    System,
    agent_system,
    build_product,
    feasible_tuples,
    group_system,
    product,
    team_product,
)

__all__ = [
    "Buchi",
    "Product",
    "System",
    "agent_system",
    "build_product",
    "feasible_tuples",
    "group_formula",
    "group_product",
    "group_system",
    "groups_of",
    "mission_products",
    "must_stay_pairs",
    "parse_formula",
    "product",
    "rename_aps",
    "team_product",
    "team_task_agents",
    "translate",
]
