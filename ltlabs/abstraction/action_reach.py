"""The check ``actions reachable (inverse kinematics)``: every agent that may do an action can put
its end effector on the action's target at every region of the action.

For each (action, region, agent) :func:`ltlabs.robots.ik.solve_ik` searches a configuration with
the base in the region's goal disc (Definition 1 with the goal condition's ε: ‖p_B − p_k‖ ≤
r_k − d̄_B − ε, the bases the controller drives to), every joint within its limits, the end
effector within a tenth of the action's tolerance of the target (execution solves the same
problem at the round's start and must then hold it within the tolerance), and
:func:`ltlabs.robots.ik.goal_problem` satisfied: no self-collision, det(J Jᵀ) above
``controller.goal_min_manipulability``, the link ellipsoids clear of the other regions and
inside the workspace. (A base in the Definition-1 disc keeps the whole agent inside its region,
d̄_B being the agent's reach, so the last two hold by construction; they are checked anyway.)

The check is fatal: a plan could route an agent to an action it cannot do. It asks every
*allowed* agent, which is stricter than "some agent can": an agent that cannot reach the target
is to be removed from ``actions.A.agents`` (the message says so), so the planner never assigns
it the action. :mod:`ltlabs.abstraction.assumptions` registers it in
:data:`ltlabs.abstraction.check_registry.ASSUMPTIONS`, after the paper's checks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ltlabs.abstraction.actions import action_target, goal_disc
from ltlabs.abstraction.check_registry import Context, Outcome
from ltlabs.errors import SpecError
from ltlabs.spec.model import ActionSpec, Mission, Region

__all__ = ["action_reach"]

#: The IK's own tolerance, as a fraction of the action's.
IK_FRACTION = 0.1


def _acceptor(robot: Any, others: list[Region], m: Mission) -> Callable[[np.ndarray], str]:
    from ltlabs.robots.ik import goal_problem

    def accept(q: np.ndarray) -> str:
        return goal_problem(
            robot,
            q,
            regions=others,
            workspace_radius=m.workspace.radius,
            min_manipulability=m.controller.goal_min_manipulability,
        )

    return accept


def action_reach(ctx: Context) -> Outcome:
    """Every allowed agent of every action reaches the action's target at each of its regions."""
    m = ctx.mission
    if not m.actions:
        return Outcome([], "no actions")
    fails, shown = [], []
    for act in m.actions:
        for region in act.regions:
            target = action_target(m, act, region)
            others = [r for r in m.regions if r.name != region]
            for agent in act.agents:
                passed, failure = _reach_one(ctx, act, region, agent, target, others)
                if failure is None:
                    shown.append(passed)
                else:
                    fails.append(failure)
    return Outcome(fails, "; ".join(shown))


def _reach_one(
    ctx: Context,
    act: ActionSpec,
    region: str,
    agent: str,
    target: np.ndarray,
    others: list[Region],
) -> tuple[str, tuple[str, str] | None]:
    """One (action, region, agent): (what the passed check shows, None), or ("", the failure
    as (location, message))."""
    from ltlabs.robots.ik import end_effector_frame, solve_ik

    m = ctx.mission
    robot = ctx.agents.robot[agent]
    try:
        frame = end_effector_frame(robot, act.end_effector)
    except SpecError as exc:
        return "", (f"actions.{act.name}.end_effector", f"{agent}: {exc.message}")
    centre, radius = goal_disc(m, region, robot.d_B_bar, robot.base_height, m.controller.epsilon)
    loc = f"actions.{act.name}.reach"
    if radius < 0:
        return "", (
            loc,
            f"{act.name} at {region}: {agent} has no goal disc there "
            f"(r − d̄_B − ε = {radius:.3f} m)",
        )
    q0 = ctx.agents.q[agent].copy()
    q0[:2] = centre
    res = solve_ik(
        robot,
        target,
        frame=frame,
        disc=(centre, radius),
        q0=q0,
        tol=IK_FRACTION * act.tolerance,
        accept=_acceptor(robot, others, m),
        seed=m.simulation.seed,
    )
    if res.ok:
        return f"{act.name}@{region} by {agent} ({res.error * 1e3:.2f} mm)", None
    link = act.end_effector or robot.model.frames[frame].name
    why = "" if res.reason.startswith("end effector") else res.reason
    where = ", ".join(f"{x:.3f}" for x in target)
    base = robot.base_position(res.q)
    far = float(((base[:2] - centre) ** 2).sum() ** 0.5)
    return "", (
        loc,
        f"{act.name} at {region}: {agent} cannot put {link} within "
        f"{IK_FRACTION * act.tolerance:.4g} m of the target ({where}) with its "
        f"base in the goal disc (radius {radius:.3f} m about "
        f"({centre[0]:.3f}, {centre[1]:.3f})) and its joints within their "
        f"limits: nearest {res.error:.3f} m ({res.seeds} IK seeds; base "
        f"{far:.3f} m from the centre){'; ' + why if why else ''}"
        f" — move the target, or leave {agent} out of actions.{act.name}.agents",
    )
