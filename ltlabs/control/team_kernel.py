"""The driver of the compiled control law (:mod:`ltlabs.control.kernel`): :class:`TeamKernel`
holds the typed tables the ``@njit`` functions read (the team's, built once; the round's, from
the :class:`~ltlabs.control.round.RoundSetup` at :meth:`TeamKernel.start_round`) and the
preallocated work arrays, and turns one call into a :class:`~ltlabs.control.evaluation.TeamEval`.

The terms of the control law that need Pinocchio (the capped damping's mass matrices, gravity
compensation in 3-D) are fetched into fixed arrays first (:meth:`TeamKernel.fetch_dynamics`, the
only Python per evaluation) and added by the compiled :func:`add_dynamics_terms`, which the
right-hand side of the closed loop (``ltlabs.sim.plant.closed_loop_rhs``) calls inside its one
compiled call: one implementation of those terms for the samples and the integration.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from ltlabs.control.evaluation import TeamEval
from ltlabs.control.kernel import capped_damping_force, evaluate_team, evaluate_team_views
from ltlabs.geometry.jit import njit  # numba, with the shared cache (jit.py)
from ltlabs.robots.compiled import TeamKinematics

if TYPE_CHECKING:
    from ltlabs.control.round import RoundSetup

#: the controller whose team tables the kernel reads (``TeamController``: not imported, the
#: controller imports this module and the two must not import each other)
TeamController = Any

__all__ = ["TeamKernel", "add_dynamics_terms", "region_groups"]

#: the tuples of typed tables the ``@njit`` functions take (their layouts are the kernel's)
Tables = tuple[Any, ...]


@njit(cache=True)
def add_dynamics_terms(v_all: np.ndarray, q_off: np.ndarray, X: Tables, tau: np.ndarray) -> None:
    """The control law's Pinocchio terms into τ (team vectors): for every capped agent i,
    −(Λ_i(q) − λ I) q̇_i (the kernel's law applied λ q̇_i; ``capped_damping_force``), then
    + g(q) when the team is 3-D. ``X`` = (capped agents, offsets of their M_i in ``M_flat``,
    M_flat (row-major blocks), λ, rate cap, g (team vector), whether to add g), filled by
    :meth:`TeamKernel.fetch_dynamics` at the same q."""
    capped, m_off, M_flat, lam, rate_cap, grav, with_g = X
    for j in range(len(capped)):
        i = capped[j]
        a, b = q_off[i], q_off[i + 1]
        n = b - a
        M = np.empty((n, n))
        for r in range(n):
            for c in range(n):
                M[r, c] = M_flat[m_off[j] + r * n + c]
        damp = -lam * v_all[a:b]
        capped_damping_force(M, lam, rate_cap, v_all[a:b], damp)
        for r in range(n):
            tau[a + r] -= damp[r]
    if with_g:
        for k in range(len(tau)):
            tau[k] += grav[k]


def region_groups(c: TeamController, r: RoundSetup, d: int) -> Tables:
    """The link–region pairs of the round set-up ``r`` (``r.reg_link``, ``r.reg_k``: per agent,
    per avoided region, the agent's links) as groups (agent i, region k) for
    :func:`near_rows`: first pair and count of every group, its squared bound (d̄_B,i + max
    activation distance of its pairs, with a relative margin of 1e-9 against rounding), the
    group of every (i, k) (−1: none), the regions sorted along the horizontal axis of larger
    spread, their coordinates on it, the region centres and the largest bound (the window of
    the axis search)."""
    reg_link, reg_k = np.asarray(r.reg_link, np.int64), np.asarray(r.reg_k, np.int64)
    region_c = _f(c.region_c, (-1, d))
    K = region_c.shape[0]
    group_of = np.full((c.N, max(K, 1)), -1, np.int64)
    if len(reg_link):
        agent = np.asarray(c.link_agent, np.int64)[reg_link]
        new = np.r_[True, (agent[1:] != agent[:-1]) | (reg_k[1:] != reg_k[:-1])]
        start = np.flatnonzero(new)
        count = np.diff(np.r_[start, len(reg_link)])
        g_agent, g_k = agent[start], reg_k[start]
        reach = np.asarray(c.d_B, float)[g_agent] + np.maximum.reduceat(
            np.sqrt(np.asarray(r.reg_act2, float)), start
        )
        reach = reach * (1.0 + 1e-9) + 1e-9
        group_of[g_agent, g_k] = np.arange(len(start))
    else:
        start = count = np.zeros(0, np.int64)
        reach = np.zeros(0)
    spread = np.ptp(region_c[:, :2], axis=0) if K else np.zeros(2)
    axis = 0 if spread[0] >= spread[1] else 1
    order = np.argsort(region_c[:, axis], kind="stable") if K else np.zeros(0, np.int64)
    return (
        _i(start),
        _i(count),
        _f(reach * reach),
        group_of,
        _i(order),
        _f(region_c[order, axis]) if K else np.zeros(0),
        region_c,
        float(reach.max()) if len(reach) else 0.0,
        int(axis),
    )


def _f(x: npt.ArrayLike, shape: tuple[int, ...] | None = None) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    return a if shape is None else a.reshape(shape)


def _i(x: npt.ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.int64)


class TeamKernel:
    """The compiled evaluation of one :class:`~ltlabs.control.controller.TeamController`: the
    team's constant tables (built once), the round's (from its set-up, :meth:`start_round`) and the
    preallocated work arrays."""

    def __init__(self, ctrl: TeamController) -> None:
        self.ctrl = c = ctrl
        self.d = d = c.dim
        self.N = N = c.N
        self.nq = nq = int(c.q_off[-1])
        self.kinematics = K = TeamKinematics(c.robots, c.q_off, with_ee=True)
        self.kin = (K.oR, K.ot, K.rotations, K.centers, K.J_lin, K.J_ang)
        self.q_off = _i(c.q_off)
        self.base0 = _f(c.base0)
        self.A = (_i(c.ap_i), _i(c.ap_j), _f(c.ap_dcon2))
        self.T = self._pair_tables()
        self.semi = _f(c.semi)
        self.region_c = _f(c.region_c, (-1, d))
        self.sensed = np.empty(len(c.ap_i), np.int64)
        self.base = np.empty((N, d))
        self.w = 1 if d == 2 else 3
        self.G_own = np.empty((N, d))
        self.G_conn = np.empty((len(c.conn_i), d))
        self.dphi_dg = np.empty(N)
        self.dphi_db = np.empty(N)
        self.man_grad = np.zeros(nq)
        self.gains = (float(c.gains.k), float(c.gains.rho), float(c.gains.sigma))
        self.lambda_ = float(c.gains.lambda_)
        self.capped = list(c.damping.capped)
        self.scratch = (self.G_own, self.G_conn, self.dphi_dg, self.dphi_db)
        self.man = self._manipulability_tables()
        self.X = self._dynamics_tables()
        self.calls = 0
        self.Lt = int(c.l_off[-1])
        self.V = self._view_tables()
        self.K = (K.tables_j, K.tables_l, self.kin, self.base0, self.base, self.A, self.sensed, d)
        # the right-hand side's outputs (``ltlabs.sim.plant.closed_loop_rhs``): written in place
        # by every step; :meth:`make_eval` copies them
        self.rhs_out = self._outputs()
        self.rhs_man_val = self.man_val.copy()
        self.rhs_man = (*self.man[:2], self.rhs_man_val, *self.man[3:])
        self.start_round(c.round)

    def _pair_tables(self) -> Tables:
        """The team's link-pair tables: inter-agent pairs (by agent pair), own pairs, radii."""
        c = self.ctrl
        return (
            (
                _i(c.ap_start),
                _i(c.ap_count),
                _i(c.inter_a),
                _i(c.inter_b),
                _f(c.inter_bar),
                _f(c.inter_act),
                _f(c.inter_rho),
                _f(c.inter_act2),
            ),
            (
                _i(c.self_a),
                _i(c.self_b),
                _f(c.self_bar),
                _f(c.self_act),
                _f(c.self_rho),
                _f(c.self_act2),
            ),
            (_f(c.rho),),
        )

    def _manipulability_tables(self) -> Tables:
        """det J Jᵀ of the agents where it varies (their end-effector rows follow the links) and
        the constant ones: ln (det)², gradient buffer, values, the varying agents, task rows."""
        c, N = self.ctrl, self.N
        self.ln_man = np.array(c.const_ln_man, dtype=np.float64)  # own copy: written per call
        self.man_val = np.array(c.const_man, dtype=np.float64)
        rows = np.zeros((N, 6), np.int64)
        n_rows = np.zeros(N, np.int64)
        for i, r in enumerate(c.robots):
            rows[i, : len(r.task_rows)] = r.task_rows
            n_rows[i] = len(r.task_rows)
        return (
            self.ln_man,
            self.man_grad,
            self.man_val,
            _i(c.varying_manip),
            rows,
            n_rows,
            int(c.l_off[-1]),
        )

    def _outputs(self) -> tuple[np.ndarray, ...]:
        """(τ, ĉ̇, β, γ, φ, ∇φ, ‖q_i‖, scratch …): the output tuple of one evaluation."""
        N, nq = self.N, self.nq
        buf = np.empty(2 * nq + 5 * N)
        tau, grad = buf[:nq], buf[nq : 2 * nq]
        o = 2 * nq
        c_dot, beta, gamma, phi, q_norm = (buf[o + k * N : o + (k + 1) * N] for k in range(5))
        return (tau, c_dot, beta, gamma, phi, grad, q_norm, *self.scratch)

    def _dynamics_tables(self) -> Tables:
        """Arrays of :func:`add_dynamics_terms` (filled by :meth:`fetch_dynamics`), and the
        Pinocchio calls that fill them: (function, model, data, q slice, destination view)."""
        c = self.ctrl
        n = [int(c.q_off[i + 1] - c.q_off[i]) for i in self.capped]
        m_off = np.concatenate([[0], np.cumsum([k * k for k in n])]).astype(np.int64)
        M_flat = np.zeros(int(m_off[-1]))
        grav = np.zeros(self.nq)
        self._fetches: list[tuple[Any, Any, Any, slice, np.ndarray]] = []
        for j, i in enumerate(self.capped):
            r, sl = c.robots[i], slice(int(c.q_off[i]), int(c.q_off[i + 1]))
            M_i = M_flat[m_off[j] : m_off[j + 1]].reshape(n[j], n[j])  # a view, row-major
            self._fetches.append((pin.crba, r.model, r.data, sl, M_i))
        if self.d == 3:
            for i, r in enumerate(c.robots):
                sl = slice(int(c.q_off[i]), int(c.q_off[i + 1]))
                self._fetches.append((pin.computeGeneralizedGravity, r.model, r.data, sl, grav[sl]))
        return (
            _i(self.capped),
            m_off[:-1].copy(),
            M_flat,
            self.lambda_,
            float(c.damping.rate_cap),
            grav,
            self.d == 3,
        )

    def fetch_dynamics(self, q_all: np.ndarray) -> None:
        """M_i(q_i) of the capped agents (crba) and g(q) in 3-D (Pinocchio) into the arrays of
        :func:`add_dynamics_terms`; nothing to do for a planar team without capped agents."""
        for f, model, data, sl, dest in self._fetches:
            dest[...] = f(model, data, q_all[sl])

    def _view_tables(self) -> Tables:
        """Sensing noise on neighbours (evaluate_team_views): link rows true at [0, L), sensed at
        [L, 2L) (L = links + end effectors, the kinematics' rows)."""
        c, d, K, Lt = self.ctrl, self.d, self.kinematics, self.Lt
        L = K.centers.shape[0]
        n_max = K.J_lin.shape[2]
        self.view_kin = (
            K.oR,
            K.ot,
            np.empty((2 * L, 3, 3)),
            np.empty((2 * L, 3)),
            np.empty((2 * L, 3, n_max)),
            np.empty((2 * L, 3, n_max)),
        )
        self.view_semi = np.zeros((2 * L, d))
        self.view_semi[:Lt] = self.view_semi[L : L + Lt] = self.semi
        self.view_link_agent = np.zeros(2 * L, np.int64)
        self.view_link_agent[:Lt] = self.view_link_agent[L : L + Lt] = c.link_agent
        return (self.view_kin, np.empty((self.N, d)), L)

    def start_round(self, setup: RoundSetup) -> None:
        """Use the round set-up ``setup`` (:class:`ltlabs.control.round.RoundSetup`: goals, γ
        scales, E0, avoided regions, stays) and size the row buffers for every acting row."""
        c, d, r = self.ctrl, self.d, setup
        self.R = (
            _i(r.reg_link),
            _i(r.reg_k),
            _f(r.reg_center, (-1, d)),
            _f(r.reg_act2),
            _f(r.reg_bar),
            float(c.gains.activation),
            _f(c.region_r),
            region_groups(c, r, d),
        )
        self.C = (
            (
                self.q_off,
                _i(c.l_off),
                _i(c.link_agent),
                _i(c.coord_agent),
                _f(r.scale2_all),
                _f(r.goal_all),
                _f(r.E0),
                _f(np.broadcast_to(c.ws_R2, (self.N,))),
                _i(c.conn_i),
                _i(c.conn_j),
                _f(c.conn_d2),
                _f(c.conn_m),
            ),
            (*self.gains, self.lambda_),
            (_i(r.stay_agent), _f(r.stay_c, (-1, d)), _f(r.stay_R2)),
        )
        own = len(c.self_a) + len(r.reg_link)
        self.rows, self.g, self.G, self.bar_out = self._row_buffers(len(c.inter_a) + own)
        self.work = (self.T, self.rows, self.semi, self.region_c, self.g, self.bar_out, self.G)
        # with sensing noise an inter-agent link pair is a row in each agent's view
        rows, g, G, bar_out = self._row_buffers(2 * len(c.inter_a) + own)
        self.view_work = (self.T, rows, self.view_semi, self.region_c, g, bar_out, G)
        C0 = self.C[0]
        self.view_C = ((C0[0], C0[1], self.view_link_agent, *C0[3:]), *self.C[1:])
        # the arguments of the right-hand side's kernel call after the state (sim/plant.py)
        self.rhs = (self.K, self.R, self.C, self.work, self.rhs_man, self.rhs_out, self.X)

    def _row_buffers(self, P: int) -> tuple[Tables, Tables, Tables, Tables]:
        """Row arrays (link a, link b, region, Δ̄, activation, bounding radii), barrier inputs,
        pose gradients and barrier outputs for up to ``P`` acting rows."""
        d, w = self.d, self.w
        P = max(1, P)
        rows = (
            np.empty(P, np.int64),
            np.empty(P, np.int64),
            np.empty(P, np.int64),
            np.empty(P),
            np.empty(P),
            np.empty(P),
        )
        g = (
            np.empty((P, d)),
            np.empty((P, d, d)),
            np.empty((P, d)),
            np.empty((P, d)),
            np.empty((P, d, d)),
            np.empty((P, d)),
        )
        G = (np.empty((P, d)), np.empty((P, w)), np.empty((P, d)), np.empty((P, w)))
        bar_out = (
            np.empty(P),
            np.empty((P, d)),
            np.empty((P, w)),
            np.empty((P, d)),
            np.empty((P, w)),
        )
        return rows, g, G, bar_out

    def evaluate_raw(
        self,
        q_all: npt.ArrayLike,
        v_all: npt.ArrayLike,
        c_hat: npt.ArrayLike,
        q_sensed: npt.ArrayLike | None = None,
    ) -> Tables:
        """τ and the other team outputs at (q, q̇, ĉ) (team vectors) without building a
        ``TeamEval`` (the right-hand side needs τ and ĉ̇ only): a tuple for :meth:`make_eval`.

        ``q_sensed`` (sensing noise): the configurations the agents sense of each other; every
        agent's own terms use its true configuration in ``q_all`` (:func:`evaluate_team_views`).
        Such a result has no ``TeamEval`` (:meth:`make_eval` refuses it)."""
        q_all = _f(q_all)
        v_all = _f(v_all)
        man = self.man_val.copy()
        out = self._outputs()
        tau = out[0]
        M = (*self.man[:2], man, *self.man[3:])
        if q_sensed is None:
            S = evaluate_team(q_all, v_all, _f(c_hat), self.K, self.R, self.C, self.work, M, out)
        else:
            S = evaluate_team_views(
                q_all,
                _f(q_sensed),
                v_all,
                _f(c_hat),
                self.K,
                self.V,
                self.R,
                self.view_C,
                self.view_work,
                M,
                out,
            )
        if self._fetches:
            self.fetch_dynamics(q_all)
            add_dynamics_terms(v_all, self.q_off, self.X, tau)
        self.calls += 1
        return out, S, man, self.calls if q_sensed is None else -self.calls

    def make_eval(self, raw: Tables) -> TeamEval:
        """The ``TeamEval`` of :meth:`evaluate_raw`'s result ``raw``; only valid before the next
        evaluation (link poses, bases and sensed pairs are read from the work arrays)."""
        out, S, man, call = raw
        if call < 0:
            raise RuntimeError("make_eval of a sensing-noise evaluation: there is no one team view")
        if call != self.calls:
            raise RuntimeError("make_eval after a later evaluation: the work arrays moved on")
        c, d = self.ctrl, self.d
        sensed = self.sensed[:S]
        K = self.kinematics
        if out is self.rhs_out:  # the right-hand side's arrays: the next step overwrites them
            out = tuple(a.copy() for a in out[:7])
        return TeamEval(
            tau_all=out[0],
            c_hat_dot=out[1],
            beta=out[2],
            gamma=out[3],
            phi=out[4],
            grad_all=out[5],
            centers=K.centers[: self.Lt, :d].copy(),
            rotations=K.rotations[: self.Lt, :d, :d].copy(),
            base=self.base.copy(),
            sensed_pairs=np.stack([c.ap_i[sensed], c.ap_j[sensed]], axis=1),
            manipulability=np.array(man, float),
            q_norm=out[6],
            q_off=c.q_off,
        )

    def evaluate(
        self, q_all: npt.ArrayLike, v_all: npt.ArrayLike, c_hat: npt.ArrayLike
    ) -> TeamEval:
        """The team evaluation at (q, q̇, ĉ) (team vectors): a ``TeamEval``."""
        return self.make_eval(self.evaluate_raw(q_all, v_all, c_hat))
