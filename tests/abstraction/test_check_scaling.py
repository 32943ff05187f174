"""The assumption checks' pre-filters are sound: on crowded random starts (links touching
regions and each other), the start-clear and collision checks report exactly the failures that
the exact separation test of *every* agent–region and link pair reports (the brute force the
checks did before issue 21)."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from ltlabs.abstraction.assumptions import check_assumptions
from ltlabs.geometry import Ellipsoid, separated, sphere
from ltlabs.robots import build_robot
from ltlabs.spec import parse_mission


def crowded_mission(seed: int, dim: int):
    rng = np.random.default_rng(seed)
    model = "paper" if dim == 2 else "spatial_arm"
    regions = {
        f"r{k}": {"center": [*rng.uniform(-12, 12, 2), *([0.0] if dim == 3 else [])], "radius": 2}
        for k in range(12)
    }
    agents = {}
    for i in range(20):
        base = [*rng.uniform(-9, 9, 2), *([0.0] if dim == 3 else [])]
        joints = list(rng.uniform(-np.pi, np.pi, 1 if dim == 2 else 3))
        agents[f"a{i}"] = {
            "robot": {"model": model},
            "start": {"base": base, "joints": joints},
            "sensing_radius": 30,
        }
    data = {"workspace": {"radius": 40, "dim": dim}, "regions": regions, "agents": agents}
    return parse_mission(data, source="crowded.yaml")


def brute_force(mission):
    """Every agent–region pair and every pair of links of different agents, exact test."""
    dim = mission.workspace.dim
    links, names, start = {}, {}, {}
    for a in mission.agents:
        robot = build_robot(a.robot, dim)
        q = robot.q_from(np.asarray(a.start_base), np.asarray(a.start_joints))
        kin = robot.kinematics(q)
        links[a.name] = [
            Ellipsoid(np.asarray(robot.link_semi_axes[m]), kin.rotations[m], kin.centers[m])
            for m in range(len(robot.link_names))
        ]
        names[a.name] = robot.link_names
        p = np.asarray(robot.base_position(q))
        inside = [
            (float(np.linalg.norm(p - r.center)), r.name)
            for r in mission.regions
            if np.linalg.norm(p - r.center) <= r.radius - robot.d_B_bar + 1e-9
        ]
        start[a.name] = min(inside)[1] if inside else None
    intrusions = []
    for a in mission.agents:
        for r in mission.regions:
            if r.name == start[a.name]:
                continue
            ball = sphere(r.center, r.radius)
            hit = [m for m, e in enumerate(links[a.name]) if not separated(e, ball)]
            if hit:
                intrusions.append(
                    f"{a.name} intrudes into {r.name} ({', '.join(names[a.name][m] for m in hit)})"
                )
    collisions = [
        f"{a.name}.{names[a.name][m]} and {b.name}.{names[b.name][n]} collide"
        for a, b in combinations(mission.agents, 2)
        for m, ea in enumerate(links[a.name])
        for n, eb in enumerate(links[b.name])
        if not separated(ea, eb)
    ]
    return intrusions, collisions


@pytest.mark.parametrize(("seed", "dim"), [(s, 2) for s in range(6)] + [(s, 3) for s in range(3)])
def test_prefiltered_checks_equal_the_exact_test_of_every_pair(seed, dim):
    m = crowded_mission(seed, dim)
    checks = {c.name: c for c in check_assumptions(m)}
    intrusions, collisions = brute_force(m)
    clear = checks["start clear of other regions (Def. 3)"]
    free = checks["start collision-free (Problem 1)"]
    assert [msg for _, msg in clear.failures] == intrusions
    inter = [msg for _, msg in free.failures if " collide" in msg and msg.count(".") >= 2]
    assert inter == collisions


def test_crowded_draws_exercise_both_checks():
    # crowded enough that the comparison above has teeth: failures of both kinds, and many
    # agent–region and link pairs close but apart (which the pre-filter must not skip wrongly)
    found = [brute_force(crowded_mission(s, 2)) for s in range(6)]
    assert sum(len(i) for i, _ in found) >= 10 and sum(len(c) for _, c in found) >= 5


def test_progress_names_every_check_in_order():
    seen = []
    check_assumptions(crowded_mission(0, 2), lambda name, k, total: seen.append((k, total, name)))
    from ltlabs.abstraction.assumptions import ASSUMPTIONS

    assert seen == [(k, len(ASSUMPTIONS), n) for k, n in enumerate(ASSUMPTIONS, start=1)]
