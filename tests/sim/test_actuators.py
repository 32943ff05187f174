"""Actuators: torque limits applied in the plant, peak ‖τ‖ from the integration's accepted steps,
and a status that is not "ok" when the torques leave the controller's guarantees."""

import dataclasses

import numpy as np
from scipy.integrate._ivp.rk import RK45

from ltlabs.control import TeamController
from ltlabs.robots.team import build_team
from ltlabs.sim.dynamics import TeamODE, accepting, friction_mixing
from ltlabs.sim.execute import Execution
from ltlabs.sim.trace import RoundRecord


def _limited(mission, limit):
    agents = tuple(
        dataclasses.replace(a, robot=dataclasses.replace(a.robot, torque_limit=limit))
        for a in mission.agents
    )
    return dataclasses.replace(mission, agents=agents)


def _state(team, rng):
    q = team.start_configurations()
    dq = [rng.normal(scale=2.0, size=n) for n in team.n]
    return q, dq, np.concatenate([*q, *dq, [0.3, 0.2, 0.1]])


def test_plant_applies_the_clipped_torque(paper_mission):
    m = _limited(paper_mission, 5.0)
    team = build_team(m)
    ctrl = TeamController(team)
    q, dq, y = _state(team, np.random.default_rng(1))
    c_true = np.array([0.5, 0.8, 0.3])
    ode = TeamODE(ctrl, c_true)
    out = ode(0.0, y)
    ev = ctrl.evaluate(q, dq, y[-3:])
    nq = ode.nq
    clipped = 0
    for i, r in enumerate(team.robots):
        sl = slice(ctrl.q_off[i], ctrl.q_off[i + 1])
        tau = np.clip(ev.tau[i], -5.0, 5.0)
        clipped += int(np.any(tau != ev.tau[i]))
        f = c_true[i] * np.linalg.norm(q[i]) * (friction_mixing(r.nq) @ dq[i])
        lhs = r.mass_matrix(q[i]) @ out[nq:][sl] + r.coriolis_matrix(q[i], dq[i]) @ dq[i]
        assert np.allclose(lhs + f, tau, rtol=1e-9, atol=1e-9)
    assert clipped > 0  # the state is one where the limit acts


def test_peak_torque_comes_from_the_accepted_steps(paper_mission):
    """Brute force: rebuild every accepted RK45 stage state from the solver's K and the
    tableau, evaluate the controller there; the maximum equals the ODE's recorded peak (rejected
    trials left out)."""
    run = Execution(paper_mission)
    names = paper_mission.agent_names
    run.start_round(
        dict(zip(names, ("pi1", "pi2", "pi1"), strict=True)),
        dict(zip(names, ("pi2", "pi1", "pi3"), strict=True)),
    )
    team, ctrl = run.team, run.ctrl
    y0 = np.concatenate([*run.q, *run.dq, run.c_hat])
    ode = TeamODE(ctrl, run.c_true)
    solver = accepting("RK45", ode)(ode, 0.0, y0, 0.6, rtol=1e-6, atol=1e-8)
    brute = np.zeros(team.N)
    steps = 0
    while solver.status == "running":
        t_old, y_old = solver.t, solver.y.copy()
        solver.step()
        h = solver.t - t_old
        steps += 1
        stages = [y_old + h * (RK45.A[s, :s] @ solver.K[:s]) for s in range(1, RK45.n_stages)]
        for y in [*stages, solver.y]:
            qs, dqs, ch = ode.unpack(y)
            tau = ctrl.evaluate(qs, dqs, ch).tau
            brute = np.maximum(brute, [np.linalg.norm(t) for t in tau])
    assert steps > 5 and ode.evaluations > 6 * steps - 1
    assert np.all(brute > 0)
    np.testing.assert_allclose(ode.peak_tau, brute, rtol=1e-12)


def test_torque_status_is_not_ok(paper_mission):
    run = Execution(paper_mission)
    ode = TeamODE(run.ctrl, run.c_true)
    y = np.concatenate([*run.q, *run.dq, run.c_hat])
    names = paper_mission.agent_names
    targets = {n: "pi1" for n in names}

    def closed(max_tau, saturated):
        rr = RoundRecord(0, "prefix", targets, targets, 0.0, 1.0)
        rr.max_tau = dict(zip(names, max_tau, strict=True))
        rr.tau_saturated = dict(zip(names, saturated, strict=True))
        run.close_round(rr, ode, "arrived", y, targets)
        return rr.status

    alarm = paper_mission.simulation.torque_alarm
    assert closed([10.0, 20.0, 30.0], [0, 0, 0]) == "ok"
    assert closed([10.0, 20.0, 30.0], [0, 4, 0]) == "torque limit"
    assert closed([10.0, 2 * alarm, 30.0], [0, 0, 0]) == "torque alarm"
