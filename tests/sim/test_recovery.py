"""Stalled rounds: the detector's thresholds on known V and speed histories, and a stall
reproduced end to end (an agent held by symmetry in front of a region it must avoid) that the
recovery completes, with every event in the trace."""

from __future__ import annotations

import numpy as np
import pytest

from ltlabs.sim.recovery import StallDetector, arrival_order, executed_history
from ltlabs.sim.trace import RoundRecord


def detector(V, speed, pending=True, **kw):
    """A detector whose V(t) and ‖q̇(t)‖ are given functions of t (y = [t])."""
    opts = {"window": 10.0, "progress": 1e-3, "speed": 0.05, **kw}
    return StallDetector(
        0.0,
        lambda y: V(y[0]),
        lambda y: [speed(y[0])],
        lambda y: np.array([pending]),
        **opts,
    )


def first_stall(det, t_end=60.0, dt=0.05):
    for t in np.arange(0.0, t_end, dt):
        if det(t, np.array([t])) < 0:
            return t
    return None


def test_constant_V_at_rest_is_a_stall_one_window_after_it_began():
    # V decreases until t = 12, then stays at 5 with the agent at rest
    det = detector(lambda t: 5.0 + max(12.0 - t, 0.0), lambda t: 0.0 if t > 12 else 1.0)
    t = first_stall(det)
    # one window after the stop, within a check step; the settling test (E(t − 2W), E(t − W),
    # E(t): drops 10 and 0.5, E* = 4.97) can find it half a window sooner
    assert 21.0 <= t <= 22.0 + 10.0 / 20 + 0.05


def test_energy_settling_at_a_positive_value_is_a_stall_and_one_decaying_to_zero_is_not():
    # E → 0.39 with time constant 6 s, the agent creeping (0.01 m/s): the relative drop per 10 s
    # reaches 1e-3 only at t ≈ 60 s; the settling test finds it when < 1 % of E is left to fall
    settle = detector(lambda t: 0.39 + 0.3 * np.exp(-t / 6.0), lambda t: 0.01)
    t = first_stall(settle, t_end=120.0)
    rest = 0.3 * np.exp(-t / 6.0)
    assert t is not None and t < 40.0 and rest <= 0.01 * (0.39 + rest)
    # the same approach decaying to 0 (an agent arriving slowly, time constant 60 s): never
    arrive = detector(lambda t: 0.69 * np.exp(-t / 60.0), lambda t: 0.01)
    assert first_stall(arrive, t_end=120.0) is None


def test_progress_above_the_threshold_is_not_a_stall():
    # V falls by 0.2 % per 10 s (threshold 0.1 %) with the agent nearly at rest: no stall
    det = detector(lambda t: 100.0 * (1 - 0.0002 * t), lambda t: 0.01)
    assert first_stall(det) is None
    det = detector(lambda t: 100.0 * (1 - 0.00005 * t), lambda t: 0.01)
    assert first_stall(det) is not None


def test_moving_agents_or_arrived_agents_are_not_stalled():
    assert first_stall(detector(lambda t: 5.0, lambda t: 0.06)) is None  # above 0.05
    assert first_stall(detector(lambda t: 5.0, lambda t: 0.04)) is not None
    assert first_stall(detector(lambda t: 5.0, lambda t: 0.0, pending=False)) is None


def test_the_event_is_a_step_at_the_stall_time():
    det = detector(lambda t: 5.0, lambda t: 0.0)
    t = first_stall(det)
    # root finding inside the last step sees +1 before the stall and −1 from it on
    assert det(t - 0.01, np.array([t - 0.01])) == 1.0
    assert det(t, np.array([t])) == -1.0
    assert det(t + 5, np.array([t + 5])) == -1.0


def test_arrival_order_and_history():
    assert arrival_order(["a", "b", "c"], [2.0, 0.5, 1.0], [True, True, False]) == ["b", "a"]
    recs = [
        RoundRecord(0, "prefix", {"a": "x", "b": "y"}, {"a": "y", "b": "x"}, 0, 1, "ok"),
        RoundRecord(1, "prefix", {"a": "y", "b": "x"}, {"a": "z", "b": "z"}, 1, 2, "stalled"),
    ]
    assert executed_history(recs, {"a": "x", "b": "y"}, ["a", "b"]) == {
        "a": ["x", "y"],
        "b": ["y", "x"],
    }


