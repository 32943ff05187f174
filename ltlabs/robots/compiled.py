"""Forward kinematics and link-frame Jacobians of a whole team in one compiled (numba) call.

The tables are read ONCE from each robot's Pinocchio model (:func:`kinematic_tables`): joint
parents, joint placements, joint kinds and axes, the link frames' parent joints and placements.
At run time :func:`team_kinematics` walks every joint of every agent in topological order
(Pinocchio numbers a parent before its children), as Pinocchio's forward pass does:

    oMi[j] = oMi[parent(j)] · jointPlacement[j] · M_j(q_j),
    M_j = (Rot(a_j, q_j), 0) for a revolute joint, (I, a_j q_j) for a prismatic one,
    oMf    = oMi[parentJoint(f)] · framePlacement[f],

and the LOCAL_WORLD_ALIGNED frame Jacobian of frame f (``pin.getFrameJacobian(..., LWA)``): for
every joint k on the chain from the root to parentJoint(f), with world axis w_k = oR_k a_k,

    revolute:  J_lin[:, k] = w_k × (p_f − o_k),  J_ang[:, k] = w_k,
    prismatic: J_lin[:, k] = w_k,                J_ang[:, k] = 0.

Supported joints: RX, RY, RZ, PX, PY, PZ and revolute/prismatic about any fixed axis
(``RevoluteUnaligned``, ``PrismaticUnaligned``). Anything else (spherical, planar, free-flyer,
composite, mimic, the unbounded revolute with nq = 2) is refused by :func:`kinematic_tables` with
a :class:`ltlabs.errors.SpecError` naming the joint, rather than computed wrong. The built-in
kinds use PX, PY and RZ (paper, planar arm) or PX, PY, RZ, RY (spatial arm); TIAGo's locked model
(``tiago_no_hand``) uses PX, PY and revolute joints (tests/robots/test_compiled_kinematics.py).

numba is imported by this module: import it only where a run integrates (``ltlabs check`` and
``plan`` must not pay numba's start-up).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ltlabs.errors import SpecError
from ltlabs.geometry.jit import njit  # numba, with the shared cache (jit.py)

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot

REVOLUTE, PRISMATIC = 0, 1

# Pinocchio joint short names → (kind, fixed axis or None: read ``joint.axis``)
_JOINT_KINDS = {
    "JointModelRX": (REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRY": (REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRZ": (REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelPX": (PRISMATIC, (1.0, 0.0, 0.0)),
    "JointModelPY": (PRISMATIC, (0.0, 1.0, 0.0)),
    "JointModelPZ": (PRISMATIC, (0.0, 0.0, 1.0)),
    "JointModelRevoluteUnaligned": (REVOLUTE, None),
    "JointModelPrismaticUnaligned": (PRISMATIC, None),
}


class KinematicTables(NamedTuple):
    """Kinematic tables of a team (joints and link frames of every agent, concatenated).

    Joints are numbered over the team (agent i's joints ``[j_off[i], j_off[i+1])``, Pinocchio's
    universe joint left out, so a root joint has parent −1).
    """

    j_off: np.ndarray  # (N+1,) joint offsets of every agent
    parent: np.ndarray  # (J,) team index of the parent joint, −1 at an agent's root
    kind: np.ndarray  # (J,) REVOLUTE or PRISMATIC
    axis: np.ndarray  # (J, 3) unit axis in the joint frame
    place_R: np.ndarray  # (J, 3, 3) joint placement in the parent joint's frame
    place_t: np.ndarray  # (J, 3)
    coord: np.ndarray  # (J,) coordinate of the joint in its agent's q (idx_q)
    link_joint: np.ndarray  # (Lt,) team index of every link frame's parent joint
    link_R: np.ndarray  # (Lt, 3, 3) link frame placement in its parent joint's frame
    link_t: np.ndarray  # (Lt, 3)
    n_max: int  # largest n_i (columns of the Jacobian arrays)


def _frame_tables(model: Any, frames: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = len(frames)
    joint = np.empty(n, np.int64)
    R = np.empty((n, 3, 3))
    t = np.empty((n, 3))
    for m, f in enumerate(frames):
        fr = model.frames[f]
        joint[m] = fr.parentJoint - 1
        R[m] = fr.placement.rotation
        t[m] = fr.placement.translation
    return joint, R, t


def robot_tables(robot: Robot) -> tuple[np.ndarray, ...]:
    """The per-joint and per-link-frame tables of one robot's Pinocchio model (refuses a joint
    kind it does not support, naming it)."""
    model = robot.model
    J = model.njoints - 1
    parent = np.empty(J, np.int64)
    kind = np.empty(J, np.int64)
    axis = np.empty((J, 3))
    place_R = np.empty((J, 3, 3))
    place_t = np.empty((J, 3))
    coord = np.empty(J, np.int64)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        name = jm.shortname()
        if name not in _JOINT_KINDS or jm.nq != 1 or jm.nv != 1:
            raise SpecError(
                "robot",
                f"joint {model.names[j]!r} of the {robot.kind} model is a {name}: the compiled "
                f"kinematics supports {', '.join(sorted(_JOINT_KINDS))} (lock the joint with "
                "robot.lock_joints)",
            )
        k, ax = _JOINT_KINDS[name]
        a = np.asarray(jm.axis if ax is None else ax, float)
        parent[j - 1] = model.parents[j] - 1
        kind[j - 1] = k
        axis[j - 1] = a / np.linalg.norm(a)
        pl = model.jointPlacements[j]
        place_R[j - 1] = pl.rotation
        place_t[j - 1] = pl.translation
        coord[j - 1] = jm.idx_q
    link_joint, link_R, link_t = _frame_tables(model, robot.link_frames)
    if np.any(link_joint < 0):
        raise SpecError("robot", f"a link frame of the {robot.kind} model is fixed to the world")
    return parent, kind, axis, place_R, place_t, coord, link_joint, link_R, link_t


def kinematic_tables(robots: Sequence[Robot], with_ee: bool = False) -> KinematicTables:
    """The concatenated tables of a team (built once, at controller construction). With
    ``with_ee`` every agent's end-effector frame follows all the links (row Lt + i)."""
    parts = [robot_tables(r) for r in robots]
    nj = [len(p[0]) for p in parts]
    j_off = np.concatenate([[0], np.cumsum(nj)]).astype(np.int64)
    parent = np.concatenate(
        [np.where(p[0] >= 0, p[0] + j_off[i], -1) for i, p in enumerate(parts)]
    ).astype(np.int64)
    frames = [(p[6] + j_off[i], p[7], p[8]) for i, p in enumerate(parts)]
    if with_ee:
        for i, r in enumerate(robots):
            joint, R, t = _frame_tables(r.model, [r.ee_frame])
            frames.append((joint + j_off[i], R, t))
    return KinematicTables(
        j_off=j_off,
        parent=parent,
        kind=np.concatenate([p[1] for p in parts]).astype(np.int64),
        axis=np.concatenate([p[2] for p in parts]),
        place_R=np.concatenate([p[3] for p in parts]),
        place_t=np.concatenate([p[4] for p in parts]),
        coord=np.concatenate([p[5] for p in parts]).astype(np.int64),
        link_joint=np.concatenate([f[0] for f in frames]).astype(np.int64),
        link_R=np.concatenate([f[1] for f in frames]),
        link_t=np.concatenate([f[2] for f in frames]),
        n_max=max(r.nq for r in robots),
    )


