"""Barriers: analytic gradients vs central finite differences, tangency, the 3D soundness gap."""

import numpy as np
import pytest
from geometry_oracles import (
    coal_distance,
    expm_so3,
    random_pairs,
    random_rotations,
    rot2,
    tangent_offset,
)

from ltlabs.geometry import Ellipsoid, barrier, pair_barrier, region_barrier, sphere


def _turn(R, w):
    """R ← exp([w]×) R (world-frame rotation about the ellipsoid's centre)."""
    return (rot2(w[0]) if R.shape == (2, 2) else expm_so3(w)) @ R


def _fd_gradient(f, ca, Ra, cb, Rb, h=1e-6):
    d = len(ca)
    w = 1 if d == 2 else 3
    g = []
    for k in range(d):
        e = np.eye(d)[k] * h
        g.append((f(ca + e, Ra, cb, Rb) - f(ca - e, Ra, cb, Rb)) / (2 * h))
    for k in range(w):
        e = np.eye(w)[k] * h
        g.append((f(ca, _turn(Ra, e), cb, Rb) - f(ca, _turn(Ra, -e), cb, Rb)) / (2 * h))
    for k in range(d):
        e = np.eye(d)[k] * h
        g.append((f(ca, Ra, cb + e, Rb) - f(ca, Ra, cb - e, Rb)) / (2 * h))
    for k in range(w):
        e = np.eye(w)[k] * h
        g.append((f(ca, Ra, cb, _turn(Rb, e)) - f(ca, Ra, cb, _turn(Rb, -e))) / (2 * h))
    return np.array(g)


@pytest.mark.parametrize(
    ("d", "kind", "family"),
    [
        (2, "paper", "uniform"),
        (2, "pencil", "uniform"),
        (2, "auto", "uniform"),
        (3, "paper", "uniform"),
        (3, "pencil", "uniform"),
        # Within 1e-5…1e-3 of tangency: the pencil barrier stays smooth there.
        (2, "pencil", "near"),
        (3, "pencil", "near"),
    ],
)
def test_gradients_match_central_differences(d, kind, family):
    rng = np.random.default_rng(10 + d)
    ca, Ra, sa, cb, Rb, sb = random_pairs(rng, 200 if family == "uniform" else 40, d, family)
    B = pair_barrier(ca, Ra, sa, cb, Rb, sb, kind=kind)
    idx = np.nonzero(B.value > 0)[0][:12]
    assert len(idx) == 12
    for i in idx:

        def f(ca_, Ra_, cb_, Rb_, i=i):
            return pair_barrier(ca_, Ra_, sa[i], cb_, Rb_, sb[i], kind=kind).value[0]

        fd = _fd_gradient(f, ca[i], Ra[i], cb[i], Rb[i])
        an = np.concatenate([B.d_ca[i], B.d_wa[i], B.d_cb[i], B.d_wb[i]])
        assert np.max(np.abs(fd - an)) <= 1e-5 * np.max(np.abs(an))


@pytest.mark.parametrize("d", [2, 3])
def test_region_barrier_gradient_and_value(d):
    rng = np.random.default_rng(3)
    P = 8
    ca = rng.uniform(-1, 1, (P, d))
    Ra = random_rotations(rng, P, d)
    sa = rng.uniform(0.2, 0.8, (P, d))
    centers = rng.uniform(2.5, 4, (P, d))
    radii = rng.uniform(0.5, 1.5, P)
    B = region_barrier(ca, Ra, sa, centers, radii)
    assert np.all(B.value > 0) and np.all(B.d_wb == 0)
    for i in range(P):
        # Same value as the general pair with an identity-rotation sphere.
        s = sphere(centers[i], radii[i])
        assert B.value[i] == pytest.approx(barrier(Ellipsoid(sa[i], Ra[i], ca[i]), s), rel=1e-12)

        def f(ca_, Ra_, cb_, Rb_, i=i):
            return region_barrier(ca_, Ra_, sa[i], centers[i], radii[i]).value[0]

        fd = _fd_gradient(f, ca[i], Ra[i], centers[i], np.eye(d))
        w = 1 if d == 2 else 3
        an = np.concatenate([B.d_ca[i], B.d_wa[i]])
        assert np.max(np.abs(fd[: d + w] - an)) <= 1e-5 * np.max(np.abs(an))


@pytest.mark.parametrize(("d", "kind"), [(2, "paper"), (2, "pencil"), (3, "pencil")])
def test_barrier_tends_to_zero_monotonically_at_tangency(d, kind):
    rng = np.random.default_rng(20 + d)
    ca, Ra, sa, _, Rb, sb = random_pairs(rng, 6, d, "uniform")
    for i in range(6):
        u = rng.normal(size=d)
        u /= np.linalg.norm(u)
        t_star = tangent_offset(ca[i], Ra[i], sa[i], Rb[i], sb[i], u)
        eps = np.logspace(-1, -5, 9)
        cb = ca[i] + (t_star * (1 + eps))[:, None] * u
        v = pair_barrier(ca[i], Ra[i], sa[i], cb, Rb[i], sb[i], kind=kind).value
        assert np.all(v > 0)
        assert np.all(np.diff(v) < 0)
        # Linear (pencil) or cubic (δ of a linearly vanishing Δ) decay over four decades.
        assert v[-1] < (2e-4 if kind == "pencil" else 1e-9) * v[0]
        inside = ca[i] + t_star * (1 - 1e-4) * u
        v_in = pair_barrier(ca[i], Ra[i], sa[i], inside, Rb[i], sb[i], kind=kind).value[0]
        assert coal_distance(ca[i], Ra[i], sa[i], inside, Rb[i], sb[i]) < 0
        if kind == "pencil":
            assert v_in == 0


