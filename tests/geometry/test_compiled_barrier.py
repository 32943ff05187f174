"""The compiled barrier rows (``ltlabs.geometry.compiled``) against the numpy reference
``pair_barrier(kind="auto")`` on ≥ 5,000 seeded pairs per dimension, their gradients against
central differences, the degenerate cases, and that ``import ltlabs`` does not import numba."""

from __future__ import annotations

import subprocess
import sys
import warnings
from fractions import Fraction

import numpy as np
import pytest
from geometry_oracles import expm_so3, random_pairs, random_rotations, rot2

from ltlabs.geometry import compiled, pair_barrier


def _unit(rng, n, d):
    u = rng.normal(size=(n, d))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def _families(rng, d):
    """{family: pose} covering every regime the controller meets (≥ 5,000 pairs in all)."""
    out = {}
    for fam, n in (("uniform", 1000), ("elongated", 800), ("round", 400), ("nested", 400)):
        out[fam] = random_pairs(rng, n, d, fam)
    # Within ±1e-5…1e-3 of coal-located tangency, both sides of contact.
    out["near"] = random_pairs(rng, 300, d, "near")

    def shapes(n):
        return (
            rng.uniform(-10, 10, (n, d)),
            random_rotations(rng, n, d),
            rng.uniform(0.05, 1, (n, d)),
            random_rotations(rng, n, d),
            rng.uniform(0.05, 1, (n, d)),
        )

    ca, Ra, sa, Rb, sb = shapes(500)
    out["far"] = (ca, Ra, sa, ca + _unit(rng, 500, d) * rng.uniform(5, 60, (500, 1)), Rb, sb)
    ca, Ra, sa, Rb, sb = shapes(600)
    sa[:, 0] *= 10 ** rng.uniform(1, 3, 600)  # aspect up to 1,000
    sb[:, -1] *= 10 ** rng.uniform(1, 3, 600)
    gap = rng.uniform(0, 3, (600, 1)) * sa.max(1, keepdims=True)
    out["needles"] = (ca, Ra, sa, ca + _unit(rng, 600, d) * gap, Rb, sb)
    # Region spheres as the controller passes them: the b side with R = I, semi-axes r.
    ca, Ra, sa, _, _ = shapes(700)
    r = rng.uniform(1, 5, (700, 1))
    cb = ca + _unit(rng, 700, d) * (r + rng.uniform(-1, 3, (700, 1)))
    out["region"] = (ca, Ra, sa, cb, np.broadcast_to(np.eye(d), (700, d, d)), np.repeat(r, d, 1))
    # Equal circles / spheres: coincident, overlapping, near touching, apart.
    ca, Ra, _, Rb, _ = shapes(600)
    r = rng.uniform(0.2, 2, (600, 1))
    k = rng.choice([0.0, 1.0, 2.0, 2.5], (600, 1)) * rng.uniform(0.95, 1.05, (600, 1))
    out["equal"] = (
        ca,
        Ra,
        np.repeat(r, d, 1),
        ca + _unit(rng, 600, d) * r * k,
        Rb,
        np.repeat(r, d, 1),
    )
    # Overlapping at every depth.
    ca, Ra, sa, Rb, sb = shapes(400)
    out["overlapping"] = (ca, Ra, sa, ca + rng.uniform(-0.5, 0.5, (400, d)) * sa, Rb, sb)
    return {k: tuple(np.ascontiguousarray(x, dtype=float) for x in v) for k, v in out.items()}


@pytest.fixture(scope="module", params=[2, 3], ids=["2d", "3d"])
def pose_sets(request):
    d = request.param
    return d, _families(np.random.default_rng(7100 + d), d)


def test_compiled_rows_agree_with_numpy_on_every_family(pose_sets):
    d, families = pose_sets
    assert sum(len(p[0]) for p in families.values()) >= 5000
    for fam, pose in families.items():
        P = len(pose[0])
        ref = pair_barrier(*pose)
        got = compiled.pair_barriers(*pose)
        assert got[0].shape == (P,) and got[2].shape == (P, 1 if d == 2 else 3)
        # Same verdict (0 exactly where numpy says not separated), then the same value.
        assert np.array_equal(got[0] > 0, ref.value > 0), fam
        assert np.allclose(got[0], ref.value, rtol=1e-9, atol=0), fam
        # Gradients: relative to the pair's largest component; a pair of aspect κ is
        # conditioned like κ² (measured differences ≤ 4e-14 κ² of the largest component).
        scale = np.max(np.abs(np.concatenate([g.reshape(P, -1) for g in ref[1:]], 1)), 1)
        aspect = np.maximum(pose[2].max(1) / pose[2].min(1), pose[5].max(1) / pose[5].min(1))
        atol = (1e-9 * scale * (1 + (aspect / 100) ** 2))[:, None]
        for name, g, r in zip(("d_ca", "d_wa", "d_cb", "d_wb"), got[1:], ref[1:], strict=True):
            assert np.all(np.abs(g - r) <= 1e-9 * np.abs(r) + atol), (fam, name)
    # Every regime is really exercised: separated and overlapping pairs in the mixed families.
    for fam in ("uniform", "near", "equal", "region"):
        v = compiled.pair_barriers(*families[fam])[0]
        assert 0.2 < np.mean(v > 0) < 0.9, fam
    assert not np.any(compiled.pair_barriers(*families["nested"])[0])
    assert np.all(compiled.pair_barriers(*families["far"])[0] > 0)


