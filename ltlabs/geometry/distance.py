"""Signed distance between ellipsoids (for monitors and reports), computed by coal.

coal (installed with Pinocchio) runs GJK for the distance of disjoint convex shapes and EPA for
the penetration depth of overlapping ones (GJK tolerance 1e-9, EPA 1e-8; measured against
the closed form on spheres: gaps within 1e-9, depths within 1e-6).
"""

from __future__ import annotations

from typing import Any

import coal
import numpy as np

from ltlabs.geometry.ellipsoid import Ellipsoid


def _coal_shape(e: Ellipsoid, extrude: float) -> tuple[Any, Any]:
    if e.dim == 3:
        return coal.Ellipsoid(*e.semi_axes), coal.Transform3s(e.rotation, e.center)
    R = np.eye(3)
    R[:2, :2] = e.rotation
    shape = coal.Ellipsoid(e.semi_axes[0], e.semi_axes[1], extrude)
    return shape, coal.Transform3s(R, np.append(e.center, 0.0))


def clearance(a: Ellipsoid, b: Ellipsoid) -> float:
    """Signed distance: > 0 the gap between disjoint ellipsoids, < 0 minus the penetration depth.

    Planar ellipses are extruded to ellipsoids with the same third semi-axis
    h = max of all four in-plane semi-axes, centred in z = 0; this is exact both ways:
    each z-slice of an extruded ellipsoid is its ellipse shrunk about its centre, so the 3D gap
    equals the 2D gap; and with h ≥ every in-plane semi-axis the support function in a tilted
    direction (m cos φ, sin φ) is ≥ the in-plane one along m, so no tilted translation separates
    the pair more cheaply than an in-plane one: the penetration depths agree too. Where coal's
    EPA returns a depth that is not the minimum, the planar support-function minimum replaces it.

    >>> from ltlabs.geometry import sphere
    >>> round(clearance(sphere([0, 0], 1), sphere([3, 0], 1)), 9)
    1.0
    """
    if a.dim != b.dim:
        raise ValueError("both ellipsoids must have the same dimension")
    h = float(max(a.semi_axes.max(), b.semi_axes.max()))
    sa, Ta = _coal_shape(a, h)
    sb, Tb = _coal_shape(b, h)
    # coal's default tolerances (1e-6) leave errors of that size. EPA at 1e-8 occasionally fails
    # (returns −DBL_MAX); then the default EPA tolerance is used.
    for epa_tol in (1e-8, 1e-6):
        req = coal.DistanceRequest()
        req.gjk_tolerance = 1e-9
        req.epa_tolerance = epa_tol
        req.epa_max_iterations = 1000
        dist = float(coal.distance(sa, Ta, sb, Tb, req, coal.DistanceResult()))
        if np.isfinite(dist) and abs(dist) < 1e300:
            break
    if dist < 0 and a.dim == 2:
        # EPA on the extruded pair sometimes stops on a face that is not the nearest one (1 of
        # 15 random overlapping pairs: depth 1.602 for 1.278). Every direction u gives a
        # separating translation of length g(u), so the depth is min_u g(u) in the plane.
        dist = max(dist, -_planar_depth(a, b))
    return dist


def _planar_depth(a: Ellipsoid, b: Ellipsoid, n: int = 720) -> float:
    """Penetration depth of two ellipses: min over unit u of g(u) = h_a(u) + h_b(−u) − u·(c_b − c_a)
    (support functions h(u) = |S Rᵀ u| about the centres), on a grid of n angles refined by
    golden-section search between the neighbours of every local minimum of the grid."""
    dc = b.center - a.center

    def g(th: np.ndarray) -> np.ndarray:
        u = np.stack([np.cos(th), np.sin(th)], axis=-1)
        ha = np.linalg.norm((u @ a.rotation) * a.semi_axes, axis=-1)
        hb = np.linalg.norm((u @ b.rotation) * b.semi_axes, axis=-1)
        support: np.ndarray = ha + hb - u @ dc
        return support

    step = 2 * np.pi / n
    th = step * np.arange(n)
    v = g(th)
    loc = np.flatnonzero((v <= np.roll(v, 1)) & (v <= np.roll(v, -1)))
    lo, hi = th[loc] - step, th[loc] + step
    phi = 0.5 * (np.sqrt(5.0) - 1.0)
    for _ in range(40):  # bracket shrinks by 0.618⁴⁰ ≈ 4e-9 of a grid step
        m1, m2 = hi - phi * (hi - lo), lo + phi * (hi - lo)
        left = g(m1) <= g(m2)
        hi = np.where(left, m2, hi)
        lo = np.where(left, lo, m1)
    return float(min(v.min(), g(0.5 * (lo + hi)).min()))
