"""Inverse kinematics of an agent's end effector: a configuration q whose end-effector frame is
at a target point, with the base in a disc and every joint within its limits.

Damped least squares on the frame's position Jacobian (LOCAL_WORLD_ALIGNED, Pinocchio):
Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, e = target − p(q), the step bounded, q clipped to the joint limits
and the base projected into its disc after every step (a projected DLS). It is run from several
seeds (the current configuration, the joints at zero, then seeded random joints within their
limits and base points of the disc) and keeps the first configuration that reaches the target
within ``tol`` and passes ``accept`` (the caller's conditions: self-collision, singularity,
clearance), else the one nearest the target. Deterministic for a given seed.

Only the position of the frame is a target (the issue's ``reach`` is a point); in the plane the
x, y rows. A URDF's locked joints are not in q, so they keep their values.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ltlabs.errors import SpecError

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot

#: An array of floats (a configuration, a target, joint limits).
Vector = np.ndarray[Any, np.dtype[np.float64]]

__all__ = ["IkResult", "end_effector_frame", "end_effector_position", "goal_problem", "solve_ik"]

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: Damping λ of the least squares [m]: keeps steps bounded near singular configurations.
DAMPING = 0.05
#: Largest joint-space step per iteration (rad or m).
MAX_STEP = 0.2
#: Iterations per seed and seeds tried at most.
ITERATIONS = 300
SEEDS = 12


@dataclass(frozen=True)
class IkResult:
    """``q`` (the best configuration found), ``error`` ‖p_ee(q) − target‖ [m], ``ok`` (error ≤
    tol and ``accept`` passed), ``seeds`` tried and ``reason`` when not ok."""

    q: np.ndarray
    error: float
    ok: bool
    seeds: int
    reason: str = ""


def end_effector_frame(robot: Robot, link: str | None) -> int:
    """The Pinocchio frame id of ``link`` (a frame or link name of the model), or the robot's
    end effector (its last link) when None. Raises SpecError for an unknown name."""
    if link is None:
        return int(robot.ee_frame)
    model = robot.model
    if not model.existFrame(link):
        names = sorted({f.name for f in model.frames if f.name != "universe"})
        shown = ", ".join(names[:30]) + (" …" if len(names) > 30 else "")
        raise SpecError("end_effector", f"{link!r} is not a link of the robot (links: {shown})")
    return int(model.getFrameId(link))


def end_effector_position(robot: Robot, q: Sequence[float] | Vector, frame: int) -> Vector:
    """p_ee(q): the frame's origin, (x, y) in 2D, (x, y, z) in 3D."""
    pin.framesForwardKinematics(robot.model, robot.data, np.asarray(q, float))
    return np.array(robot.data.oMf[frame].translation[: robot.dim])


def _limits(robot: Robot) -> tuple[Vector, Vector]:
    lo = np.array(robot.model.lowerPositionLimit, float)
    hi = np.array(robot.model.upperPositionLimit, float)
    lo[: robot.n_base], hi[: robot.n_base] = -np.inf, np.inf  # the base is held by its disc
    bad = ~(lo < hi)  # unset limits (0, 0) or reversed: treat as free
    lo[bad], hi[bad] = -np.inf, np.inf
    lo[lo <= -1e10], hi[hi >= 1e10] = -np.inf, np.inf  # "no limit" written as ±DBL_MAX
    return lo, hi


def _project(q: Vector, lo: Vector, hi: Vector, centre: Vector, radius: float) -> Vector:
    q = np.clip(q, lo, hi)
    d = q[:2] - centre
    n = float(np.linalg.norm(d))
    if n > radius:
        q[:2] = centre + d * (radius / n) if n > 0 else centre
    return q


def solve_ik(
    robot: Robot,
    target: Sequence[float] | Vector,
    *,
    frame: int,
    disc: tuple[np.ndarray, float],
    q0: Sequence[float] | Vector,
    tol: float = 1e-4,
    accept: Callable[[np.ndarray], str] | None = None,
    seeds: int = SEEDS,
    seed: int = 0,
    starts: Sequence[Vector] = (),
    nearest: np.ndarray | None = None,
) -> IkResult:
    """A configuration with the end effector ``frame`` at ``target`` (module docstring).

    ``disc``: (centre (2,), radius) of the base positions allowed (in the base plane);
    ``q0``: the first seed (``starts``: more, tried next); ``accept(q)`` returns "" for an
    acceptable configuration or why not. ``nearest`` (weights per coordinate): try every seed
    and return the acceptable configuration nearest ``q0`` in that weighted norm (execution: the
    controller's γ_i metric, so the arm's pull at the round's start is the least), instead of
    the first one found.

    >>> from ltlabs.robots import build_robot
    >>> from ltlabs.spec.model import RobotSpec
    >>> r = build_robot(RobotSpec(model="planar_arm"), 2)
    >>> q0 = r.q_from([0, 0])
    >>> res = solve_ik(r, [1.0, 0.5], frame=r.ee_frame, disc=(np.zeros(2), 0.0), q0=q0)
    >>> res.ok, bool(res.error < 1e-4), bool(np.allclose(res.q[:2], 0.0))
    (True, True, True)
    """
    target = np.asarray(target, float)
    centre, radius = np.asarray(disc[0], float)[:2], max(float(disc[1]), 0.0)
    lo, hi = _limits(robot)
    rng = np.random.default_rng(seed)
    best: tuple[float, np.ndarray, str] = (np.inf, np.asarray(q0, float), "")
    starts = _fixed_starts(robot, q0, starts, lo, hi)
    span = _random_span(lo, hi)
    tried = 0
    found: tuple[float, np.ndarray, float] | None = None
    for k in range(max(seeds, len(starts))):
        q = starts[k] if k < len(starts) else _random_start(rng, span, centre, radius)
        q = _project(q.copy(), lo, hi, centre, radius)
        tried += 1
        q = _descend(robot, q, target, frame, tol, (lo, hi), (centre, radius))
        err = float(np.linalg.norm(end_effector_position(robot, q, frame) - target))
        far = f"end effector {err:.3f} m from the target"
        why = far if not err <= tol else accept(q) if accept is not None else ""
        if not why:
            if nearest is None:
                return IkResult(q, err, True, tried)
            d = float(np.linalg.norm(np.asarray(nearest) * (q - starts[0])))
            if found is None or d < found[0]:
                found = (d, q, err)
            continue
        if err < best[0] - 1e-12 or (best[2] and not why):
            best = (err, q, why)
    if found is not None:
        return IkResult(found[1], found[2], True, tried)
    return IkResult(best[1], best[0], False, tried, best[2])