SADDLE = """\
name: saddle
workspace: {radius: 10}
regions:
  west: {center: [-6, 0], radius: 2.5}
  middle: {center: [0, 0], radius: 2}
  east: {center: [6, 0], radius: 2.5}
agents:
  a1:
    start: {base: [-6, 0], joints: [0.0]}
    sensing_radius: 14
    task: F east & G !middle
simulation: {friction: 0.0, max_time_per_round: 100, stall: {window: 5}}
"""


@pytest.fixture(scope="module")
def saddle(tmp_path_factory):
    from ltlabs.spec import load_mission

    p = tmp_path_factory.mktemp("saddle") / "saddle.yaml"
    p.write_text(SADDLE)
    return load_mission(p)


@pytest.mark.slow
def test_a_stall_is_detected_and_recovered(saddle):
    """Start, goal and the avoided region on one line, no friction (nothing breaks the
    symmetry): the agent stops in front of 'middle' for good. Detected after one window, then a
    retry with other goal points completes the round; Spot verifies the task."""
    from ltlabs.planning import plan_mission
    from ltlabs.sim import execute
    from ltlabs.verification import verify_trace

    plan = plan_mission(saddle)
    tr = execute(saddle, plan)
    kinds = [e.kind for e in tr.events]
    assert kinds[0] == "stall"
    assert "recovered" in kinds
    assert tr.violation is None and [r.status for r in tr.rounds] == ["ok"]
    stall = tr.events[0]
    # independent check of the stall from the trace: at rest when it was found, V flat over
    # the window before, stopped on the line short of the region it must not enter
    before = np.flatnonzero(tr.t <= stall.time)
    k = before[-1]
    assert np.linalg.norm(tr.dq["a1"][k]) < 0.05
    w = np.flatnonzero(tr.t >= tr.t[k] - 5.0)[0]
    assert tr.V[w] - tr.V[k] <= 1.5e-3 * abs(tr.V[w])  # the 1e-3 threshold, sampled
    x, y = tr.q["a1"][k][:2]
    assert abs(y) < 1e-6 and -5.0 < x < -2.0
    assert stall.time < 40.0  # long before the 100 s round limit
    assert verify_trace(saddle, plan, tr)["status"] == "satisfied"


@pytest.mark.slow
def test_no_replan_ends_a_stalled_round_as_a_timeout_long_before_the_limit(saddle, monkeypatch):
    """Without retries and with replanning off (``--no-replan``), a stall ends the run as
    today's timeout, but at its detection rather than at the 100 s round limit."""
    import importlib

    from ltlabs.planning import plan_mission

    ex = importlib.import_module("ltlabs.sim.execute")  # the module (ltlabs.sim.execute the name
    monkeypatch.setattr(ex, "RETRIES", ())  # is the function re-exported by ltlabs.sim)
    tr = ex.execute(saddle, plan_mission(saddle), replan=False)
    assert [e.kind for e in tr.events] == ["stall"]
    assert tr.violation is not None and tr.violation.guarantee == "time limit"
    assert "not recovered" in tr.violation.message
    assert tr.rounds[-1].status == "timeout"
    assert tr.t[-1] < 40.0


def test_replan_continues_the_task_from_the_reached_regions(paper_mission):
    """After round 0 of the paper plan, a replan from where the team is (each agent at the
    centre of its round-0 target) and the executed word gives the rest of the same plan."""
    from ltlabs.planning import plan_mission
    from ltlabs.sim.execute import Execution, schedule

    m = paper_mission
    plan = plan_mission(m)
    sched = schedule(m, plan)
    run = Execution(m)
    (_, r0), (_, r1) = sched[0], sched[1]
    run.records.append(
        RoundRecord(0, "prefix", {a: r0[a][0] for a in r0}, {a: r0[a][1] for a in r0}, 0, 1, "ok")
    )
    for i, a in enumerate(run.names):
        run.q[i][:2] = m.region(r0[a][1]).center
    stalled = RoundRecord(
        1, "prefix", {a: r1[a][0] for a in r1}, {a: r1[a][1] for a in r1}, 1, 2, "stalled"
    )
    new = run.replan(sched[1:], stalled)
    assert [e.kind for e in run.events] == ["replan"]
    moving = [mv for _, mv in new if any(s != d for s, d in mv.values())]
    assert moving[0] == r1  # round 1 of the original plan: (π2, π1, π3) → (π1, π2, π2)
    assert run.index_offset == 2
