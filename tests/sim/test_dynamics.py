"""Closed-loop dynamics: paper eq. (dynamics) with the unknown friction of Assumption 1."""

import numpy as np

from ltlabs.control import TeamController
from ltlabs.sim import build_team
from ltlabs.sim.dynamics import TeamODE, friction_mixing


def test_friction_mixing_is_orthogonal_and_not_damping():
    for n in (2, 3, 5):
        R = friction_mixing(n)
        assert np.allclose(R.T @ R, np.eye(n))
        assert not np.allclose(R, np.eye(n))


def test_rhs_satisfies_the_lagrangian_dynamics(paper_mission):
    ctrl = TeamController(build_team(paper_mission))
    robots = ctrl.robots
    rng = np.random.default_rng(0)
    q = [
        r.q_from(a.start_base, a.start_joints)
        for r, a in zip(robots, paper_mission.agents, strict=True)
    ]
    dq = [rng.normal(size=r.nq) for r in robots]
    c_hat = np.array([0.1, 0.2, 0.3])
    c_true = np.array([0.5, 0.8, 0.3])
    ode = TeamODE(ctrl, c_true)
    y = np.concatenate([*q, *dq, c_hat])
    out = ode(0.0, y)
    ev = ctrl.evaluate(q, dq, c_hat)
    nq = ode.nq
    for i, r in enumerate(robots):
        sl = slice(ctrl.q_off[i], ctrl.q_off[i + 1])
        ddq = out[nq:][sl]
        assert np.allclose(out[:nq][sl], dq[i])
        # the friction the plant feels, from Assumption 1's model (not the ODE's own helper)
        f = c_true[i] * np.linalg.norm(q[i]) * (friction_mixing(r.nq) @ dq[i])
        assert np.allclose(ode.friction(y)[sl], f)
        # Assumption 1 holds with equality: ‖f_i‖ = c_i ‖q_i‖ ‖q̇_i‖
        assert np.isclose(
            np.linalg.norm(f), c_true[i] * np.linalg.norm(q[i]) * np.linalg.norm(dq[i])
        )
        # M q̈ + N q̇ + g + f = τ, with M (crba), N (Coriolis matrix), g from Pinocchio
        lhs = r.mass_matrix(q[i]) @ ddq + r.coriolis_matrix(q[i], dq[i]) @ dq[i] + r.gravity(q[i])
        assert np.allclose(lhs + f, ev.tau[i], rtol=1e-9, atol=1e-8)
        # adaptation law ĉ̇ = σ ‖q̇‖² ‖q‖
        sigma = paper_mission.controller.sigma
        assert np.isclose(out[2 * nq + i], sigma * dq[i] @ dq[i] * np.linalg.norm(q[i]))


def _spatial_pair():
    """Two spatial arms in 3-D (gravity; their light links get the capped damping)."""
    from ltlabs.spec import parse_mission

    robot = {"model": "spatial_arm"}
    return parse_mission(
        {
            "name": "rhs-3d",
            "workspace": {"radius": 12.0, "dim": 3},
            "regions": {
                "west": {"center": [-5.0, 0.0, 0.0], "radius": 3.5},
                "east": {"center": [5.0, 0.0, 0.0], "radius": 3.5},
            },
            "agents": {
                "a1": {"robot": robot, "start": {"base": [-5.0, 0.5, 0.0]}, "sensing_radius": 12},
                "a2": {"robot": robot, "start": {"base": [5.0, -0.5, 0.0]}, "sensing_radius": 12},
            },
        },
        source="<test>",
    )


def _reference(ctrl, q, dq, c_hat):
    """The numpy law (the controller's method here; the oracle module of tests/control once the
    law has one source, issue 20)."""
    if hasattr(ctrl, "evaluate_reference"):
        return ctrl.evaluate_reference(q, dq, c_hat)
    from reference_law import evaluate_reference  # tests/control on pytest's pythonpath

    return evaluate_reference(ctrl, q, dq, c_hat)


def test_compiled_rhs_of_a_3d_team_with_capped_damping_matches_the_numpy_law():
    """One compiled call (controller, capped damping, gravity, friction) against the numpy
    reference law and Pinocchio's M, N, g: M q̈ + N q̇ + g + f = τ_reference."""
    mission = _spatial_pair()
    ctrl = TeamController(build_team(mission))
    assert ctrl.damping.capped  # the capped-damping terms are exercised
    ctrl.start_round(
        ctrl.round_setup(None, {"a1": "west", "a2": "east"}, {"a1": "east", "a2": "west"})
    )
    robots = ctrl.robots
    rng = np.random.default_rng(3)
    q = [
        np.asarray(r.q_from(a.start_base, a.start_joints), float)
        for r, a in zip(robots, mission.agents, strict=True)
    ]
    q = [qi + rng.normal(scale=0.2, size=qi.size) for qi in q]
    dq = [rng.normal(size=r.nq) for r in robots]
    c_hat = np.array([0.2, 0.4])
    c_true = np.array([0.6, 0.3])
    ode = TeamODE(ctrl, c_true)
    y = np.concatenate([*q, *dq, c_hat])
    out = ode(0.0, y)
    ref = _reference(ctrl, q, dq, c_hat)
    nq = ode.nq
    for i, r in enumerate(robots):
        sl = slice(ctrl.q_off[i], ctrl.q_off[i + 1])
        f = c_true[i] * np.linalg.norm(q[i]) * (friction_mixing(r.nq) @ dq[i])
        lhs = r.mass_matrix(q[i]) @ out[nq:][sl] + r.coriolis_matrix(q[i], dq[i]) @ dq[i]
        tau_ref = ref.tau[i]
        assert np.allclose(
            lhs + r.gravity(q[i]) + f, tau_ref, rtol=1e-8, atol=1e-8 * (1 + np.abs(tau_ref).max())
        )
        assert np.allclose(out[:nq][sl], dq[i])
        assert np.isclose(out[2 * nq + i], ref.c_hat_dot[i])
    # the TeamEval of the state just evaluated is a copy: the next evaluation leaves it alone
    ev = ode.evaluate(y)
    tau_before = ev.tau_all.copy()
    ode(0.0, y + 0.01)
    assert np.array_equal(ev.tau_all, tau_before)
    assert np.allclose(ev.tau_all, np.concatenate(ref.tau), rtol=1e-8, atol=1e-8)
