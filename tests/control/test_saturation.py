"""φ_{i,a}, φ_{i,c}: strictly increasing, φ(0) = 0, saturated functions C² (paper Section IV)."""

import numpy as np
import pytest

from ltlabs.control.saturation import phi_a, phi_c


@pytest.mark.parametrize("fn", [phi_a, phi_c])
def test_increasing_zero_and_saturated(fn):
    u = np.linspace(0.0, 1.0, 2001)
    v, dv = fn(u)
    assert v[0] == 0.0
    assert np.all(np.diff(v) > 0.0)  # strictly increasing on [0, 1]
    assert np.all(dv[1:-1] > 0.0)
    w, dw = fn(np.array([1.0, 1.5, 10.0]))
    assert np.all(w == 1.0) and np.all(dw == 0.0)


@pytest.mark.parametrize("fn", [phi_a, phi_c])
def test_derivative_matches_finite_differences(fn):
    u = np.linspace(0.01, 1.5, 300)
    h = 1e-6
    fd = (fn(u + h)[0] - fn(u - h)[0]) / (2 * h)
    assert np.allclose(fn(u)[1], fd, atol=1e-6)


@pytest.mark.parametrize(("fn", "point"), [(phi_a, 1.0), (phi_c, 1.0), (phi_c, 0.0)])
def test_c2_at_switching_points(fn, point):
    # One-sided second differences on both sides of the switching point agree (both → 0).
    for h in (1e-3, 1e-4):
        left = (fn(point - 2 * h)[0] - 2 * fn(point - h)[0] + fn(point)[0]) / h**2
        right = (fn(point + 2 * h)[0] - 2 * fn(point + h)[0] + fn(point)[0]) / h**2
        assert abs(left - right) < 100 * h
