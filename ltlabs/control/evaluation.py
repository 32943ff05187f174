"""What one evaluation of the control law returns: :class:`TeamEval` (the whole team, from the
compiled kernel or its numpy oracle in the tests) and :class:`LocalPotential` (one agent's
decentralized view). Data only: the controller and the kernel both import it, neither imports
the other."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BetaFactors", "LocalPotential", "NearPairs", "TeamEval"]


@dataclass
class TeamEval:
    """Everything the team evaluation computes at one configuration (arrays over agents).

    τ and the potential gradient are kept as one team vector (what the simulator consumes);
    ``tau`` and ``grad`` give the per-agent views.
    """

    tau_all: np.ndarray  # (Σ n_i,)
    c_hat_dot: np.ndarray  # (N,)
    beta: np.ndarray  # (N,)
    gamma: np.ndarray  # (N,)
    phi: np.ndarray  # (N,)
    grad_all: np.ndarray  # (Σ n_i,) ∇_{q_i}φ_i + Σ_{j∈N_i} ∇_{q_i}φ_j
    centers: np.ndarray  # (Lt,d)
    rotations: np.ndarray  # (Lt,d,d)
    base: np.ndarray  # (N,d)
    sensed_pairs: np.ndarray  # (S, 2) agent pairs (i < j) within sensing radius of each other
    manipulability: np.ndarray  # (N,)
    q_norm: np.ndarray  # (N,) ‖q_i‖
    q_off: np.ndarray  # (N+1,) offsets of each agent's coordinates in the team vectors

    @property
    def sensed(self) -> np.ndarray:
        """(N,N) bool: sensed[i, j] iff j's base is within d_con_ij of i's (i ≠ j)."""
        N = len(self.q_off) - 1
        out = np.zeros((N, N), bool)
        i, j = self.sensed_pairs.T
        out[i, j] = out[j, i] = True
        return out

    @property
    def tau(self) -> list[np.ndarray]:
        """τ_i of every agent (views into ``tau_all``)."""
        return np.split(self.tau_all, self.q_off[1:-1])

    @property
    def grad(self) -> list[np.ndarray]:
        """∇_{q_i}φ_i + Σ_{j∈N_i} ∇_{q_i}φ_j of every agent (views into ``grad_all``)."""
        return np.split(self.grad_all, self.q_off[1:-1])


@dataclass
class LocalPotential:
    """What agent i computes from its own sensing: φ_i, β_i, γ_i, ∇_{q_i}φ_i and, for every sensed
    agent j, ∇_{q_j}φ_i (the message it sends to j)."""

    phi: float
    beta: float
    gamma: float
    grad_self: np.ndarray
    grad_neighbours: dict[int, np.ndarray]


@dataclass
class NearPairs:
    """The pair factors of β that act at one configuration: rows ``[0, n_inter)`` are link pairs
    of two agents, ``[n_inter, n_link)`` own link pairs, ``[n_link, P)`` link–region pairs."""

    a: np.ndarray  # (P,) first link of every row
    b: np.ndarray  # (n_link,) second link of the link rows
    region: np.ndarray  # (P − n_link,) region of the link–region rows
    bar: np.ndarray  # (P,) Δ̄ of every row
    act: np.ndarray  # (P,) activation distance a_ab of every row
    rho_sum: np.ndarray  # (P,) sum of the two bounding-sphere radii of every row
    n_inter: int

    @property
    def n_link(self) -> int:
        return len(self.b)

    @property
    def size(self) -> int:
        return len(self.a)


@dataclass
class BetaFactors:
    """ln of every factor of β_i at one configuration (paper eq. betas), from the kernel:
    ``pair_ln`` per acting row of ``near`` (an inter-agent row belongs to both agents),
    ``workspace_ln`` (N,), ``connectivity_ln`` per connectivity term (``conn_i``, ``conn_j`` of
    the controller), ``stay_ln`` per stay of the round, ``manipulability_ln`` (N,) =
    ln (det J Jᵀ)² with ``manipulability`` = det J Jᵀ; the link poses and bases used;
    ``dphi_dgamma`` (N,) ∂φ_i/∂γ_i there (the slope of the goal's pull)."""

    near: NearPairs
    pair_ln: np.ndarray
    workspace_ln: np.ndarray
    connectivity_ln: np.ndarray
    stay_ln: np.ndarray
    manipulability_ln: np.ndarray
    manipulability: np.ndarray
    centers: np.ndarray
    rotations: np.ndarray
    base: np.ndarray
    dphi_dgamma: np.ndarray