@njit(cache=True)
def _axis_rotation(a: np.ndarray, theta: float, out: np.ndarray) -> None:
    """Rodrigues: rotation by ``theta`` about the unit axis ``a`` (3×3 into ``out``)."""
    c, s = np.cos(theta), np.sin(theta)
    t = 1.0 - c
    x, y, z = a[0], a[1], a[2]
    out[0, 0] = c + t * x * x
    out[0, 1] = t * x * y - s * z
    out[0, 2] = t * x * z + s * y
    out[1, 0] = t * x * y + s * z
    out[1, 1] = c + t * y * y
    out[1, 2] = t * y * z - s * x
    out[2, 0] = t * x * z - s * y
    out[2, 1] = t * y * z + s * x
    out[2, 2] = c + t * z * z


@njit(cache=True)
def joint_placements(
    q_all: np.ndarray,
    q_off: np.ndarray,
    j_off: np.ndarray,
    parent: np.ndarray,
    kind: np.ndarray,
    axis: np.ndarray,
    place_R: np.ndarray,
    place_t: np.ndarray,
    coord: np.ndarray,
    oR: np.ndarray,
    ot: np.ndarray,
) -> None:
    """World placements (oR (J,3,3), ot (J,3)) of every joint of the team at ``q_all``."""
    M = np.empty((3, 3))
    A = np.empty((3, 3))
    for i in range(len(j_off) - 1):
        for j in range(j_off[i], j_off[i + 1]):
            qj = q_all[q_off[i] + coord[j]]
            # parent placement (identity at the agent's root)
            p = parent[j]
            for r in range(3):
                for c in range(3):
                    if p < 0:
                        A[r, c] = place_R[j, r, c]
                    else:
                        A[r, c] = (
                            oR[p, r, 0] * place_R[j, 0, c]
                            + oR[p, r, 1] * place_R[j, 1, c]
                            + oR[p, r, 2] * place_R[j, 2, c]
                        )
            for r in range(3):
                if p < 0:
                    ot[j, r] = place_t[j, r]
                else:
                    ot[j, r] = (
                        ot[p, r]
                        + oR[p, r, 0] * place_t[j, 0]
                        + oR[p, r, 1] * place_t[j, 1]
                        + oR[p, r, 2] * place_t[j, 2]
                    )
            if kind[j] == REVOLUTE:
                _axis_rotation(axis[j], qj, M)
                for r in range(3):
                    for c in range(3):
                        oR[j, r, c] = A[r, 0] * M[0, c] + A[r, 1] * M[1, c] + A[r, 2] * M[2, c]
            else:
                for r in range(3):
                    for c in range(3):
                        oR[j, r, c] = A[r, c]
                    ot[j, r] += qj * (
                        A[r, 0] * axis[j, 0] + A[r, 1] * axis[j, 1] + A[r, 2] * axis[j, 2]
                    )


