"""Goal configurations q_{k'_i} of a round (paper eq. gamma_i and the text under it).

For every agent the goal base position lies at least ε inside the disc of Definition 1:
‖p_B(q_{k'}) − p_{k'}‖ ≤ r_{k'} − d̄_B − ε (the paper's condition is garbled; this is its meaning).
Candidates are tried in order of distance from the agent's current base (short motions first):
the nearest point of that disc, then a deterministic (seeded) set of points of the disc. The arm
joints keep their current values. A candidate is accepted when

- it is not singular (det J Jᵀ > ``controller.goal_min_manipulability``),
- its link ellipsoids are separated, with clearance ≥ ``controller.goal_clearance``, from those of
  every agent already placed,
- every must-stay pair already placed has bases within d_con − ``planner.connectivity_margin``
  (the one margin the planner's round test uses too).

Agents are placed greedily; if one cannot be placed, the whole placement is retried with the
agents in a different (seeded) order. When 20 such attempts fail, the bases of the planner's own
whole-round test (:func:`ltlabs.abstraction.placement.place_round`, footprints d̄_B +
goal_clearance apart) are used: every round the planner accepts is placed. A round it refuses
raises :class:`GoalError`, a :class:`~ltlabs.errors.PlacementError` (exit code 2) naming the
round's targets and what did not fit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs import rules
from ltlabs.abstraction.placement import place_round
from ltlabs.control.params import Gains
from ltlabs.errors import PlacementError
from ltlabs.geometry import Ellipsoid, clearance

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot
    from ltlabs.robots.team import Team
    from ltlabs.spec.model import Mission, Region

N_CANDIDATES = 400
#: (robot of each agent, its sensing radius, the must-stay pairs, the planner's connectivity
#: margin): what a candidate goal is checked against (:func:`_fits`)
PlacementContext = tuple[dict[str, "Robot"], dict[str, float], set[tuple[str, str]], float]
Goals = dict[str, np.ndarray]


class GoalError(PlacementError):
    """No goal configurations satisfy the round's constraints (exit code 2: the plan's round,
    not the spec, is at fault)."""


def _disc(
    mission: Mission, robot: Robot, region: Region, epsilon: float
) -> tuple[np.ndarray, float]:
    """Centre (d,), radius of the set of admissible base positions, in the base's plane."""
    c = np.asarray(region.center, float)
    if mission.workspace.dim == 2:
        return c, rules.goal_disc_radius(region.radius, robot.d_B_bar, epsilon)
    dz = robot.base_height - c[2]
    R = rules.goal_disc_radius(region.radius, robot.d_B_bar, epsilon, height_offset=dz)
    return np.array([c[0], c[1], robot.base_height]), R


def _candidates(
    center: np.ndarray, R: float, current: np.ndarray, rng: np.random.Generator
) -> list[np.ndarray]:
    """Base positions in the disc, nearest to ``current`` first."""
    d = center.size
    planar = 2
    e = current - center
    e[planar:] = 0.0
    n = np.linalg.norm(e)
    first = current.copy() if n <= R else center + e * (R / n)
    th = rng.uniform(0, 2 * np.pi, N_CANDIDATES)
    r = R * np.sqrt(rng.uniform(0, 1, N_CANDIDATES))
    pts = np.repeat(center[None, :], N_CANDIDATES, axis=0)
    pts[:, 0] += r * np.cos(th)
    pts[:, 1] += r * np.sin(th)
    order = np.argsort(np.linalg.norm(pts[:, :planar] - current[:planar], axis=1))
    return [first, *pts[order]] if d else [first]


def _ellipsoids(robot: Robot, q: np.ndarray) -> list[Ellipsoid]:
    k = robot.kinematics(q)
    return [
        Ellipsoid(robot.link_semi_axes[m], k.rotations[m], k.centers[m])
        for m in range(len(robot.link_names))
    ]


def goal_configurations(
    team: Team,
    q_now: Mapping[str, Any],
    targets: Mapping[str, str],
    *,
    gains: Gains | None = None,
    seed: int | None = None,
) -> Goals:
    """q_{k'_i} for every agent (dict name → (n_i,) array), deterministic for a given seed.

    Parameters
    ----------
    team : Team (``ltlabs.robots.team.build_team(mission)``)
    q_now : dict name → current configuration
    targets : dict name → target region name
    gains : ControllerOptions, optional (the mission's): ``epsilon``, ``goal_clearance``,
        ``goal_min_manipulability`` (the connectivity margin is ``planner.connectivity_margin``)

    Raises
    ------
    GoalError
        the round cannot be placed (the planner refuses such rounds, so only a round given by
        hand, or gains other than the mission's, get here)
    """
    mission = team.mission
    g = Gains.resolve(mission, gains)
    seed = mission.simulation.seed if seed is None else seed
    names = list(mission.agent_names)
    rng = np.random.default_rng(seed)
    order = list(names)
    for _attempt in range(20):
        goals = _place_greedy(team, q_now, targets, g, order, rng)
        if goals is not None:
            return goals
        order = list(rng.permutation(names))
    d_bar = {n: r.d_B_bar for n, r in zip(names, team.robots, strict=True)}
    return _shared_placement(team, q_now, targets, g, d_bar)


