"""Closed-loop team dynamics: paper eq. (dynamics) M q̈ + N q̇ + g + f = τ with eq. (control law)
and eq. (adaptation law), as one ODE for ``scipy.integrate.solve_ivp``.

State y = (q_1 … q_N, q̇_1 … q̇_N, ĉ_1 … ĉ_N). Forward dynamics by Pinocchio's ABA
(``Robot.forward_dynamics(q, q̇, τ − f)``).

Unknown friction (Assumption 1): f_i = c_i ‖q_i‖ R_i q̇_i with R_i a fixed orthogonal matrix
(planar rotations by 60° on coordinate pairs (0,1), (2,3), …; identity on a last odd one), so
‖f_i‖ = c_i ‖q_i‖ ‖q̇_i‖ exactly (the bound holds with equality) and f_i is not plain damping: half
of it (cos 60°) dissipates, the rest couples the coordinates. The true c_i
(``mission.simulation.friction_of(agent)``) is only known here, never to the controller.
"""

from __future__ import annotations

import numpy as np

FRICTION_ANGLE = np.pi / 3


def friction_mixing(n: int) -> np.ndarray:
    """The fixed orthogonal R_i of the friction model (n×n)."""
    R = np.eye(n)
    c, s = np.cos(FRICTION_ANGLE), np.sin(FRICTION_ANGLE)
    for a in range(0, n - 1, 2):
        R[a : a + 2, a : a + 2] = [[c, -s], [s, c]]
    return R


class TeamODE:
    """The right-hand side; counts its evaluations and keeps the last controller evaluation.

    ``perturbation`` (:class:`ltlabs.sim.perturbation.Perturbation`, optional): the friction
    model, the external disturbance d(t) (added to τ) and the sensing noise n(t) (the controller's
    law is evaluated at q + n(t); :meth:`evaluate`, which the monitors and the trace use, stays at
    the true state)."""

    def __init__(self, controller, c_true, progress=None, perturbation=None):
        self.ctrl = controller
        self.c_true = np.asarray(c_true, float)
        self.nq = nq = int(controller.q_off[-1])
        self.R_all = np.zeros((nq, nq))  # block-diagonal R_i, one matvec for the team
        for i, n in enumerate(controller.n):
            sl = slice(controller.q_off[i], controller.q_off[i + 1])
            self.R_all[sl, sl] = friction_mixing(n)
        self.c_coord = self.c_true[controller.coord_agent]
        self.N = controller.N
        self.evaluations = 0
        self.last_y = None
        self.last_eval = None
        self.progress = progress
        self.perturbation = perturbation

    def unpack(self, y):
        nq, N = self.nq, self.N
        q = self.ctrl.split(y[:nq])
        dq = self.ctrl.split(y[nq : 2 * nq])
        return q, dq, y[2 * nq : 2 * nq + N]

    def friction(self, y) -> np.ndarray:
        """f of every agent (team vector): f_i = c_i ‖q_i‖ R_i q̇_i (Assumption 1)."""
        if self.perturbation is not None:
            return self.perturbation.friction(y)
        nq, ca = self.nq, self.ctrl.coord_agent
        qn = np.sqrt(np.bincount(ca, weights=y[:nq] ** 2, minlength=self.N))
        return (self.c_coord * qn[ca]) * (self.R_all @ y[nq : 2 * nq])

    def evaluate(self, y):
        """The controller's evaluation at state ``y`` (cached for the last state: the events and
        the monitors ask again for the state the integrator just evaluated)."""
        if self.last_y is not None and np.array_equal(y, self.last_y):
            return self.last_eval
        q, dq, c_hat = self.unpack(y)
        ev = self.ctrl.evaluate(q, dq, c_hat)
        self.last_y = np.array(y, copy=True)
        self.last_eval = ev
        return ev

    def __call__(self, t, y):
        self.evaluations += 1
        self.last_t, self.last_rhs_y = t, y  # where an interrupted run stops
        pert = self.perturbation
        noise = pert.noise(t) if pert is not None else None
        if noise is None:
            ev = self.evaluate(y)
        else:  # the controller reads noisy positions; the plant moves with the true ones
            _, dq, c_hat = self.unpack(y)
            ev = self.ctrl.evaluate(self.ctrl.split(y[: self.nq] + noise), dq, c_hat)
        nq, off = self.nq, self.ctrl.q_off
        out = np.empty_like(y)
        out[:nq] = y[nq : 2 * nq]
        tau = ev.tau_all - self.friction(y)
        d = pert.disturbance(t) if pert is not None else None
        if d is not None:
            tau = tau + d
        if not np.all(np.isfinite(tau)):
            tau = np.where(np.isfinite(tau), tau, 0.0)  # outside D_i: the guarantee event stops
        for i, r in enumerate(self.ctrl.robots):
            a, b = off[i], off[i + 1]
            out[nq + a : nq + b] = r.forward_dynamics(y[a:b], y[nq + a : nq + b], tau[a:b])
        out[2 * nq :] = ev.c_hat_dot
        if self.progress is not None and self.evaluations % 400 == 0:
            self.progress(t)
        return out
