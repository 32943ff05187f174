"""Hybrid execution of plans: the paper's example end to end (slow), time limits, determinism."""

import dataclasses
import itertools

import numpy as np
import pytest

from ltlabs.errors import GuaranteeViolation
from ltlabs.geometry import Ellipsoid, clearance
from ltlabs.sim import execute, raise_on_violation, schedule
from ltlabs.sim.trace import Trace


class _Plan:
    """A fixed sequence of rounds (the planner's TeamPlan interface: rounds(), prefix length)."""

    def __init__(self, rounds, n_prefix):
        self._rounds = rounds
        self.num_prefix_rounds = n_prefix

    def rounds(self):
        return self._rounds


PAPER_ROUNDS = [
    {"a1": ("pi1", "pi2"), "a2": ("pi2", "pi1"), "a3": ("pi1", "pi3")},
    {"a1": ("pi2", "pi1"), "a2": ("pi1", "pi2"), "a3": ("pi3", "pi2")},
    {"a1": ("pi1", "pi1"), "a2": ("pi2", "pi2"), "a3": ("pi2", "pi2")},
]


def test_schedule_repeats_the_suffix_and_keeps_idle_rounds_for_skipping(paper_mission):
    m = dataclasses.replace(
        paper_mission, simulation=dataclasses.replace(paper_mission.simulation, suffix_repeats=3)
    )
    s = schedule(m, _Plan(PAPER_ROUNDS, 2))
    assert [p for p, _ in s] == ["prefix", "prefix", "suffix", "suffix", "suffix"]


def test_time_limit_stops_the_run_deterministically(paper_mission):
    m = dataclasses.replace(
        paper_mission,
        simulation=dataclasses.replace(paper_mission.simulation, max_time_per_round=0.5),
    )
    calls = []
    a = execute(m, _Plan(PAPER_ROUNDS, 2), progress=lambda *args: calls.append(args))
    b = execute(m, _Plan(PAPER_ROUNDS, 2))
    assert calls and calls[0] == (0, 3, 0.0) and all(c[:2] == (0, 3) for c in calls)
    assert a.violation is not None and a.violation.guarantee == "time limit"
    assert len(a.rounds) == 1 and a.rounds[0].status == "timeout"
    assert np.array_equal(a.t, b.t) and np.array_equal(a.q["a2"], b.q["a2"])
    with pytest.raises(GuaranteeViolation) as exc:
        raise_on_violation(a)
    assert exc.value.exit_code == 3 and exc.value.guarantee == "time limit"


def _ellipse(trace, k, link):
    return Ellipsoid(
        trace.link_semi_axes[link], trace.link_rotation[k, link], trace.link_center[k, link]
    )


