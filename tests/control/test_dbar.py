"""Sound pair activation (issue 7 item 4): a pair the controller skips has factor exactly 1.

The worst orientations are found here by a dense grid and a local optimiser over the relative
orientations (independent of the module's seeded sampler); coal is the contact oracle.
"""

import coal
import numpy as np
import pytest
from scipy.optimize import minimize

from ltlabs.control.dbar import (
    activation_bar,
    inter_activation,
    pair_log_factors,
    reach,
    self_activation,
)
from ltlabs.geometry import pair_barrier
from ltlabs.robots import build_robot
from ltlabs.spec.model import LinkSpec, RobotSpec

PAPER_LINK = (0.5, 0.1)
PAPER_BASE = (0.3, 0.3)
SPATIAL_LINKS = ((0.2, 0.06, 0.06), (0.25, 0.05, 0.05), (0.2, 0.04, 0.04))


def _rot2(th):
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def _rot3(v):
    """Rotation matrix of the rotation vector v (Rodrigues)."""
    th = np.linalg.norm(v)
    if th < 1e-15:
        return np.eye(3)
    k = v / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _pose(x, sa, sb, gap):
    """Pair pose from orientation parameters x: a at 0, b along +x at bounding-sphere ``gap``."""
    dim = len(sa)
    dist = max(sa) + max(sb) + gap
    if dim == 2:
        Ra, Rb = _rot2(x[0]), _rot2(x[1])
    else:
        Ra, Rb = _rot3(x[:3]), _rot3(x[3:])
    cb = np.zeros(dim)
    cb[0] = dist
    return np.zeros(dim), Ra, cb, Rb


def _log_factor(x, sa, sb, gap, bar, act):
    ca, Ra, cb, Rb = _pose(x, sa, sb, gap)
    B = pair_barrier(ca, Ra, np.asarray(sa), cb, Rb, np.asarray(sb))
    F = pair_log_factors(
        B, np.array([bar]), ca[None], cb[None], np.array([max(sa) + max(sb)]), np.array([act])
    )
    return float(F.ln[0]), float(B.value[0])


def _worst_delta(sa, sb, gap):
    """min over orientations of Δ at bounding-sphere ``gap``: dense grid, then Nelder–Mead."""
    dim = len(sa)
    rng = np.random.default_rng(0)
    if dim == 2:
        g = np.linspace(-np.pi, np.pi, 73)
        starts = np.array([(a, b) for a in g for b in g])
    else:
        starts = rng.normal(scale=1.5, size=(600, 6))
    poses = [_pose(x, sa, sb, gap) for x in starts]
    ca, Ra, cb, Rb = (np.array([p[k] for p in poses]) for k in range(4))
    vals = pair_barrier(ca, Ra, np.asarray(sa), cb, Rb, np.asarray(sb)).value
    best = []
    for k in np.argsort(vals)[:3]:
        r = minimize(
            lambda x: _log_factor(x, sa, sb, gap, 1.0, 1.0)[1],
            starts[k],
            method="Nelder-Mead",
            options={"xatol": 1e-8, "fatol": 1e-12, "maxiter": 1500},
        )
        best.append((r.fun, r.x))
    return min(best, key=lambda t: t[0])


CASES = [
    (PAPER_LINK, PAPER_LINK),
    (PAPER_BASE, PAPER_LINK),
    (SPATIAL_LINKS[0], SPATIAL_LINKS[2]),
    (SPATIAL_LINKS[1], SPATIAL_LINKS[2]),
]


@pytest.mark.parametrize(("sa", "sb"), CASES)
def test_skipped_pair_is_saturated_at_its_worst_orientation(sa, sb):
    act = 0.5
    bar = activation_bar(sa, sb, 0.0, act)
    delta_min, x_worst = _worst_delta(sa, sb, act)
    # The old rule (skip when the bounding spheres are ≥ activation apart, factor φ_a(Δ/Δ̄) with
    # Δ̄ the sampled minimum) is not sound: the worst orientation lies below the sampled Δ̄.
    assert delta_min < bar
    # The factor used now is exactly 1 from twice the activation gap on
    for gap in (2 * act, 2.02 * act, 4 * act, 20 * act):
        ln_f, _ = _log_factor(x_worst, sa, sb, gap, bar, act)
        assert ln_f == 0.0
    # ... while it acts just inside the activation distance (so the test is not vacuous)
    ln_f, _ = _log_factor(x_worst, sa, sb, 0.9 * act, bar, act)
    assert ln_f < 0.0


@pytest.mark.parametrize(("sa", "sb"), CASES)
def test_factor_vanishes_exactly_at_contact(sa, sb):
    """F > 0 iff coal finds the pair separated; F = φ_a(Δ/Δ̄) where the bounding spheres meet."""
    rng = np.random.default_rng(1)
    dim = len(sa)
    bar = activation_bar(sa, sb, 0.0, 0.5)
    seen = {True: 0, False: 0}
    for _ in range(300):
        x = rng.uniform(-np.pi, np.pi, 2 if dim == 2 else 6)
        gap = rng.uniform(-max(sa) - max(sb) + 0.02, 0.0)
        _, Ra, cb, Rb = _pose(x, sa, sb, gap)
        ln_f, delta = _log_factor(x, sa, sb, gap, bar, 0.5)
        s3a, s3b = (*sa, min(sa))[:3], (*sb, min(sb))[:3]
        Ta, Tb = coal.Transform3s(), coal.Transform3s()
        R3a, R3b = np.eye(3), np.eye(3)
        R3a[:dim, :dim], R3b[:dim, :dim] = Ra, Rb
        Ta.setRotation(R3a)
        Tb.setRotation(R3b)
        Tb.setTranslation(np.append(cb, [0.0] * (3 - dim)))
        res = coal.DistanceResult()
        ea, eb = coal.Ellipsoid(*s3a), coal.Ellipsoid(*s3b)
        dist = coal.distance(ea, Ta, eb, Tb, coal.DistanceRequest(), res)
        if abs(dist) < 1e-6:
            continue  # numerically tangent
        seen[dist > 0] += 1
        assert (ln_f > -np.inf) == (dist > 0), (x, gap, dist, ln_f)
        if dist > 0:
            u = min(delta / bar, 1.0)
            assert np.isclose(np.exp(ln_f), 1 - (1 - u) ** 3, rtol=1e-12, atol=1e-15)
    assert seen[True] > 20 and seen[False] > 20


