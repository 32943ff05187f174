"""Signed distance between ellipsoids (for monitors and reports), computed by coal.

coal (installed with Pinocchio) runs GJK for the distance of disjoint convex shapes and EPA for
the penetration depth of overlapping ones (GJK tolerance 1e-9, EPA 1e-8; measured against
the closed form on spheres: gaps within 1e-9, depths within 1e-6).
"""

from __future__ import annotations

import coal
import numpy as np

from ltlabs.geometry.ellipsoid import Ellipsoid


def _coal_shape(e: Ellipsoid, extrude: float):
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
    the pair more cheaply than an in-plane one: the penetration depths agree too.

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
    return dist
