"""Goal configurations q_{k'_i} of a round (paper eq. gamma_i and the text under it).

For every agent the goal base position lies at least ε inside the disc of Definition 1:
‖p_B(q_{k'}) − p_{k'}‖ ≤ r_{k'} − d̄_B − ε (the paper's condition is garbled; this is its meaning).
Candidates are tried in order of distance from the agent's current base (short motions first):
the nearest point of that disc, then a deterministic (seeded) set of points of the disc. The arm
joints keep their current values. A candidate is accepted when

- it is not singular,
- its link ellipsoids are separated, with clearance ≥ ``controller.goal_clearance``, from those of
  every agent already placed (agents sharing a target among them),
- every must-stay pair already placed has bases within d_con − ``controller.goal_connect_margin``.

(and det J Jᵀ > ``controller.goal_min_manipulability``; all three from the spec's ``controller:``.)

Agents are placed greedily; if one cannot be placed, the whole placement is retried with the
agents in a different (seeded) order. When 20 such attempts fail, a constructive pass places the
agents along the must-stay graph, each first at the point of its disc nearest to a placed partner,
with the planner's connectivity margin: every round that the planner's pairwise "exists" test
accepts for one must-stay pair is then placed (tests/sim/test_goals.py). Several agents competing
for one region can still fail (GoalError); the pairwise test does not see them.
"""

from __future__ import annotations

import numpy as np

from ltlabs.errors import LtlabsError
from ltlabs.geometry import Ellipsoid, clearance

N_CANDIDATES = 400
# the planner's "exists" test is an exact inequality; its boundary case must place
_ROUNDING = 1e-9


class GoalError(LtlabsError):
    """No goal configurations satisfy the round's constraints."""


def _disc(mission, robot, region, epsilon):
    """Centre (d,), radius of the set of admissible base positions, in the base's plane."""
    c = np.asarray(region.center, float)
    R = region.radius - robot.d_B_bar - epsilon
    if mission.workspace.dim == 3:
        dz = robot.base_height - c[2]
        R = np.sqrt(max(R * R - dz * dz, 0.0)) if R > abs(dz) else -1.0
        c = np.array([c[0], c[1], robot.base_height])
    return c, R


def _candidates(center, R, current, rng):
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


def _ellipsoids(robot, q):
    k = robot.kinematics(q)
    return [
        Ellipsoid(robot.link_semi_axes[m], k.rotations[m], k.centers[m])
        for m in range(len(robot.link_names))
    ]


def goal_configurations(team, q_now, targets, *, gains=None, seed=None):
    """q_{k'_i} for every agent (dict name → (n_i,) array), deterministic for a given seed.

    Parameters
    ----------
    team : Team (``ltlabs.robots.team.build_team(mission)``)
    q_now : dict name → current configuration
    targets : dict name → target region name
    gains : ControllerOptions, optional (the mission's): ``epsilon``, ``goal_clearance``,
        ``goal_connect_margin``, ``goal_min_manipulability``
    """
    mission, robots = team.mission, team.robots
    g = gains or mission.controller
    eps = g.epsilon
    seed = mission.simulation.seed if seed is None else seed
    names = list(mission.agent_names)
    robot_of = dict(zip(names, robots, strict=True))
    d_con = {a.name: a.sensing_radius for a in mission.agents}
    must = {(a.name, b) for a in mission.agents for b in a.connected_to}
    rng = np.random.default_rng(seed)

    def place(order, anchor_of, connect_margin):
        """Greedy placement in ``order``; None when an agent cannot be placed."""
        placed: dict[str, np.ndarray] = {}
        ells: dict[str, list] = {}
        for name in order:
            robot = robot_of[name]
            region = mission.region(targets[name])
            center, R = _disc(mission, robot, region, eps)
            if R < 0:
                raise GoalError(
                    f"region {region.name} is too small for agent {name} "
                    f"(r − d̄_B − ε = {region.radius - robot.d_B_bar - eps:.3f} m)"
                )
            q0 = np.asarray(q_now[name], float)
            toward = anchor_of(name, placed, robot.base_position(q0))
            found = None
            for p in _candidates(center, R, toward, rng):
                q = q0.copy()
                q[:2] = p[:2]
                if robot.manipulability(q)[0] <= g.goal_min_manipulability:
                    continue
                if any(
                    np.linalg.norm(robot.base_position(q) - robot_of[o].base_position(placed[o]))
                    > min(d_con[name], d_con[o]) - connect_margin + _ROUNDING
                    for o in placed
                    if (name, o) in must or (o, name) in must
                ):
                    continue
                mine = _ellipsoids(robot, q)
                if any(
                    clearance(a, b) < g.goal_clearance
                    for o in placed
                    for a in mine
                    for b in ells[o]
                ):
                    continue
                found = q
                break
            if found is None:
                return None
            placed[name] = found
            ells[name] = _ellipsoids(robot, found)
        return {n: placed[n] for n in names}

    def own_base(name, placed, current):
        return current

    order = list(names)
    for _attempt in range(20):
        goals = place(order, own_base, g.goal_connect_margin)
        if goals is not None:
            return goals
        order = list(rng.permutation(names))

    # Constructive pass: the planner's round test (abstraction.feasibility, "exists") proves
    # that each must-stay pair has goal bases within d_con − planner.connectivity_margin, the
    # closest points of the two discs along their centre line. Place agents along the must-stay
    # graph, each first trying the point of its disc nearest to a placed partner (or to an
    # unplaced partner's target), with the planner's margin, so a pairwise-feasible round is
    # placed whenever the pairs do not also compete for space.
    def partners(name):
        return [o for o in names if (name, o) in must or (o, name) in must]

    def toward_partner(name, placed, current):
        done = [o for o in partners(name) if o in placed]
        if done:
            return robot_of[done[0]].base_position(placed[done[0]])
        todo = partners(name)
        if todo:
            return np.asarray(mission.region(targets[todo[0]]).center, float)
        return current

    order, seen = [], set()
    for root in names:
        queue = [root]  # breadth first: partners are placed next to each other
        while queue:
            a = queue.pop(0)
            if a not in seen:
                seen.add(a)
                order.append(a)
                queue.extend(partners(a))
    margin = min(g.goal_connect_margin, mission.planner.connectivity_margin)
    goals = place(order, toward_partner, margin)
    if goals is not None:
        return goals
    raise GoalError(
        "no goal configurations satisfy Definition 1 with margin ε, collision freedom and "
        f"connectivity for targets {targets}"
    )