def test_log_factor_gradients_match_finite_differences():
    """In the cutoff zone (activation < gap < 2 activation) both Δ and the gap move F."""
    rng = np.random.default_rng(2)
    for dim, (sa, sb) in ((2, CASES[0]), (3, CASES[2])):
        for _ in range(5):
            ca = rng.normal(size=dim)
            Ra = _rot2(rng.uniform(-3, 3)) if dim == 2 else _rot3(rng.normal(size=3))
            Rb = _rot2(rng.uniform(-3, 3)) if dim == 2 else _rot3(rng.normal(size=3))
            u = rng.normal(size=dim)
            cb = ca + u / np.linalg.norm(u) * (max(sa) + max(sb) + 0.75)
            sa_, sb_ = np.array(sa), np.array(sb)
            bar = 10.0 * float(pair_barrier(ca, Ra, sa_, cb, Rb, sb_).value[0])
            rs, act = np.array([max(sa) + max(sb)]), np.array([0.5])

            def lnF(ca, cb, Ra=Ra, Rb=Rb, sa_=sa_, sb_=sb_, bar=bar, rs=rs, act=act):
                B = pair_barrier(ca, Ra, sa_, cb, Rb, sb_)
                return pair_log_factors(B, np.array([bar]), ca[None], cb[None], rs, act)

            G = lnF(ca, cb)
            assert -np.inf < G.ln[0] < 0.0
            h = 1e-6
            for k in range(dim):
                e = np.zeros(dim)
                e[k] = h
                fd_a = (lnF(ca + e, cb).ln[0] - lnF(ca - e, cb).ln[0]) / (2 * h)
                fd_b = (lnF(ca, cb + e).ln[0] - lnF(ca, cb - e).ln[0]) / (2 * h)
                assert np.isclose(G.d_ca[0, k], fd_a, rtol=1e-5, atol=1e-7)
                assert np.isclose(G.d_cb[0, k], fd_b, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize(("model", "dim"), [("paper", 2), ("planar_arm", 2), ("spatial_arm", 3)])
def test_reach_bounds_every_link_bounding_sphere(model, dim):
    """Brute force over random joints: ‖c_m − p_B‖ + ρ_m ≤ R_m (what makes the sensing cap of
    the activation distance sound)."""
    robot = build_robot(RobotSpec(model=model), dim)
    R = reach(robot)
    rho = np.max(np.asarray(robot.link_semi_axes), axis=1)
    rng = np.random.default_rng(3)
    worst = np.zeros(len(R))
    for _ in range(2000):
        q = robot.q_from(rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi, robot.nq - 2))
        k = robot.kinematics(q)
        worst = np.maximum(worst, np.linalg.norm(k.centers - k.base, axis=1) + rho)
    assert np.all(worst <= R + 1e-12)


def test_activation_distances():
    assert inter_activation(0.5, 8.0, 1.4, 1.4) == 0.5
    assert inter_activation(0.5, 3.0, 1.4, 1.4) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="sensing radius 2 m is too small"):
        inter_activation(0.5, 2.0, 1.4, 1.4)
    assert self_activation(0.5, 0.2) == pytest.approx(0.05)
    assert self_activation(0.5, 3.0) == 0.5
    assert self_activation(0.5, -0.1) == 0.5
    # a planar arm's base and second link: 0.2 m apart in the stretched pose
    arm = build_robot(RobotSpec(model="planar_arm", links=(LinkSpec(0.5, 1.0, 0.05),) * 2), 2)
    c = arm.kinematics(np.zeros(arm.nq)).centers
    rho = np.max(np.asarray(arm.link_semi_axes), axis=1)
    assert np.linalg.norm(c[2] - c[0]) - rho[0] - rho[2] == pytest.approx(0.2)


def test_batched_activation_bars_equal_one_by_one():
    """activation_bars (batched pair_barrier calls, duplicates and already-known keys mixed in)
    gives activation_bar's value for link–link pairs in 2-D and 3-D and link–region pairs."""
    from ltlabs.control.dbar import activation_bar, activation_bars

    rng = np.random.default_rng(5)
    keys = [(tuple(rng.uniform(0.05, 0.4, 3)), tuple(rng.uniform(0.05, 0.4, 3)), 0.0, 0.5)]
    keys += [(tuple(rng.uniform(0.05, 0.4, 3)), None, 2.5, 0.4) for _ in range(3)]
    keys += [(tuple(rng.uniform(0.05, 0.4, 2)), tuple(rng.uniform(0.05, 0.4, 2)), 0.0, 0.3)]
    keys += [(tuple(rng.uniform(0.05, 0.4, 3)), tuple(rng.uniform(0.05, 0.4, 3)), 0.0, 0.2)] * 2
    keys += keys[:2]
    got = activation_bars(keys)
    want = [activation_bar(*k) for k in keys]
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert activation_bars(keys[:1]) == got[:1]
