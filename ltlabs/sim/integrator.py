"""Automatic choice of the integrator of a round (``simulation.method: auto``, the default).

The closed loop is stiff when a mode of its linearisation decays much faster than the motion the
round asks for: an explicit Runge–Kutta method then takes steps of ≈ 3.3 / ρ (ρ the spectral
radius of the Jacobian ∂f/∂y; 3.3 is where the Dormand–Prince stability region meets the
negative real axis) whatever the accuracy needs. LSODA switches to BDF on such systems but pays
for a finite-difference Jacobian (one right-hand side per state) at every refresh, which loses on
large teams that are not stiff (docs/control.md, "Solver choice").

The two costs scale differently with the size n_y of the state: RK45's stability-limited cost
is ≈ 6 evaluations per step of 3.3/ρ s, whatever n_y; every Jacobian refresh of LSODA costs n_y
evaluations (plus an n_y × n_y LU). So the rate at which LSODA starts to pay grows with n_y: the
switch is at :data:`STIFF_RATE` for states up to :data:`REFERENCE_STATES` (the size it was
measured on) and at STIFF_RATE · n_y / REFERENCE_STATES above. Measured on 100 paper agents
(n_y = 700, ρ ≈ 108 /s at the round start, one round cut at 3 s): LSODA 42,509 evaluations
(63 a step), RK45 2,924, i.e. 0.10× against 0.99× real time on CPU (README, "Measured").

At the start of every round the spectral radius is estimated by power iteration on
Jacobian–vector products (finite differences of the right-hand side, :data:`POWER_STEPS`
evaluations, independent of the team size), and the round is integrated with

- ``RK45`` if ρ ≤ :func:`stiff_rate` of the state size (STIFF_RATE for the small teams it was
  measured on: the explicit step limit 3.3/ρ ≥ 3.3/STIFF_RATE s),
- ``LSODA`` otherwise.

``simulation.method`` naming a method overrides the choice.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

#: spectral radius [1/s] above which a round counts as stiff (measured, docs/control.md)
STIFF_RATE = 100.0
#: state size (2 Σ n_i + N) the switch was measured on: the paper spec, 3 agents of 3 coordinates
REFERENCE_STATES = 21
#: power-iteration steps of the spectral-radius estimate (one RHS evaluation each)
POWER_STEPS = 24
NONSTIFF, STIFF = "RK45", "LSODA"


def spectral_radius(
    f: Callable[[float, np.ndarray], np.ndarray],
    t: float,
    y: npt.ArrayLike,
    *,
    steps: int = POWER_STEPS,
    seed: int = 0,
) -> float:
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


def stiff_rate(n_states: int) -> float:
    """The spectral radius [1/s] above which LSODA is chosen for a state of ``n_states``
    entries (module docstring: LSODA's Jacobian refresh costs n_states evaluations).

    >>> stiff_rate(21), round(stiff_rate(700), 1)
    (100.0, 3333.3)
    """
    return STIFF_RATE * max(1.0, n_states / REFERENCE_STATES)


def choose_method(
    requested: str, f: Callable[[float, np.ndarray], np.ndarray], t: float, y: npt.ArrayLike
) -> tuple[str, float | None]:
    """The method of a round and the stiffness estimate it was chosen on (None if the user
    named the method)."""
    if requested != "auto":
        return requested, None
    rate = spectral_radius(f, t, y)
    return (STIFF if rate > stiff_rate(np.size(y)) else NONSTIFF), rate
