"""ltlabs.abstraction: T_i per agent (paper eq. (TS)) and connectivity feasibility of a round."""

from ltlabs.abstraction.assumptions import TOL, Check, check_assumptions, require_valid
from ltlabs.abstraction.feasibility import (
    explain_pair,
    feasibility_matrix,
    pair_d_con,
    round_feasible,
)
from ltlabs.abstraction.system import (
    TransitionSystem,
    cost_matrix,
    d_bars_of,
    must_stay_neighbours,
    start_regions,
    transition_system,
)

__all__ = [
    "TOL",
    "Check",
    "TransitionSystem",
    "check_assumptions",
    "cost_matrix",
    "d_bars_of",
    "explain_pair",
    "feasibility_matrix",
    "must_stay_neighbours",
    "pair_d_con",
    "require_valid",
    "round_feasible",
    "start_regions",
    "transition_system",
]
