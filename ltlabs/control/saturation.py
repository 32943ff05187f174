"""C² saturations of the paper's distance functions (paper Section IV, below eq. (betas)).

The paper asks for strictly increasing polynomials φ_{i,a}, φ_{i,c} with φ(0) = 0 that make the
saturated functions β_{i_m,j_l} (saturating at Δ̄_{i_m,j_l}) and β_{ij,c} (zero for η < 0, saturating
at d_con²) twice continuously differentiable. Both are implemented on the normalised argument
u = x / x̄ (x̄ the saturation point) and return values in [0, 1]; the paper's functions are x̄ times
these (a constant factor, which changes neither the zeros, nor smoothness, nor decentralization).

- ``phi_a``: cubic h(u) = 1 − (1 − u)³ = 3u − 3u² + u³ on [0, 1), 1 beyond.
  h(1) = 1, h'(1) = h''(1) = 0 (C² at the saturation point), h'(u) = 3(1 − u)² > 0 on [0, 1),
  h(0) = 0 with h'(0) = 3: the barrier vanishes linearly at contact (Δ ≥ 0 is the domain).
- ``phi_conn``: h(u) = 1 − (1 − u)^m, the connectivity factor β_{ij,c} (m from
  :func:`connectivity_degree`): C² at the saturation, linear at η = 0 like ``phi_a`` at contact
  (outside the domain D_i either way). It replaced the quintic below for β_{ij,c} (issue 15:
  ≈ 10u³ near the sensing limit, so a start 0.1 m inside d_con gave β_i ≈ 4·10⁻⁵ and
  ‖τ(0)‖ ≈ 10⁵; docs/control.md, "Connectivity factor").
- ``phi_c``: quintic smoothstep h(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1), 0 below, 1 beyond.
  h(0) = h'(0) = h''(0) = 0 and h(1) = 1, h'(1) = h''(1) = 0; h'(u) = 30u²(1 − u)² > 0 on
  (0, 1). Used as the C² cutoff of the pair factors (:mod:`ltlabs.control.dbar`).
"""

from __future__ import annotations

import numpy as np


def phi_a(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic saturation h(u) = 1 − (1 − u)³ clipped to [0, 1], and h'(u).

    Values below 0 give 0 (collision: the caller reports it).

    >>> v, d = phi_a(np.array([0.0, 0.5, 1.0, 2.0]))
    >>> v.tolist(), d.tolist()
    ([0.0, 0.875, 1.0, 1.0], [3.0, 0.75, 0.0, 0.0])
    """
    u = np.asarray(u, dtype=float)
    w = np.clip(1.0 - u, 0.0, 1.0)
    value = np.where(u < 0.0, 0.0, 1.0 - w**3)
    slope = np.where(u < 0.0, 0.0, 3.0 * w**2)
    return value, slope


def phi_c(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quintic smoothstep h(u) = 10u³ − 15u⁴ + 6u⁵ clipped to [0, 1], and h'(u).

    >>> v, d = phi_c(np.array([-1.0, 0.5, 1.0, 3.0]))
    >>> v.tolist(), d.tolist()
    ([0.0, 0.5, 1.0, 1.0], [0.0, 1.875, 0.0, 0.0])
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    value = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
    slope = 30.0 * u**2 * (1.0 - u) ** 2
    return value, slope


def connectivity_degree(d_con: float, band: float) -> int:
    """Degree m of the connectivity saturation :func:`phi_conn` for a sensing radius ``d_con``:
    the factor 1 − (1 − u)^m, u = η / d_con², differs from 1 by e^{−2mδ/d_con} at δ inside
    d_con, so m = ⌈d_con / (2 band)⌉ makes it act within ≈ ``band`` of d_con; at least 3 (C² at
    the saturation u = 1).

    >>> connectivity_degree(8.0, 0.5), connectivity_degree(1.0, 0.5)
    (8, 3)
    """
    return max(3, int(np.ceil(d_con / (2.0 * band) - 1e-9)))


def phi_conn(u: np.ndarray, m: np.ndarray | int) -> tuple[np.ndarray, np.ndarray]:
    """Connectivity saturation h(u) = 1 − (1 − u)^m on [0, 1] (0 below, 1 above) and h'(u).

    Strictly increasing on [0, 1], h(0) = 0, h(1) = 1 with its first m − 1 derivatives 0 there
    (C² at the saturation η = d_con²). At η = 0 (connectivity lost) it is linear, h'(0) = m, like
    ``phi_a`` at contact: the set η ≤ 0 lies outside the domain D_i (β_i = 0, φ_i = ∞), and the
    barrier's log-gradient near it is ≈ 1/δ instead of the smoothstep's 3/δ (δ the distance to
    d_con); docs/control.md, "Connectivity factor".

    >>> v, d = phi_conn(np.array([-1.0, 0.0, 0.5, 1.0, 2.0]), 3)
    >>> v.tolist(), d.tolist()
    ([0.0, 0.0, 0.875, 1.0, 1.0], [0.0, 3.0, 0.75, 0.0, 0.0])
    """
    u = np.asarray(u, dtype=float)
    m = np.asarray(m, dtype=float)
    w = np.clip(1.0 - u, 0.0, 1.0)
    value = np.where(u < 0.0, 0.0, 1.0 - w**m)
    slope = np.where(u < 0.0, 0.0, m * w ** (m - 1.0))
    return value, slope
