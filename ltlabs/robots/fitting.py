"""Ellipsoids fitted to point sets, and the farthest point of an ellipsoid from a given point.

An ellipsoid here is ``(center (3,), rotation (3,3), semi_axes (3,))``: the set of
``center + rotation @ diag(semi_axes) @ u`` with ``|u| <= 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

# Smallest semi-axis given to a fitted ellipsoid: flat geometry (a single face, a thin plate)
# still gets a volume, so that its quadric is invertible.
MIN_SEMI_AXIS = 1e-3


def farthest_distance(offset: Any, semi_axes: Any) -> float:
    """max over the ellipsoid of the distance to a point, exactly.

    Parameters
    ----------
    offset : (d,) array
        Centre of the ellipsoid minus the point, in the ellipsoid's principal frame.
    semi_axes : (d,) array

    Returns
    -------
    float
        ``max_{|u|<=1} |offset + diag(semi_axes) u|``. The maximum of a convex quadratic over the
        unit ball lies on the sphere; its Lagrange condition is the secular equation
        ``sum_i b_i^2 / (mu - a_i)^2 = 1`` with ``a = s^2``, ``b = s * offset`` and
        ``mu >= max a`` (trust-region theory), solved here by bisection to machine precision.
    """
    d = np.asarray(offset, dtype=float)
    s = np.asarray(semi_axes, dtype=float)
    scale = max(float(np.linalg.norm(d)), float(s.max()))
    if scale == 0.0:
        return 0.0
    d, s = d / scale, s / scale
    a = s * s
    b = s * d
    a_max = a.max()
    top = a >= a_max * (1.0 - 1e-12)
    rest = ~top
    if np.linalg.norm(b[top]) <= 1e-13:
        # Hard case: no offset along the longest axes; if the rest of the secular sum stays
        # below one at mu = a_max, u fills up along a longest axis.
        u = np.zeros_like(d)
        u[rest] = b[rest] / (a_max - a[rest])
        nrm2 = float(u @ u)
        if nrm2 <= 1.0:
            u[np.flatnonzero(top)[0]] = np.sqrt(1.0 - nrm2)
            return scale * float(np.linalg.norm(d + s * u))
    lo, hi = a_max, a_max + float(np.linalg.norm(b)) + 1e-12
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if np.sum((b / (mid - a)) ** 2) > 1.0:
            lo = mid
        else:
            hi = mid
    u = b / (hi - a)
    u /= np.linalg.norm(u)
    return scale * float(np.linalg.norm(d + s * u))


def _principal(A_shape: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and semi-axes of {x : x^T A x <= 1}, longest axis first, det(R) = +1."""
    w, V = np.linalg.eigh(A_shape)
    semi = 1.0 / np.sqrt(np.maximum(w, 1e-300))
    order = np.argsort(-semi)
    semi, V = semi[order], V[:, order]
    if np.linalg.det(V) < 0:
        V[:, -1] *= -1.0
    return V, semi


def _khachiyan(
    P: np.ndarray, eps: float = 1e-2, max_iter: int = 20000
) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-volume enclosing ellipsoid of the rows of P (Khachiyan's algorithm).

    Stops when max_i M_i <= (d + 1)(1 + eps), the duality gap criterion, so the volume is within
    a factor (1 + eps)^((d+1)/2) of the minimum. Returns centre c and shape A with
    (p - c)^T A (p - c) <= 1 approximately (callers rescale to exact enclosure).
    """
    n, d = P.shape
    Q = np.vstack([P.T, np.ones(n)])
    u = np.full(n, 1.0 / n)
    for _ in range(max_iter):
        X = (Q * u) @ Q.T
        M = np.einsum("ij,ji->i", Q.T, np.linalg.solve(X, Q))
        j = int(np.argmax(M))
        if M[j] <= (d + 1.0) * (1.0 + eps):
            break
        step = (M[j] - d - 1.0) / ((d + 1.0) * (M[j] - 1.0))
        u *= 1.0 - step
        u[j] += step
    c = P.T @ u
    cov = (P.T * u) @ P - np.outer(c, c)
    return c, np.linalg.inv(cov) / d


def _box_ellipsoid(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PCA box ellipsoid: axes of the point covariance, semi-axes sqrt(d) x box half-extents."""
    d = P.shape[1]
    mean = P.mean(axis=0)
    _, _, Vt = np.linalg.svd(P - mean, full_matrices=True)
    R = Vt.T
    if np.linalg.det(R) < 0:
        R[:, -1] *= -1.0
    proj = (P - mean) @ R
    lo, hi = proj.min(axis=0), proj.max(axis=0)
    center = mean + R @ (0.5 * (lo + hi))
    half = np.maximum(0.5 * (hi - lo), MIN_SEMI_AXIS)
    A = R @ np.diag(1.0 / (d * half**2)) @ R.T
    return center, A


def enclosing_ellipsoid(
    points: Any, balls: Sequence[tuple[Any, float]] = ()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An ellipsoid that contains every point and every ball given.

    Parameters
    ----------
    points : (N, 3) array
        Mesh vertices, box corners, vertices of polygons circumscribing cylinder rims.
    balls : sequence of (center (3,), radius)
        Spheres that must be enclosed exactly (sphere collision primitives).

    Returns
    -------
    center, rotation, semi_axes
        Minimum-volume ellipsoid of the convex hull (Khachiyan) when the hull is full-dimensional,
        otherwise a PCA box ellipsoid; semi-axes floored at ``MIN_SEMI_AXIS``; then scaled up by the
        smallest factor that puts every point and every ball inside (exact check).
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    ball_pts = [c + r * e for c, r in balls for e in np.vstack([np.eye(3), -np.eye(3)])]
    allp = np.vstack([P, *ball_pts]) if ball_pts else P
    if len(allp) == 0:
        raise ValueError("no points to enclose")
    from scipy.spatial import ConvexHull, QhullError  # lazily: 0.3 s of start-up

    try:
        hull = ConvexHull(allp)
        H = allp[hull.vertices]
        center, A = _khachiyan(H)
        if not np.all(np.isfinite(A)):
            raise np.linalg.LinAlgError
    except (QhullError, np.linalg.LinAlgError, ValueError):
        center, A = _box_ellipsoid(allp)
    R, semi = _principal(A)
    semi = np.maximum(semi, MIN_SEMI_AXIS)
    # Exact scale: every point and every ball inside (1e-9 margin against round-off).
    scale = 1.0
    if len(P):
        loc = (P - center) @ R / semi
        scale = max(scale, float(np.sqrt(np.max(np.sum(loc * loc, axis=1)))))
    for c, r in balls:
        # max over the ball of |S^-1 R^T (x - center)|: a farthest-point problem.
        off = (R.T @ (np.asarray(c) - center)) / semi
        scale = max(scale, farthest_distance(off, r / semi))
    return center, R, semi * scale * (1.0 + 1e-9)


def circumscribed_polygon(center: Any, axis: Any, radius: float, n: int = 16) -> np.ndarray:
    """Vertices of a regular n-gon whose inscribed circle is the circle (center, axis, radius)."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    t = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, t)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    ang = 2.0 * np.pi * np.arange(n) / n
    rc = radius / np.cos(np.pi / n)
    out: np.ndarray = np.asarray(center) + rc * (
        np.outer(np.cos(ang), e1) + np.outer(np.sin(ang), e2)
    )
    return out
