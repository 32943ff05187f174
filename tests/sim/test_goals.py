"""Goal configurations q_{k'_i}: Definition 1 with margin ε, collision-free, connected."""

import itertools

import numpy as np

from ltlabs.geometry import Ellipsoid, clearance
from ltlabs.sim import build_team, goal_configurations

ROUNDS = (
    {"a1": "pi2", "a2": "pi1", "a3": "pi3"},
    {"a1": "pi1", "a2": "pi2", "a3": "pi2"},
    {"a1": "pi1", "a2": "pi1", "a3": "pi1"},  # all three share one region
)


def _ells(robot, q):
    k = robot.kinematics(q)
    return [
        Ellipsoid(s, R, c)
        for s, R, c in zip(robot.link_semi_axes, k.rotations, k.centers, strict=True)
    ]


def test_goals_satisfy_the_round_constraints(paper_mission):
    m = paper_mission
    team = build_team(m)
    robots = team.robots
    q = {
        a.name: r.q_from(a.start_base, a.start_joints)
        for r, a in zip(robots, m.agents, strict=True)
    }
    eps = m.controller.epsilon
    for targets in ROUNDS:
        goals = goal_configurations(team, q, targets)
        again = goal_configurations(team, q, targets)
        assert all(np.array_equal(goals[n], again[n]) for n in goals)  # deterministic
        for a, r in zip(m.agents, robots, strict=True):
            reg = m.region(targets[a.name])
            d = np.linalg.norm(r.base_position(goals[a.name]) - np.asarray(reg.center))
            assert d <= reg.radius - r.d_B_bar - eps + 1e-9
            assert r.manipulability(goals[a.name])[0] > 1e-3
        for (a, ra), (b, rb) in itertools.combinations(zip(m.agents, robots, strict=True), 2):
            gap = min(
                clearance(x, y) for x in _ells(ra, goals[a.name]) for y in _ells(rb, goals[b.name])
            )
            assert gap >= m.controller.goal_clearance - 1e-9
            if b.name in a.connected_to:
                dist = np.linalg.norm(goals[a.name][:2] - goals[b.name][:2])
                margin = m.planner.connectivity_margin
                assert dist <= min(a.sensing_radius, b.sensing_radius) - margin


def test_nearest_admissible_point_is_preferred(paper_mission):
    # Agent a1 alone going from (-3, -4) to pi2 = B((6, -4), 4): the nearest point of the disc of
    # radius 4 − d̄_B − ε = 2.75 is (3.25, -4), and nothing else is in the way there.
    m = paper_mission
    team = build_team(m)
    robots = team.robots
    q = {
        a.name: r.q_from(a.start_base, a.start_joints)
        for r, a in zip(robots, m.agents, strict=True)
    }
    goals = goal_configurations(team, q, {"a1": "pi2", "a2": "pi1", "a3": "pi3"})
    assert np.allclose(goals["a1"], [6 - 4 + 1.0 + 0.25, -4.0, q["a1"][2]])


def test_a_feasible_round_is_placeable_up_to_the_feasibility_boundary():
    """Issue 10: whenever the planner's round test ("exists") accepts a must-stay pair's targets,
    goal placement finds configurations; checked independently of the placement code: bases in
    the Definition-1 discs with margin ε and within d_con − planner.connectivity_margin. Region
    centres 9 … 13.6 m apart: the feasibility boundary is 13.4 m (8 − 0.1 + 2 (4 − 1 − 0.25))."""
    from ltlabs.abstraction.feasibility import round_feasible
    from ltlabs.sim.goals import GoalError
    from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

    placed = refused = 0
    for D in np.arange(9.0, 13.61, 0.2):
        regions = (
            Region("A", (-D / 2, 0.0), 4.0, frozenset({"A"})),
            Region("B", (D / 2, 0.0), 4.0, frozenset({"B"})),
            Region("S1", (-D / 2, 12.0), 3.0, frozenset({"S1"})),
            Region("S2", (D / 2, 12.0), 3.0, frozenset({"S2"})),
        )
        agents = (
            AgentSpec("a1", RobotSpec(), (-D / 2, 12.0), (0.0,), 8.0, ("a2",)),
            AgentSpec("a2", RobotSpec(), (D / 2, 12.0), (3.14,), 8.0, ("a1",)),
        )
        m = Mission("m", Workspace(40.0, 2), regions, agents)
        team = build_team(m)
        d_bars = {a.name: r.d_B_bar for a, r in zip(m.agents, team.robots, strict=True)}
        targets = {"a1": "A", "a2": "B"}
        q_now = {
            a.name: r.q_from(a.start_base, a.start_joints)
            for a, r in zip(m.agents, team.robots, strict=True)
        }
        if not round_feasible(m, d_bars, "a1", "a2", "A", "B"):
            refused += 1
            with_error = False
            try:
                goal_configurations(team, q_now, targets)
            except GoalError:
                with_error = True
            assert with_error  # nothing to place beyond the exact test's boundary
            continue
        goals = goal_configurations(team, q_now, targets)
        bases = {n: team.robots[i].base_position(goals[n]) for i, n in enumerate(("a1", "a2"))}
        for n, region in (("a1", regions[0]), ("a2", regions[1])):
            rho = region.radius - d_bars[n] - m.controller.epsilon
            assert np.linalg.norm(bases[n] - np.asarray(region.center)) <= rho + 1e-9
        assert (
            np.linalg.norm(bases["a1"] - bases["a2"]) <= 8.0 - m.planner.connectivity_margin + 1e-9
        )
        placed += 1
    assert placed >= 20 and refused >= 1