@njit(cache=True)
def link_frames(
    oR: np.ndarray,
    ot: np.ndarray,
    link_joint: np.ndarray,
    link_R: np.ndarray,
    link_t: np.ndarray,
    cR: np.ndarray,
    cp: np.ndarray,
) -> None:
    """World rotation (Lt,3,3) and origin (Lt,3) of every link frame."""
    for m in range(len(link_joint)):
        j = link_joint[m]
        for r in range(3):
            cp[m, r] = (
                ot[j, r]
                + oR[j, r, 0] * link_t[m, 0]
                + oR[j, r, 1] * link_t[m, 1]
                + oR[j, r, 2] * link_t[m, 2]
            )
            for c in range(3):
                cR[m, r, c] = (
                    oR[j, r, 0] * link_R[m, 0, c]
                    + oR[j, r, 1] * link_R[m, 1, c]
                    + oR[j, r, 2] * link_R[m, 2, c]
                )


@njit(cache=True)
def link_jacobian(
    m: int,
    oR: np.ndarray,
    ot: np.ndarray,
    cp: np.ndarray,
    parent: np.ndarray,
    kind: np.ndarray,
    axis: np.ndarray,
    coord: np.ndarray,
    link_joint: np.ndarray,
    J_lin: np.ndarray,
    J_ang: np.ndarray,
) -> None:
    """LOCAL_WORLD_ALIGNED Jacobian of link frame ``m`` (columns in its agent's own q) into
    ``J_lin[m]``, ``J_ang[m]`` (3, n_max); columns of joints off its chain are 0."""
    for r in range(3):
        for c in range(J_lin.shape[2]):
            J_lin[m, r, c] = 0.0
            J_ang[m, r, c] = 0.0
    k = link_joint[m]
    while k >= 0:
        col = coord[k]
        w0 = oR[k, 0, 0] * axis[k, 0] + oR[k, 0, 1] * axis[k, 1] + oR[k, 0, 2] * axis[k, 2]
        w1 = oR[k, 1, 0] * axis[k, 0] + oR[k, 1, 1] * axis[k, 1] + oR[k, 1, 2] * axis[k, 2]
        w2 = oR[k, 2, 0] * axis[k, 0] + oR[k, 2, 1] * axis[k, 1] + oR[k, 2, 2] * axis[k, 2]
        if kind[k] == REVOLUTE:
            e0 = cp[m, 0] - ot[k, 0]
            e1 = cp[m, 1] - ot[k, 1]
            e2 = cp[m, 2] - ot[k, 2]
            J_lin[m, 0, col] = w1 * e2 - w2 * e1
            J_lin[m, 1, col] = w2 * e0 - w0 * e2
            J_lin[m, 2, col] = w0 * e1 - w1 * e0
            J_ang[m, 0, col] = w0
            J_ang[m, 1, col] = w1
            J_ang[m, 2, col] = w2
        else:
            J_lin[m, 0, col] = w0
            J_lin[m, 1, col] = w1
            J_lin[m, 2, col] = w2
        k = parent[k]


