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
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolver, Radau
from scipy.integrate._ivp.rk import RungeKutta

if TYPE_CHECKING:
    from ltlabs.control.controller import TeamController
    from ltlabs.control.evaluation import TeamEval
    from ltlabs.control.team_kernel import TeamKernel

SOLVERS = {"RK45": RK45, "RK23": RK23, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}

FRICTION_ANGLE = np.pi / 3


class Perturbation(Protocol):
    """What the right-hand side reads of :class:`ltlabs.sim.perturbation.Perturbation` (not
    imported: that module imports this one)."""

    A_all: np.ndarray  # block-diagonal friction matrices A_i of the model

    @property
    def has_disturbance(self) -> bool: ...

    def disturbance(self, t: float) -> np.ndarray | None: ...

    def noise(self, t: float) -> np.ndarray | None: ...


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
    use, stays at the true state).

    One evaluation is one compiled call (:func:`ltlabs.sim.plant.closed_loop_rhs`: controller,
    plant torque, ẏ but q̈) between Pinocchio's terms of the law (``TeamKernel.fetch_dynamics``)
    and its forward dynamics; with sensing noise the controller's call is the kernel's
    ``evaluate_raw(…, q_sensed)`` and the plant :func:`ltlabs.sim.plant.plant_into`."""

    def __init__(
        self,
        controller: TeamController,
        c_true: npt.ArrayLike,
        progress: Callable[[float], object] | None = None,
        perturbation: Perturbation | None = None,
    ) -> None:
        from ltlabs.sim import plant  # numba: imported here, at run time

        self._plant = plant
        self.ctrl = controller
        self.c_true = np.asarray(c_true, float)
        self.nq = nq = int(controller.q_off[-1])
        self.N = N = controller.N
        off = np.asarray(controller.q_off, np.int64)
        lims = [r.torque_limit for r in controller.robots]
        self.tau_limit: np.ndarray | None = (
            None
            if all(lim is None for lim in lims)
            else np.concatenate(
                [
                    np.full(n, np.inf) if lim is None else np.asarray(lim, float)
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
        self.last_t = 0.0
        self.last_rhs_y: np.ndarray | None = None  # where an interrupted run stops
        self.last_y: np.ndarray | None = None
        self.last_eval: TeamEval | None = None
        self.progress = progress
        self.perturbation = perturbation
        self.kernel: TeamKernel = controller.kernel
        self._last_raw: tuple[Any, ...] | None = None  # the kernel's output of the last state
        # friction blocks A_i (the model's; R_i by default), row-major, and the plant's tables
        blocks = [
            friction_mixing(n) if perturbation is None else perturbation.A_all[a:b, a:b]
            for n, a, b in zip(controller.n, off[:-1], off[1:], strict=True)
        ]
        self._A = np.concatenate([b.reshape(-1) for b in blocks]) if blocks else np.zeros(0)
        self._a_off = np.concatenate([[0], np.cumsum([b.size for b in blocks])])[:-1]
        self._a_off = self._a_off.astype(np.int64)
        self._disturbed = perturbation is not None and perturbation.has_disturbance
        self._noisy = perturbation is not None
        self._dist = np.zeros(nq)
        limit = np.full(nq, np.inf) if self.tau_limit is None else self.tau_limit
        self._P = (off, self.c_true, self._A, self._a_off, limit, self._dist, self._disturbed)
        self._tau = np.empty(nq)  # the plant's τ (input of the forward dynamics)
        self._forward = controller.team.dynamics.forward_dynamics
        self._tables_of: tuple[Any, ...] | None = None  # the kernel's rhs the tables hold
        self._tables: Any = None
        self._rhs = self._plant.closed_loop_rhs

    def unpack(self, y: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
        nq, N, off = self.nq, self.N, self._P[0]
        q = [y[off[i] : off[i + 1]] for i in range(N)]
        dq = [y[nq + off[i] : nq + off[i + 1]] for i in range(N)]
        return q, dq, y[2 * nq : 2 * nq + N]

    def friction(self, y: np.ndarray) -> np.ndarray:
        """f of every agent (team vector): f_i = c_i ‖q_i‖ A_i q̇_i (Assumption 1), the plant's
        own function (:func:`ltlabs.sim.plant.friction_into`)."""
        f = np.zeros(self.nq)
        y = np.ascontiguousarray(y, dtype=float)
        self._plant.friction_into(y, self._P[0], self.c_true, self._A, self._a_off, 1.0, f)
        return f

    def evaluate(self, y: np.ndarray) -> TeamEval:
        """The controller's evaluation at state ``y`` (cached for the last state: the events and
        the monitors ask again for the state the integrator just evaluated). Computed by the
        right-hand side's compiled call (the same kernel; no second compiled library to load),
        its plant outputs dropped."""
        if self.last_y is not None and np.array_equal(y, self.last_y):
            raw = self._last_raw
            if self.last_eval is None and raw is not None and raw[-1] == self.kernel.calls:
                self.last_eval = self.kernel.make_eval(raw)
            if self.last_eval is not None:
                return self.last_eval
        y = np.ascontiguousarray(y, dtype=float)
        k = self.kernel
        S = self._closed_loop(y, np.empty(self.nq), np.empty(self.N), np.empty(self.N, np.bool_))
        ev = k.make_eval((k.rhs_out, S, k.rhs_man_val, k.calls))
        self.last_y = np.array(y, copy=True)
        self.last_eval = ev
        return ev

    def _closed_loop(
        self,
        y: np.ndarray,
        tau: np.ndarray,
        norm: np.ndarray,
        sat: np.ndarray,
        out: np.ndarray | None = None,
    ) -> int:
        """One compiled closed-loop call at ``y`` (``plant.closed_loop_rhs``; ẏ but q̈ into
        ``out`` when given); the controller's outputs stay in ``kernel.rhs_out``."""
        k = self.kernel
        if k.rhs is not self._tables_of:  # a new round set-up: new tables
            self._tables_of = k.rhs
            self._tables = self._plant.closed_loop_tables(k.rhs, self._P)
        k.fetch_dynamics(y[: self.nq])
        ydot = np.empty_like(y) if out is None else out
        S: int = self._plant.closed_loop_rhs(y, self.nq, self._tables, tau, norm, sat, ydot)
        k.calls += 1
        return S

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        self.evaluations += 1
        self.last_t, self.last_rhs_y = t, y
        nq, N, k, tau = self.nq, self.N, self.kernel, self._tau
        y = np.ascontiguousarray(y, dtype=float)
        if self._disturbed:
            self._dist[:] = self.perturbation.disturbance(t)  # type: ignore[union-attr]
        out = np.empty_like(y)
        norm = np.empty(N)
        sat = np.empty(N, np.bool_)
        noise = self.perturbation.noise(t) if self._noisy else None  # type: ignore[union-attr]
        if noise is None:
            if k.rhs is not self._tables_of:
                self._tables_of = k.rhs
                self._tables = self._plant.closed_loop_tables(k.rhs, self._P)
            k.fetch_dynamics(y[:nq])
            S = self._rhs(y, nq, self._tables, tau, norm, sat, out)  # the _closed_loop call
            k.calls += 1
            # evaluate(y) of this state builds its TeamEval from the kernel's arrays if asked
            self.last_y = np.array(y, copy=True)
            self.last_eval = None
            self._last_raw = (k.rhs_out, S, k.rhs_man_val, k.calls)
        else:
            # each agent reads its own q and its neighbours' q + n(t); the plant moves with
            # the true q
            raw = k.evaluate_raw(y[:nq], y[nq : 2 * nq], y[2 * nq : 2 * nq + N], y[:nq] + noise)
            self._plant.plant_into(y, raw[0][0], self._P, tau, norm, sat)
            out[:nq] = y[nq : 2 * nq]
            out[2 * nq :] = raw[0][1]
        self._pending_norm.append(norm)
        self._pending_t.append(float(t))
        if self.tau_limit is not None:
            self._pending_sat.append(sat)
        # every agent's q̈ in one ABA on the team model (its result is copied into ``out``)
        out[nq : 2 * nq] = self._forward(y[:nq], y[nq : 2 * nq], tau)
        self.rhs_seconds += time.perf_counter() - start
        if self.progress is not None and self.evaluations % 400 == 0:
            self.progress(t)
        return out

    def discard_pending(self) -> None:
        """Forget the evaluations since the last accepted step (probes, not integration)."""
        self._pending_norm.clear()
        self._pending_t.clear()
        self._pending_sat.clear()

    def accept(self, last: int | None = None) -> None:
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


def accepting(method: str | type[OdeSolver], ode: TeamODE) -> type[OdeSolver]:
    """The solver class ``method`` (a name of :data:`SOLVERS` or an ``OdeSolver`` class) with a
    hook that calls ``ode.accept`` after every accepted step (module docstring: explicit
    Runge–Kutta folds the accepted trial's stages, the other methods τ at the accepted state)."""
    base = SOLVERS[method] if isinstance(method, str) else method
    explicit_rk = issubclass(base, RungeKutta)

    # a base class chosen at run time: mypy cannot check it (python/mypy#2477)
    class Accepting(base):  # type: ignore[valid-type, misc]
        def _step_impl(self) -> tuple[bool, str | None]:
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
