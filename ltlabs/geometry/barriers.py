"""Vectorised separation tests and collision barriers with analytic pose gradients.

Poses are batched over P pairs: centres ``c (P,d)``, rotations ``R (P,d,d)``, semi-axes
``s (P,d)``. Gradients are taken along a translation of the centre (``d_c``) and along a
world-frame infinitesimal rotation about the ellipsoid's own centre, Ṙ = [ω]× R (``d_w``;
in 2D ω is the scalar rate about z). A robot layer therefore gets
∇_q v = J_linᵀ d_c + J_angᵀ d_w from LOCAL_WORLD_ALIGNED frame Jacobians.

Two barrier kinds:

``"paper"``
    Σ_s δ(Δ^s) over the shadows on the xy, xz, yz planes (one plane in 2D), Δ^s the
    discriminant of det(λE^s_a − E^s_b) with both conics normalised to |det| = 1
    (paper eq. (delta) and Δ_{i_m,j_l}, Section III). Sound in 2D; **not** sound in 3D (see
    below).
``"pencil"``
    r = (μ1 − μ2)² / (μ1 μ2) built on the two negative roots μ1 < μ2 < 0 of the full
    (d+1)×(d+1) pencil det(μE_a − E_b) (Wang, Wang & Kim 2001; Choi et al. 2009 in 2D).
    Sound in 2D and 3D.

Default ``"auto"``: in 2D the paper's barrier (what the paper simulates), set to 0 on pairs the
exact test finds overlapping; in 3D the pencil barrier, because the paper's is unsound there.

Why each kind is sound or not (:func:`pair_barrier`)
----------------------------------------------------

``"paper"``: Δ_{i_m,j_l} = Σ_s δ(Δ^s), δ(x) = x³ for x > 0 (paper eq. (delta)), Δ^s the
discriminant of the shadow pencil on plane s, both shadow conics scaled to |det| = 1.
With unit |det|, Δ^s is invariant under any affine map applied to both shadows; it grows
like (distance/size)⁸, so δ(Δ^s) like (distance/size)²⁴: the controller must saturate it
(β with Δ̄, paper eq. (betas)). In 2D (one plane) this is sound along continuous motion:
from a separated start, Δ first vanishes at external tangency (paper Prop. "ellipsoids").
It is not an instantaneous test: a four-point crossing or one ellipse inside the other also
has Δ > 0, which is why "auto" multiplies it by the exact separation indicator (continuous,
and C², because δ(Δ) and its first two derivatives vanish at tangency, the only place where
the indicator switches along a continuous motion).

In 3D it is **not** sound as a barrier. (i) It is only sufficient: the disjoint unit spheres
at 0 and (1.3, 1.3, 1.3) have all three shadows overlapping, so the value is 0 on a
separated pair. (ii) A shadow whose two ellipses already cross in four points has Δ^s > 0
although they overlap; e.g. two crossed needles above each other keep Δ^xy > 0 while they
are lowered into each other, so Σ_s δ(Δ^s) stays > 0 through the collision.

``"pencil"``: let μ1 < μ2 < 0 be the two negative roots of det(μE_a − E_b) (they exist and
are distinct iff the pair is separated: Wang, Wang & Kim 2001 in 3D, Choi et al. 2009 in
2D). The value is r = (μ1 − μ2)² / (μ1 μ2). Claims and proof:

* r > 0 iff separated: μ1 ≠ μ2 and μ1 μ2 > 0 exactly when two distinct negative roots exist;
  otherwise the value is defined as 0.
* r → 0 at tangency, linearly: at external tangency μ1 = μ2 (a negative double root). The
  two roots near the double root are the roots of an analytic quadratic factor
  μ² − S μ + Π of the pencil polynomial, so r = S²/Π − 4 is analytic across tangency and
  changes sign there (the pair becomes complex); its gradient stays bounded.
* Sound along continuous motion: roots move continuously with the pose; leaving the
  separated set requires the two negative roots to meet (r = 0) since none can cross 0
  (the polynomial is nonzero at 0) nor escape to −∞ (the leading coefficient is det E_a ≠ 0).
* r depends only on the roots, which are invariant under positive rescaling of either
  quadric and under any affine map applied to both, so no normalisation is needed; r is
  symmetric in (a, b) (μ ↦ 1/μ) and grows like (distance/size)⁴ (unit spheres: 0.33 at
  gap 0.02, 45 at gap 1, 9.6e3 at centre distance 10), far below δ(Δ) (4.8e10 at gap 1).
* Reported as 0 on non-separated pairs, the value is continuous everywhere and smooth on
  the separated set; it is not C¹ across tangency (slope > 0 outside, 0 inside). Compose
  with δ (paper eq. (delta)) if a C² extension by zero is wanted.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ltlabs.geometry._linalg import (
    adj2,
    axial,
    bracketed_root,
    cof3,
    cross2,
    det2,
    gram,
    horner,
    inner,
    inv2,
    matmul,
    matvec,
    real_roots_quadratic,
    smallest_real_root_cubic,
)
from ltlabs.geometry.ellipsoid import PLANES, Ellipsoid, discriminant, dual_matrix

KINDS = ("paper", "pencil", "auto")


class Barrier(NamedTuple):
    """Barrier values and gradients over P pairs (a, b).

    ``value (P,)``; ``d_ca, d_cb (P,d)`` w.r.t. the centres; ``d_wa, d_wb (P,w)`` w.r.t.
    world-frame rotations (w = 1 in 2D, 3 in 3D).
    """

    value: np.ndarray
    d_ca: np.ndarray
    d_wa: np.ndarray
    d_cb: np.ndarray
    d_wb: np.ndarray


def _batch(c: Any, R: Any, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c = np.asarray(c, dtype=float)
    R = np.asarray(R, dtype=float)
    s = np.asarray(s, dtype=float)
    if c.ndim == 1:
        c = c[None]
    d = c.shape[1]
    if d not in (2, 3):
        raise ValueError(f"centres must have 2 or 3 coordinates, got {d}")
    if R.ndim == 2:
        R = np.broadcast_to(R, (c.shape[0], d, d))
    if s.ndim <= 1:
        s = np.broadcast_to(s, (c.shape[0], d))
    return c, R, s


def broadcast_pairs(ca: Any, Ra: Any, sa: Any, cb: Any, Rb: Any, sb: Any) -> list[np.ndarray]:
    """The two sides of P pairs as arrays of one batch size P (a single ellipsoid broadcast)."""
    ca, Ra, sa = _batch(ca, Ra, sa)
    cb, Rb, sb = _batch(cb, Rb, sb)
    P = max(ca.shape[0], cb.shape[0])
    d = ca.shape[1]
    if cb.shape[1] != d:
        raise ValueError("both ellipsoids of a pair must have the same dimension")
    shapes = ((P, d), (P, d, d), (P, d)) * 2
    return [
        x if x.shape == shp else np.broadcast_to(x, shp)
        for x, shp in zip((ca, Ra, sa, cb, Rb, sb), shapes, strict=True)
    ]


def _shape(R: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Q = R diag(s²) Rᵀ (P,d,d)."""
    return gram(R * s[:, None, :])


