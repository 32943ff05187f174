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
                margin = m.controller.goal_connect_margin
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