@pytest.mark.slow
def test_paper_example_reproduces(paper_mission, tmp_path):
    """Paper Section V: both transitions complete with β_i > 0, no collision, connectivity kept,
    c̃_i bounded, V non-increasing, by the run's own monitors and recomputed from the trace."""
    from ltlabs.planning import plan_mission

    m = paper_mission
    c = m.controller
    assert (c.k, c.lambda_, c.rho, c.sigma) == (5, 10, 1, 0.01)
    plan = plan_mission(m)
    trace = execute(m, plan)
    # --- the run's own monitors
    assert trace.violation is None, trace.violation
    assert [r.status for r in trace.rounds] == ["ok", "ok"]
    assert [r.targets for r in trace.rounds] == [
        {"a1": "pi2", "a2": "pi1", "a3": "pi3"},
        {"a1": "pi1", "a2": "pi2", "a3": "pi2"},
    ]
    for r in trace.rounds:
        assert min(r.min_beta.values()) > 0 and r.min_clearance > 0
        assert r.min_connectivity_margin > 0

    # --- independently, from the trace saved to disk
    trace.save(tmp_path / "trace.npz")
    tr = Trace.load(tmp_path / "trace.npz")
    assert np.all(tr.beta > 0) and np.all(np.isfinite(tr.c_tilde))
    assert np.max(np.abs(tr.c_tilde)) < 10.0
    names = tr.agents
    base = {a: tr.q[a][:, :2] for a in names}
    agent_of = tr.link_agent
    Lt = len(agent_of)
    inter = [(x, y) for x, y in itertools.combinations(range(Lt), 2) if agent_of[x] != agent_of[y]]
    for k in range(0, len(tr.t), 2):
        gaps = [clearance(_ellipse(tr, k, x), _ellipse(tr, k, y)) for x, y in inter]
        assert min(gaps) > 0.0, tr.t[k]
    for a in m.agents:
        for b in a.connected_to:
            d = np.linalg.norm(base[a.name] - base[b], axis=1)
            assert np.all(d <= min(a.sensing_radius, m.agent(b).sensing_radius))
        assert np.all(np.linalg.norm(base[a.name], axis=1) + 1.0 < m.workspace.radius)
    for ri, r in enumerate(tr.rounds):
        sel = np.flatnonzero(tr.round == ri)
        end = sel[-1]
        for a in names:  # Definition 1 at the end of the round (d̄_B = 1 for the paper's agent)
            reg = m.region(r.targets[a])
            assert np.linalg.norm(base[a][end] - reg.center) <= reg.radius - 1.0 + 1e-9
        for k in sel[::4]:
            for link in range(Lt):
                a = names[agent_of[link]]
                for reg in m.regions:
                    if reg.name in (r.sources[a], r.targets[a]):
                        continue
                    ball = Ellipsoid(np.full(2, reg.radius), np.eye(2), np.asarray(reg.center))
                    assert clearance(_ellipse(tr, k, link), ball) > 0.0
        dV = np.diff(tr.V[sel])
        assert np.all(dV <= 1e-5 * (1 + np.abs(tr.V[sel][:-1])))


@pytest.mark.slow
def test_spatial_arms_swap_in_3d():
    """Two 3-joint spatial arms swap regions in 3D (pencil barrier, gravity compensation)."""
    from ltlabs.robots import build_robot
    from ltlabs.spec.model import (
        AgentSpec,
        LinkSpec,
        Mission,
        Region,
        RobotSpec,
        SimulationOptions,
        Workspace,
    )

    arm = RobotSpec(
        model="spatial_arm",
        links=(LinkSpec(0.4, 2.0, 0.06), LinkSpec(0.5, 1.0, 0.05), LinkSpec(0.4, 0.5, 0.04)),
    )
    regions = (
        Region("A", (-4.0, 0.0, 0.0), 3.0, frozenset({"A"})),
        Region("B", (4.0, 0.0, 0.0), 3.0, frozenset({"B"})),
    )
    agents = (
        AgentSpec("a", arm, (-4.5, 0.5), (0.3, 0.4, 0.5), 10.0, ("b",)),
        AgentSpec("b", arm, (4.5, -0.5), (2.0, 0.4, 0.5), 10.0, ("a",)),
    )
    # no integrator named: the round's stiffness chooses it (docs/control.md, "Robot kinds")
    sim = SimulationOptions(friction=(("a", 0.3), ("b", 0.3)), max_time_per_round=60)
    m = Mission("swap-3d", Workspace(12.0, 3), regions, agents, simulation=sim)
    trace = execute(m, _Plan([{"a": ("A", "B"), "b": ("B", "A")}], 1))
    assert trace.violation is None, trace.violation
    (r,) = trace.rounds
    assert r.status == "ok" and r.min_clearance > 0 and min(r.min_beta.values()) > 0
    d_B = build_robot(arm, 3).d_B_bar
    for name, reg in (("a", regions[1]), ("b", regions[0])):
        base = np.append(trace.q[name][-1][:2], 0.0)  # base_height 0
        assert np.linalg.norm(base - np.asarray(reg.center)) <= reg.radius - d_B + 1e-9
