"""Built-in agents: ``paper``, ``planar_arm``, ``spatial_arm`` (see :class:`RobotSpec`).

Every model starts with the chained base: prismatic x (placed at height ``base_height`` in 3D,
0 in 2D), prismatic y carrying the base body (a solid ellipsoid with the base semi-axes and mass)
and the base ellipsoid frame ``base``. No base yaw: the paper's agent is driven by a 2D base force
and one joint torque, so q = (x, y, θ). Links are uniform solid ellipsoids of semi-axes
(length/2, width, width) centred at their midpoints; the collision ellipsoid adds ``pad`` along the
link.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ltlabs.errors import SpecError
from ltlabs.robots.fitting import farthest_distance
from ltlabs.robots.robot import PLANAR_TASK_ROWS, LinkInfo, Robot
from ltlabs.spec.model import ROBOT_KINDS, LinkSpec, RobotSpec

GRAVITY = np.array([0.0, 0.0, -9.81])

# Rotation taking the ellipsoid's first axis (x) to z: columns (e_z, e_x, e_y), det = +1.
_X_TO_Z = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])


def base_semi_axes3(spec: RobotSpec) -> tuple[float, float, float]:
    s = tuple(float(x) for x in spec.base_semi_axes)
    if len(s) == 2:
        s = (*s, min(s))
    if len(s) != 3 or min(s) <= 0:
        raise SpecError("robot.base_semi_axes", f"expected 2 or 3 positive numbers, got {s}")
    return s


def base_model(dim: int, base_height: float) -> tuple[pin.Model, int]:
    """The chained prismatic base (x, y) with no body yet; returns (model, id of the y joint)."""
    model = pin.Model()
    model.gravity = pin.Motion(GRAVITY, np.zeros(3))
    h = float(base_height) if dim == 3 else 0.0
    jx = model.addJoint(
        0, pin.JointModelPX(), pin.SE3(np.eye(3), np.array([0.0, 0.0, h])), "base_x"
    )
    jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "base_y")
    return model, jy


def _add_link(
    model: pin.Model, joint: int, name: str, link: LinkSpec, axis_rot: np.ndarray
) -> LinkInfo:
    """Body and ellipsoid frame of one link lying along ``axis_rot @ e_x`` from its joint."""
    a = 0.5 * link.length
    centre = axis_rot @ np.array([a, 0.0, 0.0])
    inertia = pin.Inertia.FromEllipsoid(link.mass, a, link.width, link.width)
    inertia = inertia.se3Action(pin.SE3(axis_rot, np.zeros(3)))
    model.appendBodyToJoint(joint, inertia, pin.SE3(np.eye(3), centre))
    fid = model.addFrame(pin.Frame(name, joint, pin.SE3(axis_rot, centre), pin.FrameType.OP_FRAME))
    return LinkInfo(name, fid, (a + link.pad, link.width, link.width))


def _check_links(spec: RobotSpec, links: tuple[LinkSpec, ...]) -> None:
    for m, link in enumerate(links):
        loc = f"robot.links[{m}]"
        if link.length <= 0 or link.width <= 0 or link.mass <= 0 or link.pad < 0:
            raise SpecError(loc, "length, width and mass must be positive and pad ≥ 0")


#: What an arm builder returns: the last joint, the placement of the end-effector frame on it,
#: the task-space rows of :meth:`Robot.manipulability` (None: all), and whether d̄_B is exact.
Arm = tuple[int, pin.SE3, "tuple[int, ...] | None", bool]


def planar_arm(
    model: pin.Model,
    parent: int,
    links: tuple[LinkSpec, ...],
    infos: list[LinkInfo],
    sa: tuple[float, float, float],
) -> Arm:
    """Revolute-z joints; joint 1 at the base centre (paper Section V: link of length 1 from the
    base, d̄_B = 1)."""
    I3 = np.eye(3)
    placement = pin.SE3.Identity()
    for m, link in enumerate(links):
        j = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{m + 1}")
        infos.append(_add_link(model, j, f"link{m + 1}", link, I3))
        placement = pin.SE3(I3, np.array([link.length, 0.0, 0.0]))
        parent = j
    return parent, placement, PLANAR_TASK_ROWS, True


def spatial_arm(
    model: pin.Model,
    parent: int,
    links: tuple[LinkSpec, ...],
    infos: list[LinkInfo],
    sa: tuple[float, float, float],
) -> Arm:
    """Yaw joint on top of the base with a vertical first link, then pitch joints; at q = 0 the
    arm is stretched horizontally along the base's x."""
    I3 = np.eye(3)
    j = model.addJoint(
        parent, pin.JointModelRZ(), pin.SE3(I3, np.array([0.0, 0.0, sa[2]])), "joint1"
    )
    infos.append(_add_link(model, j, "link1", links[0], _X_TO_Z))
    # Exact d̄_B needs link 1's farthest point from its joint on its axis (collinear with the
    # base-to-joint offset); a fat first link makes the triangle bound strict.
    l0 = links[0]
    far1 = farthest_distance(np.array([0.5 * l0.length, 0, 0]), np.array(infos[-1].semi_axes))
    exact = abs(far1 - (l0.length + l0.pad)) <= 1e-12 * (1 + far1)
    placement = pin.SE3(I3, np.array([0.0, 0.0, l0.length]))
    parent = j
    for m, link in enumerate(links[1:], start=2):
        j = model.addJoint(parent, pin.JointModelRY(), placement, f"joint{m}")
        infos.append(_add_link(model, j, f"link{m}", link, I3))
        placement = pin.SE3(I3, np.array([link.length, 0.0, 0.0]))
        parent = j
    return parent, placement, None, exact


