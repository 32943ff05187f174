"""Exact separation and signed distance against coal (GJK/EPA, an independent algorithm).

2D pairs go to coal extruded along z with the same third semi-axis h: every z-slice of an
extruded ellipsoid is its ellipse shrunk about its centre, so the 3D pair is disjoint iff the
planar pair is, and the gaps agree. Nothing in coal uses the pencil or the cubic.
"""

import numpy as np
import pytest
from geometry_oracles import coal_distance, random_rotations, rot2

from ltlabs.geometry import (
    Ellipsoid,
    clearance,
    pair_barrier,
    pair_separated,
    pencil_separated,
    separated,
    sphere,
)


@pytest.mark.parametrize("d", [2, 3])
def test_separated_agrees_with_coal_on_random_pairs(pair_sets, d):
    *pose, dist = pair_sets[d]
    assert len(dist) >= 10_000
    sure = np.abs(dist) > 1e-6
    sep = pair_separated(*pose)
    assert np.array_equal(sep[sure], dist[sure] > 0)
    # Every family contributes both outcomes or is checked for its expected one.
    assert 0.2 < sep.mean() < 0.9
    # The pencil test (a second exact method) agrees in 2D too.
    assert np.array_equal(pencil_separated(*pose)[sure], dist[sure] > 0)


# The 3D paper barrier is only a sufficient condition: see test_geometry_barrier.py.
@pytest.mark.parametrize(("d", "kind"), [(2, "auto"), (2, "paper"), (2, "pencil"), (3, "auto")])
def test_sound_barriers_positive_exactly_on_separated_pairs(pair_sets, d, kind):
    *pose, dist = pair_sets[d]
    sure = np.abs(dist) > 1e-6
    v = pair_barrier(*pose, kind=kind).value
    assert np.all(v[sure & (dist > 0)] > 0)
    if kind == "paper":
        # As written, Δ > 0 also on four-point crossings and nested pairs (only sound along
        # continuous motion from a separated start).
        assert np.any(v[sure & (dist < 0)] > 0)
    else:
        assert np.all(v[sure & (dist < 0)] == 0)


def test_scalar_separated_and_the_three_shadow_example():
    a, b = sphere([0, 0, 0], 1.0), sphere([1.3, 1.3, 1.3], 1.0)
    assert separated(a, b)  # |c| = 2.25 > 2
    assert not separated(a, sphere([1.1, 1.1, 1.1], 1.0))  # |c| = 1.91 < 2
    assert separated(Ellipsoid([2, 0.5], rot2(0.0), [0, 0]), Ellipsoid([1, 1], np.eye(2), [0, 1.6]))
    assert not separated(
        Ellipsoid([2, 0.5], rot2(0.0), [0, 0]), Ellipsoid([1, 1], np.eye(2), [0, 1.4])
    )


@pytest.mark.parametrize("d", [2, 3])
def test_clearance_of_spheres_is_exact_both_signs(d):
    rng = np.random.default_rng(1)
    for _ in range(50):
        r1, r2 = rng.uniform(0.2, 2, 2)
        u = rng.normal(size=d)
        u /= np.linalg.norm(u)
        gap = rng.uniform(-0.5, 1.0) * min(r1, r2)
        c = rng.uniform(-3, 3, d)
        cl = clearance(sphere(c, r1), sphere(c + (r1 + r2 + gap) * u, r2))
        assert abs(cl - gap) < (1e-8 if gap > 0 else 1e-5)


def _boundary(e, th):
    return e.center + (np.stack([np.cos(th), np.sin(th)], -1) * e.semi_axes) @ e.rotation.T


def test_planar_clearance_matches_boundary_sampling():
    """Disjoint ellipses: the gap equals the minimum distance between boundary samples."""
    rng = np.random.default_rng(2)
    coarse = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    checked = 0
    while checked < 20:
        a = Ellipsoid(rng.uniform(0.3, 2, 2), rot2(rng.uniform(0, 6.3)), rng.uniform(-1, 1, 2))
        b = Ellipsoid(rng.uniform(0.3, 2, 2), rot2(rng.uniform(0, 6.3)), rng.uniform(-4, 4, 2))
        if not separated(a, b):
            continue
        pa, pb = _boundary(a, coarse), _boundary(b, coarse)
        dd = np.linalg.norm(pa[:, None] - pb[None], axis=-1)
        i, j = np.unravel_index(np.argmin(dd), dd.shape)
        step = coarse[1]
        fa = _boundary(a, coarse[i] + np.linspace(-2 * step, 2 * step, 2001))
        fb = _boundary(b, coarse[j] + np.linspace(-2 * step, 2 * step, 2001))
        brute = np.min(np.linalg.norm(fa[:, None] - fb[None], axis=-1))
        cl = clearance(a, b)
        assert cl <= brute + 1e-7
        assert brute - cl < 1e-6
        checked += 1


