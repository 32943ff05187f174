"""ltlabs.robots: Pinocchio models of the agents (paper Section III) built from a ``RobotSpec``.

>>> from ltlabs.spec.model import RobotSpec
>>> robot = build_robot(RobotSpec(model="paper"), dim=2)
>>> robot.nq, robot.link_names, round(robot.d_B_bar, 9)
(3, ('base', 'link1'), 1.0)
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import numpy as np

from ltlabs.errors import SpecError
from ltlabs.robots.robot import Kinematics, LinkInfo, Robot
from ltlabs.spec.model import RobotSpec

__all__ = ["Kinematics", "LinkInfo", "Robot", "build_robot"]

from ltlabs.spec.model import ROBOT_KINDS

# Loading a URDF and fitting its ellipsoids takes 0.1–1 s; several packages build the same robot.
_URDF_CACHE: dict[tuple[Any, ...], Robot] = {}


def build_robot(spec: RobotSpec, dim: int, **urdf_options: Any) -> Robot:
    """The :class:`Robot` of one agent.

    Parameters
    ----------
    spec : RobotSpec
        ``model`` is a built-in kind (:data:`~ltlabs.spec.model.ROBOT_KINDS`) or ``"urdf"``.
    dim : int
        Workspace dimension, 2 or 3 (``spatial_arm`` and ``urdf`` need 3).
    **urdf_options
        For ``urdf`` only: ``package_dirs``, ``lock_joints``, ``end_effector``
        (see :func:`ltlabs.robots.urdf.build_urdf`).
    """
    if dim not in (2, 3):
        raise SpecError("workspace.dim", f"expected 2 or 3, got {dim!r}")
    if spec.model in ROBOT_KINDS:
        if urdf_options:
            raise TypeError(f"options {sorted(urdf_options)} apply to urdf robots only")
        from ltlabs.robots.builtin import build_builtin

        robot = build_builtin(spec, dim)
    elif spec.model == "urdf":
        robot = _cached_urdf(spec, dim, urdf_options)
    else:
        raise SpecError(
            "robot.model",
            f"unknown model {spec.model!r}; expected one of {[*ROBOT_KINDS, 'urdf']}",
        )
    robot.torque_limit = torque_limits(spec, robot)
    return robot


def torque_limits(spec: RobotSpec, robot: Robot) -> np.ndarray | None:
    """``spec.torque_limit`` as one bound per coordinate of q ((nq,) array), or None."""
    lim = spec.torque_limit
    if lim is None:
        return None
    if isinstance(lim, str):  # "urdf": the URDF's effort limits, located errors in urdf.py
        from ltlabs.robots.urdf import effort_limits

        if spec.model != "urdf":
            raise SpecError(
                "robot.torque_limit",
                f"{lim!r} takes the limits from a URDF's effort attributes; this robot is the "
                f"built-in model {spec.model!r}, not a URDF",
            )
        out = effort_limits(robot)
    elif isinstance(lim, (int, float)):
        out = np.full(robot.nq, float(lim))
    else:
        out = np.asarray(lim, dtype=float)
        if out.shape != (robot.nq,):
            names = ", ".join(robot.model.names[1:])
            raise SpecError(
                "robot.torque_limit",
                f"expected one number or {robot.nq} (one per coordinate: {names}), got {out.size}",
            )
    if not np.all(out > 0):
        raise SpecError("robot.torque_limit", f"expected positive numbers, got {lim}")
    out.flags.writeable = False
    return out


def _cached_urdf(spec: RobotSpec, dim: int, options: dict[str, Any]) -> Robot:
    """A URDF robot built once per (spec, dim, options); each call gets its own Pinocchio data
    (the model is shared and never modified after the build)."""
    from ltlabs.robots.urdf import build_urdf

    opts = tuple(sorted((k, _freeze(v)) for k, v in options.items()))
    key = (spec, dim, opts)
    robot = _URDF_CACHE.get(key)
    if robot is None:
        # agents whose held joints start alike share one model (their other start joints differ)
        plain = dataclasses.replace(spec, hold_at=())
        probe = _URDF_CACHE.get((plain, dim, opts, "any"))
        if probe is not None:
            robot = _URDF_CACHE.get((plain, dim, opts, _held_values(probe, spec.hold_at)))
        if robot is None:
            robot = build_urdf(spec, dim, **options)
            _URDF_CACHE[(plain, dim, opts, "any")] = robot
            _URDF_CACHE[(plain, dim, opts, _held_values(robot, spec.hold_at))] = robot
        _URDF_CACHE[key] = robot
    twin = copy.copy(robot)
    twin.data = robot.model.createData()
    return twin


def _held_values(robot: Robot, hold_at: tuple[float, ...]) -> tuple[float, ...]:
    """The start angles of ``robot``'s held joints in ``hold_at`` (its start joints; ``()``
    when there are none or the count is not the robot's)."""
    if len(hold_at) != robot.n_start_joints:
        return ()
    return tuple(float(hold_at[k]) for k, _ in robot.held_start)


def _freeze(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return tuple(value)
    return value