#: The arm builder of every built-in kind (:data:`ltlabs.spec.model.ROBOT_KINDS`, same keys):
#: it adds the joints and links on the base's last joint ``parent`` and appends their LinkInfo.
ARMS: dict[str, Callable[..., Arm]] = {
    "paper": planar_arm,
    "planar_arm": planar_arm,
    "spatial_arm": spatial_arm,
}


def _check_kind(spec: RobotSpec, links: tuple[LinkSpec, ...], dim: int) -> None:
    """The rules of the kind's row (the loader applies them with the place in the file)."""
    kind = ROBOT_KINDS[spec.model]
    _check_links(spec, links)
    for location, problem in (
        ("robot.model", kind.dim_problem(dim)),
        ("robot.links", kind.links_problem(len(links))),
    ):
        if problem:
            raise SpecError(location, problem)
    if spec.base_mass <= 0:
        raise SpecError("robot.base_mass", f"expected a positive mass, got {spec.base_mass}")


def build_builtin(spec: RobotSpec, dim: int) -> Robot:
    """A built-in agent (a kind of :data:`~ltlabs.spec.model.ROBOT_KINDS`): the planar base,
    then the kind's arm (:data:`ARMS`)."""
    links = tuple(spec.links) or ROBOT_KINDS[spec.model].default_links
    _check_kind(spec, links, dim)
    sa = base_semi_axes3(spec)
    model, jy = base_model(dim, spec.base_height)
    model.appendBodyToJoint(jy, pin.Inertia.FromEllipsoid(spec.base_mass, *sa), pin.SE3.Identity())
    base_f = model.addFrame(pin.Frame("base", jy, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    infos = [LinkInfo("base", base_f, sa)]
    parent, placement, task_rows, exact = ARMS[spec.model](model, jy, links, infos, sa)
    ee = model.addFrame(pin.Frame("ee", parent, placement, pin.FrameType.OP_FRAME))
    return Robot(
        model,
        infos,
        dim=dim,
        n_base=2,
        base_height=spec.base_height if dim == 3 else 0.0,
        ee_frame=ee,
        adjacent_pairs=[(m, m + 1) for m in range(len(infos) - 1)],
        task_rows=task_rows,
        kind=spec.model,
        d_B_bar_exact=exact,
    )
