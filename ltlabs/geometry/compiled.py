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
(x/0 → ±inf or NaN, as in numpy) instead of Python's ZeroDivisionError. Small matrices are
tuples (row-major), never arrays: an array allocation costs ≈ 0.1 µs, the whole 2D row ≈ 0.2 µs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from ltlabs.geometry.barriers import Barrier, broadcast_pairs
from ltlabs.geometry.jit import njit  # numba, with the shared cache (jit.py)

_jit = njit(cache=True, error_model="numpy")
_BIG = np.finfo(np.float64).max
_TWO_PI_3 = 2.0 * np.pi / 3.0

Array = npt.NDArray[np.float64]
#: A 3×3 matrix as its 9 entries, row by row (numba keeps them in registers).
M9 = tuple[float, float, float, float, float, float, float, float, float]
V3 = tuple[float, float, float]


# ------------------------------------------------------- 3×3 matrices as row-major 9-tuples


@_jit
def _mat(X: Array, p: int) -> M9:
    """Row p of a (P,3,3) array as a 9-tuple."""
    return (
        X[p, 0, 0], X[p, 0, 1], X[p, 0, 2],
        X[p, 1, 0], X[p, 1, 1], X[p, 1, 2],
        X[p, 2, 0], X[p, 2, 1], X[p, 2, 2],
    )  # fmt: skip


@_jit
def _mm(A: M9, B: M9) -> M9:
    """A B."""
    return (
        A[0] * B[0] + A[1] * B[3] + A[2] * B[6],
        A[0] * B[1] + A[1] * B[4] + A[2] * B[7],
        A[0] * B[2] + A[1] * B[5] + A[2] * B[8],
        A[3] * B[0] + A[4] * B[3] + A[5] * B[6],
        A[3] * B[1] + A[4] * B[4] + A[5] * B[7],
        A[3] * B[2] + A[4] * B[5] + A[5] * B[8],
        A[6] * B[0] + A[7] * B[3] + A[8] * B[6],
        A[6] * B[1] + A[7] * B[4] + A[8] * B[7],
        A[6] * B[2] + A[7] * B[5] + A[8] * B[8],
    )


@_jit
def _mtm(A: M9, B: M9) -> M9:
    """Aᵀ B."""
    return (
        A[0] * B[0] + A[3] * B[3] + A[6] * B[6],
        A[0] * B[1] + A[3] * B[4] + A[6] * B[7],
        A[0] * B[2] + A[3] * B[5] + A[6] * B[8],
        A[1] * B[0] + A[4] * B[3] + A[7] * B[6],
        A[1] * B[1] + A[4] * B[4] + A[7] * B[7],
        A[1] * B[2] + A[4] * B[5] + A[7] * B[8],
        A[2] * B[0] + A[5] * B[3] + A[8] * B[6],
        A[2] * B[1] + A[5] * B[4] + A[8] * B[7],
        A[2] * B[2] + A[5] * B[5] + A[8] * B[8],
    )


@_jit
def _gram(M: M9) -> M9:
    """M Mᵀ (``_linalg.gram``)."""
    g00 = M[0] * M[0] + M[1] * M[1] + M[2] * M[2]
    g11 = M[3] * M[3] + M[4] * M[4] + M[5] * M[5]
    g22 = M[6] * M[6] + M[7] * M[7] + M[8] * M[8]
    g01 = M[0] * M[3] + M[1] * M[4] + M[2] * M[5]
    g02 = M[0] * M[6] + M[1] * M[7] + M[2] * M[8]
    g12 = M[3] * M[6] + M[4] * M[7] + M[5] * M[8]
    return (g00, g01, g02, g01, g11, g12, g02, g12, g22)


@_jit
def _mv(A: M9, v0: float, v1: float, v2: float) -> V3:
    """A v."""
    return (
        A[0] * v0 + A[1] * v1 + A[2] * v2,
        A[3] * v0 + A[4] * v1 + A[5] * v2,
        A[6] * v0 + A[7] * v1 + A[8] * v2,
    )