def _turn(R, w):
    """R ← exp([w]×) R for (P,d,d) R and (P,w) w (world-frame rotation about the centre)."""
    if R.shape[-1] == 2:
        return np.matmul(rot2(w[:, 0]), R)
    return np.stack([expm_so3(wi) @ Ri for wi, Ri in zip(w, R, strict=True)])


def test_compiled_gradients_match_central_differences():
    """Every pose gradient of the compiled rows vs central differences of the compiled value
    (centres, and rotations R ← exp([h e_k]×)R), all perturbed poses in one batch."""
    h = 1e-6
    for d in (2, 3):
        rng = np.random.default_rng(7200 + d)
        fams = [random_pairs(rng, 250, d, "uniform"), random_pairs(rng, 150, d, "elongated")]
        pose = [np.concatenate([f[k] for f in fams]) for k in range(6)]
        # Region spheres of radius 1–5 on the b side.
        ca, Ra, sa = (x[:100] for x in random_pairs(rng, 100, d, "uniform")[:3])
        r = rng.uniform(1, 5, (100, 1))
        cb = ca + _unit(rng, 100, d) * (r + rng.uniform(0.2, 2, (100, 1)))
        region = (ca, Ra, sa, cb, np.broadcast_to(np.eye(d), (100, d, d)), np.repeat(r, d, 1))
        pose = [np.concatenate([p, q]) for p, q in zip(pose, region, strict=True)]
        pose = [np.ascontiguousarray(x, dtype=float) for x in pose]
        v, *grads = compiled.pair_barriers(*pose)
        keep = np.nonzero(v > 0)[0]
        assert keep.size >= 250
        ca, Ra, sa, cb, Rb, sb = (x[keep] for x in pose)
        analytic = np.concatenate([g[keep] for g in grads], 1)
        w = 1 if d == 2 else 3
        fd = []
        for side in ("a", "b"):
            for k in range(d):  # translations of the centre
                e = np.eye(d)[k] * h
                plus = (ca + e, Ra, sa, cb, Rb, sb) if side == "a" else (ca, Ra, sa, cb + e, Rb, sb)
                minus = (
                    (ca - e, Ra, sa, cb, Rb, sb) if side == "a" else (ca, Ra, sa, cb - e, Rb, sb)
                )
                fd.append((plus, minus))
            for k in range(w):  # world-frame rotations about the centre
                e = np.broadcast_to(np.eye(w)[k] * h, (len(keep), w))
                if side == "a":
                    plus, minus = (
                        (ca, _turn(Ra, e), sa, cb, Rb, sb),
                        (ca, _turn(Ra, -e), sa, cb, Rb, sb),
                    )
                else:
                    plus, minus = (
                        (ca, Ra, sa, cb, _turn(Rb, e), sb),
                        (ca, Ra, sa, cb, _turn(Rb, -e), sb),
                    )
                fd.append((plus, minus))
        columns = []  # in Barrier order: d_ca, d_wa, d_cb, d_wb
        for plus, minus in fd:
            vp = compiled.pair_barrier_compiled(*plus).value
            vm = compiled.pair_barrier_compiled(*minus).value
            columns.append((vp - vm) / (2 * h))
        numeric = np.stack(columns, 1)
        err = np.max(np.abs(numeric - analytic), 1) / np.max(np.abs(analytic), 1)
        assert np.all(err <= 1e-5), (d, np.max(err))


@pytest.mark.parametrize("d", [2, 3])
def test_degenerate_and_non_finite_inputs_give_what_numpy_gives(d):
    I, o, one, e = np.eye(d), np.zeros(d), np.ones(d), np.eye(d)[0]
    cases = [
        (o, I, one, o, I, one),  # identical
        (o, I, one, o, I, 0.5 * one),  # concentric
        (o, I, one, 2 * e, I, one),  # exactly tangent
        (o, I, np.r_[0.0, np.ones(d - 1)], 3 * e, I, one),  # a zero semi-axis
        (o, I, 0 * one, 3 * e, I, 0 * one),  # two points
        (np.full(d, np.nan), I, one, 3 * e, I, one),
        (np.full(d, np.inf), I, one, 3 * e, I, one),
        (o, np.full((d, d), np.nan), one, 3 * e, I, one),
        (o, I, -one, 3 * e, I, one),  # negative semi-axes (squared away)
        (o, I, 1e-7 * one, 1e7 * one, I, 1e-7 * one),  # ratio 10¹⁴: δ(Δ) overflows in 2D
        (o, I, 1e-20 * one, 1e20 * one, I, 1e-20 * one),  # ratio 10⁴⁰
        (1e300 * one, I, one, 1e300 * one + 3 * e, I, one),  # centres near the float limit
        (o, I, 1e-300 * one, 3e-300 * e, I, 1e-300 * one),  # sizes near the float limit
        (o, I, np.r_[1e6, np.ones(d - 1)], 3 * np.eye(d)[-1], I, one),  # aspect 10⁶
    ]
    for i, pose in enumerate(cases):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            ref = pair_barrier(*pose)
        got = compiled.pair_barrier_compiled(*pose)
        for r, g in zip(ref, got, strict=True):
            assert np.all(np.isfinite(g)), i
            assert np.allclose(g, r, rtol=1e-9, atol=0), (i, ref, got)


