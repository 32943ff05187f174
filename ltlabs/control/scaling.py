"""Per-robot scaling of the controller where the paper leaves the choice open.

The damping term of eq. (control law), −λ_i q̇_i, gives every mode of the closed loop a decay
rate λ_i / m_k, m_k the eigenvalues of the mass matrix M_i(q). The paper's agent (base 11 kg,
link 0.28 kg m² about its joint) has rates 0.9 s⁻¹ and 35.9 s⁻¹. Arms with light distal links
have m_min ≈ 0.009–0.02 kg m², hence λ/m_min ≈ 570–1150 s⁻¹ (measured at the round start of a
two-agent swap: planar 2-link 572, planar 3-link 1149, spatial 3-link 1125 s⁻¹): a mode that
relaxes in 1 ms while the mission takes tens of seconds, i.e. a stiff ODE, and the explicit
integrator's step is bound to ≈ 3/rate.

The proof of the paper's theorem uses the damping only through −q̇ᵀ(λ_i I)q̇ ≤ 0 in V̇; any
symmetric positive definite Λ_i(q) does the same. We use

    Λ_i(q) = V diag(min(λ_i, κ m_k)) Vᵀ,    M_i(q) = V diag(m_k) Vᵀ,

i.e. λ_i along every direction whose decay rate λ_i / m_k stays below the cap κ
(``Gains.damping_rate_cap``, 40 s⁻¹), and the rate κ along the lighter ones: M⁻¹Λ has eigenvalues
min(λ_i / m_k, κ). Λ_i = λ_i I exactly when no mode exceeds κ, which is the case of the paper's
agent for every q (its rates do not depend on the joint angle): the paper's gains and results
are unchanged. The adaptive term −ĉ_i‖q_i‖q̇_i stays the paper's (isotropic): it must dominate
the friction bound ‖f_i‖ ≤ c_i‖q_i‖‖q̇_i‖ in the Euclidean norm.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot

F64 = npt.NDArray[np.float64]

CHECK_SAMPLES = 16


def needs_damping_cap(
    robot: Robot, lambda_: float, rate_cap: float, q_start: npt.ArrayLike | None = None
) -> bool:
    """Whether some mode of ``robot`` decays faster than ``rate_cap`` under λ I: checked at
    ``q_start`` and at seeded random joint configurations (a mass matrix depends on the joints
    only). Robots for which this is False keep Λ = λ I (no per-evaluation cost)."""
    rng = np.random.default_rng(11)
    qs = [] if q_start is None else [np.asarray(q_start, float)]
    for _ in range(CHECK_SAMPLES):
        q = np.zeros(robot.nq)
        q[robot.n_base :] = rng.uniform(-np.pi, np.pi, robot.nq - robot.n_base)
        qs.append(q)
    m_min = min(float(np.linalg.eigvalsh(robot.mass_matrix(q))[0]) for q in qs)
    return lambda_ / m_min > rate_cap


def capped_damping(M: F64, lambda_: float, rate_cap: float) -> F64:
    """Λ(q) = V diag(min(λ, κ m_k)) Vᵀ for the mass matrix ``M`` = V diag(m_k) Vᵀ.

    >>> M = np.diag([10.0, 0.01])
    >>> capped_damping(M, 10.0, 40.0).round(6).tolist()
    [[10.0, 0.0], [0.0, 0.4]]
    """
    m, V = np.linalg.eigh(M)
    out: F64 = (V * np.minimum(lambda_, rate_cap * m)) @ V.T
    return out


class TeamDamping:
    """Λ_i(q_i) q̇_i for a whole team, as one team vector.

    Agents that never exceed the cap use λ_i q̇_i (vectorised); the others compute Λ_i(q) from
    their mass matrix (Pinocchio CRBA) at every evaluation.
    """

    def __init__(
        self,
        robots: Sequence[Robot],
        lambda_: float,
        rate_cap: float,
        q_off: npt.ArrayLike,
        q_start: Sequence[npt.ArrayLike | None] | None = None,
    ) -> None:
        self.robots = list(robots)
        self.lambda_ = float(lambda_)
        self.rate_cap = float(rate_cap)
        self.q_off = np.asarray(q_off, int)
        starts: Sequence[npt.ArrayLike | None] = (
            q_start if q_start is not None else [None] * len(self.robots)
        )
        self.capped = [
            i
            for i, (r, q0) in enumerate(zip(self.robots, starts, strict=True))
            if needs_damping_cap(r, self.lambda_, self.rate_cap, q0)
        ]

    def __call__(self, q: Sequence[F64], v_all: F64) -> F64:
        """Λ q̇ (Σ n_i,) from the agents' configurations ``q`` (list) and velocities ``v_all``."""
        out: F64 = self.lambda_ * v_all
        for i in self.capped:
            sl = slice(self.q_off[i], self.q_off[i + 1])
            M = self.robots[i].mass_matrix(q[i])
            out[sl] = capped_damping(M, self.lambda_, self.rate_cap) @ v_all[sl]
        return out

    def agent(self, i: int, q_i: npt.ArrayLike, v_i: npt.ArrayLike) -> F64:
        """Λ_i(q_i) q̇_i of one agent (the decentralized form)."""
        v = np.asarray(v_i, float)
        if i not in self.capped:
            out: F64 = self.lambda_ * v
            return out
        M = self.robots[i].mass_matrix(np.asarray(q_i, float))
        damp: F64 = capped_damping(M, self.lambda_, self.rate_cap) @ v
        return damp