@_jit
def _cof3(X: M9) -> M9:
    """Cofactor matrix (``_linalg.cof3``; symmetric stays symmetric)."""
    a, b, c, d, e, f, g, h, i = X
    return (
        e * i - f * h, f * g - d * i, d * h - e * g,
        c * h - b * i, a * i - c * g, b * g - a * h,
        b * f - c * e, c * d - a * f, a * e - b * d,
    )  # fmt: skip


@_jit
def _inner(X: M9, Y: M9) -> float:
    """Frobenius inner product ⟨X, Y⟩."""
    return (
        X[0] * Y[0] + X[1] * Y[1] + X[2] * Y[2]
        + X[3] * Y[3] + X[4] * Y[4] + X[5] * Y[5]
        + X[6] * Y[6] + X[7] * Y[7] + X[8] * Y[8]
    )  # fmt: skip


@_jit
def _add(X: M9, Y: M9) -> M9:
    return (
        X[0] + Y[0], X[1] + Y[1], X[2] + Y[2],
        X[3] + Y[3], X[4] + Y[4], X[5] + Y[5],
        X[6] + Y[6], X[7] + Y[7], X[8] + Y[8],
    )  # fmt: skip


@_jit
def _scale(x: float, X: M9) -> M9:
    return (
        x * X[0], x * X[1], x * X[2],
        x * X[3], x * X[4], x * X[5],
        x * X[6], x * X[7], x * X[8],
    )  # fmt: skip


@_jit
def _comb(x: float, X: M9, y: float, Y: M9, z: float, Z: M9) -> M9:
    """x X + y Y + z Z, entry by entry, summed left to right."""
    return (
        x * X[0] + y * Y[0] + z * Z[0], x * X[1] + y * Y[1] + z * Z[1],
        x * X[2] + y * Y[2] + z * Z[2], x * X[3] + y * Y[3] + z * Z[3],
        x * X[4] + y * Y[4] + z * Z[4], x * X[5] + y * Y[5] + z * Z[5],
        x * X[6] + y * Y[6] + z * Z[6], x * X[7] + y * Y[7] + z * Z[7],
        x * X[8] + y * Y[8] + z * Z[8],
    )  # fmt: skip


# ------------------------------------------------------------------ scalar root finding


@_jit
def _horner(coef: tuple[float, ...], x: float) -> tuple[float, float]:
    """Value and derivative at x of the polynomial ``coef`` (a tuple, highest degree first)."""
    f = coef[0]
    df = 0.0
    for k in range(1, len(coef)):
        df = df * x + f
        f = f * x + coef[k]
    return f, df


@_jit
def _root_scalar(coef: tuple[float, ...], lo: float, hi: float, x: float) -> float:
    """Safeguarded Newton root of ``coef`` in (lo, hi) where it changes sign: a step that
    leaves the bracket bisects instead; stops one step after a step ≤ 1e-9 |x|
    (``_linalg._root_scalar``, same steps and stopping rule)."""
    flo = 0.0
    for k in range(len(coef)):
        flo = flo * lo + coef[k]
    neg_lo = flo < 0
    # Python's min(max(x, lo), hi), NaN passing through as it does there.
    if lo > x:
        x = lo
    if hi < x:
        x = hi
    last = False
    for _ in range(100):
        f, df = _horner(coef, x)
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


@_jit
def _smallest_real_root_cubic(a: float, b: float, c: float, d: float) -> float:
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


# ------------------------------------------------------------------------ row outputs


@_jit
def _clean(g: Array, p: int) -> None:
    for k in range(g.shape[1]):
        if not math.isfinite(g[p, k]):
            g[p, k] = 0.0


@_jit
def _finite_row(p: int, value: Array, d_ca: Array, d_wa: Array, d_cb: Array, d_wb: Array) -> None:
    """``barriers._finite`` on row p: NaN value → 0, +inf → largest float, −inf → 0; every
    non-finite gradient entry → 0."""
    v = value[p]
    if math.isnan(v) or v == -math.inf:
        value[p] = 0.0
    elif v == math.inf:
        value[p] = _BIG
    _clean(d_ca, p)
    _clean(d_wa, p)
    _clean(d_cb, p)
    _clean(d_wb, p)


