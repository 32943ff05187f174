"""The kernel's sensing step (``ltlabs.control.kernel.sense``: all pairs for small teams, sort
and sweep above ``SWEEP_AGENTS``) against brute force: every pair's distance in numpy."""

import numpy as np
import pytest

from ltlabs.control.kernel import SWEEP_AGENTS, sense


@pytest.mark.parametrize("N", [0, 1, 2, 7, SWEEP_AGENTS, SWEEP_AGENTS + 1, 60, 150])
@pytest.mark.parametrize("dim", [2, 3])
def test_sensed_pairs_are_all_pairs_within_d_con(N, dim):
    rng = np.random.default_rng(N + 10 * dim)
    ai, aj = np.triu_indices(N, 1)
    for trial in range(20):
        # clustered or spread teams, x or y the long axis, ties on the sweep axis
        spread = rng.choice([5.0, 40.0, 200.0], size=dim)
        base = rng.uniform(-1.0, 1.0, (N, dim)) * spread
        if N > 3:
            base[2, :2] = base[3, :2]  # same place
            base[0] = np.round(base[0])  # integers: the distance 5 below is exact
            base[1] = base[0]
            base[1, trial % 2] += 5.0  # exactly d_con = 5 apart along x or y: sensed (≤)
        d_con = rng.uniform(2.0, 12.0, N)
        dcon2 = np.minimum(d_con[ai], d_con[aj]) ** 2
        if N > 3:
            dcon2[0] = 25.0
        out = np.empty(max(len(ai), 1), np.int64)
        S = sense(base, ai.astype(np.int64), aj.astype(np.int64), dcon2, out)
        want = np.flatnonzero(np.sum((base[ai] - base[aj]) ** 2, axis=1) <= dcon2)
        assert np.array_equal(out[:S], want)
        if N > 3:
            assert 0 in want  # the boundary case is part of what is checked


def _region_mission(kind, n_agents, rng):
    from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace

    robot, dim = {
        "paper": (RobotSpec(), 2),
        "spatial": (RobotSpec(model="spatial_arm", base_height=0.3), 3),
    }[kind]
    z = (robot.base_height,) if dim == 3 else ()
    centres = [(x, y) for x in (-30.0, -18.0, -6.0, 6.0, 18.0) for y in (-20.0, -8.0, 4.0)]
    regions = tuple(
        Region(f"r{k}", (x, y, *z), 3.0, frozenset({f"r{k}"})) for k, (x, y) in enumerate(centres)
    )
    agents = tuple(AgentSpec(f"a{i}", robot, (0.0, 0.0), (), 8.0) for i in range(n_agents))
    return Mission(f"regions_{kind}", Workspace(60.0, dim), regions, agents)


@pytest.mark.parametrize("kind", ["paper", "spatial"])
def test_link_region_rows_are_every_pair_within_its_activation(kind):
    """``near_rows`` visits link–region pairs through per-agent groups near the base; the rows it
    returns equal a brute-force scan of every (link, avoided region) pair of the round with the
    team's own kinematics (Robot.kinematics, Pinocchio) for the link centres."""
    from ltlabs.control import TeamController
    from ltlabs.control.kernel import near_rows
    from ltlabs.robots.team import build_team

    rng = np.random.default_rng(5)
    mission = _region_mission(kind, 9, rng)
    team = build_team(mission)
    ctrl = TeamController(team)
    names = mission.region_names
    for trial in range(8):
        src = {a: names[int(rng.integers(len(names)))] for a in team.names}
        tgt = {a: names[int(rng.integers(len(names)))] for a in team.names}
        ctrl.start_round(ctrl.round_setup(None, src, tgt))
        k = ctrl.kernel
        # bases near (within a few metres of) random regions, some right at a region's edge
        q = []
        for r in team.robots:
            c = np.asarray(mission.regions[int(rng.integers(len(names)))].center[:2])
            qi = rng.uniform(-np.pi, np.pi, r.nq)
            qi[:2] = c + rng.normal(scale=3.0 + trial, size=2)
            q.append(qi)
        q_all = np.concatenate(q)
        k.evaluate_raw(q_all, np.zeros_like(q_all), np.zeros(team.N))
        kin, base, sensed, d = k.K[2], k.K[4], k.K[6], k.K[7]
        rows = k.rows
        P, _, n_link = near_rows(kin[3], d, sensed, 0, k.T, k.R, rows, base)
        got = sorted(zip(rows[0][n_link:P].tolist(), rows[2][n_link:P].tolist(), strict=True))
        centres = np.concatenate(
            [r.kinematics(qi).centers for r, qi in zip(team.robots, q, strict=True)]
        )
        e2 = np.sum((centres[ctrl.round.reg_link] - team.region_c[ctrl.round.reg_k]) ** 2, axis=1)
        hit = e2 < ctrl.round.reg_act2
        want = sorted(
            zip(ctrl.round.reg_link[hit].tolist(), ctrl.round.reg_k[hit].tolist(), strict=True)
        )
        assert got == want
        assert rows[0][n_link:P].tolist() == ctrl.round.reg_link[hit].tolist()  # and in pair order
        if trial == 0:
            assert len(want) > 0  # the check has pairs to find
