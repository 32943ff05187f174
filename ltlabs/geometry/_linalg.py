"""Small vectorised linear algebra used by the geometry kernels (batched over a leading axis)."""

from __future__ import annotations

import numpy as np


def det2(X: np.ndarray) -> np.ndarray:
    """Determinant of (..., 2, 2) matrices."""
    return X[..., 0, 0] * X[..., 1, 1] - X[..., 0, 1] * X[..., 1, 0]


def inv2(X: np.ndarray) -> np.ndarray:
    """Inverse of (..., 2, 2) matrices."""
    adj = np.empty_like(X)
    adj[..., 0, 0] = X[..., 1, 1]
    adj[..., 1, 1] = X[..., 0, 0]
    adj[..., 0, 1] = -X[..., 0, 1]
    adj[..., 1, 0] = -X[..., 1, 0]
    return adj / det2(X)[..., None, None]


def adj2(X: np.ndarray) -> np.ndarray:
    """Adjugate of (..., 2, 2) matrices."""
    adj = np.empty_like(X)
    adj[..., 0, 0] = X[..., 1, 1]
    adj[..., 1, 1] = X[..., 0, 0]
    adj[..., 0, 1] = -X[..., 0, 1]
    adj[..., 1, 0] = -X[..., 1, 0]
    return adj


def cof3(X: np.ndarray) -> np.ndarray:
    """Cofactor matrix of (..., 3, 3) matrices (= adjugate transposed; symmetric in, symmetric out)."""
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


def det3(X: np.ndarray) -> np.ndarray:
    """Determinant of (..., 3, 3) matrices."""
    return (
        X[..., 0, 0] * (X[..., 1, 1] * X[..., 2, 2] - X[..., 1, 2] * X[..., 2, 1])
        - X[..., 0, 1] * (X[..., 1, 0] * X[..., 2, 2] - X[..., 1, 2] * X[..., 2, 0])
        + X[..., 0, 2] * (X[..., 1, 0] * X[..., 2, 1] - X[..., 1, 1] * X[..., 2, 0])
    )


def inner(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Frobenius inner product ⟨X, Y⟩ = tr(Xᵀ Y) over the last two axes."""
    return np.sum(X * Y, axis=(-2, -1))


def matmul(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Batched product of small matrices by broadcasting (faster than np.matmul for 2×2, 3×3)."""
    return np.sum(X[..., :, :, None] * Y[..., None, :, :], axis=-2)


def axial(M: np.ndarray) -> np.ndarray:
    """Vector m with tr([ω]× M) = ω·m for every ω: (..., 3, 3) → (..., 3); (..., 2, 2) → (..., 1)."""
    if M.shape[-1] == 2:
        return (M[..., 0, 1] - M[..., 1, 0])[..., None]
    return np.stack(
        [M[..., 1, 2] - M[..., 2, 1], M[..., 2, 0] - M[..., 0, 2], M[..., 0, 1] - M[..., 1, 0]],
        axis=-1,
    )


def cross2(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """r × v: (..., 3) → (..., 3); planar (..., 2) → (..., 1) (the z component)."""
    if r.shape[-1] == 2:
        return (r[..., 0] * v[..., 1] - r[..., 1] * v[..., 0])[..., None]
    return np.cross(r, v)


def horner(coef: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and derivative of polynomials ``coef (P, n+1)`` (highest degree first) at ``x (P,)``."""
    f = coef[:, 0].copy()
    df = np.zeros_like(x)
    for k in range(1, coef.shape[1]):
        df = df * x + f
        f = f * x + coef[:, k]
    return f, df


def real_roots_quadratic(a, b, c):
    """Real roots of a x² + b x + c (a ≠ 0) as (P, 2), NaN where complex."""
    disc = b * b - 4 * a * c
    sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
    # Numerically stable form: q = -(b + sign(b) sqrt(disc)) / 2.
    q = -0.5 * (b + np.where(b >= 0, sq, -sq))
    r1 = q / a
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = np.where(q != 0, c / q, r1)
    return np.stack([r1, r2], axis=-1)


def real_roots_cubic(a, b, c, d):
    """Real roots of a x³ + b x² + c x + d (a ≠ 0) as (P, 3), NaN where complex.

    Closed form (trigonometric for three real roots, Cardano for one), then two Newton
    steps on the original cubic to remove the cancellation of the closed form.
    """
    B, C, D = b / a, c / a, d / a
    p = C - B * B / 3
    q = 2 * B**3 / 27 - B * C / 3 + D
    disc = (q / 2) ** 2 + (p / 3) ** 3
    three = disc <= 0
    m = 2 * np.sqrt(np.maximum(-p / 3, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        arg = np.where(m > 0, 3 * q / (p * m), 0.0)
    theta = np.arccos(np.clip(arg, -1, 1)) / 3
    k = np.arange(3) * (2 * np.pi / 3)
    t3 = m[:, None] * np.cos(theta[:, None] - k[None, :])
    sq = np.sqrt(np.maximum(disc, 0))
    t1 = np.cbrt(-q / 2 + sq) + np.cbrt(-q / 2 - sq)
    t = np.where(three[:, None], t3, np.stack([t1, np.full_like(t1, np.nan), t1 * np.nan], -1))
    x = t - (B / 3)[:, None]
    for _ in range(2):
        f = ((x + B[:, None]) * x + C[:, None]) * x + D[:, None]
        df = (3 * x + 2 * B[:, None]) * x + C[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(df != 0, f / df, 0.0)
        x = x - np.where(np.isfinite(step), step, 0.0)
    return x


def bracketed_root(coef, lo, hi, x0, *, iters=80):
    """Root of each polynomial in (lo, hi) where it changes sign: safeguarded Newton.

    Newton steps that leave the current bracket are replaced by bisection, so the iteration
    always converges (linearly at worst, quadratically near a simple root).
    """
    lo = lo.copy()
    hi = hi.copy()
    flo, _ = horner(coef, lo)
    neg_lo = flo < 0
    x = np.clip(x0, lo, hi)
    for _ in range(iters):
        f, df = horner(coef, x)
        same = (f < 0) == neg_lo
        lo = np.where(same, x, lo)
        hi = np.where(same, hi, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = x - f / df
        bad = ~((xn > lo) & (xn < hi)) | ~np.isfinite(xn)
        xn = np.where(bad, 0.5 * (lo + hi), xn)
        done = (np.abs(xn - x) <= 4e-16 * np.abs(x) + 1e-300) | (f == 0)
        x = np.where(f == 0, x, xn)
        if done.all():
            break
    return x