@_jit
def _zero_row(p: int, value: Array, d_ca: Array, d_wa: Array, d_cb: Array, d_wb: Array) -> None:
    value[p] = 0.0
    d_ca[p, :] = 0.0
    d_wa[p, :] = 0.0
    d_cb[p, :] = 0.0
    d_wb[p, :] = 0.0


# ------------------------------------------------------------------------------ 2D


@_jit
def _unit_side(
    c0: float,
    c1: float,
    o0: float,
    o1: float,
    s0: float,
    s1: float,
    R00: float,
    R01: float,
    R10: float,
    R11: float,
    inv: float,
) -> tuple[float, float, float, float, float, M9]:
    """One ellipse of the unit pair (``barriers._unit_pairs``): centre (c − o)/L, shape
    Q = R diag((s/L)²) Rᵀ (entry by entry as ``gram``), and its dual
    [[Q − c cᵀ, −c], [−cᵀ, −1]] (``ellipsoid.dual_matrix``)."""
    x0 = (c0 - o0) * inv
    x1 = (c1 - o1) * inv
    u0 = s0 * inv
    u1 = s1 * inv
    a, b = R00 * u0, R01 * u1
    c, d = R10 * u0, R11 * u1
    q00 = a * a + b * b
    q11 = c * c + d * d
    q01 = a * c + b * d
    D = (
        q00 - x0 * x0, q01 - x0 * x1, -x0,
        q01 - x1 * x0, q11 - x1 * x1, -x1,
        -x0, -x1, -1.0,
    )  # fmt: skip
    return x0, x1, q00, q01, q11, D


@_jit
def _dual_pose_grad2(
    f: float,
    G: M9,
    g: float,
    q00: float,
    q01: float,
    q11: float,
    x0: float,
    x1: float,
    L: float,
    d_c: Array,
    d_w: Array,
    p: int,
) -> None:
    """Pose gradient of ⟨f G, dD⟩ + ⟨g Q⁻¹, dQ⟩ of a planar dual D (``barriers._dual_pose_grad``):
    d_c = −2 (G11 c + g12) / L (back from unit-pair coordinates), d_w = 2 axial(Q (G11 + g Q⁻¹))."""
    G00, G01, G02 = f * G[0], f * G[1], f * G[2]
    G10, G11, G12 = f * G[3], f * G[4], f * G[5]
    d_c[p, 0] = -2.0 * (G00 * x0 + G01 * x1 + G02) / L
    d_c[p, 1] = -2.0 * (G10 * x0 + G11 * x1 + G12) / L
    det = q00 * q11 - q01 * q01
    g00 = G00 + g * (q11 / det)
    g01 = G01 + g * (-q01 / det)
    g10 = G10 + g * (-q01 / det)
    g11 = G11 + g * (q00 / det)
    # axial(M) = M01 − M10 with M = Q (G11 + g Q⁻¹).
    d_w[p, 0] = 2.0 * ((q00 * g01 + q01 * g11) - (q01 * g00 + q11 * g10))


