"""Automatic choice of the integrator of a round (``simulation.method: auto``, the default).

The closed loop is stiff when a mode of its linearisation decays much faster than the motion the
round asks for: an explicit Runge–Kutta method then takes steps of ≈ 3.3 / ρ (ρ the spectral
radius of the Jacobian ∂f/∂y; 3.3 is where the Dormand–Prince stability region meets the
negative real axis) whatever the accuracy needs. LSODA switches to BDF on such systems but pays
for a finite-difference Jacobian (one right-hand side per state) at every refresh, which loses on
large teams that are not stiff (docs/control.md, "Solver choice").

At the start of every round the spectral radius is estimated by power iteration on
Jacobian–vector products (finite differences of the right-hand side, :data:`POWER_STEPS`
evaluations, independent of the team size), and the round is integrated with

- ``RK45`` if ρ ≤ :data:`STIFF_RATE` (the explicit step limit 3.3/ρ ≥ 3.3/STIFF_RATE s),
- ``LSODA`` otherwise.

``simulation.method`` naming a method overrides the choice.
"""

from __future__ import annotations

import numpy as np

#: spectral radius [1/s] above which a round counts as stiff (measured, docs/control.md)
STIFF_RATE = 100.0
#: power-iteration steps of the spectral-radius estimate (one RHS evaluation each)
POWER_STEPS = 24
NONSTIFF, STIFF = "RK45", "LSODA"


def spectral_radius(f, t, y, *, steps: int = POWER_STEPS, seed: int = 0) -> float:
    """Estimate of the spectral radius of ∂f/∂y at (t, y) by power iteration on
    J v ≈ (f(t, y + εv) − f(t, y)) / ε (ε relative to ‖y‖).

    >>> A = np.diag([-1.0, -50.0, -2.0])
    >>> round(spectral_radius(lambda t, y: A @ y, 0.0, np.ones(3)), 6)
    50.0
    """
    y = np.asarray(y, float)
    f0 = np.asarray(f(t, y), float)
    v = np.random.default_rng(seed).normal(size=y.size)
    v /= np.linalg.norm(v)
    eps = 1e-7 * max(1.0, float(np.linalg.norm(y)))
    est = 0.0
    for _ in range(steps):
        Jv = (np.asarray(f(t, y + eps * v), float) - f0) / eps
        n = float(np.linalg.norm(Jv))
        if not np.isfinite(n) or n == 0.0:
            break
        est = n
        v = Jv / n
    return est


def choose_method(requested: str, f, t, y) -> tuple[str, float | None]:
    """The method of a round and the stiffness estimate it was chosen on (None if the user
    named the method)."""
    if requested != "auto":
        return requested, None
    rate = spectral_radius(f, t, y)
    return (STIFF if rate > STIFF_RATE else NONSTIFF), rate
