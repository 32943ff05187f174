"""ltlabs.logic: Spot Büchi automata and product automata (HOA/DOT/JSON export)."""

from ltlabs.logic.buchi import Buchi, parse_formula, rename_aps, translate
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
    "group_system",
    "parse_formula",
    "product",
    "rename_aps",
    "team_product",
    "translate",
]
