"""Quadrics, shadows and the cubic invariants, against brute force and numpy's det/roots."""

import numpy as np
import pytest
from geometry_oracles import random_rotations, rot2

from ltlabs.geometry import Ellipsoid, pair_barrier, sphere
from ltlabs.geometry.ellipsoid import (
    characteristic_cubic,
    delta,
    discriminant,
    normalize_conic,
    shadow,
    shadow_discriminant,
)


def _surface(e, n, rng):
    u = rng.normal(size=(n, e.dim))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return e.center + (u * e.semi_axes) @ e.rotation.T


def _form(E, p):
    z = np.concatenate([p, np.ones((len(p), 1))], 1)
    return np.einsum("pi,ij,pj->p", z, E, z)


@pytest.mark.parametrize("d", [2, 3])
def test_quadric_vanishes_on_the_surface_and_dual_is_its_inverse(d):
    rng = np.random.default_rng(0)
    e = Ellipsoid(rng.uniform(0.3, 2, d), random_rotations(rng, 1, d)[0], rng.normal(size=d))
    E = e.quadric()
    assert np.allclose(_form(E, _surface(e, 100, rng)), 0, atol=1e-12)
    assert _form(E, e.center[None])[0] == pytest.approx(-1.0)
    np.testing.assert_allclose(E @ e.dual(), np.eye(d + 1), atol=1e-12)
    assert e.contains(e.center) and not e.contains(e.center + 2.01 * e.semi_axes.max())


def test_invalid_ellipsoids_are_rejected():
    with pytest.raises(ValueError, match="positive"):
        Ellipsoid([1.0, -1.0], np.eye(2), [0, 0])
    with pytest.raises(ValueError, match="rotation"):
        Ellipsoid([1.0, 1.0], np.diag([1.0, -1.0]), [0, 0])
    with pytest.raises(ValueError, match="d in"):
        Ellipsoid([1.0, 1.0, 1.0], np.eye(2), [0, 0])


@pytest.mark.parametrize("plane", ["xy", "xz", "yz"])
def test_shadow_is_the_projection_not_the_slice(plane):
    rng = np.random.default_rng(1)
    e = Ellipsoid([2.0, 0.4, 1.0], random_rotations(rng, 1, 3)[0], [0.5, -1.0, 2.0])
    s = shadow(e, plane)
    idx = {"xy": [0, 1], "xz": [0, 2], "yz": [1, 2]}[plane]
    proj = _surface(e, 20000, rng)[:, idx]
    # Normalised quadratic form of the shadow on projected points: ≤ 1, and reaching 1.
    M = s.rotation @ np.diag(s.semi_axes**-2) @ s.rotation.T
    form = np.einsum("pi,ij,pj->p", proj - s.center, M, proj - s.center)
    assert form.max() <= 1 + 1e-9 and form.max() > 0.999
    # Dropping a row and a column of the quadric gives the slice, a strictly smaller conic.
    keep = [*idx, 3]
    E_slice = e.quadric()[np.ix_(keep, keep)]
    outside_slice = _form(E_slice, proj) > 0
    assert outside_slice.mean() > 0.05


def test_characteristic_cubic_and_discriminant_against_numpy():
    rng = np.random.default_rng(2)
    for _ in range(20):
        a = Ellipsoid(rng.uniform(0.3, 2, 2), rot2(rng.uniform(0, 6)), rng.normal(size=2))
        b = Ellipsoid(rng.uniform(0.3, 2, 2), rot2(rng.uniform(0, 6)), 2 * rng.normal(size=2))
        A, B = a.quadric(), b.quadric()
        lam = np.array([-2.0, -0.5, 0.5, 1.5])
        fit = np.polyfit(lam, [np.linalg.det(x * A - B) for x in lam], 3)
        c = np.array(characteristic_cubic(A, B))
        np.testing.assert_allclose(c, fit, rtol=1e-8, atol=1e-10 * np.abs(fit).max())
        r = np.roots(c)
        by_roots = c[0] ** 4 * np.prod([(r[i] - r[j]) ** 2 for i, j in ((0, 1), (0, 2), (1, 2))])
        assert discriminant(*c) == pytest.approx(by_roots.real, rel=1e-6, abs=1e-9)


def test_normalised_discriminant_is_affine_invariant():
    rng = np.random.default_rng(3)
    a = Ellipsoid([1.5, 0.3], rot2(0.4), [0.0, 0.0])
    b = Ellipsoid([0.7, 0.5], rot2(-1.1), [2.5, 1.0])
    M, t = rng.normal(size=(2, 2)) + 2 * np.eye(2), rng.normal(size=2)

    def moved(e):
        Q = M @ e.rotation @ np.diag(e.semi_axes**2) @ e.rotation.T @ M.T
        w, V = np.linalg.eigh(Q)
        V[:, 0] *= np.sign(np.linalg.det(V))
        return Ellipsoid(np.sqrt(w), V, M @ e.center + t)

    assert shadow_discriminant(moved(a), moved(b)) == pytest.approx(
        shadow_discriminant(a, b), rel=1e-8
    )
    assert np.abs(np.linalg.det(normalize_conic(a.quadric()))) == pytest.approx(1.0)


@pytest.mark.parametrize("d", [2, 3])
def test_paper_barrier_is_the_sum_of_delta_of_primal_shadow_discriminants(d):
    """The kernel works on dual sub-blocks; the paper writes primal shadow conics. With unit
    |det| both discriminants agree exactly (Δ_dual = Δ / (det A det B)⁴)."""
    rng = np.random.default_rng(4)
    planes = ["xy"] if d == 2 else ["xy", "xz", "yz"]
    positive = 0
    for _ in range(20):
        a = Ellipsoid(rng.uniform(0.3, 2, d), random_rotations(rng, 1, d)[0], rng.normal(size=d))
        b = Ellipsoid(
            rng.uniform(0.3, 2, d), random_rotations(rng, 1, d)[0], 3 * rng.normal(size=d)
        )
        want = sum(float(delta(shadow_discriminant(a, b, p))) for p in planes)
        got = pair_barrier(
            a.center, a.rotation, a.semi_axes, b.center, b.rotation, b.semi_axes, kind="paper"
        ).value[0]
        assert got == pytest.approx(want, rel=1e-7, abs=1e-300)
        positive += want > 0
    assert positive >= 5


def test_delta_and_sphere():
    np.testing.assert_array_equal(delta([-1.0, 0.0, 2.0]), [0.0, 0.0, 8.0])
    s = sphere([1.0, 2.0], 0.5)
    assert s.dim == 2 and np.array_equal(s.rotation, np.eye(2))
    assert s.contains([1.4, 2.0]) and not s.contains([1.6, 2.0])