def test_paper_barrier_is_not_sound_in_3d_and_the_pencil_is():
    """Crossed needles lowered into each other: their xy shadows cross in four points all along,
    so Δ^xy > 0 and the paper's Σ_s δ(Δ^s) stays positive through the collision."""
    sa, sb = np.array([3.0, 0.3, 0.3]), np.array([0.3, 3.0, 0.3])
    zs = np.linspace(1.0, 0.3, 71)  # a continuous motion from separated to colliding
    ca = np.zeros(3)
    cb = np.stack([np.zeros_like(zs), np.zeros_like(zs), zs], 1)
    dist = np.array([coal_distance(ca, np.eye(3), sa, c, np.eye(3), sb) for c in cb])
    assert dist[0] > 0 and dist[-1] < 0
    paper = pair_barrier(ca, np.eye(3), sa, cb, np.eye(3), sb, kind="paper").value
    pencil = pair_barrier(ca, np.eye(3), sa, cb, np.eye(3), sb, kind="pencil").value
    assert np.all(paper > 0)  # never warns, collides anyway
    sure = np.abs(dist) > 1e-6  # z = 0.6 is the tangent configuration itself
    assert np.all((pencil > 0)[sure] == (dist > 0)[sure])
    # The pencil barrier reaches 0 exactly when the motion first touches (coal: z = 0.6).
    first_zero = zs[np.argmax(pencil == 0)]
    assert 0.59 <= first_zero <= 0.6


def test_paper_barrier_misses_disjoint_spheres_with_overlapping_shadows():
    a, b = sphere([0, 0, 0], 1.0), sphere([1.3, 1.3, 1.3], 1.0)
    assert coal_distance(a.center, a.rotation, a.semi_axes, b.center, b.rotation, b.semi_axes) > 0
    assert barrier(a, b, kind="paper") == 0.0  # all three shadows overlap
    assert barrier(a, b, kind="pencil") > 0
    assert barrier(a, b) == barrier(a, b, kind="pencil")  # auto is the pencil in 3D


@pytest.mark.parametrize("d", [2, 3])
def test_pencil_is_symmetric_and_invariant_under_common_similarity(d):
    rng = np.random.default_rng(5)
    ca, Ra, sa, cb, Rb, sb = random_pairs(rng, 300, d, "uniform")
    v = pair_barrier(ca, Ra, sa, cb, Rb, sb, kind="pencil").value
    v_swapped = pair_barrier(cb, Rb, sb, ca, Ra, sa, kind="pencil").value
    G = random_rotations(rng, 1, d)[0]
    t, k = rng.normal(size=d), 2.7
    v_moved = pair_barrier(
        k * ca @ G.T + t, G @ Ra, k * sa, k * cb @ G.T + t, G @ Rb, k * sb, kind="pencil"
    ).value
    assert np.sum(v > 0) > 100
    np.testing.assert_allclose(v_swapped, v, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(v_moved, v, rtol=1e-8, atol=1e-12)


def test_kind_is_checked_and_single_pairs_broadcast():
    with pytest.raises(ValueError, match="kind"):
        pair_barrier(
            np.zeros(2), np.eye(2), np.ones(2), np.ones(2) * 3, np.eye(2), np.ones(2), kind="x"
        )
    out = pair_barrier(
        np.zeros(3), np.eye(3), np.ones(3), [[3.0, 0, 0], [0, 4.0, 0]], np.eye(3), 1.0 * np.ones(3)
    )
    assert out.value.shape == (2,) and out.d_wa.shape == (2, 3)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("kind", ["auto", "paper", "pencil"])
def test_no_nan_or_inf_reaches_the_caller_at_extreme_ratios(d, kind):
    # Spheres of radius 1e-7 at distance/size ratios 10⁷ and 10¹⁴. δ(Δ) ~ ratio²⁴: the paper
    # kind is representable up to ~10⁸ (6e195 at 10⁸); beyond, it must still return numbers.
    for dist, positive in ((1.0, True), (1e7, kind == "pencil" or (d == 3 and kind == "auto"))):
        B = pair_barrier(
            np.zeros(d), np.eye(d), np.full(d, 1e-7), np.full(d, dist), np.eye(d),
            np.full(d, 1e-7), kind=kind,
        )  # fmt: skip
        assert all(np.all(np.isfinite(x)) for x in B)
        assert (B.value[0] > 0) or not positive


@pytest.mark.parametrize(("d", "kind"), [(2, "auto"), (2, "paper"), (3, "pencil"), (3, "paper")])
def test_gradients_far_from_the_origin(d, kind):
    """Pairs 10³ m out at 0.1 scale: the centring/scaling of the paper kind must carry into d_c."""
    rng = np.random.default_rng(40 + d)
    ca, Ra, sa, cb, Rb, sb = random_pairs(rng, 200, d, "uniform")
    o = np.full(d, 1e3)
    ca, sa, cb, sb = 0.1 * ca + o, 0.1 * sa, 0.1 * cb + o, 0.1 * sb
    B = pair_barrier(ca, Ra, sa, cb, Rb, sb, kind=kind)
    idx = np.nonzero(B.value > 0)[0][:6]
    assert len(idx) == 6
    for i in idx:

        def f(ca_, Ra_, cb_, Rb_, i=i):
            return pair_barrier(ca_, Ra_, sa[i], cb_, Rb_, sb[i], kind=kind).value[0]

        fd = _fd_gradient(f, ca[i], Ra[i], cb[i], Rb[i], h=1e-7)
        an = np.concatenate([B.d_ca[i], B.d_wa[i], B.d_cb[i], B.d_wb[i]])
        assert np.max(np.abs(fd - an)) <= 1e-5 * np.max(np.abs(an))
