"""The :class:`Robot` of one agent: a Pinocchio model with Euclidean q, its link ellipsoids,
Jacobians, manipulability and Lagrangian dynamics (paper eq. dynamics).

Coordinates: q = (x, y, arm joints...), nq = nv; the first ``n_base`` = 2 entries are the base's
chained prismatic x and y joints (paper Section III: the free-flyer/planar joints of Pinocchio are
not Euclidean, the paper's ‖q‖ and ∇_q assume they are).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from ltlabs.errors import SpecError
from ltlabs.robots.fitting import farthest_distance

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

# Task-space rows of a 6-row LOCAL_WORLD_ALIGNED Jacobian (vx, vy, vz, wx, wy, wz).
PLANAR_TASK_ROWS = (0, 1, 5)

#: det(J Jᵀ) at or below this is a singular configuration (Problem 1's det ≠ 0 with rounding):
#: the one threshold of the start check and the run's singularity monitor.
SINGULAR = 1e-9
SPATIAL_TASK_ROW_CANDIDATES = ((0, 1, 2, 3, 4, 5), (0, 1, 2, 5), (0, 1, 2))


def _lapack() -> tuple[Any, Any]:
    """scipy's LAPACK Cholesky, imported on first use: scipy.linalg costs ≈ 0.4 s of start-up
    that ``ltlabs check`` and ``plan`` do not need."""
    global _LAPACK
    if _LAPACK is None:
        from scipy.linalg.lapack import dpotrf, dpotrs

        _LAPACK = (dpotrf, dpotrs)
    return _LAPACK


_LAPACK: tuple[Any, Any] | None = None


class Kinematics(NamedTuple):
    """Link ellipsoid poses and their Jacobians at one configuration.

    ``centers (L,d)``, ``rotations (L,d,d)`` (columns: the ellipsoid's axes in the world),
    ``J_lin (L,d,nq)``, ``J_ang (L,w,nq)`` (LOCAL_WORLD_ALIGNED: ċ = J_lin q̇, Ṙ = [J_ang q̇]× R;
    w = 1 in 2D, the rate about z), ``base (d,)`` = p_B(q), ``J_base (d,nq)`` (read-only).
    The arrays are fresh for every call (views into two per-call buffers).
    """

    centers: np.ndarray
    rotations: np.ndarray
    J_lin: np.ndarray
    J_ang: np.ndarray
    base: np.ndarray
    J_base: np.ndarray


@dataclass(frozen=True)
class LinkInfo:
    """One link ellipsoid: a Pinocchio OP_FRAME at its centre, axes along its semi-axes."""

    name: str
    frame_id: int
    semi_axes: tuple[float, float, float]


class Robot:
    """One agent's model. Build it with :func:`ltlabs.robots.build_robot`.

    Attributes
    ----------
    model, data : pinocchio.Model, pinocchio.Data
    nq : int
        Number of coordinates (= nv).
    n_base : int
        Base coordinates at the front of q (x, y).
    dim : int
        Workspace dimension (2 or 3); centres, rotations and Jacobian rows are of this dimension.
    link_names : tuple[str, ...]
        Link 0 is the base ellipsoid.
    link_semi_axes : (L, d) array
    adjacent_pairs : tuple[tuple[int, int], ...]
        Link index pairs joined by a joint (parent, child), including base–first link. Their
        ellipsoids overlap by construction (the joint sits inside both), so they are excluded from
        self-collision.
    touching_pairs : tuple[tuple[int, int], ...]
        Non-adjacent pairs whose ellipsoids overlap in the reference pose q = 0 (base at the
        origin, every joint at 0; for URDF robots the locked joints sit at their neutral value),
        computed once at build with the exact separation test. Robotics' SRDF convention
        (``disable_collisions`` with reason "Default"): pairs that touch at rest (fingers in the
        palm, covers on the torso) are not monitored; a barrier on them would be 0 from the start.
    self_collision_pairs : tuple[tuple[int, int], ...]
        All other pairs (i < j), i.e. the non-adjacent pairs separated at q = 0: the one set the
        start check, the controller's β and the monitors keep apart.
    torque_limit : (nq,) array or None
        |τ_k| bound per coordinate (base forces, then joint torques) from ``robot.torque_limit``
        of the spec (set by :func:`ltlabs.robots.build_robot`); None: unlimited.
    d_B_bar : float
        d̄_B of paper Section III: max over q of the distance from p_B(q) to the agent's volume.
        ``d_B_bar_exact`` says whether it is the exact supremum or an upper bound.
    task_rows : tuple[int, ...]
        Rows (of vx, vy, vz, wx, wy, wz) of the end-effector Jacobian used by
        :meth:`manipulability`.
    ee_frame : int
        Pinocchio frame id of the end effector.
    collision_model : pinocchio.GeometryModel or None
        URDF robots: the collision geometry on ``model`` (what the link ellipsoids enclose); URDF
        robots also carry ``link_geometries`` (collision object names per link), ``locked_joints``
        and ``urdf_path``.
    """

    def __init__(
        self,
        model: pin.Model,
        links: list[LinkInfo],
        *,
        dim: int,
        n_base: int,
        base_height: float,
        ee_frame: int,
        adjacent_pairs: list[tuple[int, int]],
        task_rows: tuple[int, ...] | None = None,
        kind: str = "",
        collision_model: pin.GeometryModel | None = None,
        d_B_bar_exact: bool = False,
    ):
        if dim not in (2, 3):
            raise SpecError("workspace.dim", f"expected 2 or 3, got {dim!r}")
        self.model = model
        self.data = model.createData()
        self.kind = kind
        self.torque_limit: np.ndarray | None = None
        self.dim = dim
        self.nq = model.nq
        if model.nq != model.nv:
            raise SpecError("robot", "the model's configuration is not Euclidean (nq != nv)")
        self.n_base = n_base
        self.base_height = float(base_height)
        self.links = tuple(links)
        self.link_names = tuple(li.name for li in links)
        self.link_frames = tuple(li.frame_id for li in links)
        self._n_links = len(links)
        semi3 = np.array([li.semi_axes for li in links], dtype=float)
        self.link_semi_axes = semi3[:, :dim].copy()
        self.adjacent_pairs = tuple(sorted({(min(a, b), max(a, b)) for a, b in adjacent_pairs}))
        self.ee_frame = ee_frame
        self.collision_model = collision_model
        self._ang = slice(5, 6) if dim == 2 else slice(3, 6)
        J_base = np.zeros((dim, self.nq))
        J_base[0, 0] = J_base[1, 1] = 1.0
        J_base.flags.writeable = False
        self._J_base = J_base
        self._base0 = np.zeros(dim)
        if dim == 3:
            self._base0[2] = self.base_height
        self.task_rows = tuple(task_rows) if task_rows is not None else self._generic_task_rows()
        self._setup_manipulability()
        self.touching_pairs, self.self_collision_pairs = self._self_collision_pairs()
        self.d_B_bar = self._d_B_bar()
        self.d_B_bar_exact = bool(d_B_bar_exact)

    def __repr__(self) -> str:
        return (
            f"Robot(kind={self.kind!r}, dim={self.dim}, nq={self.nq}, "
            f"links={len(self.link_names)}, d_B_bar={self.d_B_bar:.6g})"
        )

    # ----------------------------------------------------------------- configuration
    #: Joints the model holds rigid (URDF ``robot.hold_joints``): (position in ``start.joints``,
    #: the angle it is held at); ``start.joints`` lists them, q does not.
    held_start: tuple[tuple[int, float], ...] = ()

    @property
    def n_start_joints(self) -> int:
        """How many joint angles ``start.joints`` gives: q's joints and the held ones."""
        return int(self.nq) - self.n_base + len(self.held_start)

    def q_from(self, base: Any, joints: Any = ()) -> np.ndarray:
        """q from a base position (x, y) (or (x, y, z) in 3D, z = the fixed base height) and the
        arm joints (empty: all zero; or :attr:`n_start_joints` of them, the held joints'
        entries at the angles the model holds them at)."""
        base = np.asarray(base, dtype=float).ravel()
        if base.size == 3 and self.dim == 3:
            if abs(base[2] - self.base_height) > 1e-9:
                raise SpecError(
                    "start_base",
                    f"the base moves at the fixed height {self.base_height}, got z = {base[2]}",
                )
            base = base[:2]
        if base.size != self.n_base:
            raise SpecError("start_base", f"expected {self.n_base} coordinates, got {base.size}")
        joints = np.asarray(joints, dtype=float).ravel()
        n_arm = self.nq - self.n_base
        if joints.size == 0:
            joints = np.zeros(n_arm)
        if self.held_start and joints.size == self.n_start_joints:
            joints = self._without_held(joints)
        if joints.size != n_arm:
            raise SpecError("start_joints", f"expected {n_arm} joint values, got {joints.size}")
        return np.concatenate([base, joints])

    def _without_held(self, joints: np.ndarray) -> np.ndarray:
        """The start joints without the held ones, which must be at the angles held."""
        for k, value in self.held_start:
            if abs(joints[k] - value) > 1e-9:
                raise SpecError(
                    "start_joints",
                    f"joint {k} is held at {value:g} (robot.hold_joints), got {joints[k]:g}",
                )
        held = {k for k, _ in self.held_start}
        return np.array([x for k, x in enumerate(joints) if k not in held])

    def base_position(self, q: Any) -> np.ndarray:
        """p_B(q): the base centre, (x, y) in 2D and (x, y, base_height) in 3D."""
        base: np.ndarray = self._base0.copy()
        base[:2] = np.asarray(q, dtype=float)[:2]
        return base

    # ----------------------------------------------------------------- kinematics
    def kinematics(self, q: Any) -> Kinematics:
        """Link ellipsoid poses T_{i_m}(q) and their frame Jacobians (LOCAL_WORLD_ALIGNED).

        One ``computeJointJacobians`` (forward kinematics included) and one
        ``updateFramePlacements``; then one ``getFrameJacobian`` and one placement per link,
        written into two fresh arrays (the hot path of every controller evaluation).
        """
        model, data, d = self.model, self.data, self.dim
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        H = np.empty((self._n_links, 4, 4))
        J = np.empty((self._n_links, 6, self.nq))
        oMf = data.oMf
        jac = pin.getFrameJacobian
        for l, f in enumerate(self.link_frames):
            H[l] = oMf[f].homogeneous
            J[l] = jac(model, data, f, LWA)
        base = self._base0.copy()
        base[:2] = q[:2]
        return Kinematics(H[:, :d, 3], H[:, :d, :d], J[:, :d], J[:, self._ang], base, self._J_base)

    def link_poses(self, q: Any) -> tuple[np.ndarray, np.ndarray]:
        """Centres (L,d) and rotations (L,d,d) of the link ellipsoids: forward kinematics only
        (the controller asks for Jacobians only of the links whose pair factors act)."""
        model, data, d = self.model, self.data, self.dim
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        pin.updateFramePlacements(model, data)
        H = np.empty((self._n_links, 4, 4))
        oMf = data.oMf
        for l, f in enumerate(self.link_frames):
            H[l] = oMf[f].homogeneous
        return H[:, :d, 3], H[:, :d, :d]

    def link_jacobians(self, q: Any, links: Any) -> tuple[np.ndarray, np.ndarray]:
        """J_lin (m,d,nq) and J_ang (m,w,nq) (LOCAL_WORLD_ALIGNED) of the links ``links``."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
        J = np.empty((len(links), 6, self.nq))
        frames, jac = self.link_frames, pin.getFrameJacobian
        for m, l in enumerate(links):
            J[m] = jac(model, data, frames[l], LWA)
        return J[:, : self.dim], J[:, self._ang]

    def ee_jacobian(self, q: Any) -> np.ndarray:
        """The 6×nq LOCAL_WORLD_ALIGNED Jacobian J_i(q) of the end effector."""
        pin.computeJointJacobians(self.model, self.data, np.asarray(q, dtype=float))
        pin.updateFramePlacements(self.model, self.data)
        J: np.ndarray = pin.getFrameJacobian(self.model, self.data, self.ee_frame, LWA)
        return J

    def manipulability_det(self, q: Any) -> float:
        """det(J Jᵀ) on the task rows, without its gradient (numpy's LU: no scipy import, which
        ``check`` and ``plan`` would otherwise pay ≈ 0.35 s for at a 3-D arm's start check)."""
        Jr = self.ee_jacobian(q).take(self._rows, 0)
        return float(np.linalg.det(Jr @ Jr.T))

    def manipulability(self, q: Any) -> tuple[float, np.ndarray]:
        """det(J Jᵀ) on the task rows (paper: the singular set S_i, the factor (det J Jᵀ)² of
        eq. betas) and its exact gradient in q.

        ∂J/∂q_k comes from the closed form of the derivative of a geometric Jacobian at a point
        (columns J_i = (v_i, ω_i)): for k ≤ i, ∂J_i/∂q_k = (ω_k × v_i, ω_k × ω_i); for k > i,
        (ω_i × v_k, 0), with k, i along the end effector's kinematic chain (Pinocchio orders
        ancestors first). Then ∂det A = tr(adj(A) ∂A) with A = J Jᵀ.
        """
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
        J6 = pin.getFrameJacobian(model, data, self.ee_frame, LWA)
        rows = self._rows
        Jr = J6.take(rows, 0)
        A = Jr @ Jr.T
        if A.shape[0] == 3:
            # closed-form cofactors (exact polynomials, no LAPACK, valid where A is singular)
            det, adj = _det_adj3(A)
            G = adj @ Jr
        else:
            dpotrf, dpotrs = _lapack()
            chol, info = dpotrf(A)
            if info == 0:
                root = math.prod(chol.diagonal().tolist())
                det = root * root
                X, _ = dpotrs(chol, Jr)
                G = det * X  # adj(A) Jr
            else:
                det = float(np.linalg.det(A))
                G = _adjugate_spd(A, det) @ Jr
        # ∂det/∂q_k = 2 Σ_i G_i · ∂J_i/∂q_k (G padded to 6 rows); by the triple product:
        # 2 [ω_k · Σ_{i≥k} v_i × g_i + v_k · Σ_{i<k} g_i × ω_i + ω_k · Σ_{i>k} ω_i × h_i]
        # (g, h: linear and angular rows of G).
        if self._planar:
            # Rows (x, y, ωz), every ω along z: ω_k × ω_i = 0 and ω_k × v_i = ω_k (−v_iy, v_ix),
            # so with K[i, j] = g_i · (−v_jy, v_jx):
            # ∂det/∂q_k = 2 [ω_k Σ_{i≥k} K[i, i] + Σ_{i<k} ω_i K[i, k]].
            K = G[:2].T @ (_ROT90 @ Jr[:2])
            w2 = 2.0 * Jr[2]
            return float(det), w2 * (K.diagonal() @ self._U) + w2 @ (K * self._Ls)
        # Z = [v; ω; G; 0] flattened; flat index tables pick the three column-wise crosses
        # (v × g | g × ω | ω × h) as one (3, 3n) array, and [ω | v] for the final dot products.
        Zf = np.concatenate((J6, G, self._zero_row)).ravel()
        I1, I2, I3, I4, I5 = self._cross_idx
        C = Zf.take(I1) * Zf.take(I2) - Zf.take(I3) * Zf.take(I4)
        Wt = C @ self._sums  # (3, 2n): [S1 + S3 | P]
        return float(det), (_ONES3 @ (Zf.take(I5) * Wt)) @ self._fold

    def _setup_manipulability(self) -> None:
        n = self.nq
        idx = np.arange(n)
        U = (idx[:, None] >= idx[None, :]).astype(float)  # [i, k] = 1 for i >= k
        Ls = (idx[:, None] < idx[None, :]).astype(float)  # i < k
        Us = (idx[:, None] > idx[None, :]).astype(float)  # i > k
        Z = np.zeros((n, n))
        self._U, self._Ls = U, Ls
        self._sums = np.block([[U, Z], [Z, Ls], [Us, Z]])
        self._rows = np.array(self.task_rows)
        self._planar = self.task_rows == PLANAR_TASK_ROWS
        r = len(self.task_rows)
        pos = {row: 6 + m for m, row in enumerate(self.task_rows)}
        zero = 6 + r
        v_row, w_row = [0, 1, 2], [3, 4, 5]
        g_row = [pos.get(a, zero) for a in (0, 1, 2)]
        h_row = [pos.get(3 + a, zero) for a in (0, 1, 2)]
        pairs = ((v_row, g_row), (g_row, w_row), (w_row, h_row))
        cols = np.arange(n)

        def table(first: int, second: int) -> np.ndarray:
            # [a, p n + i] -> flat index of component (a + first) % 3 of X_p (second = 0) or
            # Y_p (second = 1) in column i.
            return np.array(
                [
                    np.concatenate([pr[second][(a + first) % 3] * n + cols for pr in pairs])
                    for a in range(3)
                ]
            )

        I5 = np.array(
            [np.concatenate([w_row[a] * n + cols, v_row[a] * n + cols]) for a in range(3)]
        )
        self._cross_idx = (table(1, 0), table(2, 1), table(2, 0), table(1, 1), I5)
        self._zero_row = np.zeros((1, n))
        self._fold = 2.0 * np.vstack([np.eye(n), np.eye(n)])

    # ----------------------------------------------------------------- dynamics
    def mass_matrix(self, q: Any) -> np.ndarray:
        """M(q) of paper eq. dynamics (crba, symmetrised)."""
        # The Python binding of crba fills the lower triangle too (checked in the tests).
        M: np.ndarray = pin.crba(self.model, self.data, np.asarray(q, dtype=float)).copy()
        return M

    def coriolis_matrix(self, q: Any, v: Any) -> np.ndarray:
        """N(q, q̇) of paper eq. dynamics, with Ṁ − 2N skew-symmetric (computeCoriolisMatrix)."""
        N: np.ndarray = pin.computeCoriolisMatrix(
            self.model, self.data, np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        ).copy()
        return N

    def gravity(self, q: Any) -> np.ndarray:
        """g(q) of paper eq. dynamics (zero for planar robots: gravity is along −z)."""
        g: np.ndarray = pin.computeGeneralizedGravity(
            self.model, self.data, np.asarray(q, dtype=float)
        ).copy()
        return g

    def forward_dynamics(self, q: Any, v: Any, tau: Any) -> np.ndarray:
        """q̈ = M⁻¹(τ − N q̇ − g) (aba)."""
        ddq: np.ndarray = pin.aba(
            self.model,
            self.data,
            np.asarray(q, dtype=float),
            np.asarray(v, dtype=float),
            np.asarray(tau, dtype=float),
        ).copy()
        return ddq

    # ----------------------------------------------------------------- build-time helpers
    def _self_collision_pairs(
        self,
    ) -> tuple[tuple[tuple[int, int], ...], tuple[tuple[int, int], ...]]:
        """(touching, monitored): the non-adjacent link pairs split by whether their ellipsoids
        overlap at the reference pose q = 0 (one vectorised exact test)."""
        from ltlabs.geometry import pair_separated

        L = len(self.links)
        adj = set(self.adjacent_pairs)
        pairs = [(i, j) for i in range(L) for j in range(i + 1, L) if (i, j) not in adj]
        if not pairs:
            return (), ()
        k = self.kinematics(np.zeros(self.nq))
        a, b = np.array(pairs).T
        s = self.link_semi_axes
        sep = pair_separated(k.centers[a], k.rotations[a], s[a], k.centers[b], k.rotations[b], s[b])
        touching = tuple(p for p, ok in zip(pairs, sep, strict=True) if not ok)
        monitored = tuple(p for p, ok in zip(pairs, sep, strict=True) if ok)
        return touching, monitored

    def _generic_task_rows(self) -> tuple[int, ...]:
        """Largest candidate row set whose Jacobian block has full row rank at random q."""
        rng = np.random.default_rng(0)
        qs = [rng.uniform(-np.pi, np.pi, self.nq) for _ in range(3)]
        Js = [self.ee_jacobian(q).copy() for q in qs]
        for rows in SPATIAL_TASK_ROW_CANDIDATES:
            if all(np.linalg.matrix_rank(J[list(rows)], tol=1e-8) == len(rows) for J in Js):
                return rows
        return (0, 1)

    def _d_B_bar(self) -> float:
        """Upper bound of d̄_B by the triangle inequality along each link's kinematic chain.

        max ‖p − p_B‖ ≤ Σ_joints ‖joint offset‖ (+ max |q| of prismatic joints) + the exact
        farthest point of the link ellipsoid from its joint. Revolute limits are ignored, so the
        bound holds for all q ∈ ℝⁿ (paper's sup); it is the exact supremum when every chain can
        be stretched straight towards the farthest point (revolute chains without limits, as in
        the built-in models).
        """
        model, d = self.model, self.dim
        reach = np.zeros(model.njoints)
        base_joint = self.n_base  # joints 1..n_base are the base; p_B is the origin of the last
        for j in range(base_joint + 1, model.njoints):
            t = model.jointPlacements[j].translation[:d]
            r = reach[model.parents[j]] + float(np.linalg.norm(t))
            if is_prismatic(model.joints[j]):
                i = model.joints[j].idx_q
                lim = max(abs(model.lowerPositionLimit[i]), abs(model.upperPositionLimit[i]))
                r += float(lim) if np.isfinite(lim) else np.inf
            reach[j] = r
        best = 0.0
        for li in self.links:
            fr = model.frames[li.frame_id]
            pl = fr.placement
            off = pl.rotation.T @ pl.translation  # ellipsoid centre in its own frame
            far = farthest_distance(off[:d], np.asarray(li.semi_axes)[:d])
            best = max(best, reach[fr.parentJoint] + far)
        return float(best)


# Cyclic row shifts: x × y = x[_CYC1] * y[_CYC2] - x[_CYC2] * y[_CYC1] (rows = components).
_CYC1 = np.array([1, 2, 0])
_CYC2 = np.array([2, 0, 1])
_ROT90 = np.array([[0.0, -1.0], [1.0, 0.0]])
_ONES3 = np.ones(3)


def is_prismatic(joint: Any) -> bool:
    """Whether a Pinocchio joint model translates (PX/PY/PZ or a prismatic kind)."""
    name = joint.shortname()
    return name in ("JointModelPX", "JointModelPY", "JointModelPZ") or "Prismatic" in name


def _det_adj3(A: np.ndarray) -> tuple[float, np.ndarray]:
    """det(A) and adj(A) of a 3×3 matrix by cofactors, in Python floats (2 µs, no LAPACK)."""
    (a, b, c), (d, e, f), (g, h, i) = A.tolist()
    c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
    adj = np.array(
        [
            [c00, c * h - b * i, b * f - c * e],
            [c01, a * i - c * g, c * d - a * f],
            [c02, b * g - a * h, a * e - b * d],
        ]
    )
    return a * c00 + b * c01 + c * c02, adj


def _adjugate_spd(A: np.ndarray, det: float) -> np.ndarray:
    """adj(A) of a symmetric positive semidefinite A, also where A is singular."""
    if det > 1e-10 * max(np.trace(A), 1e-300) ** A.shape[0]:
        return det * np.linalg.inv(A)
    w, V = np.linalg.eigh(A)
    k = A.shape[0]
    prod = np.array([np.prod(np.delete(w, i)) for i in range(k)])
    adj: np.ndarray = (V * prod) @ V.T
    return adj