def _closed_form(d, ra, rb, D):
    """Exact value and dv/dD of the default barrier for spheres (circles) of radii ra, rb at
    centre distance D, in rational arithmetic.

    2D, ra = rb (both duals already have |det| = 1): det(λA − B) = (λ−1)(−(λ−1)² − t²(λ−1) − t²)
    with t = D/r, so Δ = t⁶(t² − 4) and δ(Δ) = Δ³.
    3D pencil in a's unit frame: q(μ) ∝ (μ−k)²(μ² − (1+k−τ²)μ + k), k = (rb/ra)², τ = D/ra,
    so r = (1+k−τ²)²/k − 4 (unit spheres: τ²(τ² − 4)).
    """
    D, ra, rb = Fraction(D), Fraction(ra), Fraction(rb)
    if d == 2:
        t = D / ra
        v = t**18 * (t * t - 4) ** 3
        dv = (18 * t**17 * (t * t - 4) ** 3 + 6 * t**19 * (t * t - 4) ** 2) / ra
    else:
        k, tau = (rb / ra) ** 2, D / ra
        v = (1 + k - tau * tau) ** 2 / k - 4
        dv = -4 * tau * (1 + k - tau * tau) / k / ra
    return float(v), float(dv)


@pytest.mark.parametrize("d", [2, 3])
def test_spheres_match_the_closed_forms(d):
    """An oracle independent of both implementations: circles / spheres (the 3D ones of unequal
    radii, as region spheres are) from just outside contact to 10⁴ radii apart. Value and
    gradient (along the centre line, no rotation term) to 1e-9 / 1e-8; the far pairs lose
    digits like (distance/size)² in both versions (measured, and said in docs/geometry.md)."""
    rng = np.random.default_rng(7300 + d)
    for t in (2.001, 2.1, 3.0, 10.0, 100.0, 1e3, 1e4, 1e5):
        ra = float(rng.uniform(0.1, 2))
        rb = ra if d == 2 else float(rng.uniform(0.1, 2))
        u = _unit(rng, 1, d)[0]
        ca = rng.uniform(-3, 3, d)
        cb = ca + 0.5 * t * (ra + rb) * u
        v, dv = _closed_form(d, ra, rb, np.linalg.norm(cb - ca))
        R = random_rotations(rng, 2, d)  # a sphere's orientation changes nothing
        B = compiled.pair_barrier_compiled(ca, R[0], np.full(d, ra), cb, R[1], np.full(d, rb))
        tol = 1e-9 + 1e-16 * t**2
        assert abs(B.value[0] - v) <= tol * v, t
        g = dv * u
        assert np.allclose(B.d_cb[0], g, rtol=0, atol=10 * tol * abs(dv)), t
        assert np.allclose(B.d_ca[0], -g, rtol=0, atol=10 * tol * abs(dv)), t
        assert np.all(np.abs(np.concatenate([B.d_wa[0], B.d_wb[0]])) <= 10 * tol * abs(dv) * ra)


def test_rows_fill_only_their_own_row():
    """barrier_row_2d/3d write row p and nothing else (the team kernel fills shared arrays)."""
    for d, row in ((2, compiled.barrier_row_2d), (3, compiled.barrier_row_3d)):
        pose = [
            np.ascontiguousarray(x) for x in random_pairs(np.random.default_rng(d), 5, d, "uniform")
        ]
        w = 1 if d == 2 else 3
        out = [np.full(5, -7.0), np.full((5, d), -7.0), np.full((5, w), -7.0)]
        out = [out[0], out[1], out[2], out[1].copy(), out[2].copy()]
        row(3, *pose, *out)
        ref = pair_barrier(*(x[3:4] for x in pose))
        for o, r in zip(out, ref, strict=True):
            assert np.all(o[[0, 1, 2, 4]] == -7.0)
            assert np.allclose(o[3], r[0], rtol=1e-9, atol=1e-12 * np.max(np.abs(r)))


def test_numba_is_not_imported_by_ltlabs_or_its_geometry():
    code = "import sys, ltlabs, ltlabs.geometry, ltlabs.cli\nprint('numba' in sys.modules)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