@_jit
def barrier_row_2d(
    p: int,
    ca: Array,
    Ra: Array,
    sa: Array,
    cb: Array,
    Rb: Array,
    sb: Array,
    value: Array,
    d_ca: Array,
    d_wa: Array,
    d_cb: Array,
    d_wb: Array,
) -> None:
    """Row p of ``pair_barrier(..., kind="auto")`` in 2D: δ(Δ) gated by the exact test.

    Inputs ca, cb (P,2), Ra, Rb (P,2,2), sa, sb (P,2); outputs value (P,), d_ca, d_cb (P,2),
    d_wa, d_wb (P,1), row p overwritten.
    """
    # The pair moved to its midpoint and scaled by its largest semi-axis.
    L = max(max(sa[p, 0], sa[p, 1]), max(sb[p, 0], sb[p, 1]))
    inv = 1.0 / L
    o0 = 0.5 * (ca[p, 0] + cb[p, 0])
    o1 = 0.5 * (ca[p, 1] + cb[p, 1])
    xa0, xa1, qa00, qa01, qa11, Da = _unit_side(
        ca[p, 0], ca[p, 1], o0, o1, sa[p, 0], sa[p, 1],
        Ra[p, 0, 0], Ra[p, 0, 1], Ra[p, 1, 0], Ra[p, 1, 1], inv,
    )  # fmt: skip
    xb0, xb1, qb00, qb01, qb11, Db = _unit_side(
        cb[p, 0], cb[p, 1], o0, o1, sb[p, 0], sb[p, 1],
        Rb[p, 0, 0], Rb[p, 0, 1], Rb[p, 1, 0], Rb[p, 1, 1], inv,
    )  # fmt: skip
    Ca = _cof3(Da)
    Cb = _cof3(Db)
    # Cubic det(λD_a − D_b) with det D = −det Q in closed form (barriers._shadow_cubic).
    dqa = qa00 * qa11 - qa01 * qa01
    dqb = qb00 * qb11 - qb01 * qb01
    c3 = -dqa
    c2 = -_inner(Ca, Db)
    c1 = _inner(Da, Cb)
    c0 = dqb
    # Powers as products: numba lowers x**n to a libm pow call (≈ 25 ns each).
    c3s, c2s, c1s, c0s = c3 * c3, c2 * c2, c1 * c1, c0 * c0
    c2c, c1c = c2s * c2, c1s * c1
    raw = 18 * c3 * c2 * c1 * c0 - 4 * c2c * c0 + c2s * c1s - 4 * c3 * c1c - 27 * c3s * c0s
    # |det D| = det Q; Δ is homogeneous of degree 6 in each conic.
    dq = dqa * dqb
    norm = 1.0 / (dq * dq)
    Dn = norm * raw
    # Separated iff Δ > 0 and not all three roots positive (barriers._all_roots_positive).
    if not (Dn > 0 and not (-c2 / c3 > 0 and c1 / c3 > 0)):
        _zero_row(p, value, d_ca, d_wa, d_cb, d_wb)
        return
    Dn2 = Dn * Dn
    value[p] = Dn2 * Dn
    fac = 3 * Dn2
    D3 = 18 * c2 * c1 * c0 - 4 * c1c - 54 * c3 * c0s
    D2 = 18 * c3 * c1 * c0 - 12 * c2s * c0 + 2 * c2 * c1s
    D1 = 18 * c3 * c2 * c0 + 2 * c2s * c1 - 12 * c3 * c1s
    D0 = 18 * c3 * c2 * c1 - 4 * c2c - 54 * c3s * c0
    # ∂⟨cof A, B⟩/∂A = cof(A+B) − cof A − cof B (polarised cofactor).
    S = _cof3(_add(Da, Db))
    Pm = _comb(1.0, S, -1.0, Ca, -1.0, Cb)
    GA = _comb(D3, Ca, -D2, Pm, D1, Cb)
    GB = _comb(-D2, Ca, D1, Pm, -D0, Cb)
    f = fac * norm
    g = -2 * fac * Dn
    _dual_pose_grad2(f, GA, g, qa00, qa01, qa11, xa0, xa1, L, d_ca, d_wa, p)
    _dual_pose_grad2(f, GB, g, qb00, qb01, qb11, xb0, xb1, L, d_cb, d_wb, p)
    _finite_row(p, value, d_ca, d_wa, d_cb, d_wb)


# ------------------------------------------------------------------------------ 3D


