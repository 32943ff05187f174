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
