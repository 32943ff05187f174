"""A staying agent (its round's source and target region are the same) stays in its region at
every instant of the round: the stay factor β_i,stay of the controller makes Definition 1
invariant, even for an agent that starts the round moving outward next to the region's edge
(the mechanism of the 3 unverified random missions of issue 8, docs/robustness.md).

Independent checks: Definition 1 from Pinocchio's forward kinematics of the trace's q (the base
frame), not from the controller; Spot's verdict on the executed run."""

import numpy as np
import pinocchio as pin
import pytest

from ltlabs.planning import plan_mission
from ltlabs.robots.team import build_team
from ltlabs.sim import execute
from ltlabs.sim.execute import Execution
from ltlabs.spec import parse_mission
from ltlabs.verification import verify_trace

HOME_R = 3.0  # a1 stays in `home`; Definition 1: ‖p_B‖ ≤ HOME_R − d̄_B = 2 m
START = (1.9, 0.0)  # 0.1 m from the edge of that disc


def _spec(initial_velocity, seed):
    return {
        "name": "stay",
        "workspace": {"radius": 12.0, "dim": 2},
        "regions": {
            "home": {"center": [0.0, 0.0], "radius": HOME_R},
            "west": {"center": [-7.0, 0.0], "radius": 3.0},
            "north": {"center": [0.0, 7.5], "radius": 3.0},
        },
        "agents": {
            "a1": {
                "start": {"base": list(START), "joints": [0.0]},
                "sensing_radius": 8.0,
                "task": "G home",
            },
            "a2": {
                "start": {"base": [-7.0, 0.0], "joints": [0.0]},
                "sensing_radius": 8.0,
                "task": "F north",
            },
        },
        "simulation": {"initial_velocity": initial_velocity, "seed": seed},
    }


def _outward_seed(v):
    """A seed whose drawn q̇_a1(t0) points out of `home` at ≥ 0.6 v (the test's premise)."""
    for seed in range(200):
        m = parse_mission(_spec(v, seed), source="stay")
        dq = Execution(m).dq[0]
        if dq[0] >= 0.6 * v:
            return m
    raise AssertionError("no seed draws an outward velocity")


def _base_distances(mission, trace, agent, center):
    """‖p_B − c‖ at every sample, p_B = translation of the robot's base frame (Pinocchio FK)."""
    team = build_team(mission)
    robot = team.robots[mission.agent_names.index(agent)]
    fid = robot.model.getFrameId("base")
    out = []
    for q in trace.q[agent]:
        pin.framesForwardKinematics(robot.model, robot.data, q)
        p = robot.data.oMf[fid].translation[:2]
        out.append(float(np.linalg.norm(p - np.asarray(center))))
    return np.array(out), robot.d_B_bar


@pytest.mark.slow
def test_staying_agent_started_outward_stays_in_its_region():
    v = 1.5
    mission = _outward_seed(v)
    plan = plan_mission(mission)
    assert plan.rounds()[0]["a1"] == ("home", "home")  # a1 stays while a2 moves
    trace = execute(mission, plan)
    assert trace.violation is None, trace.violation
    dist, d_bar = _base_distances(mission, trace, "a1", (0.0, 0.0))
    limit = HOME_R - d_bar
    # premise: the outward start carried a1 toward the edge (beyond where it started) ...
    assert dist.max() > np.hypot(*START) + 0.03
    # ... and Definition 1 held at every sample of the run
    assert np.all(dist <= limit), f"a1 {dist.max() - limit:.4f} m outside home"
    ver = verify_trace(mission, plan, trace)
    assert ver["satisfied"], ver


def test_stay_factor_dropped_for_an_agent_starting_on_the_edge():
    """An agent that starts its round on its region's Definition-1 edge cannot be given the
    stay factor (it would be 0, β_i = 0): the controller drops it, the run says so with an
    event, and the monitor does not claim the stay."""
    spec = _spec(0.0, 0)
    spec["agents"]["a1"]["start"]["base"] = [2.0, 0.0]  # exactly r − d̄_B from the centre
    mission = parse_mission(spec, source="stay")
    run = Execution(mission)
    run.start_round({"a1": "home", "a2": "west"}, {"a1": "home", "a2": "north"})
    assert run.ctrl.round.stay_dropped == ("a1",) and run.ctrl.round.stay_agent.size == 0
    assert [e.kind for e in run.events] == ["stay unguaranteed"]
    assert run.monitor.stays == []
    # the controller and the monitor read one set-up, decided from the start configuration
    setup = run.ctrl.round_setup(
        None,
        {"a1": "home", "a2": "west"},
        {"a1": "home", "a2": "north"},
        dict(zip(run.names, run.q, strict=True)),
    )
    assert setup.stays == [] and setup.stay_dropped == ("a1",)
    assert run.ctrl.round_setup(None, *[{"a1": "home", "a2": "west"}] * 2).stay_dropped == ()
    # strictly inside: the factor applies and the monitor checks the stay
    spec["agents"]["a1"]["start"]["base"] = [1.99, 0.0]
    run = Execution(parse_mission(spec, source="stay"))
    run.start_round({"a1": "home", "a2": "west"}, {"a1": "home", "a2": "north"})
    assert list(run.ctrl.round.stay_agent) == [0] and run.ctrl.round.stay_dropped == ()
    assert [s[0] for s in run.monitor.stays] == [0]


