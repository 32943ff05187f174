"""Ellipsoids (3D) and ellipses (2D) as quadrics, their shadows, and the paper's cubic invariants.

A link of agent i is the ellipsoid E_{i_m} = {z : zᵀ E z ≤ 0}, z = [p; 1], with
E = T⁻ᵀ diag(a⁻², b⁻², c⁻², −1) T⁻¹ and T = [[R, p], [0, 1]] (paper Section II,
"Problem formulation"). The dual E⁻¹ = T diag(a², b², c², −1) Tᵀ is linear in the shape
Q = R diag(s²) Rᵀ, which is why every kernel here works on duals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ltlabs.geometry._linalg import cof3, det3, inner

PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


@dataclass(frozen=True, eq=False)
class Ellipsoid:
    """An ellipsoid (``dim`` 3) or ellipse (``dim`` 2) {p : (p−c)ᵀ R diag(s⁻²) Rᵀ (p−c) ≤ 1}.

    Parameters
    ----------
    semi_axes : (d,) positive semi-axes (a, b[, c]) along the columns of ``rotation``.
    rotation : (d, d) rotation matrix R (world ← body).
    center : (d,) centre p.

    Examples
    --------
    >>> e = Ellipsoid([2.0, 1.0], np.eye(2), [0.0, 0.0])
    >>> e.dim, float(e.quadric()[0, 0]), float(e.quadric()[2, 2])
    (2, 0.25, -1.0)
    """

    semi_axes: np.ndarray
    rotation: np.ndarray
    center: np.ndarray

    def __post_init__(self) -> None:
        s = np.asarray(self.semi_axes, dtype=float).reshape(-1)
        R = np.asarray(self.rotation, dtype=float)
        c = np.asarray(self.center, dtype=float).reshape(-1)
        d = s.size
        if d not in (2, 3) or R.shape != (d, d) or c.shape != (d,):
            raise ValueError(
                f"Ellipsoid needs semi_axes (d,), rotation (d,d), center (d,) with d in (2, 3); "
                f"got {s.shape}, {R.shape}, {c.shape}"
            )
        if not np.all(s > 0):
            raise ValueError(f"semi-axes must be positive, got {s}")
        if not np.allclose(R.T @ R, np.eye(d), atol=1e-8) or np.linalg.det(R) < 0:
            raise ValueError("rotation must be a proper rotation matrix (RᵀR = I, det R = +1)")
        object.__setattr__(self, "semi_axes", s)
        object.__setattr__(self, "rotation", R)
        object.__setattr__(self, "center", c)

    @property
    def dim(self) -> int:
        """2 for a planar ellipse, 3 for an ellipsoid."""
        return self.semi_axes.size

    def shape_matrix(self) -> np.ndarray:
        """Q = R diag(s²) Rᵀ (the dual's top-left block plus c cᵀ)."""
        result: np.ndarray = (self.rotation * self.semi_axes**2) @ self.rotation.T
        return result

    def quadric(self) -> np.ndarray:
        """E = T⁻ᵀ diag(s⁻², −1) T⁻¹, (d+1)×(d+1); zᵀ E z ≤ 0 inside (paper Sec. II)."""
        M = (self.rotation / self.semi_axes**2) @ self.rotation.T
        c = self.center
        Mc = M @ c
        d = self.dim
        E = np.empty((d + 1, d + 1))
        E[:d, :d] = M
        E[:d, d] = E[d, :d] = -Mc
        E[d, d] = c @ Mc - 1.0
        return E

    def dual(self) -> np.ndarray:
        """E⁻¹ = T diag(s², −1) Tᵀ = [[Q − c cᵀ, −c], [−cᵀ, −1]]."""
        return dual_matrix(self.shape_matrix(), self.center)

    def contains(self, p: Any) -> bool:
        """Whether the point p lies in the closed ellipsoid."""
        z = np.append(np.asarray(p, dtype=float), 1.0)
        return bool(z @ self.quadric() @ z <= 0)


def sphere(center: Any, radius: float) -> Ellipsoid:
    """Region sphere π_k = B(p_k, r_k) as an ellipsoid (identity rotation), dimension of ``center``.

    The paper's eq. (region matrix) writes T_{π_k} = [[I, p_k], [0, −r_k²]]; that matrix is not
    symmetric and zᵀ T z ≤ 0 is not the ball (it is |p|² + p·p_k ≤ r_k²). The quadric of the ball
    is [[I, −p_k], [−p_kᵀ, |p_k|² − r_k²]] = r_k² · ``sphere(p_k, r_k).quadric()`` (a positive
    factor, which changes none of the tests or barriers here).

    >>> 4.0 * sphere([1.0, 0.0, 0.0], 2.0).quadric()[3]
    array([-1., -0., -0., -3.])
    """
    c = np.asarray(center, dtype=float).reshape(-1)
    return Ellipsoid(np.full(c.size, float(radius)), np.eye(c.size), c)


def dual_matrix(Q: np.ndarray, c: np.ndarray) -> np.ndarray:
    """[[Q − c cᵀ, −c], [−cᵀ, −1]] for (..., k, k) shapes Q and (..., k) centres c."""
    k = Q.shape[-1]
    D = np.empty((*Q.shape[:-2], k + 1, k + 1))
    D[..., :k, :k] = Q - c[..., :, None] * c[..., None, :]
    D[..., :k, k] = -c
    D[..., k, :k] = -c
    D[..., k, k] = -1.0
    return D


def shadow(e: Ellipsoid, plane: str) -> Ellipsoid:
    """The shadow (orthogonal projection) of a 3D ellipsoid on ``plane`` ("xy", "xz", "yz").

    The shadow is all points of the plane hit by projecting some point of the ellipsoid; its
    dual is the sub-block of the 3D dual on (plane axes, w). Dropping a row and a column of the
    *quadric* instead gives the slice through the plane, which is smaller and wrong here.
    A planar ellipse's "xy" shadow is itself.
    """
    if e.dim == 2:
        if plane != "xy":
            raise ValueError(f"a planar ellipse has only the 'xy' plane, got {plane!r}")
        return e
    idx = list(PLANES[plane])
    Qs = e.shape_matrix()[np.ix_(idx, idx)]
    w, V = np.linalg.eigh(Qs)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    return Ellipsoid(np.sqrt(w), V, e.center[idx])


def normalize_conic(M: np.ndarray) -> np.ndarray:
    """M / |det M|^{1/n}: a positive rescaling to unit |det| (keeps the sign that the tests use)."""
    n = M.shape[-1]
    result: np.ndarray = M / np.abs(np.linalg.det(M))[..., None, None] ** (1.0 / n)
    return result


def characteristic_cubic(
    A: np.ndarray, B: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients (c3, c2, c1, c0) of f(λ) = det(λA − B) for 3×3 conics (batched).

    c3 = det A, c2 = −tr(adj(A) B), c1 = tr(A adj(B)), c0 = −det B (paper Prop. "cubic").
    """
    return det3(A), -inner(cof3(A), B), inner(A, cof3(B)), -det3(B)


def discriminant(c3: Any, c2: Any, c1: Any, c0: Any) -> Any:
    """Δ = 18 c3c2c1c0 − 4c2³c0 + c2²c1² − 4c3c1³ − 27c3²c0² (= c3⁴ Π (λi−λj)²).

    >>> float(discriminant(1.0, -6.0, 11.0, -6.0))   # roots 1, 2, 3: (1·1·2)² = 4
    4.0
    """
    return (
        18 * c3 * c2 * c1 * c0
        - 4 * c2**3 * c0
        + c2**2 * c1**2
        - 4 * c3 * c1**3
        - 27 * c3**2 * c0**2
    )


def delta(x: Any) -> np.ndarray:
    """δ(x) = x³ for x > 0, 0 otherwise: C² at 0 (paper eq. (delta) with φ_δ(x) = x³)."""
    x = np.asarray(x, dtype=float)
    return np.where(x > 0, x**3, 0.0)


def shadow_discriminant(a: Ellipsoid, b: Ellipsoid, plane: str = "xy") -> float:
    """Normalised Δ^s of det(λ E^s_a − E^s_b) on one plane (the paper's Δ^s_{i_m,j_l}).

    Both shadow conics are scaled to |det| = 1 (a positive factor), so Δ^s is invariant under
    any affine map of the plane applied to both shadows and of order (distance / size)⁸.
    """
    A = normalize_conic(shadow(a, plane).quadric())
    B = normalize_conic(shadow(b, plane).quadric())
    return float(discriminant(*characteristic_cubic(A, B)))
