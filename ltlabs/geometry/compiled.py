"""Compiled (numba) scalar-per-pair twins of :func:`ltlabs.geometry.pair_barrier` (``kind="auto"``).

Same mathematics, same steps and the same conventions as the numpy reference in
:mod:`ltlabs.geometry.barriers` (checked against it on thousands of pairs in
``tests/geometry/test_compiled_barrier.py``):

* 2D: the paper's discriminant barrier δ(Δ) = Δ³ on the pair moved to its midpoint and scaled
  by its largest semi-axis, both dual conics normalised to |det| = 1, and set to 0 where the
  exact root-sign test finds the pair overlapping (``_paper(..., gate=True)``);
* 3D: the pencil barrier r = (μ1 − μ2)²/(μ1 μ2) with the safeguarded Newton root bracketing of
  ``_pencil`` (its scalar path, ``_root_scalar``, for both roots);
* no NaN or inf leaves a row: the per-entry rules of ``_finite`` (NaN value → 0, +inf → the
  largest float, a non-finite gradient entry → 0).

The functions are ``@njit`` so that compiled callers (the team kernel of ``ltlabs.control``)
call them without leaving machine code; :func:`pair_barriers` also works from Python. numba is
imported here only: ``import ltlabs.geometry`` does not import this module, so ``ltlabs check``
and ``ltlabs plan`` never pay numba's import. ``error_model="numpy"`` gives IEEE division
(x/0 → ±inf or NaN, as in numpy) instead of Python's ZeroDivisionError.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_JIT = {"cache": True, "error_model": "numpy"}
_BIG = np.finfo(np.float64).max
_TWO_PI_3 = 2.0 * np.pi / 3.0


# ----------------------------------------------------------------------- scalar helpers


@njit(**_JIT)
def _cof3(X, C):
    """Cofactor matrix of a 3×3 ``X`` into ``C`` (``_linalg.cof3``)."""
    a, b, c = X[0, 0], X[0, 1], X[0, 2]
    d, e, f = X[1, 0], X[1, 1], X[1, 2]
    g, h, i = X[2, 0], X[2, 1], X[2, 2]
    C[0, 0] = e * i - f * h
    C[0, 1] = f * g - d * i
    C[0, 2] = d * h - e * g
    C[1, 0] = c * h - b * i
    C[1, 1] = a * i - c * g
    C[1, 2] = b * g - a * h
    C[2, 0] = b * f - c * e
    C[2, 1] = c * d - a * f
    C[2, 2] = a * e - b * d


@njit(**_JIT)
def _inner3(X, Y):
    """Frobenius inner product of two 3×3 matrices."""
    s = 0.0
    for i in range(3):
        for j in range(3):
            s += X[i, j] * Y[i, j]
    return s


@njit(**_JIT)
def _dual2(Q, c, D):
    """[[Q − c cᵀ, −c], [−cᵀ, −1]] of a planar shape Q and centre c into ``D`` (3×3)."""
    for i in range(2):
        for j in range(2):
            D[i, j] = Q[i, j] - c[i] * c[j]
        D[i, 2] = -c[i]
        D[2, i] = -c[i]
    D[2, 2] = -1.0


@njit(**_JIT)
def _shape2(R, s, Q):
    """Q = R diag(s²) Rᵀ of a planar ellipse (``barriers._shape``, entry by entry as ``gram``)."""
    a, b = R[0, 0] * s[0], R[0, 1] * s[1]
    c, d = R[1, 0] * s[0], R[1, 1] * s[1]
    Q[0, 0] = a * a + b * b
    Q[1, 1] = c * c + d * d
    Q[0, 1] = Q[1, 0] = a * c + b * d


@njit(**_JIT)
def _gram3(M, G):
    """M Mᵀ of a 3×3 ``M`` into ``G`` (``_linalg.gram``)."""
    for i in range(3):
        for j in range(i, 3):
            v = M[i, 0] * M[j, 0] + M[i, 1] * M[j, 1] + M[i, 2] * M[j, 2]
            G[i, j] = v
            G[j, i] = v


@njit(**_JIT)
def _horner(coef, n, x):
    """Value and derivative at x of the polynomial ``coef[:n]`` (highest degree first)."""
    f = coef[0]
    df = 0.0
    for k in range(1, n):
        df = df * x + f
        f = f * x + coef[k]
    return f, df


@njit(**_JIT)
def _root_scalar(coef, n, lo, hi, x):
    """Safeguarded Newton root of ``coef[:n]`` in (lo, hi) where it changes sign: a step that
    leaves the bracket bisects instead; stops one step after a step ≤ 1e-9 |x|
    (``_linalg._root_scalar``, same steps and stopping rule)."""
    flo = 0.0
    for k in range(n):
        flo = flo * lo + coef[k]
    neg_lo = flo < 0
    # Python's min(max(x, lo), hi), NaN passing through as it does there.
    if lo > x:
        x = lo
    if hi < x:
        x = hi
    last = False
    for _ in range(100):
        f, df = _horner(coef, n, x)
        if f == 0:
            return x
        if (f < 0) == neg_lo:
            lo = x
        else:
            hi = x
        xn = x - f / df if df != 0 else lo - 1.0
        if not (lo <= xn <= hi):
            xn = 0.5 * (lo + hi)
        small = abs(xn - x) <= 1e-9 * abs(x) + 1e-300
        x = xn
        if last:
            break
        last = small
    return x


@njit(**_JIT)
def _smallest_real_root_cubic(a, b, c, d):
    """Smallest real root of a x³ + b x² + c x + d (``_linalg.smallest_real_root_cubic``):
    trigonometric form for three real roots, Cardano for one, then two Newton steps."""
    B, C, D = b / a, c / a, d / a
    B3 = B / 3
    p = C - B * B3
    q = (2 * B3 * B3 - C) * B3 + D
    disc = 0.25 * q * q + p * p * p / 27
    if disc <= 0:
        m = 2 * math.sqrt(-p / 3) if -p / 3 > 0 else 0.0
        arg = 3 * q / (p * m) if m > 0 else 0.0
        if arg < -1.0:
            arg = -1.0
        elif arg > 1.0:
            arg = 1.0
        t = m * math.cos(math.acos(arg) / 3 + _TWO_PI_3)
    else:
        sq = math.sqrt(disc)
        t = np.cbrt(-q / 2 + sq) + np.cbrt(-q / 2 - sq)
    x = t - B3
    for _ in range(2):
        f = ((x + B) * x + C) * x + D
        df = (3 * x + 2 * B) * x + C
        step = f / df
        if math.isfinite(step):
            x = x - step
    return x


@njit(**_JIT)
def _finite_row(p, value, d_ca, d_wa, d_cb, d_wb):
    """``barriers._finite`` on row p: NaN value → 0, +inf → largest float, −inf → 0; every
    non-finite gradient entry → 0."""
    v = value[p]
    if math.isnan(v) or v == -math.inf:
        value[p] = 0.0
    elif v == math.inf:
        value[p] = _BIG
    for g in (d_ca, d_wa, d_cb, d_wb):
        for k in range(g.shape[1]):
            if not math.isfinite(g[p, k]):
                g[p, k] = 0.0


@njit(**_JIT)
def _zero_row(p, value, d_ca, d_wa, d_cb, d_wb):
    value[p] = 0.0
    for g in (d_ca, d_wa, d_cb, d_wb):
        for k in range(g.shape[1]):
            g[p, k] = 0.0


# ------------------------------------------------------------------------------ 2D


@njit(**_JIT)
def _dual_pose_grad2(f, GX, Gq, Q, c, L, d_c, d_w, p):
    """Pose gradient of f⟨GX, dD⟩ + ⟨Gq, dQ⟩ of a planar dual D (``barriers._dual_pose_grad``):
    d_c = −2 (G11 c + g12) / L (back from unit-pair coordinates), d_w = 2 axial(Q (G11 + Gq))."""
    for i in range(2):
        d_c[p, i] = -2.0 * (f * GX[i, 0] * c[0] + f * GX[i, 1] * c[1] + f * GX[i, 2]) / L
    # axial(M) = M01 − M10 with M = Q (G11 + Gq).
    g00 = f * GX[0, 0] + Gq[0, 0]
    g01 = f * GX[0, 1] + Gq[0, 1]
    g10 = f * GX[1, 0] + Gq[1, 0]
    g11 = f * GX[1, 1] + Gq[1, 1]
    m01 = Q[0, 0] * g01 + Q[0, 1] * g11
    m10 = Q[1, 0] * g00 + Q[1, 1] * g10
    d_w[p, 0] = 2.0 * (m01 - m10)


@njit(**_JIT)
def barrier_row_2d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb):
    """Row p of ``pair_barrier(..., kind="auto")`` in 2D: δ(Δ) gated by the exact test.

    Inputs ca, cb (P,2), Ra, Rb (P,2,2), sa, sb (P,2); outputs value (P,), d_ca, d_cb (P,2),
    d_wa, d_wb (P,1), row p overwritten.
    """
    # Midpoint and largest semi-axis (barriers._unit_pairs).
    L = max(max(sa[p, 0], sa[p, 1]), max(sb[p, 0], sb[p, 1]))
    inv = 1.0 / L
    xa = np.empty(2)
    xb = np.empty(2)
    ua = np.empty(2)
    ub = np.empty(2)
    for i in range(2):
        o = 0.5 * (ca[p, i] + cb[p, i])
        xa[i] = (ca[p, i] - o) * inv
        xb[i] = (cb[p, i] - o) * inv
        ua[i] = sa[p, i] * inv
        ub[i] = sb[p, i] * inv
    Qa = np.empty((2, 2))
    Qb = np.empty((2, 2))
    _shape2(Ra[p], ua, Qa)
    _shape2(Rb[p], ub, Qb)
    Da = np.empty((3, 3))
    Db = np.empty((3, 3))
    Ca = np.empty((3, 3))
    Cb = np.empty((3, 3))
    _dual2(Qa, xa, Da)
    _dual2(Qb, xb, Db)
    _cof3(Da, Ca)
    _cof3(Db, Cb)
    dqa = Qa[0, 0] * Qa[1, 1] - Qa[0, 1] * Qa[1, 0]
    dqb = Qb[0, 0] * Qb[1, 1] - Qb[0, 1] * Qb[1, 0]
    c3 = -dqa
    c2 = -_inner3(Ca, Db)
    c1 = _inner3(Da, Cb)
    c0 = dqb
    raw = (
        18 * c3 * c2 * c1 * c0
        - 4 * c2**3 * c0
        + c2**2 * c1**2
        - 4 * c3 * c1**3
        - 27 * c3**2 * c0**2
    )
    # |det D| = det Q; Δ is homogeneous of degree 6 in each conic.
    norm = 1.0 / (dqa * dqb) ** 2
    Dn = norm * raw
    # Separated iff Δ > 0 and not all three roots positive (barriers._all_roots_positive).
    pos = Dn > 0 and not (-c2 / c3 > 0 and c1 / c3 > 0)
    if not pos:
        _zero_row(p, value, d_ca, d_wa, d_cb, d_wb)
        return
    value[p] = Dn**3
    fac = 3 * Dn**2
    D3 = 18 * c2 * c1 * c0 - 4 * c1**3 - 54 * c3 * c0**2
    D2 = 18 * c3 * c1 * c0 - 12 * c2**2 * c0 + 2 * c2 * c1**2
    D1 = 18 * c3 * c2 * c0 + 2 * c2**2 * c1 - 12 * c3 * c1**2
    D0 = 18 * c3 * c2 * c1 - 4 * c2**3 - 54 * c3**2 * c0
    # ∂⟨cof A, B⟩/∂A = cof(A+B) − cof A − cof B (polarised cofactor).
    S = Da + Db
    Pm = np.empty((3, 3))
    _cof3(S, Pm)
    GA = np.empty((3, 3))
    GB = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            pm = Pm[i, j] - Ca[i, j] - Cb[i, j]
            GA[i, j] = D3 * Ca[i, j] - D2 * pm + D1 * Cb[i, j]
            GB[i, j] = -D2 * Ca[i, j] + D1 * pm - D0 * Cb[i, j]
    f = fac * norm
    g = -2 * fac * Dn
    GQa = np.empty((2, 2))
    GQb = np.empty((2, 2))
    # g · Q⁻¹ = g · adj Q / det Q (inv2).
    GQa[0, 0] = g * (Qa[1, 1] / dqa)
    GQa[1, 1] = g * (Qa[0, 0] / dqa)
    GQa[0, 1] = g * (-Qa[0, 1] / dqa)
    GQa[1, 0] = g * (-Qa[1, 0] / dqa)
    GQb[0, 0] = g * (Qb[1, 1] / dqb)
    GQb[1, 1] = g * (Qb[0, 0] / dqb)
    GQb[0, 1] = g * (-Qb[0, 1] / dqb)
    GQb[1, 0] = g * (-Qb[1, 0] / dqb)
    # Back from unit-pair coordinates: d_c scales by 1/L; rotations are unchanged.
    _dual_pose_grad2(f, GA, GQa, Qa, xa, L, d_ca, d_wa, p)
    _dual_pose_grad2(f, GB, GQb, Qb, xb, L, d_cb, d_wb, p)
    _finite_row(p, value, d_ca, d_wa, d_cb, d_wb)


# ------------------------------------------------------------------------------ 3D


@njit(**_JIT)
def barrier_row_3d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb):
    """Row p of ``pair_barrier(..., kind="auto")`` in 3D: the pencil barrier.

    Inputs ca, cb (P,3), Ra, Rb (P,3,3), sa, sb (P,3); outputs value (P,), d_ca, d_cb, d_wa,
    d_wb (P,3), row p overwritten. b in a's unit frame (``barriers._relative``), the quartic
    q(μ) (``_pencil_poly``), its maximum on μ < 0 (``_critical_max``), the two negative roots
    by bracketed Newton, gradients by implicit differentiation of the roots.
    """
    Ra_ = Ra[p]
    Rb_ = Rb[p]
    RaTRb = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            RaTRb[i, j] = Ra_[0, i] * Rb_[0, j] + Ra_[1, i] * Rb_[1, j] + Ra_[2, i] * Rb_[2, j]
    Nm = np.empty((3, 3))
    Mm = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            Nm[i, j] = RaTRb[i, j] * sb[p, j] / sa[p, i]
            Mm[i, j] = RaTRb[i, j] * (sa[p, i] / sb[p, j])
    Q = np.empty((3, 3))
    _gram3(Nm, Q)
    r = np.empty(3)
    c = np.empty(3)
    for i in range(3):
        r[i] = cb[p, i] - ca[p, i]
    for i in range(3):
        c[i] = (Ra_[0, i] * r[0] + Ra_[1, i] * r[1] + Ra_[2, i] * r[2]) / sa[p, i]
    det = ((sb[p, 0] * sb[p, 1] * sb[p, 2]) / (sa[p, 0] * sa[p, 1] * sa[p, 2])) ** 2
    adjQ = np.empty((3, 3))
    _gram3(Mm, adjQ)
    for i in range(3):
        for j in range(3):
            adjQ[i, j] = det * adjQ[i, j]
    # q(μ) = −μ⁴ + (1+t1−k0)μ³ − (t1+t2+k1)μ² + (t2+t3−k2)μ − t3 (σ = 1).
    k0 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    t1 = Q[0, 0] + Q[1, 1] + Q[2, 2]
    t2 = adjQ[0, 0] + adjQ[1, 1] + adjQ[2, 2]
    t3 = det
    Qc = np.empty(3)
    aQc = np.empty(3)
    for i in range(3):
        Qc[i] = Q[i, 0] * c[0] + Q[i, 1] * c[1] + Q[i, 2] * c[2]
        aQc[i] = adjQ[i, 0] * c[0] + adjQ[i, 1] * c[1] + adjQ[i, 2] * c[2]
    k1 = (c[0] * Qc[0] + c[1] * Qc[1] + c[2] * Qc[2]) - t1 * k0
    k2 = c[0] * aQc[0] + c[1] * aQc[1] + c[2] * aQc[2]
    coef = np.empty(5)
    coef[0] = -1.0
    coef[1] = 1 + t1 - k0
    coef[2] = -(t1 + t2 + k1)
    coef[3] = t2 + t3 - k2
    coef[4] = -t3
    # Smallest real critical point μ* (0 if not negative) and q(μ*): separated iff q(μ*) > 0.
    crit = _smallest_real_root_cubic(4 * coef[0], 3 * coef[1], 2 * coef[2], coef[3])
    if not (math.isfinite(crit) and crit < 0):
        crit = 0.0
    ms = crit
    qs = _horner(coef, 5, ms)[0]
    if not qs > 0:
        _zero_row(p, value, d_ca, d_wa, d_cb, d_wb)
        return
    # First Newton guesses μ* ∓ sqrt(2 q* / |q''(μ*)|) (exact for a parabola).
    d2 = np.empty(3)
    d2[0] = 12 * coef[0]
    d2[1] = 6 * coef[1]
    d2[2] = 2 * coef[2]
    aq2 = abs(_horner(d2, 3, ms)[0])
    if aq2 < 1e-300:
        aq2 = 1e-300
    h = math.sqrt(2 * qs / aq2)
    lo = 0.0
    for k in range(1, 5):
        x = abs(coef[k] / coef[0])
        if x > lo or math.isnan(x):
            lo = x
    lo = -(1 + lo)
    x2 = ms + h if h < 0.25 * abs(ms) else 0.0
    mu2 = _root_scalar(coef, 5, ms, 0.0, x2)
    mu1 = _root_scalar(coef, 5, lo, ms, ms - h)
    value[p] = (mu1 - mu2) ** 2 / (mu1 * mu2)
    # r = μ1/μ2 + μ2/μ1 − 2; dμ_i = −σ ∂p(μ_i) / q'(μ_i) (implicit function theorem).
    w1 = -(1 / mu2 - mu2 / mu1**2) / _horner(coef, 5, mu1)[1]
    w2 = -(1 / mu1 - mu1 / mu2**2) / _horner(coef, 5, mu2)[1]
    m1 = w1 + w2
    m2 = w1 * mu1 + w2 * mu2
    m3 = w1 * mu1**2 + w2 * mu2**2
    m4 = w1 * mu1**3 + w2 * mu2**3
    pt1, pt2, pt3 = m4 - m3, m2 - m3, m2 - m1
    pk0, pk1, pk2 = -m4, -m3, -m2
    # H = ∂p/∂t1 I + ∂p/∂t2 (t1 I − Q) + ∂p/∂t3 adj Q + ∂p/∂k1 (c cᵀ − k0 I)
    #   + ∂p/∂k2 (adj(Q + c cᵀ) − adj Q).
    QccT = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            QccT[i, j] = Q[i, j] + c[i] * c[j]
    cofQc = np.empty((3, 3))
    _cof3(QccT, cofQc)
    H = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            H[i, j] = (
                (pt3 - pk2) * adjQ[i, j] - pt2 * Q[i, j] + pk1 * (c[i] * c[j]) + pk2 * cofQc[i, j]
            )
    diag = pt1 + pt2 * t1 - pk1 * k0
    for i in range(3):
        H[i, i] += diag
    # Back to the world: Q_b G_b = R_a (S_a Q' H S_a⁻¹) R_aᵀ; axial(R X Rᵀ) = R axial(X).
    X = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            X[i, j] = (Q[i, 0] * H[0, j] + Q[i, 1] * H[1, j] + Q[i, 2] * H[2, j]) * (
                sa[p, i] / sa[p, j]
            )
    ax0 = 2.0 * (X[1, 2] - X[2, 1])
    ax1 = 2.0 * (X[2, 0] - X[0, 2])
    ax2 = 2.0 * (X[0, 1] - X[1, 0])
    hs = np.empty(3)
    for i in range(3):
        hs[i] = (2 * pk0 * c[i] + pk1 * (2 * Qc[i] - 2 * t1 * c[i]) + 2 * pk2 * aQc[i]) / sa[p, i]
    for i in range(3):
        wb = Ra_[i, 0] * ax0 + Ra_[i, 1] * ax1 + Ra_[i, 2] * ax2
        cbg = Ra_[i, 0] * hs[0] + Ra_[i, 1] * hs[1] + Ra_[i, 2] * hs[2]
        d_wb[p, i] = wb
        d_cb[p, i] = cbg
        d_ca[p, i] = -cbg
    # Rigid invariance: d_wa = −d_wb − r × d_cb.
    d_wa[p, 0] = -d_wb[p, 0] - (r[1] * d_cb[p, 2] - r[2] * d_cb[p, 1])
    d_wa[p, 1] = -d_wb[p, 1] - (r[2] * d_cb[p, 0] - r[0] * d_cb[p, 2])
    d_wa[p, 2] = -d_wb[p, 2] - (r[0] * d_cb[p, 1] - r[1] * d_cb[p, 0])
    _finite_row(p, value, d_ca, d_wa, d_cb, d_wb)


# ------------------------------------------------------------------------------ batch


@njit(**_JIT)
def pair_barriers(ca, Ra, sa, cb, Rb, sb):
    """(value, d_ca, d_wa, d_cb, d_wb) of P pairs, row by row; the dimension from ``ca``.

    ca, cb (P,d), Ra, Rb (P,d,d), sa, sb (P,d) float64 C-contiguous, d = 2 or 3; a region
    sphere is the b side with R = I and semi-axes r. Shapes as ``pair_barrier``'s ``Barrier``.
    """
    P, d = ca.shape
    w = 1 if d == 2 else 3
    value = np.empty(P)
    d_ca = np.empty((P, d))
    d_cb = np.empty((P, d))
    d_wa = np.empty((P, w))
    d_wb = np.empty((P, w))
    for p in range(P):
        if d == 2:
            barrier_row_2d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb)
        else:
            barrier_row_3d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb)
    return value, d_ca, d_wa, d_cb, d_wb