def test_agents_arrive_deeper_only_before_a_round_they_stay_in():
    """The agents that stay in the next round that moves anyone (idle rounds skipped) arrive
    STAY_DEPTH·ε inside their target's Definition-1 disc, the others on it (the paper's round
    end, unchanged)."""
    from ltlabs.sim.execute import STAY_DEPTH, staying_next

    names = ["a1", "a2"]
    idle = ("suffix", {"a1": ("B", "B"), "a2": ("C", "C")})
    a1_stays = ("suffix", {"a1": ("B", "B"), "a2": ("C", "A")})
    assert staying_next([idle, a1_stays], names) == {"a1"}
    assert staying_next([idle], names) == set() and staying_next([], names) == set()
    run = Execution(parse_mission(_spec(0.0, 0), source="stay"))
    run.staying_next = {"a1"}
    eps = run.ctrl.gains.epsilon
    assert run.arrival_depth("a1") == pytest.approx(STAY_DEPTH * eps) and STAY_DEPTH * eps > 0
    assert run.arrival_depth("a2") == 0.0
    # a1 at the start, 0.1 m inside home: arrived with depth STAY_DEPTH·ε (< 0.1 m) and with 0
    targets = {"a1": "home", "a2": "west"}
    assert run.in_target("a1", targets)
    run.staying_next = set()
    assert run.in_target("a1", targets)
    # a1 ε/20 inside its Definition-1 disc (radius 2 m): short of the stay depth ε/10
    i = run.names.index("a1")
    run.q[i] = run.team.robots[i].q_from((2.0 - eps / 20.0, 0.0), (0.0,))
    assert run.in_region("a1", "home")
    assert run.in_target("a1", targets)  # arrived: a1 does not stay next
    run.staying_next = {"a1"}
    assert not run.in_target("a1", targets)  # not yet: it stays next, it goes ε/10 in
    # the arrival event's sign agrees (> 0: not arrived, < 0: arrived)
    y = np.concatenate([*run.q, *run.dq, run.c_hat])
    assert run.arrival_event(targets, ["a1"])(0.0, y) > 0.0
    run.staying_next = set()
    assert run.arrival_event(targets, ["a1"])(0.0, y) < 0.0


def test_monitor_flags_a_staying_agent_outside_its_region():
    """The batched per-sample check reports `stay in region` at the first sample where the
    staying agent's base is beyond r − d̄_B, from the samples' geometry: the controller's stay
    factor is removed here (β_a1 stays > 0 outside), so no other check flags those samples."""
    run = Execution(parse_mission(_spec(0.0, 0), source="stay"))
    run.start_round({"a1": "home", "a2": "west"}, {"a1": "home", "a2": "north"})
    assert [s[0] for s in run.monitor.stays] == [0]
    run.ctrl.start_round(run.ctrl.round.only_stays([]))  # the controller without the factor
    zero = [np.zeros(x.size) for x in run.q]
    samples = []
    for x in (1.9, 1.99, 2.01, 2.1):  # a1's base; the limit is 2 m
        q = [qi.copy() for qi in run.q]
        q[0][0] = x
        ev = run.ctrl.evaluate(q, zero, np.zeros(2))
        man = [r.manipulability(qi)[0] for r, qi in zip(run.team.robots, q, strict=True)]
        samples.append((ev.centers, ev.rotations, ev.base, ev.beta, man))
    ts = np.array([0.0, 0.05, 0.1, 0.15])
    cols = [np.array([s[k] for s in samples]) for k in range(5)]
    chk = run.monitor.check_samples(ts, *cols, np.zeros(4))
    assert chk.violation is not None and chk.violation.guarantee == "stay in region"
    assert chk.violation.agent == "a1" and chk.violation.time == pytest.approx(0.1)
    assert np.all(cols[3] > 0.0)  # β > 0 at every sample: only the stay check saw it
