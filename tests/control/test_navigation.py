"""φ_i = E0 (1/(1 − φ_i^DK) − 1), φ_i^DK = γ/(γ^k + ρβ)^{1/k} (paper footnote, DK 2007)."""

import numpy as np

from ltlabs.control.navigation import navigation


def _direct(gamma, beta, k, rho, E0):
    dk = gamma / (gamma**k + rho * beta) ** (1.0 / k)
    return E0 * (1.0 / (1.0 - dk) - 1.0)


def test_matches_footnote_form_and_derivatives():
    rng = np.random.default_rng(0)
    g = rng.uniform(0.01, 2.0, 200)
    b = rng.uniform(1e-3, 1.0, 200)
    phi, dg, db = navigation(g, b, k=5, rho=1.0, E0=3.0)
    assert np.allclose(phi, _direct(g, b, 5, 1.0, 3.0), rtol=1e-9)
    h = 1e-7
    assert np.allclose(
        dg, (_direct(g + h, b, 5, 1, 3) - _direct(g - h, b, 5, 1, 3)) / (2 * h), rtol=1e-5
    )
    hb = 1e-9
    assert np.allclose(
        db, (_direct(g, b + hb, 5, 1, 3) - _direct(g, b - hb, 5, 1, 3)) / (2 * hb), rtol=1e-4
    )


def test_zero_at_goal_and_barrier_at_beta_zero():
    phi, _dg, db = navigation(np.array([0.0]), np.array([0.5]), k=5, rho=1.0, E0=1.0)
    assert phi[0] == 0.0 and db[0] == 0.0
    vals = navigation(np.full(4, 0.3), np.array([1e-2, 1e-4, 1e-8, 1e-12]), k=5, rho=1, E0=1)[0]
    assert np.all(np.diff(vals) > 0) and vals[-1] > 1e8
    assert np.isinf(navigation(np.array([0.3]), np.array([0.0]), k=5, rho=1, E0=1)[0][0])


def test_no_cancellation_when_gamma_k_dominates():
    # s − γ computed as ρβ / Σ s^{k-1-m} γ^m stays accurate where s ≈ γ.
    g, b = np.array([10.0]), np.array([1e-9])
    phi = navigation(g, b, k=5, rho=1.0, E0=1.0)[0][0]
    # φ ≈ k γ^k / (ρβ) for γ^k ≫ ρβ.
    assert np.isclose(phi, 5 * 10.0**5 / 1e-9, rtol=1e-6)