# --------------------------------------------------------------------------- paper kind


def _dual_pose_grad(
    G: np.ndarray, GQ: np.ndarray, Q: np.ndarray, cs: np.ndarray, ix: Any, d: int
) -> tuple[np.ndarray, np.ndarray]:
    """Pose gradient of ⟨G, dD^s⟩ + ⟨GQ, dQ^s⟩ for the shadow dual D^s on axes ``ix``.

    D^s = [[Q_s − c_s c_sᵀ, −c_s], [−c_sᵀ, −1]]: a translation dc changes the off-diagonal and
    the c cᵀ term, giving −2 (G11 c_s + g12); a rotation changes Q by [ω]×Q + Q[ω]×ᵀ, giving
    2 axial(Q G11_full).
    """
    P = Q.shape[0]
    G11 = G[:, :2, :2]
    g12 = G[:, :2, 2]
    d_c = np.zeros((P, d))
    d_c[:, ix] = -2.0 * (matvec(G11, cs) + g12)
    Gfull = np.zeros((P, d, d))
    Gfull[:, ix[:, None], ix[None, :]] = G11 + GQ
    d_w = 2.0 * axial(matmul(Q, Gfull))
    return d_c, d_w


def _unit_pairs(
    ca: np.ndarray, sa: np.ndarray, cb: np.ndarray, sb: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both ellipsoids of each pair moved by −(c_a + c_b)/2 and scaled by 1/L, L the pair's
    largest semi-axis; returns (ca, sa, cb, sb, L).

    The normalised Δ^s and the root signs are invariant under this common similarity, but the
    duals' block Q − c cᵀ is not computed stably far from the origin: unit-size ellipses 10⁴ m
    out were misclassified on 28 % of random pairs before this step (0 after).
    """
    o = 0.5 * (ca + cb)
    L = np.maximum(sa.max(axis=1), sb.max(axis=1))
    inv = (1.0 / L)[:, None]
    return (ca - o) * inv, sa * inv, (cb - o) * inv, sb * inv, L


def _shadow_cubic(
    Qas: np.ndarray, Qbs: np.ndarray, cas: np.ndarray, cbs: np.ndarray
) -> tuple[Any, ...]:
    """Duals D of two shadows (or planar ellipses), their cofactors and the coefficients
    (c3, c2, c1, c0) of det(λD_a − D_b) (see :func:`characteristic_cubic`).

    The dual pencil has the reciprocal roots of the primal one, with the same signs, and with
    |det| = 1 on both sides its discriminant equals the primal one exactly
    (Δ' = Δ / (det A det B)⁴). det D = −det Q in closed form: expanding det D (entries ~ |c|²)
    flipped the sign of c3 for circles 10⁷ radii apart.
    """
    Da, Db = dual_matrix(Qas, cas), dual_matrix(Qbs, cbs)
    Ca, Cb = cof3(Da), cof3(Db)
    return Da, Db, Ca, Cb, (-det2(Qas), -inner(Ca, Db), inner(Da, Cb), det2(Qbs))


def _all_roots_positive(c3: np.ndarray, c2: np.ndarray, c1: np.ndarray) -> np.ndarray:
    """With Δ > 0 (three distinct real roots, one positive): the other two are positive too
    (overlap) iff −c2/c3 > 0 and c1/c3 > 0 (proof in :func:`pair_separated`)."""
    result: np.ndarray = (-c2 / c3 > 0) & (c1 / c3 > 0)
    return result


def _per_pair(x: np.ndarray) -> np.ndarray:
    """A (P,) factor shaped to scale (P, d, d) matrices."""
    return x[:, None, None]


def _discriminant_partials(
    c3: np.ndarray, c2: np.ndarray, c1: np.ndarray, c0: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """∂Δ/∂c3, ∂Δ/∂c2, ∂Δ/∂c1, ∂Δ/∂c0 of the cubic's discriminant (``ellipsoid.discriminant``)."""
    return (
        18 * c2 * c1 * c0 - 4 * c1**3 - 54 * c3 * c0**2,
        18 * c3 * c1 * c0 - 12 * c2**2 * c0 + 2 * c2 * c1**2,
        18 * c3 * c2 * c0 + 2 * c2**2 * c1 - 12 * c3 * c1**2,
        18 * c3 * c2 * c1 - 4 * c2**3 - 54 * c3**2 * c0,
    )


def _paper(
    ca: np.ndarray,
    Ra: np.ndarray,
    sa: np.ndarray,
    cb: np.ndarray,
    Rb: np.ndarray,
    sb: np.ndarray,
    *,
    grad: bool = True,
    gate: bool = False,
) -> Barrier:
    P, d = ca.shape
    ca, sa, cb, sb, L = _unit_pairs(ca, sa, cb, sb)
    Qa, Qb = _shape(Ra, sa), _shape(Rb, sb)
    w = 1 if d == 2 else 3
    value = np.zeros(P)
    d_ca, d_cb = np.zeros((P, d)), np.zeros((P, d))
    d_wa, d_wb = np.zeros((P, w)), np.zeros((P, w))
    planes = [PLANES["xy"]] if d == 2 else list(PLANES.values())
    for plane in planes:
        ix = np.asarray(plane)
        Qas = Qa[:, ix[:, None], ix[None, :]]
        Qbs = Qb[:, ix[:, None], ix[None, :]]
        cas, cbs = ca[:, ix], cb[:, ix]
        Da, Db, Ca, Cb, (c3, c2, c1, c0) = _shadow_cubic(Qas, Qbs, cas, cbs)
        raw = discriminant(c3, c2, c1, c0)
        # |det D^s| = det Q_s; Δ is homogeneous of degree 6 in each conic.
        dqa, dqb = det2(Qas), det2(Qbs)
        norm = 1.0 / (dqa * dqb) ** 2
        Dn = norm * raw
        pos = Dn > 0
        if gate:
            # Zero on overlapping pairs too (four-point crossing and nesting also give Δ > 0):
            # the root-sign test of :func:`pair_separated` on the same cubic.
            pos = pos & ~_all_roots_positive(c3, c2, c1)
        value += np.where(pos, Dn**3, 0.0)
        if not grad:
            continue
        fac = np.where(pos, 3 * Dn**2, 0.0)
        D3, D2, D1, D0 = _discriminant_partials(c3, c2, c1, c0)
        # ∂⟨cof A, B⟩/∂A = cof(A+B) − cof A − cof B (polarised cofactor, 3×3).
        Pm = cof3(Da + Db) - Ca - Cb
        e = _per_pair
        GA = e(D3) * Ca - e(D2) * Pm + e(D1) * Cb
        GB = -e(D2) * Ca + e(D1) * Pm - e(D0) * Cb
        f = e(fac * norm)
        GQa = e(-2 * fac * Dn) * inv2(Qas)
        GQb = e(-2 * fac * Dn) * inv2(Qbs)
        gca, gwa = _dual_pose_grad(f * GA, GQa, Qa, cas, ix, d)
        gcb, gwb = _dual_pose_grad(f * GB, GQb, Qb, cbs, ix, d)
        d_ca += gca
        d_wa += gwa
        d_cb += gcb
        d_wb += gwb
    if grad:
        # Back from the unit-pair coordinates: c ↦ (c − o)/L scales d_c by 1/L; rotations and
        # the (scale-invariant) value are unchanged.
        d_ca /= L[:, None]
        d_cb /= L[:, None]
    return Barrier(value, d_ca, d_wa, d_cb, d_wb)


# -------------------------------------------------------------------------- pencil kind


def _relative(
    ca: np.ndarray, Ra: np.ndarray, sa: np.ndarray, cb: np.ndarray, Rb: np.ndarray, sb: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """b in a's unit frame (a = unit ball at 0): shape Q' = N Nᵀ, centre c', adj Q', det Q'.

    det Q' = (Π s_b / Π s_a)² and, in 3D, adj Q' = det Q' · M Mᵀ with M = N⁻ᵀ = S_a R_aᵀ R_b S_b⁻¹
    are taken in closed form: expanding det/cofactors of Q' (entries up to (s_max/s_min)²)
    cancels catastrophically for thin ellipsoids (needles of aspect 10⁶ gave det Q' < 0, hence
    q(0) > 0 and a root at 0, so the value was −inf).
    """
    RaT = np.swapaxes(Ra, 1, 2)
    RaTRb = matmul(RaT, Rb)
    Nm = RaTRb * sb[:, None, :] / sa[:, :, None]
    Qp = gram(Nm)
    r = cb - ca
    cp = matvec(RaT, r) / sa
    det = (np.prod(sb, axis=1) / np.prod(sa, axis=1)) ** 2
    if sa.shape[1] == 2:
        adjQ = adj2(Qp)  # exact (a permutation with signs)
    else:
        adjQ = det[:, None, None] * gram(RaTRb * (sa[:, :, None] / sb[:, None, :]))
    return Qp, cp, r, adjQ, det


def _pencil_poly(
    Qp: np.ndarray, cp: np.ndarray, adjQ: np.ndarray, det: np.ndarray
) -> tuple[np.ndarray, float, dict[str, np.ndarray]]:
    """q(μ) with the roots of det(μE_a − E_b), signed so that q(0) < 0 and q(−∞) = −∞.

    In a's unit frame the dual pencil det(μJ − D') (J = diag(1,…,1,−1), D' = b's dual) is
    p(μ) = (1 − μ) det(μI − Q') − μ c'ᵀ adj(μI − Q') c'. Its roots are reciprocals of the
    primal pencil's, with the same signs; r(μ1, μ2) is unchanged by μ ↦ 1/μ.
    Returns (coefficients (P, d+2) highest first, sign σ with q = σ p, invariants).
    """
    d = Qp.shape[-1]
    k0 = np.sum(cp * cp, axis=-1)
    t1 = np.trace(Qp, axis1=1, axis2=2)
    if d == 3:
        t2 = np.trace(adjQ, axis1=1, axis2=2)
        t3 = det
        Qc = matvec(Qp, cp)
        aQc = matvec(adjQ, cp)
        k1 = np.sum(cp * Qc, -1) - t1 * k0
        k2 = np.sum(cp * aQc, -1)
        one = np.ones_like(t1)
        coef = np.stack([-one, 1 + t1 - k0, -(t1 + t2 + k1), t2 + t3 - k2, -t3], axis=-1)
        inv = dict(t1=t1, t2=t2, k0=k0, adjQ=adjQ, Qc=Qc, aQc=aQc)
        return coef, 1.0, inv
    t2 = det
    aQc = matvec(adjQ, cp)
    k2 = np.sum(cp * aQc, -1)
    one = np.ones_like(t1)
    # p = −μ³ + (1 + t1 − k0) μ² + (k2 − t1 − t2) μ + t2; q = −p.
    coef = np.stack([one, -(1 + t1 - k0), -(k2 - t1 - t2), -t2], axis=-1)
    inv = dict(t1=t1, t2=t2, k0=k0, adjQ=adjQ, aQc=aQc)
    return coef, -1.0, inv


def _critical_max(coef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(μ*, q(μ*)) with μ* the smallest real critical point of q, or 0 if it is not negative.

    max_{μ<0} q > 0 iff the pair is separated, and then the maximiser is the smallest critical
    point: with roots μ1 < μ2 < 0 < μ3 ≤ μ4 the critical points lie in (μ1, μ2) (a maximum),
    (μ2, μ3) (a minimum, q < 0 there) and (μ3, μ4). Otherwise q ≤ 0 on μ < 0 and q(μ*) ≤ 0 too.
    """
    n = coef.shape[1] - 1
    dcoef = coef[:, :-1] * np.arange(n, 0, -1)[None, :]
    if n == 4:
        crit = smallest_real_root_cubic(*dcoef.T)
    else:
        with np.errstate(invalid="ignore"):
            crit = np.min(real_roots_quadratic(*dcoef.T), axis=1)
    crit = np.where(np.isfinite(crit) & (crit < 0), crit, 0.0)
    return crit, horner(coef, crit)[0]


def _smallest_root_after(
    cs: np.ndarray, mu2: np.ndarray, lo: np.ndarray, ms: np.ndarray, h: np.ndarray
) -> np.ndarray:
    """μ1 < μ* from q = (μ − μ2) g: the smallest root of the cubic g (all roots of q are real
    when separated, and μ1 is the smallest), one Newton polish on q; bracketed Newton where the
    closed form leaves (lo, μ*)."""
    if cs.shape[1] == 4:  # 2D: g is a quadratic
        g0, g1 = cs[:, 0], cs[:, 1] + mu2 * cs[:, 0]
        g2 = cs[:, 2] + mu2 * g1
        with np.errstate(invalid="ignore"):
            mu1 = np.min(real_roots_quadratic(g0, g1, g2), axis=1)
    else:
        g0 = cs[:, 0]
        g1 = cs[:, 1] + mu2 * g0
        g2 = cs[:, 2] + mu2 * g1
        g3 = cs[:, 3] + mu2 * g2
        mu1 = smallest_real_root_cubic(g0, g1, g2, g3)
    f, df = horner(cs, mu1)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu1 = mu1 - f / df
    bad = ~(np.isfinite(mu1) & (mu1 >= lo) & (mu1 < ms))
    if bad.any():
        mu1[bad] = bracketed_root(cs[bad], lo[bad], ms[bad], ms[bad] - h[bad])
    result: np.ndarray = mu1
    return result


def pencil_separated(ca: Any, Ra: Any, sa: Any, cb: Any, Rb: Any, sb: Any) -> np.ndarray:
    """Exact separation by the pencil: separated ⇔ det(μE_a − E_b) has two distinct negative roots.

    The normalised q (q(0) < 0, q → −∞ as μ → −∞, at most two negative roots) has two distinct
    negative roots iff it is positive somewhere on μ < 0, i.e. iff max over its negative
    critical points is > 0 (Wang, Wang & Kim 2001, Thm. 1; Choi et al. 2009 in 2D).
    """
    ca, Ra, sa, cb, Rb, sb = broadcast_pairs(ca, Ra, sa, cb, Rb, sb)
    Qp, cp, _, adjQ, det = _relative(ca, Ra, sa, cb, Rb, sb)
    coef, _, _ = _pencil_poly(Qp, cp, adjQ, det)
    return _critical_max(coef)[1] > 0


def _pencil_invariant_gradient(
    sigma: float,
    cs: np.ndarray,
    mu1: np.ndarray,
    mu2: np.ndarray,
    inv: dict[str, np.ndarray],
    Q: np.ndarray,
    c: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """∂r/∂Q' (H) and ∂r/∂c' (hv) in a's unit frame, from the roots μ1 < μ2 < 0 of the pencil
    polynomial ``cs`` through its invariants (``inv`` of :func:`_pencil_poly`)."""
    d = Q.shape[-1]
    # r = μ1/μ2 + μ2/μ1 − 2; dμ_i = −σ ∂p(μ_i) / q'(μ_i) (implicit function theorem).
    w1 = -sigma * (1 / mu2 - mu2 / mu1**2) / horner(cs, mu1)[1]
    w2 = -sigma * (1 / mu1 - mu1 / mu2**2) / horner(cs, mu2)[1]
    # Σ_i w_i μ_i^k for k = 0…3: every ∂p/∂(invariant) is a polynomial in μ.
    m1 = w1 + w2
    m2 = w1 * mu1 + w2 * mu2
    m3 = w1 * mu1**2 + w2 * mu2**2
    m4 = w1 * mu1**3 + w2 * mu2**3
    eye = np.eye(d)[None]

    e = _per_pair
    if d == 3:
        # p = −μ⁴ + (1+t1−k0)μ³ − (t1+t2+k1)μ² + (t2+t3−k2)μ − t3.
        pt1, pt2, pt3 = m4 - m3, m2 - m3, m2 - m1
        pk0, pk1, pk2 = -m4, -m3, -m2
        t1, k0, adjQ = inv["t1"], inv["k0"], inv["adjQ"]
        ccT = c[:, :, None] * c[:, None, :]
        # Σ of ∂p/∂t1 I + ∂p/∂t2 (t1 I − Q) + ∂p/∂t3 adj Q + ∂p/∂k1 (c cᵀ − k0 I)
        #   + ∂p/∂k2 (adj(Q + c cᵀ) − adj Q), grouped to keep (P,3,3) temporaries few.
        H = e(pt3 - pk2) * adjQ - e(pt2) * Q + e(pk1) * ccT + e(pk2) * cof3(Q + ccT)
        diag = pt1 + pt2 * t1 - pk1 * k0
        H[:, [0, 1, 2], [0, 1, 2]] += diag[:, None]
        hv = (
            2 * pk0[:, None] * c
            + pk1[:, None] * (2 * inv["Qc"] - 2 * t1[:, None] * c)
            + 2 * pk2[:, None] * inv["aQc"]
        )
    else:
        # p = −μ³ + (1+t1−k0)μ² + (k2−t1−t2)μ + t2.
        pt1, pt2 = m3 - m2, m1 - m2
        pk0, pk2 = -m3, m2
        k0 = inv["k0"]
        ccT = c[:, :, None] * c[:, None, :]
        H = e(pt1) * eye + e(pt2) * inv["adjQ"] + e(pk2) * (e(k0) * eye - ccT)
        hv = 2 * pk0[:, None] * c + 2 * pk2[:, None] * inv["aQc"]
    return H, hv


def _pencil(
    ca: np.ndarray,
    Ra: np.ndarray,
    sa: np.ndarray,
    cb: np.ndarray,
    Rb: np.ndarray,
    sb: np.ndarray,
    *,
    grad: bool = True,
) -> Barrier:
    P, d = ca.shape
    w = 1 if d == 2 else 3
    Qp, cp, r, adjQ, det = _relative(ca, Ra, sa, cb, Rb, sb)
    coef, sigma, inv = _pencil_poly(Qp, cp, adjQ, det)
    mu_s, q_s = _critical_max(coef)
    sep = q_s > 0
    value = np.zeros(P)
    out = Barrier(value, np.zeros((P, d)), np.zeros((P, w)), np.zeros((P, d)), np.zeros((P, w)))
    if not sep.any():
        return out
    sel = slice(None) if sep.all() else sep
    cs = coef[sel]
    ms, qs = mu_s[sel], q_s[sel]
    n = cs.shape[1] - 1
    # q''(μ*) for the first Newton guess μ* ∓ sqrt(2 q* / |q''|) (exact for a parabola).
    d2 = cs[:, :-2] * (np.arange(n, 1, -1) * np.arange(n - 1, 0, -1))[None, :]
    q2 = horner(d2, ms)[0]
    h = np.sqrt(2 * qs / np.maximum(np.abs(q2), 1e-300))
    lo = -(1 + np.max(np.abs(cs[:, 1:] / cs[:, :1]), axis=1))
    # μ2: Newton from 0 converges in ~5 steps unless near tangency, where the parabola is better.
    x2 = np.where(h < 0.25 * np.abs(ms), ms + h, 0.0)
    mu2 = bracketed_root(cs, ms, np.zeros_like(ms), x2)
    if cs.shape[0] > 16:
        mu1 = _smallest_root_after(cs, mu2, lo, ms, h)
    else:
        mu1 = bracketed_root(cs, lo, ms, ms - h)
    value[sel] = (mu1 - mu2) ** 2 / (mu1 * mu2)
    if not grad:
        return out
    inv = {k: v[sel] for k, v in inv.items()}
    Q, c = Qp[sel], cp[sel]
    H, hv = _pencil_invariant_gradient(sigma, cs, mu1, mu2, inv, Q, c)
    # Back to the world: Q' = A⁻¹ Q_b A⁻ᵀ, c' = A⁻¹ (c_b − c_a) with A = R_a S_a.
    # G_b = A⁻ᵀ H A⁻¹ and Q_b = A Q' Aᵀ, so Q_b G_b = R_a (S_a Q' H S_a⁻¹) R_aᵀ, and the axial
    # vector of R X Rᵀ is R axial(X).
    Ras, sas = Ra[sel], sa[sel]
    X = matmul(Q, H) * (sas[:, :, None] / sas[:, None, :])
    d_wb = 2.0 * axial(X)
    if d == 3:
        d_wb = matvec(Ras, d_wb)
    d_cb = matvec(Ras, hv / sas)
    # Rigid invariance: translating / rotating both about c_a leaves r unchanged.
    out.d_cb[sel] = d_cb
    out.d_ca[sel] = -d_cb
    out.d_wb[sel] = d_wb
    out.d_wa[sel] = -d_wb - cross2(r[sel], d_cb)
    return out


# ------------------------------------------------------------------------------ public


def pair_barrier(
    ca: Any, Ra: Any, sa: Any, cb: Any, Rb: Any, sb: Any, *, kind: str = "auto"
) -> Barrier:
    """Collision barrier of P ellipsoid pairs with analytic pose gradients.

    Parameters
    ----------
    ca, Ra, sa, cb, Rb, sb : centres (P,d), rotations (P,d,d), semi-axes (P,d) of a and b
        (single (d,) / (d,d) inputs broadcast).
    kind : "paper", "pencil" or "auto". "auto" is the paper barrier in 2D, set to 0 on pairs
        that the exact test finds overlapping (same values on every separated pair), and the
        pencil barrier in 3D.

    Returns
    -------
    Barrier
        ``value`` > 0 on separated pairs, 0 when not separated, → 0 at tangency.

    The kinds, their claims and their proofs: the module docstring, "Why each kind is sound
    or not".

    Gradients: d_c w.r.t. the centres, d_w w.r.t. world-frame infinitesimal rotations about
    each centre (Ṙ = [ω]×R), by the chain rule (implicit differentiation of the roots for the
    pencil, of the cubic coefficients for the paper kind).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    ca, Ra, sa, cb, Rb, sb = broadcast_pairs(ca, Ra, sa, cb, Rb, sb)
    d = ca.shape[1]
    if kind == "auto":
        kind = "gated" if d == 2 else "pencil"
    if kind == "pencil":
        out = _pencil(ca, Ra, sa, cb, Rb, sb)
    else:
        out = _paper(ca, Ra, sa, cb, Rb, sb, gate=kind == "gated")
    return _finite(out)


def _finite(B: Barrier) -> Barrier:
    """No NaN or inf reaches the controller: a value that overflowed (δ(Δ) grows like
    (distance/size)²⁴, past 1e308 beyond a ratio of ~10¹²) becomes the largest float, a NaN
    value 0, and a non-finite gradient 0. One scalar check on the normal path."""
    if np.isfinite(B.value.sum() + B.d_ca.sum() + B.d_wa.sum() + B.d_cb.sum() + B.d_wb.sum()):
        return B
    big = np.finfo(float).max
    value = np.nan_to_num(B.value, nan=0.0, posinf=big, neginf=0.0)
    grads = [np.nan_to_num(g, nan=0.0, posinf=0.0, neginf=0.0) for g in B[1:]]
    return Barrier(value, *grads)


def region_barrier(
    ca: Any, Ra: Any, sa: Any, centers: Any, radii: Any, *, kind: str = "auto"
) -> Barrier:
    """Barrier between link ellipsoids and region spheres π_k (paper's Δ_{i_m,π_k}).

    The sphere is an ellipsoid with identity rotation (``sphere``); ``d_cb`` is the gradient
    w.r.t. the region centre (usually unused), ``d_wb`` is zero (a sphere has no orientation).
    """
    ca, Ra, sa = _batch(ca, Ra, sa)
    centers = np.asarray(centers, dtype=float)
    d = ca.shape[1]
    centers = np.broadcast_to(centers, (max(ca.shape[0], np.atleast_2d(centers).shape[0]), d))
    radii = np.broadcast_to(np.asarray(radii, dtype=float), centers.shape[:1])
    sb = np.repeat(radii[:, None], d, axis=1)
    Rb = np.broadcast_to(np.eye(d), (centers.shape[0], d, d))
    out = pair_barrier(ca, Ra, sa, centers, Rb, sb, kind=kind)
    return out._replace(d_wb=np.zeros_like(out.d_wb))


def pair_separated(ca: Any, Ra: Any, sa: Any, cb: Any, Rb: Any, sb: Any) -> np.ndarray:
    """Exact separation test over P pairs (bool (P,)).

    2D: the root-sign test on the cubic det(λE_a − E_b) (computed on the normalised duals,
    whose roots are reciprocal with the same signs): separated ⇔ Δ > 0 and not
    (−c2/c3 > 0 and c1/c3 > 0). With Δ > 0 the three roots are real and distinct and one is
    positive (Choi et al. 2009); the other two are then both negative (separated) or both
    positive (overlap). If r1, r2 < 0 < r3 and r1 + r2 + r3 > 0, then
    r1r2 + r3(r1 + r2) < (r1+r2)²/4 − (r1+r2)² < 0, so "sum and pairwise sum both positive"
    happens exactly when all three roots are positive. The pair is first moved to the midpoint
    of its centres and scaled by its largest semi-axis (:func:`_unit_pairs`), which keeps every
    sign and keeps Q − c cᵀ accurate far from the origin.
    3D: :func:`pencil_separated` (Wang, Wang & Kim 2001).
    """
    ca, Ra, sa, cb, Rb, sb = broadcast_pairs(ca, Ra, sa, cb, Rb, sb)
    if ca.shape[1] == 3:
        return pencil_separated(ca, Ra, sa, cb, Rb, sb)
    ca, sa, cb, sb, _ = _unit_pairs(ca, sa, cb, sb)
    *_, c = _shadow_cubic(_shape(Ra, sa), _shape(Rb, sb), ca, cb)
    # Positive rescaling of either conic keeps the signs of Δ, −c2/c3 and c1/c3: no |det|
    # normalisation is needed for the test itself.
    result: np.ndarray = (discriminant(*c) > 0) & ~_all_roots_positive(*c[:3])
    return result


def separated(a: Ellipsoid, b: Ellipsoid) -> bool:
    """Whether two ellipsoids (or two ellipses) are disjoint; exact up to round-off.

    >>> from ltlabs.geometry import sphere
    >>> separated(sphere([0, 0, 0], 1), sphere([1.3, 1.3, 1.3], 1))
    True
    >>> separated(sphere([0, 0], 1), sphere([1.9, 0], 1))
    False
    """
    if a.dim != b.dim:
        raise ValueError("both ellipsoids must have the same dimension")
    return bool(
        pair_separated(a.center, a.rotation, a.semi_axes, b.center, b.rotation, b.semi_axes)[0]
    )


def barrier(a: Ellipsoid, b: Ellipsoid, *, kind: str = "auto") -> float:
    """Scalar barrier value of one pair (see :func:`pair_barrier`)."""
    out = pair_barrier(
        a.center, a.rotation, a.semi_axes, b.center, b.rotation, b.semi_axes, kind=kind
    )
    return float(out.value[0])
