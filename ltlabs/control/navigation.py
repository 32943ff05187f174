"""The decentralized navigation function φ_i (paper Section IV and its footnote).

The paper leaves φ_i to Dimarogonas & Kyriakopoulos (2007) and suggests φ_i = 1/(1 − φ_i^DK). We use
that footnote form, shifted so that φ_i = 0 at the goal and scaled to energy units:

    s_i     = (γ_i^k + ρ_i β_i)^{1/k}
    φ_i^DK  = γ_i / s_i                                   (DK 2007 with f_i ≡ 0)
    φ_i     = E0 (1/(1 − φ_i^DK) − 1) = E0 γ_i / (s_i − γ_i)

Why this form: φ_i → ∞ exactly when β_i → 0 (for γ_i > 0), which is property (i) of the paper and
what the Lyapunov argument needs (V ≤ V0 then keeps β_i away from zero); the bounded DK form
φ_i^DK → 1 would not. DK's cooperation term f_i(G_i) is left out (f_i ≡ 0): with it the goal would
not be a critical point, against property (ii). ρ_i (never defined in the paper) weights the
obstacle function against γ_i^k, as DK's denominators do; the paper's value is ρ_i = 1. E0 [J] gives
the dimensionless function the units of energy (V adds φ_i to kinetic energy); it is a free
normalisation, like the length scale used for γ_i and β_i.
"""

from __future__ import annotations

import numpy as np


def navigation(
    gamma: np.ndarray, beta: np.ndarray, *, k: float, rho: float, E0: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """φ_i and its partial derivatives ∂φ/∂γ, ∂φ/∂β (vectorised over agents).

    Returns ``inf`` (and zero derivatives) where β ≤ 0, i.e. outside the domain D_i.

    >>> phi, dg, db = navigation(np.array([0.0, 1.0]), np.array([1.0, 1.0]), k=1, rho=1, E0=1)
    >>> phi.tolist(), dg.tolist(), db.tolist()
    ([0.0, 1.0], [1.0, 1.0], [-0.0, -1.0])
    """
    gamma = np.asarray(gamma, dtype=float)
    beta = np.asarray(beta, dtype=float)
    ok = beta > 0.0
    b = np.where(ok, beta, 1.0)
    s = (gamma**k + rho * b) ** (1.0 / k)
    if float(k).is_integer() and k >= 1:
        # s − γ = ρβ / Σ_{m<k} s^{k−1−m} γ^m: no cancellation when γ^k ≫ ρβ (Horner in s).
        total = np.zeros_like(s)
        g_m = np.ones_like(s)
        for _ in range(int(k)):
            total = total * s + g_m
            g_m = g_m * gamma
        D = rho * b / total
    else:
        D = s - gamma
    s_1k = s ** (1.0 - k)
    ds_dg = gamma ** (k - 1) * s_1k
    ds_db = (rho / k) * s_1k
    phi = E0 * gamma / D
    dphi_dg = E0 * (s - gamma * ds_dg) / D**2
    dphi_db = -E0 * gamma * ds_db / D**2
    phi = np.where(ok, phi, np.inf)
    return phi, np.where(ok, dphi_dg, 0.0), np.where(ok, dphi_db, 0.0)
