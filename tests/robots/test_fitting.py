"""Ellipsoid fitting and the farthest-point solver against sampling oracles."""

from __future__ import annotations

import numpy as np
import pytest
from robot_oracles import inside, sphere_directions

from ltlabs.robots.fitting import enclosing_ellipsoid, farthest_distance


@pytest.mark.parametrize("dim", [2, 3])
def test_farthest_distance_matches_dense_sampling(dim):
    rng = np.random.default_rng(0)
    dirs = sphere_directions(200_000 if dim == 3 else 20_000, dim)
    for _ in range(30):
        s = rng.uniform(0.05, 1.0, dim)
        off = rng.normal(size=dim) * rng.choice([0.0, 0.1, 1.0, 3.0])
        sampled = np.linalg.norm(off + dirs * s, axis=1).max()
        exact = farthest_distance(off, s)
        assert exact >= sampled - 1e-12
        assert exact <= sampled + 2e-3 * (1 + exact)


def test_farthest_distance_hard_case_and_closed_forms():
    # Offset along the minor axis only (the "hard case"): on (cos t, 0.1 + 0.2 sin t),
    # |.|² = 1 - u² + (0.1 + 0.2 u)² with u = sin t, maximal at u = 0.04 / 1.92.
    u = 0.04 / 1.92
    expect = np.sqrt(1 - u * u + (0.1 + 0.2 * u) ** 2)
    assert farthest_distance([0.0, 0.1], [1.0, 0.2]) == pytest.approx(expect, rel=1e-12)
    # Paper link: joint 0.5 from the centre along the axis, semi-axes (0.5, 0.1): reach 1.
    assert farthest_distance([0.5, 0.0], [0.5, 0.1]) == 1.0
    assert farthest_distance([0, 0, 0], [0.3, 0.2, 0.1]) == pytest.approx(0.3)


def test_enclosing_ellipsoid_contains_points_and_balls_and_is_tight():
    rng = np.random.default_rng(1)
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    s = np.array([0.5, 0.2, 0.1])
    c = np.array([0.3, -0.1, 0.7])
    P = c + (sphere_directions(3000, 3) * s) @ R.T
    balls = [(c + R @ np.array([0.5, 0.0, 0.0]), 0.05)]
    c2, R2, s2 = enclosing_ellipsoid(P, balls)
    assert inside(P, c2, R2, s2).max() <= 1.0 + 1e-12
    ball_pts = balls[0][0] + 0.05 * sphere_directions(5000, 3)
    assert inside(ball_pts, c2, R2, s2).max() <= 1.0 + 1e-12
    # Without the ball, the fit of points on an ellipsoid is (nearly) that ellipsoid.
    _, _, s3 = enclosing_ellipsoid(P)
    assert np.prod(s3) <= np.prod(s) * 1.05
    np.testing.assert_allclose(np.sort(s3), np.sort(s), rtol=0.05)


def test_enclosing_ellipsoid_of_flat_points():
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])
    c, R, s = enclosing_ellipsoid(P)
    assert inside(P, c, R, s).max() <= 1.0 + 1e-12
    assert s.min() >= 1e-3