@njit(cache=True)
def team_kinematics_into(
    q_all: np.ndarray,
    q_off: np.ndarray,
    tables_j: tuple[np.ndarray, ...],
    tables_l: tuple[np.ndarray, ...],
    oR: np.ndarray,
    ot: np.ndarray,
    cR: np.ndarray,
    cp: np.ndarray,
    J_lin: np.ndarray,
    J_ang: np.ndarray,
) -> None:
    """Link frames of the whole team and the Jacobians of every link (see the module doc)."""
    j_off, parent, kind, axis, place_R, place_t, coord = tables_j
    link_joint, link_R, link_t = tables_l
    joint_placements(q_all, q_off, j_off, parent, kind, axis, place_R, place_t, coord, oR, ot)
    link_frames(oR, ot, link_joint, link_R, link_t, cR, cp)
    for m in range(len(link_joint)):
        link_jacobian(m, oR, ot, cp, parent, kind, axis, coord, link_joint, J_lin, J_ang)


class TeamKinematics:
    """Preallocated buffers and the compiled call of a team's kinematics (3-D arrays; a planar
    team reads the xy rows, the 2×2 rotation block and the z angular row)."""

    def __init__(self, robots: Sequence[Robot], q_off: Any, with_ee: bool = False):
        t = kinematic_tables(robots, with_ee)
        self.tables = t
        self.q_off = np.asarray(q_off, np.int64)
        self.tables_j = (t.j_off, t.parent, t.kind, t.axis, t.place_R, t.place_t, t.coord)
        self.tables_l = (t.link_joint, t.link_R, t.link_t)
        J, L = len(t.parent), len(t.link_joint)
        self.oR = np.empty((J, 3, 3))
        self.ot = np.empty((J, 3))
        self.rotations = np.empty((L, 3, 3))
        self.centers = np.empty((L, 3))
        self.J_lin = np.empty((L, 3, t.n_max))
        self.J_ang = np.empty((L, 3, t.n_max))

    def __call__(self, q_all: Any) -> TeamKinematics:
        """Fill the buffers at the team configuration ``q_all`` (Σ n_i,); returns self."""
        team_kinematics_into(
            np.ascontiguousarray(q_all, float),
            self.q_off,
            self.tables_j,
            self.tables_l,
            self.oR,
            self.ot,
            self.rotations,
            self.centers,
            self.J_lin,
            self.J_ang,
        )
        return self
