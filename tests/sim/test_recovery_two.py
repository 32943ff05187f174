"""The issue's stall: two agents sent into one region from the same side. The first stops at its
goal on the near edge; the second, whose goal is beside and behind it, stops at the region's
edge against the first one (a local minimum of the combined potentials) until the stall event
ends the attempt; the recovery completes the round and Spot verifies the tasks. The same stall
with the retries removed exercises replanning inside the execution."""

from __future__ import annotations

import numpy as np
import pytest

COLUMN = """\
name: column
workspace: {radius: 10}
regions:
  west: {center: [-5, 0], radius: 3}
  east: {center: [5, 0], radius: 2.4}
agents:
  a1:
    start: {base: [-3.5, 0], joints: [1.5708]}
    sensing_radius: 12
    task: F east
  a2:
    start: {base: [-6.5, 0], joints: [1.5708]}
    sensing_radius: 12
    task: F east
    connected_to: [a1]
simulation: {friction: 0.0, max_time_per_round: 60, stall: {window: 5}}
"""
EAST, R_IN = np.array([5.0, 0.0]), 2.4 - 1.0  # centre and Definition-1 radius r − d̄_B of east


@pytest.fixture(scope="module")
def column(tmp_path_factory):
    from ltlabs.spec import load_mission

    p = tmp_path_factory.mktemp("column") / "column.yaml"
    p.write_text(COLUMN)
    return load_mission(p)


def in_east(tr, agent, k):
    """Definition 1 from the trace's own base position: ‖p_B − p_east‖ ≤ r − d̄_B."""
    return float(np.linalg.norm(tr.q[agent][k][:2] - EAST)) - R_IN


@pytest.mark.slow
def test_two_agents_entering_one_region_stall_and_the_retry_completes_the_round(column):
    from ltlabs.planning import plan_mission
    from ltlabs.sim import execute
    from ltlabs.verification import verify_trace

    plan = plan_mission(column)
    tr = execute(column, plan)
    kinds = [e.kind for e in tr.events]
    assert kinds == ["stall", "retry", "recovered"]
    stall = tr.events[0]
    assert stall.agents == ("a2",)  # a1 is in, a2 is stuck
    # long before the 60 s round limit: 43.7 s, by the settling test on Σφ + kinetic energy
    # (38.5 s on V, whose c̃²/(2σ) part made steady approaches look stalled elsewhere; 59.5 s on
    # the relative drop of the task energy alone: docs/robustness.md, "Stalls")
    assert stall.time < 45.0
    # independently, from the trace at the stall: a2 at rest just outside east's Definition-1
    # disc (at its edge, beside a1), a1 inside it
    k = np.flatnonzero(tr.t <= stall.time)[-1]
    assert 0.0 < in_east(tr, "a2", k) < 0.5
    assert in_east(tr, "a1", k) <= 0.0
    assert np.linalg.norm(tr.dq["a2"][k]) < 0.05
    w = np.flatnonzero(tr.t >= tr.t[k] - 5.0)[0]
    assert tr.V[w] - tr.V[k] <= 1.5e-3 * abs(tr.V[w])  # V flat over the window (1e-3, sampled)
    # the recovery completes the round: both in east by Definition 1 at the last sample
    assert tr.violation is None and [r.status for r in tr.rounds] == ["ok"]
    assert in_east(tr, "a1", -1) <= 1e-9 and in_east(tr, "a2", -1) <= 1e-9
    assert verify_trace(column, plan, tr)["status"] == "satisfied"


@pytest.mark.slow
def test_without_retries_the_stall_is_replanned_inside_the_execution(column, monkeypatch):
    """With the retries removed the stalled round is given up and the rest of the task is
    replanned from where the team is (a1 in east, a2 in transit, counted in west); the new plan
    is executed in the same run and completes the task."""
    import importlib

    from ltlabs.planning import plan_mission
    from ltlabs.verification import verify_trace

    ex = importlib.import_module("ltlabs.sim.execute")
    monkeypatch.setattr(ex, "RETRIES", ())
    plan = plan_mission(column)
    tr = ex.execute(column, plan)
    kinds = [e.kind for e in tr.events]
    assert kinds[:2] == ["stall", "replan"]
    assert "new plan from {'a1': 'east', 'a2': 'west'}" in tr.events[1].message
    assert tr.rounds[0].status == "stalled"
    assert tr.violation is None and tr.rounds[-1].status == "ok"
    assert tr.rounds[-1].targets == {"a1": "east", "a2": "east"}
    assert in_east(tr, "a1", -1) <= 1e-9 and in_east(tr, "a2", -1) <= 1e-9
    assert verify_trace(column, plan, tr)["status"] == "satisfied"
