"""Gains and normalisation constants of the controller (paper Section IV, eq. control law)."""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class Gains:
    """Everything the controller needs besides the robots and the round's goals.

    From the paper (Section V uses k = 5, λ = 10, ρ = 1, σ = 0.01):

    ``k``: exponent of the navigation function; ``lambda_``: damping λ_i of eq. (control law);
    ``rho``: ρ_i, the weight of β_i against γ_i^k (see :mod:`ltlabs.control.navigation`);
    ``sigma``: σ_i of eq. (adaptation law); ``c_hat0``: ĉ_i(t0).

    Left free by the paper (our values, documented in docs/control.md):

    ``length``: the length scale L [m] of γ_i (positions / L); ``None`` means per agent and
    round, L_i = max(``length_factor`` × distance to the goal, target radius) (see
    ``TeamController.set_round``); the factors of β_i are ratios (‖p_B‖²/(r0 − d̄)², η/d_con²,
    Δ/Δ̄) and need no length scale. ``E0``: the energy scale [J] of φ_i; for a round whose L_i
    exceeds ``stiff_length`` it is E0 (L_i / ``stiff_length``)², so that the potential's stiffness
    near the goal, ∝ E0 / L_i², does not fade on long transits (without it a 36 m transit took
    > 600 s). ``activation``: the
    clearance [m] (bounding spheres) below which a link-pair or link-region factor of β_i starts to
    act; beyond it the factor is exactly 1 (:mod:`ltlabs.control.dbar`). ``damping_rate_cap``
    [1/s]: the fastest decay rate λ_i / m_k the damping may give a mode of mass m_k; lighter modes
    get κ m_k instead of λ_i (:mod:`ltlabs.control.scaling`; never active for the paper's agent).
    """

    k: float = 5.0
    lambda_: float = 10.0
    rho: float = 1.0
    sigma: float = 0.01
    c_hat0: float = 0.0
    length: float | None = None
    length_factor: float = 3.0
    E0: float = 800.0
    stiff_length: float = 40.0
    activation: float = 0.5
    damping_rate_cap: float = 40.0

    @classmethod
    def from_mission(cls, mission, **overrides) -> Gains:
        """The mission's controller options, with the free constants at their defaults."""
        c = mission.controller
        g = cls(k=c.k, lambda_=c.lambda_, rho=c.rho, sigma=c.sigma, c_hat0=c.c_hat0)
        return replace(g, **overrides)
