"""Every robot kind runs with the spec's defaults (no integrator named), checked from the trace.

Short variants of the shipped specs: the agents start 1 m (TIAGo 0.3 m) outside the
Definition-1 disc of their target (the full missions: benchmarks/robot_kinds_bench.py). The
trace is checked independently of the monitors: coal clearance of every inter-agent and
self-collision link pair on every sample, connectivity of the must-stay pairs, arrival by
Definition 1 at the end.
"""

import dataclasses
from pathlib import Path

import coal
import numpy as np
import pytest

from ltlabs.robots.team import build_team
from ltlabs.sim import execute
from ltlabs.spec import load_mission

SPECS = Path(__file__).resolve().parents[2] / "specs"


class _Plan:
    def __init__(self, moves):
        self._rounds = [moves]
        self.num_prefix_rounds = 1

    def rounds(self):
        return self._rounds


def _short_variant(mission, outside):
    """Agents ``outside`` m outside their target's Definition-1 disc (on the side facing the
    other region), one round; returns (mission, plan)."""
    team = build_team(mission)
    agents, moves = [], {}
    for a, d_B in zip(mission.agents, team.d_B, strict=True):
        tgt = next(r for r in mission.regions if r.name in a.task)  # "F G <target>"
        src = next(r for r in mission.regions if r is not tgt)
        c_t, c_s = np.asarray(tgt.center, float), np.asarray(src.center, float)
        u = (c_s - c_t) / np.linalg.norm(c_s - c_t)
        base = c_t + u * (tgt.radius - d_B + outside)
        base[1] += 0.3 * np.sign(a.start_base[1])
        base = tuple(float(x) for x in base[: len(a.start_base)])
        if len(base) == 3:
            base = (*base[:2], a.start_base[2])
        agents.append(dataclasses.replace(a, start_base=base))
        moves[a.name] = (src.name, tgt.name)
    return dataclasses.replace(mission, agents=tuple(agents)), _Plan(moves)


def _coal_ellipsoid(semi, R, c, dim):
    s = np.ones(3) * float(min(semi))
    s[:dim] = semi
    T = coal.Transform3s()
    R3, c3 = np.eye(3), np.zeros(3)
    R3[:dim, :dim], c3[:dim] = R, c
    T.setRotation(R3)
    T.setTranslation(c3)
    return coal.Ellipsoid(*s), T


def _min_clearance(trace, team, dim):
    pairs = [(int(a), int(b)) for a, b in zip(team.inter_a, team.inter_b, strict=True)]
    pairs += [(int(a), int(b)) for a, b in zip(team.self_a, team.self_b, strict=True)]
    best = np.inf
    for k in range(len(trace.t)):
        C, R = trace.link_center[k], trace.link_rotation[k]
        for a, b in pairs:
            ga, Ta = _coal_ellipsoid(team.semi[a], R[a], C[a], dim)
            gb, Tb = _coal_ellipsoid(team.semi[b], R[b], C[b], dim)
            res = coal.DistanceResult()
            best = min(best, coal.distance(ga, Ta, gb, Tb, coal.DistanceRequest(), res))
    return best


@pytest.mark.slow
@pytest.mark.parametrize(
    ("spec", "outside"),
    [("planar_arms.yaml", 1.0), ("spatial_arms_3d.yaml", 1.0), ("tiago.yaml", 0.3)],
)
def test_robot_kind_runs_with_defaults(spec, outside):
    mission, plan = _short_variant(load_mission(SPECS / spec), outside)
    assert mission.simulation.method == "auto"
    trace = execute(mission, plan)
    assert trace.violation is None, trace.violation
    (r,) = trace.rounds
    assert r.status == "ok" and r.method in ("RK45", "LSODA") and r.stiffness > 0
    team = build_team(mission)
    dim = mission.workspace.dim
    # independent checks on the samples: clearance (coal), connectivity, arrival (Def. 1)
    assert _min_clearance(trace, team, dim) > 0.0
    base = {n: trace.q[n][:, :2] for n in trace.agents}
    for i, a in enumerate(mission.agents):
        for nb in a.connected_to:
            d = np.linalg.norm(base[a.name] - base[nb], axis=1)
            assert np.all(d <= min(a.sensing_radius, mission.agent(nb).sensing_radius))
        tgt = mission.region(plan.rounds()[0][a.name][1])
        p_end = np.asarray(tgt.center, float)[:2]
        assert np.linalg.norm(base[a.name][-1] - p_end) <= tgt.radius - team.d_B[i] + 1e-9
    assert np.all(np.isfinite(trace.V)) and np.all(trace.beta > 0)
