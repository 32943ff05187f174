"""ltlabs.control: the paper's decentralized controller (Section IV): γ_i, β_i, φ_i, τ_i, ĉ̇_i."""

from ltlabs.control.controller import LocalPotential, TeamController, TeamEval
from ltlabs.control.navigation import navigation
from ltlabs.control.params import Gains
from ltlabs.control.saturation import phi_a, phi_c

__all__ = [
    "Gains",
    "LocalPotential",
    "TeamController",
    "TeamEval",
    "navigation",
    "phi_a",
    "phi_c",
]
