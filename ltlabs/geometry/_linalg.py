"""Small vectorised linear algebra used by the geometry kernels (batched over a leading axis)."""

from __future__ import annotations

from typing import Any

import numpy as np


def det2(X: np.ndarray) -> np.ndarray:
    """Determinant of (..., 2, 2) matrices."""
    result: np.ndarray = X[..., 0, 0] * X[..., 1, 1] - X[..., 0, 1] * X[..., 1, 0]
    return result


def adj2(X: np.ndarray) -> np.ndarray:
    """Adjugate of (..., 2, 2) matrices."""
    adj = np.empty_like(X)
    adj[..., 0, 0] = X[..., 1, 1]
    adj[..., 1, 1] = X[..., 0, 0]
    adj[..., 0, 1] = -X[..., 0, 1]
    adj[..., 1, 0] = -X[..., 1, 0]
    return adj


def inv2(X: np.ndarray) -> np.ndarray:
    """Inverse of (..., 2, 2) matrices."""
    result: np.ndarray = adj2(X) / det2(X)[..., None, None]
    return result


def cof3(X: np.ndarray) -> np.ndarray:
    """Cofactor matrix of (..., 3, 3) matrices (adjugate transposed; symmetric stays symmetric)."""
    a, b, c = X[..., 0, 0], X[..., 0, 1], X[..., 0, 2]
    d, e, f = X[..., 1, 0], X[..., 1, 1], X[..., 1, 2]
    g, h, i = X[..., 2, 0], X[..., 2, 1], X[..., 2, 2]
    C = np.empty_like(X)
    C[..., 0, 0] = e * i - f * h
    C[..., 0, 1] = f * g - d * i
    C[..., 0, 2] = d * h - e * g
    C[..., 1, 0] = c * h - b * i
    C[..., 1, 1] = a * i - c * g
    C[..., 1, 2] = b * g - a * h
    C[..., 2, 0] = b * f - c * e
    C[..., 2, 1] = c * d - a * f
    C[..., 2, 2] = a * e - b * d
    return C


def gram(M: np.ndarray) -> np.ndarray:
    """M Mᵀ of (P, k, k) matrices, k = 2 or 3, entry by entry (2–5× faster than a batched
    matmul on such small matrices)."""
    if M.shape[-1] == 2:
        a, b, c, d = M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]
        G = np.empty_like(M)
        G[:, 0, 0] = a * a + b * b
        G[:, 1, 1] = c * c + d * d
        G[:, 0, 1] = G[:, 1, 0] = a * c + b * d
        return G
    a, b, c = M[:, 0, 0], M[:, 0, 1], M[:, 0, 2]
    d, e, f = M[:, 1, 0], M[:, 1, 1], M[:, 1, 2]
    g, h, i = M[:, 2, 0], M[:, 2, 1], M[:, 2, 2]
    G = np.empty_like(M)
    G[:, 0, 0] = a * a + b * b + c * c
    G[:, 1, 1] = d * d + e * e + f * f
    G[:, 2, 2] = g * g + h * h + i * i
    G[:, 0, 1] = G[:, 1, 0] = a * d + b * e + c * f
    G[:, 0, 2] = G[:, 2, 0] = a * g + b * h + c * i
    G[:, 1, 2] = G[:, 2, 1] = d * g + e * h + f * i
    return G


def det3(X: np.ndarray) -> np.ndarray:
    """Determinant of (..., 3, 3) matrices."""
    result: np.ndarray = (
        X[..., 0, 0] * (X[..., 1, 1] * X[..., 2, 2] - X[..., 1, 2] * X[..., 2, 1])
        - X[..., 0, 1] * (X[..., 1, 0] * X[..., 2, 2] - X[..., 1, 2] * X[..., 2, 0])
        + X[..., 0, 2] * (X[..., 1, 0] * X[..., 2, 1] - X[..., 1, 1] * X[..., 2, 0])
    )
    return result


