"""Oracles for the geometry tests: seeded random pairs and coal's signed distance (GJK/EPA)."""

from __future__ import annotations

import coal
import numpy as np


def rot2(theta):
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c, -s, s, c], axis=-1).reshape(*theta.shape, 2, 2)


def expm_so3(w):
    """Rodrigues: exp([w]×) for (3,) w."""
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if th < 1e-300:
        return np.eye(3) + K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


def random_rotations(rng, n, d):
    if d == 2:
        return rot2(rng.uniform(0, 2 * np.pi, n))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(n, 3, 3)  # fmt: skip


def coal_distance(ca, Ra, sa, cb, Rb, sb):
    """Signed distance by coal (GJK/EPA); planar ellipses extruded along z (same third axis h)."""
    d = len(ca)
    if d == 2:
        h = float(max(sa.max(), sb.max()))
        out = []
        for c, R, s in ((ca, Ra, sa), (cb, Rb, sb)):
            R3 = np.eye(3)
            R3[:2, :2] = R
            out.append((coal.Ellipsoid(s[0], s[1], h), coal.Transform3s(R3, np.append(c, 0.0))))
    else:
        out = [
            (coal.Ellipsoid(*s), coal.Transform3s(R, c)) for c, R, s in ((ca, Ra, sa), (cb, Rb, sb))
        ]
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-10
    return coal.distance(out[0][0], out[0][1], out[1][0], out[1][1], req, coal.DistanceResult())


def tangent_offset(ca, Ra, sa, Rb, sb, u):
    """t* with coal distance 0 for b centred at ca + t u (bisection on coal alone)."""
    lo, hi = 0.0, 2.0 * (sa.max() + sb.max()) + 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if coal_distance(ca, Ra, sa, ca + mid * u, Rb, sb) > 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def random_pairs(rng, n, d, family):
    """n pairs (ca, Ra, sa, cb, Rb, sb) of one family.

    uniform: axes 0.2–2, centres in a box; elongated: one axis 5–10× the others;
    round: spheres; nested: b well inside a; near: b displaced to within ±1e-3 of tangency.
    """
    Ra, Rb = random_rotations(rng, n, d), random_rotations(rng, n, d)
    if family == "round":
        sa = np.repeat(rng.uniform(0.3, 2, (n, 1)), d, 1)
        sb = np.repeat(rng.uniform(0.3, 2, (n, 1)), d, 1)
    else:
        sa, sb = rng.uniform(0.2, 2, (n, d)), rng.uniform(0.2, 2, (n, d))
    if family in ("elongated", "near"):
        sa[:, 0] *= rng.uniform(5, 10, n) if family == "elongated" else rng.uniform(1, 5, n)
        sb[:, -1] *= rng.uniform(5, 10, n) if family == "elongated" else rng.uniform(1, 5, n)
    ca = rng.uniform(-1, 1, (n, d))
    spread = {"uniform": 3.0, "elongated": 8.0, "round": 3.0}.get(family, 0.0)
    cb = ca + rng.uniform(-spread, spread, (n, d))
    if family == "nested":
        sa = rng.uniform(1.0, 3.0, (n, d))
        sb = rng.uniform(0.05, 0.25, (n, d)) * sa.min(1, keepdims=True)
        cb = ca + rng.uniform(-0.3, 0.3, (n, d)) * sa.min(1, keepdims=True)
    if family == "near":
        u = rng.normal(size=(n, d))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        eps = rng.choice([-1, 1], n) * 10 ** rng.uniform(-5, -3, n)
        for i in range(n):
            t = tangent_offset(ca[i], Ra[i], sa[i], Rb[i], sb[i], u[i])
            cb[i] = ca[i] + (t + eps[i]) * u[i]
    return ca, Ra, sa, cb, Rb, sb
