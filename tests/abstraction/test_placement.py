"""The whole-round placement test (``ltlabs.abstraction.placement.place_round``), checked against
independent oracles: every placement constraint by constraint, link clearances by coal, the
known optimal packings of equal circles in a circle, the exact two-disc boundary of one pair; and
what the planner accepts, goal placement places."""

import itertools
import math

import coal
import numpy as np
import pytest

from ltlabs.abstraction.placement import place_round
from ltlabs.sim import build_team, goal_configurations
from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

# R/r of the densest packing of n equal circles in a circle (Graham, Lubachevsky et al. 1998;
# n = 2 … 10), independent of the code under test
OPTIMAL = {2: 2.0, 3: 2.1547005, 4: 2.4142136, 5: 2.7013016, 6: 3.0, 7: 3.0, 8: 3.3047649}
D_BAR, EPS, CLEAR = 1.0, 0.25, 0.3
SEP = 2 * D_BAR + CLEAR  # base distance of two footprints


def _mission(regions, n, connected=(), d_con=8.0):
    agents = tuple(
        AgentSpec(
            f"a{i}",
            RobotSpec(),
            (0.0, 0.0),
            (0.0,),
            d_con,
            tuple(f"a{j}" for (k, j) in connected if k == i),
        )
        for i in range(n)
    )
    regs = tuple(Region(name, c, r, frozenset({name})) for name, c, r in regions)
    return Mission("m", Workspace(80.0, 2), regs, agents)


def _verify(m, targets, bases, margin=0.1):
    """Every constraint of the module docstring, written out again."""
    for a, reg in targets.items():
        r = m.region(reg)
        assert np.hypot(*(bases[a] - np.asarray(r.center))) <= r.radius - D_BAR - EPS + 1e-9
    for a, b in itertools.combinations(targets, 2):
        assert np.hypot(*(bases[a] - bases[b])) >= SEP - 1e-9
    for a, b in m.connectivity_pairs:
        if a in targets and b in targets:
            d_con = min(m.agent(a).sensing_radius, m.agent(b).sensing_radius)
            assert np.hypot(*(bases[a] - bases[b])) <= d_con - margin + 1e-9


@pytest.mark.parametrize("n", sorted(OPTIMAL))
def test_equal_footprints_pack_within_one_percent_of_the_optimal_packing(n):
    # n bases SEP apart in a disc of radius ρ ⇔ n circles of radius SEP/2 in one of ρ + SEP/2
    for slack in (-0.005, 0.01, 0.05, 0.2):
        rho = (OPTIMAL[n] * (1 + slack) - 1) * SEP / 2
        m = _mission([("A", (0.0, 0.0), rho + D_BAR + EPS)], n)
        targets = {f"a{i}": "A" for i in range(n)}
        res = place_round(m, {a: D_BAR for a in targets}, targets)
        assert res.ok == (slack > 0), (n, slack, res.reason)  # below the optimum: impossible
        if res.ok:
            _verify(m, targets, res.bases)
        else:
            assert f"cannot be placed in A: its goal disc has radius {rho:.3f} m" in res.reason


def test_one_pair_places_up_to_the_exact_two_disc_boundary():
    # distinct regions, radius 4: bases can be D − 2·2.75 apart at the least; reach 8 − 0.1
    for D in np.arange(12.0, 14.0, 0.05):
        regions = [("A", (-D / 2, 0.0), 4.0), ("B", (D / 2, 0.0), 4.0)]
        m = _mission(regions, 2, connected=[(0, 1)])
        res = place_round(m, {"a0": D_BAR, "a1": D_BAR}, {"a0": "A", "a1": "B"})
        assert res.ok == (D - 5.5 <= 7.9 + 1e-12), D
        if res.ok:
            _verify(m, {"a0": "A", "a1": "B"}, res.bases)


def _random_round(rng):
    """Two to five agents in two or three regions, radius near what they need, a random
    must-stay tree, d_con near the regions' distance."""
    n = int(rng.integers(2, 6))
    k = int(rng.integers(2, 4))
    regions = [
        (f"R{j}", (12.0 * j, float(rng.uniform(-2, 2))), float(rng.uniform(2.6, 4.6)))
        for j in range(k)
    ]
    tree = [(int(rng.integers(0, i)), i) for i in range(1, n) if rng.random() < 0.7]
    m = _mission(regions, n, connected=tree, d_con=float(rng.uniform(5.0, 12.0)))
    targets = {f"a{i}": f"R{int(rng.integers(0, k))}" for i in range(n)}
    return m, targets


def _coal_clearance(team, goals):
    """Least distance between link ellipsoids of different agents, by coal."""
    shapes = []
    for a, robot in zip(team.mission.agent_names, team.robots, strict=True):
        kin = robot.kinematics(goals[a])
        for m, axes in enumerate(robot.link_semi_axes):
            # planar ellipses extruded along z with one third axis: the distance stays in z = 0
            R3 = np.eye(3)
            R3[:2, :2] = kin.rotations[m]
            tf = coal.Transform3s(R3, np.append(kin.centers[m], 0.0))
            shapes.append((a, coal.Ellipsoid(axes[0], axes[1], 1.0), tf))
    best = math.inf
    for (a, sa, ta), (b, sb, tb) in itertools.combinations(shapes, 2):
        if a != b:
            res = coal.DistanceResult()
            best = min(best, coal.distance(sa, ta, sb, tb, coal.DistanceRequest(), res))
    return best


def test_random_rounds_near_the_boundary_what_is_accepted_is_placed():
    """Random crowded rounds with must-stay trees: each accepted one satisfies every constraint;
    goal placement places every accepted round, its link ellipsoids ≥ goal_clearance apart
    (coal)."""
    rng = np.random.default_rng(10)
    accepted = refused = 0
    for _ in range(24):
        m, targets = _random_round(rng)
        team = build_team(m)
        res = place_round(m, team.d_bar, targets)
        q = {
            a: r.q_from(np.zeros(2), np.zeros(1))
            for a, r in zip(m.agent_names, team.robots, strict=True)
        }
        if not res.ok:  # (goal placement of a refused round: tests/cli/test_placement_exit.py)
            refused += 1
            continue
        accepted += 1
        _verify(m, targets, res.bases)
        goals = goal_configurations(team, q, targets)
        bases = {a: goals[a][:2] for a in m.agent_names}
        for a, reg in targets.items():
            r = m.region(reg)
            assert np.hypot(*(bases[a] - np.asarray(r.center))) <= r.radius - D_BAR - EPS + 1e-9
        for a, b in m.connectivity_pairs:
            assert np.hypot(*(bases[a] - bases[b])) <= m.agent(a).sensing_radius - 0.1 + 1e-9
        assert _coal_clearance(team, goals) >= CLEAR - 1e-6
    print(f"{accepted} accepted, {refused} refused")
    assert accepted >= 6 and refused >= 4  # both sides of the boundary are exercised