def inner(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Frobenius inner product ⟨X, Y⟩ = tr(Xᵀ Y) over the last two axes."""
    result: np.ndarray = np.sum(X * Y, axis=(-2, -1))
    return result


def matmul(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Batched product of small matrices."""
    result: np.ndarray = np.matmul(X, Y)
    return result


def matvec(X: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Batched matrix-vector product (..., n, n) × (..., n)."""
    result: np.ndarray = np.matmul(X, v[..., None])[..., 0]
    return result


def axial(M: np.ndarray) -> np.ndarray:
    """m with tr([ω]× M) = ω·m for all ω: (..., 3, 3) → (..., 3); (..., 2, 2) → (..., 1)."""
    if M.shape[-1] == 2:
        result: np.ndarray = (M[..., 0, 1] - M[..., 1, 0])[..., None]
        return result
    return np.stack(
        [M[..., 1, 2] - M[..., 2, 1], M[..., 2, 0] - M[..., 0, 2], M[..., 0, 1] - M[..., 1, 0]],
        axis=-1,
    )


def cross2(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """r × v: (..., 3) → (..., 3); planar (..., 2) → (..., 1) (the z component)."""
    if r.shape[-1] == 2:
        result: np.ndarray = (r[..., 0] * v[..., 1] - r[..., 1] * v[..., 0])[..., None]
        return result
    return np.cross(r, v)


def horner(coef: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and derivative of polynomials ``coef (P, n+1)`` (highest first) at ``x (P,)``."""
    return _horner_t(coef.T, x)


def real_roots_quadratic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Real roots of a x² + b x + c (a ≠ 0) as (P, 2), NaN where complex."""
    disc = b * b - 4 * a * c
    sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
    # Numerically stable form: q = -(b + sign(b) sqrt(disc)) / 2.
    q = -0.5 * (b + np.where(b >= 0, sq, -sq))
    r1 = q / a
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = np.where(q != 0, c / q, r1)
    return np.stack([r1, r2], axis=-1)


def smallest_real_root_cubic(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray
) -> np.ndarray:
    """Smallest real root of a x³ + b x² + c x + d (a ≠ 0), vectorised.

    Closed form (trigonometric branch k = 2 for three real roots, Cardano for one), then two
    Newton steps on the cubic to remove the cancellation of the closed form.
    """
    B, C, D = b / a, c / a, d / a
    B3 = B / 3
    p = C - B * B3
    q = (2 * B3 * B3 - C) * B3 + D
    disc = 0.25 * q * q + p * p * p / 27
    three = disc <= 0
    m = 2 * np.sqrt(np.maximum(-p / 3, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        arg = np.where(m > 0, 3 * q / (p * m), 0.0)
    t_three = m * np.cos(np.arccos(np.clip(arg, -1, 1)) / 3 + 2 * np.pi / 3)
    if three.all():
        t = t_three
    else:
        sq = np.sqrt(np.maximum(disc, 0))
        t = np.where(three, t_three, np.cbrt(-q / 2 + sq) + np.cbrt(-q / 2 - sq))
    x = t - B3
    for _ in range(2):
        f = ((x + B) * x + C) * x + D
        df = (3 * x + 2 * B) * x + C
        with np.errstate(divide="ignore", invalid="ignore"):
            step = f / df
        x = x - np.where(np.isfinite(step), step, 0.0)
    result: np.ndarray = x
    return result


def _horner_t(coefT: np.ndarray, x: Any) -> tuple[Any, Any]:
    """Value and derivative for coefficients given as (n+1, P) rows (highest degree first)."""
    f = coefT[0] * np.ones_like(x)
    df = np.zeros_like(x)
    for row in coefT[1:]:
        df = df * x + f
        f = f * x + row
    return f, df


def _root_scalar(coef: Any, lo: float, hi: float, x: float, iters: int = 100) -> float:
    """Scalar twin of :func:`bracketed_root` (same steps, same stopping rule)."""
    flo = 0.0
    for c in coef:
        flo = flo * lo + c
    neg_lo = flo < 0
    x = min(max(x, lo), hi)
    last = False
    for _ in range(iters):
        f = coef[0]
        df = 0.0
        for c in coef[1:]:
            df = df * x + f
            f = f * x + c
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


def _newton_bisect_step(
    coefT: np.ndarray, x: np.ndarray, lo: np.ndarray, hi: np.ndarray, neg_lo: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One safeguarded Newton step: shrink the bracket to the sign change, then take the Newton
    step, or bisect where it leaves the bracket. Returns (x, lo, hi, f(x before the step))."""
    f, df = _horner_t(coefT, x)
    same = (f < 0) == neg_lo
    lo = np.where(same, x, lo)
    hi = np.where(same, hi, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        xn = x - f / df
    bad = ~((xn >= lo) & (xn <= hi)) | ~np.isfinite(xn)
    return np.where(f == 0, x, np.where(bad, 0.5 * (lo + hi), xn)), lo, hi, f


def bracketed_root(
    coef: np.ndarray, lo: np.ndarray, hi: np.ndarray, x0: np.ndarray, *, iters: int = 100
) -> np.ndarray:
    """Root of each polynomial ``coef (P, n+1)`` in (lo, hi) where it changes sign.

    Safeguarded Newton: a step that leaves the current bracket is replaced by bisection, so the
    iteration always converges (linearly at worst, quadratically near a simple root). A root is
    frozen one Newton step after its step fell below 1e-9 |x|; only unfrozen roots are iterated.
    """
    if coef.shape[0] <= 16:
        # Few pairs: plain floats cost far less than numpy calls on tiny arrays.
        return np.array(
            [
                _root_scalar(c, a, b, x)
                for c, a, b, x in zip(
                    coef.tolist(), lo.tolist(), hi.tolist(), x0.tolist(), strict=True
                )
            ]
        )
    coefT = np.ascontiguousarray(coef.T)
    x = np.clip(x0, lo, hi).astype(float)
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    neg_lo = _horner_t(coefT, lo)[0] < 0
    act = np.arange(x.size)
    last = np.zeros(x.size, dtype=bool)
    # The first steps run on the full arrays (nearly all roots need them), no index gathering.
    for _ in range(3):
        x, lo, hi, _ = _newton_bisect_step(coefT, x, lo, hi, neg_lo)
    for _ in range(iters):
        if act.size == 0:
            break
        xa = x[act]
        xn, la, ha, f = _newton_bisect_step(coefT[:, act], xa, lo[act], hi[act], neg_lo[act])
        small = (np.abs(xn - xa) <= 1e-9 * np.abs(xa) + 1e-300) | (f == 0)
        x[act], lo[act], hi[act] = xn, la, ha
        # Newton converges quadratically: after a step ≤ 1e-9 |x|, one more step is exact.
        keep = ~last[act]
        last[act] = small
        act = act[keep]
    result: np.ndarray = x
    return result