def _random_span(lo: Vector, hi: Vector) -> tuple[Vector, Vector]:
    """Where random seeds draw the joints: within the limits, and within one turn where a joint
    is (nearly) free."""
    span_lo, span_hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    odd = span_lo >= span_hi  # limits outside [−π, π]
    span_lo[odd], span_hi[odd] = lo[odd], hi[odd]
    return span_lo, span_hi


def _random_start(
    rng: np.random.Generator, span: tuple[Vector, Vector], centre: Vector, radius: float
) -> Vector:
    """A random seed: joints uniform in ``span``, the base uniform in the disc."""
    q: Vector = rng.uniform(span[0], span[1])
    th, rr = rng.uniform(0, 2 * np.pi), radius * np.sqrt(rng.uniform())
    q[:2] = centre + rr * np.array([np.cos(th), np.sin(th)])
    return q


def _fixed_starts(
    robot: Robot,
    q0: Sequence[float] | Vector,
    extra: Sequence[Vector],
    lo: Vector,
    hi: Vector,
) -> list[np.ndarray]:
    """The seeds tried before the random ones: ``q0``, the caller's ``extra``, then ``q0`` with
    the joints at zero (clipped to their limits)."""
    starts = [np.asarray(q0, float).copy()]
    zero = starts[0].copy()
    zero[robot.n_base :] = np.clip(0.0, lo[robot.n_base :], hi[robot.n_base :])
    starts += [np.asarray(x, float).copy() for x in extra]
    starts.append(zero)
    return starts


def _descend(
    robot: Robot,
    q: Vector,
    target: Vector,
    frame: int,
    tol: float,
    limits: tuple[Vector, Vector],
    disc: tuple[Vector, float],
) -> Vector:
    """The projected damped-least-squares iterations from ``q`` (module docstring), until the
    end effector is within a tenth of ``tol`` of ``target`` or :data:`ITERATIONS` steps."""
    (lo, hi), (centre, radius) = limits, disc
    rows = slice(0, robot.dim)
    for _ in range(ITERATIONS):
        pin.computeJointJacobians(robot.model, robot.data, q)
        pin.updateFramePlacements(robot.model, robot.data)
        e = target - robot.data.oMf[frame].translation[: robot.dim]
        if float(np.linalg.norm(e)) <= tol * 0.1:
            break
        J = pin.getFrameJacobian(robot.model, robot.data, frame, LWA)[rows]
        dq = J.T @ np.linalg.solve(J @ J.T + DAMPING**2 * np.eye(robot.dim), e)
        step = float(np.max(np.abs(dq))) if robot.nq else 0.0
        if step > MAX_STEP:
            dq *= MAX_STEP / step
        q = _project(q + dq, lo, hi, centre, radius)
    return q


def goal_problem(
    robot: Robot,
    q: Sequence[float] | Vector,
    *,
    regions: Sequence[Any] = (),
    workspace_radius: float = np.inf,
    min_manipulability: float = 0.0,
    margin: float = 0.0,
) -> str:
    """ "" when ``q`` is a usable goal configuration of an action, else why not: no self-collision
    (``robot.self_collision_pairs`` separated), det(J Jᵀ) > ``min_manipulability`` (the
    controller's singularity barrier needs it), every link ellipsoid at least ``margin`` clear
    of ``regions`` (the other regions, as spheres) and inside the workspace ball (conservative:
    ‖c‖ + largest semi-axis ≤ r0 − margin)."""
    from ltlabs.geometry import Ellipsoid, clearance, separated, sphere

    q = np.asarray(q, float)
    det = float(robot.manipulability(q)[0])
    if not det > min_manipulability:
        return f"singular (det J Jᵀ = {det:.3g} ≤ {min_manipulability:g})"
    kin = robot.kinematics(q)
    ells = [
        Ellipsoid(robot.link_semi_axes[m], kin.rotations[m], kin.centers[m])
        for m in range(len(robot.link_names))
    ]
    for a, b in robot.self_collision_pairs:
        if not separated(ells[a], ells[b]):
            return f"links {robot.link_names[a]} and {robot.link_names[b]} collide"
    for m, e in enumerate(ells):
        out = float(np.linalg.norm(e.center) + np.max(e.semi_axes)) - workspace_radius
        if out > -margin:
            return f"link {robot.link_names[m]} reaches the workspace boundary ({out:+.3f} m)"
        for r in regions:
            gap = clearance(e, sphere(np.asarray(r.center, float), r.radius))
            if gap < margin:
                return f"link {robot.link_names[m]} is {gap:.3f} m from region {r.name}"
    return ""
