"""Closed-loop team dynamics: paper eq. (dynamics) M q̈ + N q̇ + g + f = τ with eq. (control law)
and eq. (adaptation law), as one ODE for ``scipy.integrate.solve_ivp``.

State y = (q_1 … q_N, q̇_1 … q̇_N, ĉ_1 … ĉ_N). Forward dynamics by Pinocchio's ABA, one call on
the team's model for every agent at once (``Team.dynamics``, :mod:`ltlabs.robots.team_model`;
equal to each agent's ``Robot.forward_dynamics(q_i, q̇_i, τ_i − f_i)``).

Unknown friction (Assumption 1): f_i = c_i ‖q_i‖ R_i q̇_i with R_i a fixed orthogonal matrix
(planar rotations by 60° on coordinate pairs (0,1), (2,3), …; identity on a last odd one), so
‖f_i‖ = c_i ‖q_i‖ ‖q̇_i‖ exactly (the bound holds with equality) and f_i is not plain damping: half
of it (cos 60°) dissipates, the rest couples the coordinates. The true c_i
(``mission.simulation.friction_of(agent)``) is only known here, never to the controller.

Actuators: a robot with ``torque_limit`` gets the controller's τ clipped per coordinate,
|τ_k| ≤ limit_k, before ABA (the plant applies what the motors can give).

Peak torques: every RHS evaluation's ‖τ_i‖ (commanded) and whether the limit clipped it are kept
until the integrator accepts a step; :func:`accepting` wraps a solver so that, after each accepted
step, the evaluations of that step are folded into ``peak_tau`` and ``saturated`` (explicit
Runge–Kutta: the last ``n_stages`` evaluations, those of the accepted trial; implicit methods and
LSODA: one extra evaluation at each accepted state, because their evaluations since the previous
step include Newton iterates and finite-difference Jacobian columns at states off the trajectory,
which raised false torque alarms: paper spec, adversarial friction ×10, 2.7e5 under LSODA on the
trajectory whose RK45 stages peak at 8.5e3).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolver, Radau
from scipy.integrate._ivp.rk import RungeKutta

SOLVERS = {"RK45": RK45, "RK23": RK23, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}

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
    model, the external disturbance d(t) (added to τ) and the sensing noise n(t) (each agent senses
    its neighbours at q + n(t), itself at q; :meth:`evaluate`, which the monitors and the trace
    use, stays at the true state)."""

    def __init__(self, controller, c_true, progress=None, perturbation=None):
        self.ctrl = controller
        self.c_true = np.asarray(c_true, float)
        self.nq = int(controller.q_off[-1])
        # R_i rotates coordinate pairs (a, a+1) of each agent: the team's pairs as index arrays
        first = [
            controller.q_off[i] + a for i, n in enumerate(controller.n) for a in range(0, n - 1, 2)
        ]
        self.rot_a = np.array(first, int)
        self.rot_b = self.rot_a + 1
        self.c_coord = self.c_true[controller.coord_agent]
        self.N = N = controller.N
        lims = [r.torque_limit for r in controller.robots]
        self.tau_limit = (
            None
            if all(lim is None for lim in lims)
            else np.concatenate(
                [
                    np.full(n, np.inf) if lim is None else lim
                    for lim, n in zip(lims, controller.n, strict=True)
                ]
            )
        )
        self.peak_tau = np.zeros(N)  # max ‖τ_i‖ over the accepted steps' evaluations
        self.peak_tau_t = np.zeros(N)  # the time of each agent's peak (of the stage evaluated)
        self._pending_t: list[float] = []
        self.saturated = np.zeros(N, int)  # accepted evaluations in which the limit clipped τ_i
        self._pending_norm: list[np.ndarray] = []
        self._pending_sat: list[np.ndarray] = []
        self.evaluations = 0
        self.rhs_seconds = 0.0  # wall time inside __call__ (benchmarks: per-RHS cost)
        self.last_y = None
        self.last_eval = None
        self.progress = progress
        self.perturbation = perturbation
        # the compiled controller evaluation and plant torque (numba: imported here, at run time)
        from ltlabs.sim.plant import plant_torque

        self._plant = plant_torque
        self.kernel = controller.kernel
        self._last_raw: tuple | None = None  # the kernel's output of the last state
        self._q_off = np.asarray(controller.q_off, np.int64)
        self._rot_cs = np.array([np.cos(FRICTION_ANGLE), np.sin(FRICTION_ANGLE)])
        self._limit = np.full(self.nq, np.inf) if self.tau_limit is None else self.tau_limit
        self._own_friction = perturbation is None or perturbation.friction_model == "dissipative"
        self._team_dynamics = controller.team.dynamics
        self._disturbed = perturbation is not None and perturbation.has_disturbance

    def unpack(self, y):
        nq, N = self.nq, self.N
        q = self.ctrl.split(y[:nq])
        dq = self.ctrl.split(y[nq : 2 * nq])
        return q, dq, y[2 * nq : 2 * nq + N]

    def friction(self, y) -> np.ndarray:
        """f of every agent (team vector): f_i = c_i ‖q_i‖ R_i q̇_i (Assumption 1)."""
        if self.perturbation is not None and self.perturbation.friction_model != "dissipative":
            return self.perturbation.friction(y)
        nq, ca = self.nq, self.ctrl.coord_agent
        qn = np.sqrt(np.bincount(ca, weights=y[:nq] ** 2, minlength=self.N))
        v = y[nq : 2 * nq]
        Rv = v.copy()
        a, b = self.rot_a, self.rot_b
        c, s = np.cos(FRICTION_ANGLE), np.sin(FRICTION_ANGLE)
        Rv[a] = c * v[a] - s * v[b]
        Rv[b] = s * v[a] + c * v[b]
        return (self.c_coord * qn[ca]) * Rv

    def evaluate(self, y):
        """The controller's evaluation at state ``y`` (cached for the last state: the events and
        the monitors ask again for the state the integrator just evaluated)."""
        if self.last_y is not None and np.array_equal(y, self.last_y):
            raw = self._last_raw
            if self.last_eval is None and raw is not None and raw[-1] == self.kernel.calls:
                self.last_eval = self.kernel.make_eval(raw)
            if self.last_eval is not None:
                return self.last_eval
        nq, N = self.nq, self.N
        ev = self.ctrl.evaluate_state(y[:nq], y[nq : 2 * nq], y[2 * nq : 2 * nq + N])
        self.last_y = np.array(y, copy=True)
        self.last_eval = ev
        return ev

    def __call__(self, t, y):
        start = time.perf_counter()
        self.evaluations += 1
        self.last_t, self.last_rhs_y = t, y  # where an interrupted run stops
        nq, N = self.nq, self.N
        pert = self.perturbation
        noise = pert.noise(t) if pert is not None else None
        # each agent reads its own q and its neighbours' q + n(t); the plant moves with the true q
        q_sensed = None if noise is None else y[:nq] + noise
        raw = self.kernel.evaluate_raw(y[:nq], y[nq : 2 * nq], y[2 * nq : 2 * nq + N], q_sensed)
        if noise is None:  # evaluate(y) of this state builds its TeamEval only if asked
            self.last_y = np.array(y, copy=True)
            self.last_eval = None
            self._last_raw = raw
        tau = raw[0][0].copy()
        norm = np.empty(N)
        sat = np.empty(N, np.bool_)
        self._plant(
            y,
            tau,
            self._q_off,
            self.c_true,
            self._rot_cs,
            self._limit,
            self._own_friction,
            norm,
            sat,
        )
        self._pending_norm.append(norm)
        self._pending_t.append(float(t))
        if self.tau_limit is not None:
            self._pending_sat.append(sat)
        if not self._own_friction:
            tau -= self.friction(y)
        d = pert.disturbance(t) if self._disturbed else None
        if d is not None:  # the external disturbance acts on the plant, not through the motors
            tau += d
        out = np.empty_like(y)
        out[:nq] = y[nq : 2 * nq]
        # every agent's q̈ in one ABA on the team model (its result is copied into ``out``)
        out[nq : 2 * nq] = self._team_dynamics.forward_dynamics(y[:nq], y[nq : 2 * nq], tau)
        out[2 * nq :] = raw[0][1]
        self.rhs_seconds += time.perf_counter() - start
        if self.progress is not None and self.evaluations % 400 == 0:
            self.progress(t)
        return out

    def discard_pending(self):
        """Forget the evaluations since the last accepted step (probes, not integration)."""
        self._pending_norm.clear()
        self._pending_t.clear()
        self._pending_sat.clear()

    def accept(self, last: int | None = None):
        """The integrator accepted a step: fold the ``last`` pending evaluations (all if None)
        into ``peak_tau`` and ``saturated``; drop the others (rejected trials)."""
        norms = self._pending_norm if last is None else self._pending_norm[-last:]
        times = self._pending_t if last is None else self._pending_t[-last:]
        if norms:
            arr = np.array(norms)
            k = np.argmax(arr, axis=0)
            top = arr[k, np.arange(arr.shape[1])]
            higher = top > self.peak_tau
            self.peak_tau_t = np.where(higher, np.asarray(times)[k], self.peak_tau_t)
            self.peak_tau = np.maximum(self.peak_tau, top)
        if self._pending_sat:
            sats = self._pending_sat if last is None else self._pending_sat[-last:]
            self.saturated += np.sum(sats, axis=0)
        self._pending_norm.clear()
        self._pending_t.clear()
        self._pending_sat.clear()


def accepting(method, ode: TeamODE) -> type[OdeSolver]:
    """The solver class ``method`` (a name of :data:`SOLVERS` or an ``OdeSolver`` class) with a
    hook that calls ``ode.accept`` after every accepted step (module docstring: explicit
    Runge–Kutta folds the accepted trial's stages, the other methods τ at the accepted state)."""
    base = SOLVERS[method] if isinstance(method, str) else method
    explicit_rk = issubclass(base, RungeKutta)

    # a base class chosen at run time: mypy cannot check it (python/mypy#2477)
    class Accepting(base):  # type: ignore[valid-type, misc]
        def _step_impl(self):
            ok, msg = super()._step_impl()
            if explicit_rk:
                if ok:
                    ode.accept(self.n_stages)
                return ok, msg
            ode.discard_pending()  # Newton iterates and Jacobian columns: off the trajectory
            if ok:
                ode(self.t, self.y)  # τ at the accepted state
                ode.accept(1)
            return ok, msg

    Accepting.__name__ = f"Accepting{base.__name__}"
    return Accepting