def test_planar_penetration_depth_of_circles_is_exact():
    # Extruded with h ≥ every in-plane semi-axis, the depth is the planar one (no tilt helps).
    for d_c in (0.1, 0.9, 1.7):
        cl = clearance(sphere([0.0, 0.0], 1.0), sphere([d_c, 0.0], 0.8))
        assert abs(cl - (d_c - 1.8)) < 1e-6


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize(("scale", "offset"), [(1e-3, 0.0), (1e3, 0.0), (1.0, 1e4), (1e-3, 1e2)])
def test_separation_and_barriers_survive_scale_and_distance_from_origin(
    pair_sets, d, scale, offset
):
    """A common similarity changes no coal sign; the exact test and the sound barriers must not
    change their verdict either (before the pairs were centred and scaled, 2D pairs of unit size
    10⁴ m from the origin were misclassified on 28 % of pairs)."""
    *pose, dist = (x[:3000] for x in pair_sets[d])
    ca, Ra, sa, cb, Rb, sb = pose
    o = np.full(d, offset)
    moved = (scale * ca + o, Ra, scale * sa, scale * cb + o, Rb, scale * sb)
    sure = np.abs(dist) > 1e-6
    with np.errstate(all="raise"):
        sep = pair_separated(*moved)
        B = pair_barrier(*moved)
    assert np.array_equal(sep[sure], dist[sure] > 0)
    assert np.array_equal((B.value > 0)[sure], dist[sure] > 0)
    assert all(np.all(np.isfinite(x)) for x in B)


@pytest.mark.parametrize("d", [2, 3])
def test_degenerate_pairs_identical_concentric_thin(d):
    """Identical and concentric ellipsoids, needles of aspect 10⁶ crossing or apart: verdicts
    against coal, finite barriers, zero on every overlapping pair for the sound kinds."""
    rng = np.random.default_rng(7)
    R = random_rotations(rng, 1, d)[0]
    thin = np.r_[1.0, np.full(d - 1, 1e-6)]
    cases = [
        (np.zeros(d), R, np.full(d, 0.5), np.zeros(d), R, np.full(d, 0.5)),  # identical
        (np.ones(d), R, 0.3 * np.arange(1, d + 1), np.ones(d), R, 0.3 * np.arange(1, d + 1)),
        (np.zeros(d), R, np.ones(d), np.zeros(d), np.eye(d), np.full(d, 0.3)),  # concentric
        (np.zeros(d), np.eye(d), thin, np.zeros(d), np.eye(d), np.roll(thin, 1)),  # crossing
        (np.zeros(d), R, thin, np.full(d, 3.0), np.eye(d), np.roll(thin, 1)),  # apart
        (np.zeros(d), R, np.full(d, 1e3), np.full(d, 2e3), R, np.full(d, 1e-3)),  # 10⁶ ratio
    ]
    for pose in cases:
        dist = coal_distance(*pose)
        with np.errstate(all="raise"):
            sep = pair_separated(*pose)[0]
            values = {k: pair_barrier(*pose, kind=k) for k in ("auto", "pencil")}
        assert sep == (dist > 0)
        for B in values.values():
            assert all(np.all(np.isfinite(x)) for x in B)
            assert (B.value[0] > 0) == (dist > 0)


def test_planar_penetration_depth_of_ellipses_matches_support_functions():
    """Overlapping ellipses: the depth is min over directions u of h_A(u) + h_B(−u) (support
    functions of the Minkowski difference, h(u) = c·u + |S Rᵀ u|), sampled densely; this checks
    the extrusion argument of `clearance` beyond circles."""
    rng = np.random.default_rng(8)
    th = np.linspace(0, 2 * np.pi, 200_000, endpoint=False)
    U = np.stack([np.cos(th), np.sin(th)], 1)
    checked = 0
    while checked < 15:
        a = Ellipsoid(rng.uniform(0.2, 2, 2), rot2(rng.uniform(0, 6.3)), rng.uniform(-1, 1, 2))
        b = Ellipsoid(rng.uniform(0.2, 2, 2), rot2(rng.uniform(0, 6.3)), rng.uniform(-1, 1, 2))
        if separated(a, b):
            continue
        ha = np.linalg.norm((U @ a.rotation) * a.semi_axes, axis=1)
        hb = np.linalg.norm((U @ b.rotation) * b.semi_axes, axis=1)
        g = ha + hb - U @ (b.center - a.center)
        k = np.argmin(g)
        depth = g[k]
        assert clearance(a, b) == pytest.approx(-depth, abs=2e-6)
        # coal's GJK (no EPA): moving b by depth ± 1e-5 along the best u just separates it.
        pose = (a.center, a.rotation, a.semi_axes)
        for t, sign in ((depth + 1e-5, 1), (depth - 1e-5, -1)):
            moved = (b.center + t * U[k], b.rotation, b.semi_axes)
            assert np.sign(coal_distance(*pose, *moved)) == sign
        checked += 1
