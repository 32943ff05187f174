"""Missions a user would plausibly write run with the spec's defaults (no integrator, no gains
named) to status ok, verified by Spot, with every peak ‖τ_i‖ under the default torque alarm.

The shipped specs of issue 15 (full runs: benchmarks/robot_kinds_bench.py), each checked from
outside the run as well: the start torques from the numpy reference evaluation (not the
compiled kernel the run uses), the Spot verdict of the executed trace, the trace's own samples.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from reference_law import evaluate_reference  # the numpy oracle (tests/control)

from ltlabs.planning import plan_mission
from ltlabs.robots import build_robot
from ltlabs.sim import execute
from ltlabs.sim.execute import Execution, schedule
from ltlabs.spec import load_mission
from ltlabs.verification import verify_trace

SPECS = Path(__file__).resolve().parents[2] / "specs"
ALARM = 1e5  # simulation.torque_alarm's default


def _start_torques(mission, plan):
    """‖τ_i(t0)‖ of round 0's first moving round from the numpy reference evaluation."""
    run = Execution(mission)
    for _phase, moves in schedule(mission, plan):
        src = {a: moves[a][0] for a in run.names}
        tgt = {a: moves[a][1] for a in run.names}
        if any(src[a] != tgt[a] for a in run.names):
            break
    run.start_round(src, tgt)
    ev = evaluate_reference(run.ctrl, run.q, run.dq, run.c_hat)
    return np.array([np.linalg.norm(t) for t in ev.tau]), ev.beta


def _assert_ok_verified_bounded(mission, plan, trace, *, defaults=True):
    assert mission.simulation.method == "auto"
    assert mission.controller == type(mission.controller)() or not defaults
    assert trace.violation is None, trace.violation
    assert all(r.status == "ok" for r in trace.rounds), [r.status for r in trace.rounds]
    assert not [e for e in trace.events if e.kind == "stall"], trace.events
    peak = max(max(r.max_tau.values()) for r in trace.rounds)
    assert peak <= ALARM, peak
    # the samples agree that the inputs stayed bounded and β_i > 0 on every sample
    for n in trace.agents:
        assert np.max(np.linalg.norm(trace.tau[n], axis=1)) <= peak * (1 + 1e-9)
    assert np.all(trace.beta > 0.0)
    verdict = verify_trace(mission, plan, trace)
    assert verdict["satisfied"] and verdict["status"] == "satisfied", verdict


def test_spatial_arms_crossing_from_the_sensing_limit():
    """Two spatial arms start 0.1 m inside their sensing radius and swap docks (their paths
    cross). With the quintic connectivity factor ‖τ(0)‖ was 1.1·10⁵ (1.67·10⁶ in the issue's
    variant) and the run ended with a torque alarm at 1.1·10⁸."""
    mission = load_mission(SPECS / "spatial_arms_crossing.yaml")
    a, b = mission.agents
    gap = np.linalg.norm(np.subtract(a.start_base, b.start_base))
    assert a.sensing_radius - gap == pytest.approx(0.1)
    plan = plan_mission(mission)
    tau0, beta0 = _start_torques(mission, plan)
    assert np.all(tau0 < 2e3) and np.all(beta0 > 1e-2), (tau0, beta0)
    trace = execute(mission, plan)
    _assert_ok_verified_bounded(mission, plan, trace)
    base = {n: trace.q[n][:, :2] for n in trace.agents}
    # they did cross: a ends east of where b ends, and the pair stayed connected throughout
    assert base["a"][-1, 0] > 0.0 > base["b"][-1, 0]
    assert np.all(np.linalg.norm(base["a"] - base["b"], axis=1) < a.sensing_radius)


@pytest.mark.slow
def test_planar_arm_swap_runs_with_defaults():
    mission = load_mission(SPECS / "planar_arm_swap.yaml")
    plan = plan_mission(mission)
    trace = execute(mission, plan)
    _assert_ok_verified_bounded(mission, plan, trace)
    assert len(trace.rounds) == 2  # there and back


@pytest.mark.slow
def test_mixed_team_tiago_beside_the_staying_panda():
    """Short variant of specs/mixed_team_3d.yaml: TIAGo starts past the spatial arm's region
    (at (3.5, −2.5); the full crossing is in the benchmark) with the adaptive estimate the
    crossing leaves it (ĉ ≈ 4.6), and drives into the region the Panda stays in. With E0 not
    scaled by TIAGo's 65 kg this approach took 18.1 s (damping λ + ĉ‖q‖ ≈ 50 against a weak
    potential: the full mission crept at 0.03 m/s to the 120 s limit); now 3.1 s."""
    full = load_mission(SPECS / "mixed_team_3d.yaml")
    plan = plan_mission(full)  # the start moved below is in no region: plan from the spec's
    agents = tuple(
        dataclasses.replace(a, start_base=(3.5, -2.5, 0.0)) if a.name == "tiago" else a
        for a in full.agents
    )
    controller = dataclasses.replace(full.controller, c_hat0=4.6)
    mission = dataclasses.replace(full, agents=agents, controller=controller)
    trace = execute(mission, plan)
    _assert_ok_verified_bounded(mission, plan, trace, defaults=False)
    assert trace.rounds[0].duration < 10.0


@pytest.mark.slow
def test_tiago_drives_into_a_station():
    mission = load_mission(SPECS / "tiago_station.yaml")
    plan = plan_mission(mission)
    trace = execute(mission, plan)
    _assert_ok_verified_bounded(mission, plan, trace)
    assert trace.rounds[0].method == "LSODA"  # chosen: TIAGo's wrist modes are stiff


@pytest.mark.slow
@pytest.mark.parametrize("name", ["patrol", "sequenced_visits", "relay_chain"])
def test_shipped_spec_runs_without_stall(name):
    """These specs stalled and recovered by retry (a stall found 0.09–7 s before arrival: the
    test on V was dominated by c̃²/(2σ), which does not vanish on arrival)."""
    mission = load_mission(SPECS / f"{name}.yaml")
    plan = plan_mission(mission)
    trace = execute(mission, plan)
    _assert_ok_verified_bounded(mission, plan, trace)


def test_full_tiago_swap_with_the_hand_held():
    """specs/tiago_full_swap.yaml as shipped (two tiago.urdf with the hand, 12 m swap, connected):
    the hand's 36 joints are held rigid by default (robot.hold_joints; 11 coordinates each) and
    the swap finishes in ≈ 12.6 s simulated (it ran at 0.04× real time with the 36 finger joints
    controlled: docs/control.md, "The full TIAGo"). The hand's geometry is still there: the held
    model carries all of tiago.urdf's collision objects."""
    mission = load_mission(SPECS / "tiago_full_swap.yaml")
    team_robots = [build_robot(a.robot, 3) for a in mission.agents]
    for r in team_robots:
        assert r.nq == 11 and len(r.held_joints) == 36 and r.collision_model.ngeoms >= 60
    plan = plan_mission(mission)
    trace = execute(mission, plan)
    _assert_ok_verified_bounded(mission, plan, trace)
    assert sum(r.duration for r in trace.rounds) < 30.0
    # the swap happened: each base ended in the other's start region
    assert trace.q["t1"][-1, 0] > 2.5 and trace.q["t2"][-1, 0] < -2.5
