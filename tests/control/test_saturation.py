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


@pytest.mark.parametrize("m", [3, 8, 16])
def test_connectivity_saturation(m):
    """phi_conn: 0 at u = 0 with slope m (linear, like phi_a at contact), strictly increasing,
    saturated at u = 1 with slope and curvature 0 there (C² at η = d_con²), slope = central
    differences."""
    from ltlabs.control.saturation import phi_conn

    u = np.linspace(0.0, 1.0, 2001)
    v, dv = phi_conn(u, m)
    assert v[0] == 0.0 and dv[0] == m
    # strictly increasing (on [0, 0.5]: beyond, 1 − (1 − u)^m rounds to 1 for large m)
    assert np.all(np.diff(v[:1001]) > 0.0) and np.all(dv[:-1] > 0.0)
    w, dw = phi_conn(np.array([1.0, 1.5, 10.0]), m)
    assert np.all(w == 1.0) and np.all(dw == 0.0)
    assert np.all(phi_conn(np.array([-1.0, -1e-9]), m)[0] == 0.0)
    x = np.linspace(0.01, 0.99, 200)
    h = 1e-6
    fd = (phi_conn(x + h, m)[0] - phi_conn(x - h, m)[0]) / (2 * h)
    assert np.allclose(phi_conn(x, m)[1], fd, atol=1e-6 * m)
    h = 1e-4  # second differences just below the saturation vanish like (1 − u)^(m − 2)
    below = (
        phi_conn(1 - h, m)[0] - 2 * phi_conn(1 - 2 * h, m)[0] + phi_conn(1 - 3 * h, m)[0]
    ) / h**2
    assert abs(float(below)) < 1e-2


@pytest.mark.parametrize("d_con", [5.0, 8.0, 12.0, 16.0])
def test_connectivity_factor_acts_only_near_the_sensing_radius(d_con):
    """With m = connectivity_degree(d_con, 0.5): the factor is ≥ 0.85 from 1 m inside d_con on
    (the quintic it replaced: 0.01–0.15 there) and ≈ 1/δ in log-slope near d_con."""
    from ltlabs.control.saturation import connectivity_degree, phi_conn

    m = connectivity_degree(d_con, 0.5)
    d = np.linspace(0.0, d_con - 1.0, 50)
    v, _ = phi_conn(1.0 - d**2 / d_con**2, m)
    assert np.all(v >= 0.85)
    delta = 0.01
    u = 1.0 - (d_con - delta) ** 2 / d_con**2
    f, fp = phi_conn(u, m)
    log_slope = float(fp / f) * 2.0 * (d_con - delta) / d_con**2  # d ln φ / dδ
    assert log_slope == pytest.approx(1.0 / delta, rel=0.1)
    assert phi_c(u)[0] < 1e-3 * f  # the quintic: ≈ 10u³
