"""The saturation constants Δ̄ of β_{i_m,j_l} and of the region terms (paper Section IV).

The paper asks for 0 < Δ̄_{i_m,j_l} ≤ Δ̃_{i_m,j_l}, the greatest lower bound of Δ_{i_m,j_l} over all
configurations with the link of j on the boundary of i's sensing disc. That is what makes β_i
decentralized: every term of an agent beyond the sensing radius is saturated (constant), so agent i
needs nothing from it, and β_i stays continuous when neighbours enter or leave.

The infimum has no closed form for a discriminant barrier, so it is estimated by sampling every
kinematically possible pose: with base i at the origin and base j at distance
D ∈ {1, 1.5, 2, 4}·d_con,
each link centre is drawn in the ball of radius d̄_B − (largest semi-axis) around its base (every
pose a link of the agent can take lies there), with a uniformly random orientation. The sampled
minimum is divided by ``SAFETY`` = 4. This is an estimate, not a proof; the run checks it: at
every sample the monitors evaluate every pair the controller skipped as saturated within 10 ×
``activation`` and report ``decentralization`` if one is below its Δ̄ (see
:mod:`ltlabs.sim.monitors`).

On top of that bound, Δ̄ may be chosen smaller (the paper allows any value in (0, Δ̃]): a factor then
acts only near contact. ``activation`` is the bounding-sphere clearance at which it starts to act:
Δ̄_act is the sampled minimum of the barrier over orientations with the two centres at distance
ρ_a + ρ_b + s·activation, s ∈ {1, 1.5, 2, 4, 10} (ρ the largest semi-axis).
Δ̄ = min(Δ̄_act, Δ̃ / SAFETY).
Pairs whose bounding spheres are ``activation`` or more apart are then saturated and the
controller does not evaluate them (the hot path evaluates only the pairs that are near).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ltlabs.geometry import pair_barrier

SAFETY = 4.0
N_SAMPLES = 256


def _random_rotations(rng, n, dim):
    if dim == 2:
        th = rng.uniform(-np.pi, np.pi, n)
        c, s = np.cos(th), np.sin(th)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    A = rng.normal(size=(n, 3, 3))
    Q, R = np.linalg.qr(A)
    Q = Q * np.sign(np.diagonal(R, axis1=1, axis2=2))[:, None, :]
    det = np.linalg.det(Q)
    Q[det < 0, :, 0] *= -1.0
    return Q


def _random_directions(rng, n, dim):
    v = rng.normal(size=(n, dim))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _in_ball(rng, n, dim, radius):
    r = radius * rng.uniform(0.0, 1.0, n) ** (1.0 / dim)
    return _random_directions(rng, n, dim) * r[:, None]


@lru_cache(maxsize=4096)
def activation_bar(sa: tuple, sb: tuple | None, rb: float, activation: float) -> float:
    """Δ̄_act for a link with semi-axes ``sa`` against a link ``sb`` or (``sb`` None) a region
    sphere of radius ``rb``: the sampled minimum of the barrier over orientations and directions
    with bounding-sphere clearance ``activation`` · {1, 1.5, 2, 4, 10}.

    Every pair whose bounding spheres are at least ``activation`` apart is therefore saturated
    (by this sampling): the controller skips such pairs without evaluating them.
    """
    dim = len(sa)
    rng = np.random.default_rng(12345)
    n = N_SAMPLES
    vals = []
    for scale in (1.0, 1.5, 2.0, 4.0, 10.0):
        sa_ = np.broadcast_to(np.asarray(sa, float), (n, dim))
        Ra = _random_rotations(rng, n, dim)
        if sb is None:
            sb_ = np.full((n, dim), float(rb))
            Rb = np.broadcast_to(np.eye(dim), (n, dim, dim))
            dist = max(sa) + rb + scale * activation
        else:
            sb_ = np.broadcast_to(np.asarray(sb, float), (n, dim))
            Rb = _random_rotations(rng, n, dim)
            dist = max(sa) + max(sb) + scale * activation
        ca = np.zeros((n, dim))
        cb = _random_directions(rng, n, dim) * dist
        vals.append(np.min(pair_barrier(ca, Ra, sa_, cb, Rb, sb_).value))
    return float(min(vals))


@lru_cache(maxsize=4096)
def sensing_bar(sa: tuple, sb: tuple, dbar_a: float, dbar_b: float, d_con: float) -> float:
    """Δ̃ / SAFETY: the sampled lower bound of the barrier between a link of agent i and a link of
    agent j whose bases are at distance ≥ ``d_con`` (see module docstring)."""
    dim = len(sa)
    rng = np.random.default_rng(54321)
    n = N_SAMPLES
    vals = []
    for scale in (1.0, 1.5, 2.0, 4.0):
        ca = _in_ball(rng, n, dim, max(dbar_a - max(sa), 0.0))
        cb = _in_ball(rng, n, dim, max(dbar_b - max(sb), 0.0))
        cb = cb + _random_directions(rng, n, dim) * (scale * d_con)
        v = pair_barrier(
            ca,
            _random_rotations(rng, n, dim),
            np.broadcast_to(np.asarray(sa, float), (n, dim)),
            cb,
            _random_rotations(rng, n, dim),
            np.broadcast_to(np.asarray(sb, float), (n, dim)),
        ).value
        vals.append(np.min(v))
    return float(min(vals)) / SAFETY