@_jit
def barrier_row_3d(
    p: int,
    ca: Array,
    Ra: Array,
    sa: Array,
    cb: Array,
    Rb: Array,
    sb: Array,
    value: Array,
    d_ca: Array,
    d_wa: Array,
    d_cb: Array,
    d_wb: Array,
) -> None:
    """Row p of ``pair_barrier(..., kind="auto")`` in 3D: the pencil barrier.

    Inputs ca, cb (P,3), Ra, Rb (P,3,3), sa, sb (P,3); outputs value (P,), d_ca, d_cb, d_wa,
    d_wb (P,3), row p overwritten. b in a's unit frame (``barriers._relative``), the quartic
    q(μ) (``_pencil_poly``), its maximum on μ < 0 (``_critical_max``), the two negative roots
    by bracketed Newton, gradients by implicit differentiation of the roots.
    """
    A = _mat(Ra, p)
    sa0, sa1, sa2 = sa[p, 0], sa[p, 1], sa[p, 2]
    sb0, sb1, sb2 = sb[p, 0], sb[p, 1], sb[p, 2]
    M = _mtm(A, _mat(Rb, p))  # R_aᵀ R_b
    # Q' = N Nᵀ, N = S_a⁻¹ R_aᵀ R_b S_b; adj Q' = det Q' · M' M'ᵀ, M' = S_a R_aᵀ R_b S_b⁻¹.
    Q = _gram(
        (
            M[0] * sb0 / sa0, M[1] * sb1 / sa0, M[2] * sb2 / sa0,
            M[3] * sb0 / sa1, M[4] * sb1 / sa1, M[5] * sb2 / sa1,
            M[6] * sb0 / sa2, M[7] * sb1 / sa2, M[8] * sb2 / sa2,
        )
    )  # fmt: skip
    det = (sb0 * sb1 * sb2) / (sa0 * sa1 * sa2)
    det = det * det
    G = _gram(
        (
            M[0] * (sa0 / sb0), M[1] * (sa0 / sb1), M[2] * (sa0 / sb2),
            M[3] * (sa1 / sb0), M[4] * (sa1 / sb1), M[5] * (sa1 / sb2),
            M[6] * (sa2 / sb0), M[7] * (sa2 / sb1), M[8] * (sa2 / sb2),
        )
    )  # fmt: skip
    adjQ = _scale(det, G)
    r0, r1, r2 = cb[p, 0] - ca[p, 0], cb[p, 1] - ca[p, 1], cb[p, 2] - ca[p, 2]
    c0 = (A[0] * r0 + A[3] * r1 + A[6] * r2) / sa0
    c1 = (A[1] * r0 + A[4] * r1 + A[7] * r2) / sa1
    c2 = (A[2] * r0 + A[5] * r1 + A[8] * r2) / sa2
    # q(μ) = −μ⁴ + (1+t1−k0)μ³ − (t1+t2+k1)μ² + (t2+t3−k2)μ − t3 (σ = 1).
    k0 = c0 * c0 + c1 * c1 + c2 * c2
    t1 = Q[0] + Q[4] + Q[8]
    t2 = adjQ[0] + adjQ[4] + adjQ[8]
    t3 = det
    Qc = _mv(Q, c0, c1, c2)
    aQc = _mv(adjQ, c0, c1, c2)
    k1 = (c0 * Qc[0] + c1 * Qc[1] + c2 * Qc[2]) - t1 * k0
    k2 = c0 * aQc[0] + c1 * aQc[1] + c2 * aQc[2]
    coef = (-1.0, 1 + t1 - k0, -(t1 + t2 + k1), t2 + t3 - k2, -t3)
    # Smallest real critical point μ* (0 if not negative); separated iff q(μ*) > 0.
    ms = _smallest_real_root_cubic(4 * coef[0], 3 * coef[1], 2 * coef[2], coef[3])
    if not (math.isfinite(ms) and ms < 0):
        ms = 0.0
    qs = _horner(coef, ms)[0]
    if not qs > 0:
        _zero_row(p, value, d_ca, d_wa, d_cb, d_wb)
        return
    # First Newton guesses μ* ∓ sqrt(2 q* / |q''(μ*)|) (exact for a parabola).
    aq2 = abs(_horner((12 * coef[0], 6 * coef[1], 2 * coef[2]), ms)[0])
    if aq2 < 1e-300:
        aq2 = 1e-300
    h = math.sqrt(2 * qs / aq2)
    lo = 0.0
    for k in range(1, 5):
        x = abs(coef[k] / coef[0])
        if x > lo or math.isnan(x):
            lo = x
    lo = -(1 + lo)
    mu2 = _root_scalar(coef, ms, 0.0, ms + h if h < 0.25 * abs(ms) else 0.0)
    mu1 = _root_scalar(coef, lo, ms, ms - h)
    gap = mu1 - mu2
    value[p] = gap * gap / (mu1 * mu2)
    # r = μ1/μ2 + μ2/μ1 − 2; dμ_i = −σ ∂p(μ_i) / q'(μ_i) (implicit function theorem).
    mu1s, mu2s = mu1 * mu1, mu2 * mu2
    w1 = -(1 / mu2 - mu2 / mu1s) / _horner(coef, mu1)[1]
    w2 = -(1 / mu1 - mu1 / mu2s) / _horner(coef, mu2)[1]
    m1 = w1 + w2
    m2 = w1 * mu1 + w2 * mu2
    m3 = w1 * mu1s + w2 * mu2s
    m4 = w1 * (mu1s * mu1) + w2 * (mu2s * mu2)
    pt1, pt2, pt3 = m4 - m3, m2 - m3, m2 - m1
    pk0, pk1, pk2 = -m4, -m3, -m2
    # H = ∂p/∂t1 I + ∂p/∂t2 (t1 I − Q) + ∂p/∂t3 adj Q + ∂p/∂k1 (c cᵀ − k0 I)
    #   + ∂p/∂k2 (adj(Q + c cᵀ) − adj Q).
    ccT = (
        c0 * c0, c0 * c1, c0 * c2,
        c1 * c0, c1 * c1, c1 * c2,
        c2 * c0, c2 * c1, c2 * c2,
    )  # fmt: skip
    H3 = _comb(pt3 - pk2, adjQ, -pt2, Q, pk1, ccT)
    K = _cof3(_add(Q, ccT))
    diag = pt1 + pt2 * t1 - pk1 * k0
    H = (
        H3[0] + pk2 * K[0] + diag, H3[1] + pk2 * K[1], H3[2] + pk2 * K[2],
        H3[3] + pk2 * K[3], H3[4] + pk2 * K[4] + diag, H3[5] + pk2 * K[5],
        H3[6] + pk2 * K[6], H3[7] + pk2 * K[7], H3[8] + pk2 * K[8] + diag,
    )  # fmt: skip
    # Back to the world: Q_b G_b = R_a (S_a Q' H S_a⁻¹) R_aᵀ; axial(R X Rᵀ) = R axial(X).
    X = _mm(Q, H)
    ax0 = 2.0 * (X[5] * (sa1 / sa2) - X[7] * (sa2 / sa1))
    ax1 = 2.0 * (X[6] * (sa2 / sa0) - X[2] * (sa0 / sa2))
    ax2 = 2.0 * (X[1] * (sa0 / sa1) - X[3] * (sa1 / sa0))
    h0 = (2 * pk0 * c0 + pk1 * (2 * Qc[0] - 2 * t1 * c0) + 2 * pk2 * aQc[0]) / sa0
    h1 = (2 * pk0 * c1 + pk1 * (2 * Qc[1] - 2 * t1 * c1) + 2 * pk2 * aQc[1]) / sa1
    h2 = (2 * pk0 * c2 + pk1 * (2 * Qc[2] - 2 * t1 * c2) + 2 * pk2 * aQc[2]) / sa2
    wb = _mv(A, ax0, ax1, ax2)
    gb = _mv(A, h0, h1, h2)
    for i in range(3):
        d_wb[p, i] = wb[i]
        d_cb[p, i] = gb[i]
        d_ca[p, i] = -gb[i]
    # Rigid invariance: d_wa = −d_wb − r × d_cb.
    d_wa[p, 0] = -wb[0] - (r1 * gb[2] - r2 * gb[1])
    d_wa[p, 1] = -wb[1] - (r2 * gb[0] - r0 * gb[2])
    d_wa[p, 2] = -wb[2] - (r0 * gb[1] - r1 * gb[0])
    _finite_row(p, value, d_ca, d_wa, d_cb, d_wb)


# ------------------------------------------------------------------------------ batch


@_jit
def pair_barriers(
    ca: Array, Ra: Array, sa: Array, cb: Array, Rb: Array, sb: Array
) -> tuple[Array, Array, Array, Array, Array]:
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


def pair_barrier_compiled(ca: Any, Ra: Any, sa: Any, cb: Any, Rb: Any, sb: Any) -> Barrier:
    """``pair_barrier(..., kind="auto")`` through the compiled rows, from Python.

    Same inputs (single poses broadcast) and the same :class:`~ltlabs.geometry.Barrier`.
    """
    pose = [
        np.ascontiguousarray(x, dtype=np.float64) for x in broadcast_pairs(ca, Ra, sa, cb, Rb, sb)
    ]
    return Barrier(*pair_barriers(*pose))