def _fits(
    robot: Robot,
    q: np.ndarray,
    name: str,
    placed: Goals,
    ells: dict[str, list[Ellipsoid]],
    ctx: PlacementContext,
    g: Gains,
) -> bool:
    """Whether goal ``q`` of agent ``name`` is admissible against the agents already placed
    (module docstring): not singular, within d_con − margin of its placed must-stay partners,
    link clearance ≥ ``goal_clearance`` from every placed agent."""
    robot_of, d_con, must, connect_margin = ctx
    if robot.manipulability(q)[0] <= g.goal_min_manipulability:
        return False
    if any(
        np.linalg.norm(robot.base_position(q) - robot_of[o].base_position(placed[o]))
        > rules.pair_d_con(d_con[name], d_con[o]) - connect_margin + rules.TOL
        for o in placed
        if (name, o) in must or (o, name) in must
    ):
        return False
    mine = _ellipsoids(robot, q)
    return not any(
        clearance(a, b) < g.goal_clearance for o in placed for a in mine for b in ells[o]
    )


def _place_greedy(
    team: Team,
    q_now: Mapping[str, Any],
    targets: Mapping[str, str],
    g: Gains,
    order: Sequence[str],
    rng: np.random.Generator,
) -> Goals | None:
    """Greedy placement in ``order``, each agent at its first admissible candidate (nearest to
    its current base first); None when an agent cannot be placed."""
    mission, eps = team.mission, g.epsilon
    names = list(mission.agent_names)
    robot_of = dict(zip(names, team.robots, strict=True))
    d_con = {a.name: a.sensing_radius for a in mission.agents}
    must = {(a.name, b) for a in mission.agents for b in a.connected_to}
    ctx = (robot_of, d_con, must, mission.planner.connectivity_margin)
    placed: dict[str, np.ndarray] = {}
    ells: dict[str, list[Ellipsoid]] = {}
    for name in order:
        robot = robot_of[name]
        region = mission.region(targets[name])
        center, R = _disc(mission, robot, region, eps)
        if R < 0:
            flat = rules.goal_disc_radius(region.radius, robot.d_B_bar, eps)
            raise GoalError(
                f"region {region.name} is too small for agent {name} (r − d̄_B − ε = {flat:.3f} m)"
            )
        q0 = np.asarray(q_now[name], float)
        found = None
        for p in _candidates(center, R, robot.base_position(q0), rng):
            q = q0.copy()
            q[:2] = p[:2]
            if _fits(robot, q, name, placed, ells, ctx, g):
                found = q
                break
        if found is None:
            return None
        placed[name] = found
        ells[name] = _ellipsoids(robot, found)
    return {n: placed[n] for n in names}


def _shared_placement(
    team: Team,
    q_now: Mapping[str, Any],
    targets: Mapping[str, str],
    g: Gains,
    d_bar: dict[str, float],
) -> Goals:
    """The bases of the planner's whole-round test; the arm joints keep their values (det J Jᵀ
    does not depend on the base position, the footprints keep the ellipsoids apart)."""
    mission = team.mission
    res = place_round(mission, d_bar, targets, epsilon=g.epsilon, clearance=g.goal_clearance)
    shown = ", ".join(f"{a} → {r}" for a, r in targets.items())
    if not res.ok:
        raise GoalError(
            f"no goal configurations for the round {shown}: {res.reason}",
            diagnosis={"kind": "placement", "targets": dict(targets), "reason": res.reason},
        )
    goals: Goals = {}
    for name, robot in zip(mission.agent_names, team.robots, strict=True):
        q = np.asarray(q_now[name], float).copy()
        q[:2] = res.bases[name]
        if robot.manipulability(q)[0] <= g.goal_min_manipulability:
            raise GoalError(
                f"no goal configurations for the round {shown}: {name}'s arm is singular "
                f"(det J Jᵀ ≤ controller.goal_min_manipulability = "
                f"{g.goal_min_manipulability:g}) at its current joints",
                diagnosis={"kind": "placement", "targets": dict(targets), "reason": "singular"},
            )
        goals[name] = q
    return goals
