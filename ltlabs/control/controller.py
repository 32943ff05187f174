"""The paper's decentralized controller (Section IV): γ_i, β_i, φ_i, τ_i and ĉ̇_i.

Two evaluations of the same law:

- :meth:`TeamController.local_potential` / :meth:`TeamController.agent_torque`: agent i alone,
  called with its own state and the states of the agents it senses (base within d_con), and with
  the messages ∇_{q_i}φ_j those agents send it. This is the decentralized form of eq. (control law).
- :meth:`TeamController.evaluate`: the whole team at once in one compiled call
  (:mod:`ltlabs.control.kernel`, numba); what the simulator calls. Tests prove both equal.
- :meth:`TeamController.evaluate_reference`: the same batched law in numpy (all acting link
  pairs in one vectorised ``pair_barrier`` call), the kernel's test oracle.

Structure of β_i (paper eq. betas), every factor normalised to ≤ 1 (a constant rescaling of the
paper's factor; all of them are ratios, so no length scale enters β_i; γ_i uses the per-agent
length L_i of :meth:`TeamController.set_round`):

    β_i = (det J_i J_iᵀ)² · β_iw · Π_{j∈Ñ_i} β_{ij,c} · Π_{m,(j,l)} β_{i_m,j_l}
          · Π_{m, k∈L̃} Δ_{i_m,π_k} [· β_i,stay]

- β_iw = 1 − ‖p_Bi‖² / (r0 − d̄_Bi)² (paper: (r_w − d̄)² − ‖p_B‖², r_w meaning r0);
- β_{ij,c} = 1 − (1 − η_{ij,c} / d_con²)^m, η_{ij,c} = d_con² − ‖p_Bi − p_Bj‖²
  (``saturation.phi_conn``; m = ⌈d_con / (2 activation)⌉: it acts within ≈ activation of d_con);
- β_{i_m,j_l} = φ_a(Δ_{i_m,j_l} / Δ̄) over links of sensed agents j and over the agent's own
  monitored self-collision pairs (``Robot.self_collision_pairs``: non-adjacent pairs minus those
  touching at the reference pose, the SRDF convention; ``Team.self_a/self_b``); Δ is the geometry
  layer's ``pair_barrier`` value;
- Δ_{i_m,π_k}: the same barrier between link m and the region sphere π_k, for every region other
  than the current and the target one. The paper leaves it unsaturated; it grows like distance⁸, so
  β_i would not be bounded (the paper says it is): it is saturated by φ_a like the pair terms.
- β_i,stay = 1 − ‖p_Bi − p_k‖² / (r_k − d̄_Bi)², only in a round whose source and target region
  of agent i are the same π_k (it stays while others move). Not in the paper: its abstraction
  reads π_k → π_k as "stays in π_k" (Definition 1 at every instant), but its β_i does not keep
  the agent there, and an agent pushed by one entering π_k, or still moving when the previous
  round ended, leaves π_k for a moment (measured: 3 of 100 random missions, docs/robustness.md).
  With this factor β_i > 0 along the closed loop (the theorem: V bounded ⇒ β_i > 0) is
  Definition 1 for the staying agent at every instant of the round; its goal lies ε inside the
  disc (``ltlabs.sim.goals``), so the factor does not move the minimum of φ_i. An agent that
  starts the round on or beyond the disc's edge (β_i,stay ≤ 0: a mission start, or a round
  after a replan; a round ends with an agent that stays next ``STAY_DEPTH``·ε inside,
  ``ltlabs.sim.execute``) gets no stay factor (``stay_dropped``).

Symmetry (needed by the Lyapunov argument: φ_j depends on q_i only if i ∈ N_j, and then j ∈ N_i
so that τ_i cancels ∇_{q_i}φ_j): the neighbourhood uses d_con_ij = min(d_con_i, d_con_j).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ltlabs.control.dbar import (
    PairFactors,
    activation_bars,
    inter_activation,
    pair_log_factors,
    reach,
    self_activation,
    self_bar,
)
from ltlabs.control.evaluation import BetaFactors, LocalPotential, NearPairs, TeamEval
from ltlabs.control.navigation import navigation
from ltlabs.control.params import Gains
from ltlabs.control.round import F64, I64, RoundSetup, round_setup
from ltlabs.control.saturation import connectivity_degree, phi_conn
from ltlabs.control.scaling import TeamDamping
from ltlabs.geometry import pair_barrier

if TYPE_CHECKING:
    from ltlabs.control.team_kernel import TeamKernel
    from ltlabs.robots.robot import Kinematics, Robot
    from ltlabs.robots.team import Team

#: agent i's pair factors in :meth:`TeamController.local_potential`: (own link m, source j | i |
#: −1 for a region, link l | region k, Δ̄, activation distance)
LocalRow = tuple[int, int, int, float, float]

# ln of a factor ≤ 0 (collision, connectivity loss, singularity): β_i = 0, outside D_i.
_NEG_INF = -np.inf


def _disc_log_factor(e: F64, R2: float, Jb: F64) -> tuple[float, F64]:
    """ln(1 − ‖e‖²/R2) of a disc factor (workspace β_iw: e = p_Bi; stay β_i,stay: e = p_Bi − p_k)
    and its gradient in q_i through the base Jacobian ``Jb``; (−∞, zeros) outside the disc."""
    val = 1.0 - float(e @ e) / R2
    if val <= 0.0:
        return _NEG_INF, np.zeros(Jb.shape[1])
    grad: F64 = (-2.0 / (R2 * val)) * (e @ Jb)
    return float(np.log(val)), grad


def _disc_log_factors(e: F64, R2: F64) -> tuple[F64, F64]:
    """:func:`_disc_log_factor` of n discs at once: ln (n,) and the gradients in p_B (n, d)."""
    val = 1.0 - np.einsum("nd,nd->n", e, e) / R2
    ok = val > 0.0
    safe = np.where(ok, val, 1.0)
    return np.where(ok, np.log(safe), _NEG_INF), np.where(ok, -2.0 / (R2 * safe), 0.0)[:, None] * e


# Teams larger than this find sensed agent pairs with a k-d tree of the bases (scipy cKDTree)
# instead of all N(N−1)/2 base distances.
KD_TREE_AGENTS = 32


def _tup(x: npt.ArrayLike) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x, float))


def _constant_manipulability(robot: Robot, samples: int = 16) -> tuple[float, F64] | None:
    """(det J Jᵀ, zero gradient) if the robot's manipulability does not depend on q, else None.

    E.g. the paper's agent (planar base + one revolute link, task rows x, y, yaw): J is unit upper
    triangular, det J Jᵀ ≡ 1. Decided on seeded random configurations (det is a trigonometric
    polynomial in the joints; equal values and zero gradients at 16 random points mean it is
    constant); it saves the per-evaluation Jacobian-derivative computation in the hot path.
    """
    rng = np.random.default_rng(7)
    vals = []
    for _ in range(samples):
        q = rng.uniform(-3.0, 3.0, robot.nq)
        m, g = robot.manipulability(q)
        if np.max(np.abs(g)) > 1e-12 * max(1.0, abs(m)):
            return None
        vals.append(m)
    if np.ptp(vals) > 1e-12 * max(1.0, np.max(np.abs(vals))):
        return None
    return float(np.mean(vals)), np.zeros(robot.nq)


class TeamController:
    """The controller of every agent of a team, for one round at a time.

    Parameters
    ----------
    team : ltlabs.robots.team.Team (``build_team(mission)``)
    gains : Gains, optional (the mission's ``controller:`` options)
    """

    def __init__(self, team: Team, gains: Gains | None = None) -> None:
        self.team = team
        self.mission = mission = team.mission
        self.gains = g = Gains.resolve(mission, gains)
        self.robots = list(team.robots)
        self.N = team.N
        self.dim = team.dim
        self.r0 = team.r0
        self.names = team.names
        self.d_con, self.must, self.d_B = team.d_con, team.must, team.d_B
        self.n, self.q_off, self.coord_agent = list(team.n), team.q_off, team.coord_agent
        self.l_off, self.Lt, self.link_agent = team.l_off, team.Lt, team.link_agent
        self.semi, self.rho = team.semi, team.rho
        self.region_c, self.region_r = team.region_c, team.region_r
        self.JB_all = team.J_base
        self.ws_R2 = (self.r0 - self.d_B) ** 2
        ci, cj = np.nonzero(self.must)
        self.conn_i, self.conn_j = ci.astype(int), cj.astype(int)
        self.conn_d2 = self.d_con[ci, cj] ** 2
        # degree m of each connectivity factor 1 − (1 − η/d_con²)^m: acts within ≈ the
        # activation distance of d_con (ltlabs.control.saturation.connectivity_degree)
        self.conn_m = np.array(
            [connectivity_degree(float(d), g.activation) for d in self.d_con[ci, cj]], float
        )
        # (N, C): +1 at (i, c), −1 at (j, c) for connectivity term c = (i, j)
        self._conn_scatter = np.zeros((self.N, len(ci)))
        self._conn_scatter[ci, np.arange(len(ci))] += 1.0
        self._conn_scatter[cj, np.arange(len(ci))] -= 1.0
        self._build_pairs()
        self._build_sensing()
        self._build_manipulability()
        # Λ_i(q) q̇_i: λ_i I, capped along light modes (ltlabs.control.scaling)
        self.damping = TeamDamping(self.robots, g.lambda_, g.damping_rate_cap, self.q_off)
        self._kernel: TeamKernel | None = None  # the compiled evaluation, built on first use
        self.round = self.round_setup(None, None, None)  # until a round starts

    # ------------------------------------------------------------------ team constants
    def _build_pairs(self) -> None:
        """Link-pair lists of the team with their activation distances a_ab and Δ̄ (cached per
        pair of link shapes; :mod:`ltlabs.control.dbar`) and the squared centre distances below
        which each pair is evaluated (beyond them its factor is exactly 1)."""
        t, act = self.team, self.gains.activation
        self.inter_a, self.inter_b = t.inter_a, t.inter_b
        self.inter_ag_a = self.link_agent[self.inter_a]
        self.inter_ag_b = self.link_agent[self.inter_b]
        self.self_a, self.self_b = t.self_a, t.self_b
        # inter-agent pairs: capped so that every factor is 1 beyond the sensing radius; own
        # pairs: at most half their bounding-sphere gap in the reference pose q = 0
        R = np.concatenate([reach(r) for r in self.robots]) if self.robots else np.zeros(0)
        self.inter_act = np.array(
            [
                inter_activation(act, self.d_con[i, j], R[a], R[b])
                for a, b, i, j in zip(
                    self.inter_a, self.inter_b, self.inter_ag_a, self.inter_ag_b, strict=True
                )
            ]
        )
        rho = self.rho
        self.inter_rho = rho[self.inter_a] + rho[self.inter_b]
        self.self_rho = rho[self.self_a] + rho[self.self_b]
        delta_ref = np.zeros(len(self.self_a))
        if len(self.self_a):
            k_ref = [r.kinematics(np.zeros(r.nq)) for r in self.robots]
            c_ref = np.concatenate([k.centers for k in k_ref])
            R_ref = np.concatenate([k.rotations for k in k_ref])
            sa, sb = self.self_a, self.self_b
            gap_ref = np.linalg.norm(c_ref[sa] - c_ref[sb], axis=1)
            self.self_act = np.array([self_activation(act, x) for x in gap_ref - self.self_rho])
            delta_ref = pair_barrier(
                c_ref[sa], R_ref[sa], self.semi[sa], c_ref[sb], R_ref[sb], self.semi[sb]
            ).value
        else:
            self.self_act = np.zeros(0)
        self.inter_bar = np.array(
            activation_bars(
                (_tup(self.semi[a]), _tup(self.semi[b]), 0.0, float(x))
                for a, b, x in zip(self.inter_a, self.inter_b, self.inter_act, strict=True)
            )
        )
        own = activation_bars(
            (_tup(self.semi[a]), _tup(self.semi[b]), 0.0, float(x))
            for a, b, x in zip(self.self_a, self.self_b, self.self_act, strict=True)
        )
        self.self_bar = np.array([self_bar(x, v) for x, v in zip(own, delta_ref, strict=True)])
        # F = 1 exactly from bounding-sphere gap 2 a_ab on (ltlabs.control.dbar)
        self.inter_act2 = (self.inter_rho + 2.0 * self.inter_act) ** 2
        self.self_act2 = (self.self_rho + 2.0 * self.self_act) ** 2

    def _build_sensing(self) -> None:
        """Agent pairs (i < j) in the order of the team's inter-agent link pairs, the range of
        each pair's link pairs, the base coordinates in q, and (large teams) the k-d tree radius."""
        N, t = self.N, self.team
        ai, aj = np.triu_indices(N, 1)
        self.ap_i, self.ap_j = ai.astype(int), aj.astype(int)
        self.ap_dcon2 = self.d_con[ai, aj] ** 2
        nl = np.diff(self.l_off)
        count = nl[ai] * nl[aj]
        self.ap_start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(int)
        self.ap_count = count.astype(int)
        # p_B(q) = (q_0, q_1[, base height]): the base coordinates come first (robot contract)
        self.base_idx = np.concatenate([self.q_off[:-1, None] + np.arange(2)]).ravel()
        self.base0 = np.zeros((N, self.dim))
        if self.dim == 3:
            self.base0[:, 2] = [r.base_height for r in self.robots]
        self.d_con_max = float(self.d_con.max()) if N else 0.0
        self.use_tree = N > KD_TREE_AGENTS
        assert np.array_equal(t.inter_a, self._range_pairs(np.arange(len(ai)))[0])

    def _range_pairs(self, pairs: I64) -> tuple[I64, I64]:
        """Indices into the inter-agent link pairs of the given agent pairs (dense order)."""
        counts = self.ap_count[pairs]
        total = int(counts.sum())
        if not total:
            return np.zeros(0, int), np.zeros(0, int)
        starts = self.ap_start[pairs]
        ends = np.cumsum(counts)
        idx = np.arange(total) + np.repeat(starts - (ends - counts), counts)
        return self.inter_a[idx], idx

    def _build_manipulability(self) -> None:
        """Which agents have a constant det J Jᵀ (their factor is a constant of the team)."""
        self.const_manip = [_constant_manipulability(r) for r in self.robots]
        # ln (det J Jᵀ)² and det J Jᵀ of the constant-manipulability agents (0 and nan where it
        # varies: those are evaluated per call)
        self.const_ln_man = np.array(
            [
                0.0 if c is None else (2.0 * np.log(c[0]) if c[0] > 0 else _NEG_INF)
                for c in self.const_manip
            ]
        )
        self.const_man = np.array([np.nan if c is None else c[0] for c in self.const_manip])
        self.varying_manip = np.flatnonzero([c is None for c in self.const_manip])

    # ------------------------------------------------------------------ the round
    def start_round(self, setup: RoundSetup) -> None:
        """Use the round set-up ``setup`` (:func:`ltlabs.control.round.round_setup`: goals,
        γ scales, avoided link–region pairs, stays) from now on, here and in the kernel."""
        self.round = setup
        if self._kernel is not None:
            self._kernel.start_round(setup)

    def round_setup(
        self,
        goals: Mapping[str, npt.ArrayLike] | None,
        sources: Mapping[str, str] | None,
        targets: Mapping[str, str] | None,
        q_start: Mapping[str, npt.ArrayLike] | None = None,
    ) -> RoundSetup:
        """:func:`~ltlabs.control.round.round_setup` of this controller's team and gains."""
        return round_setup(self.team, self.gains, goals, sources, targets, q_start)

    # ------------------------------------------------------------------ helpers
    def split(self, y_q: F64) -> list[F64]:
        return [y_q[self.q_off[i] : self.q_off[i + 1]] for i in range(self.N)]

    def _gamma(self, i: int, q: F64) -> tuple[float, F64]:
        e = q - self.round.goals[i]
        s2 = self.round.scale2[i]
        return float(np.sum(s2 * e * e)), 2.0 * s2 * e

    def _workspace(self, i: int, p: F64, Jb: F64) -> tuple[float, F64]:
        """ln β_iw and its gradient in q_i."""
        return _disc_log_factor(p, self.ws_R2[i], Jb)

    def _stay(self, i: int, p: F64, Jb: F64) -> tuple[float, F64]:
        """ln β_i,stay and its gradient in q_i (0 and zeros when agent i does not stay)."""
        s = np.flatnonzero(self.round.stay_agent == i)
        if not s.size:
            return 0.0, np.zeros(Jb.shape[1])
        return _disc_log_factor(p - self.round.stay_c[s[0]], self.round.stay_R2[s[0]], Jb)

    def _connect(self, i: int, j: int, pi: F64, pj: F64) -> tuple[float, F64]:
        """ln β_{ij,c} and d ln / d p_Bi (d ln / d p_Bj is its negative)."""
        d2 = self.d_con[i, j] ** 2
        e = pi - pj
        u = 1.0 - float(e @ e) / d2
        m = self.conn_m[np.flatnonzero((self.conn_i == i) & (self.conn_j == j))[0]]
        f_arr, fp_arr = phi_conn(np.array(u), m)
        f, fp = float(f_arr), float(fp_arr)
        if f <= 0.0:
            return _NEG_INF, np.zeros_like(e)
        return np.log(f), (fp / f) * (-2.0 / d2) * e

    # ------------------------------------------------------------------ team evaluation
    def evaluate(self, q: Sequence[F64], dq: Sequence[F64], c_hat: npt.ArrayLike) -> TeamEval:
        """τ_i and ĉ̇_i of every agent (eq. control law, eq. adaptation law), batched: the
        compiled kernel (:mod:`ltlabs.control.kernel`, numba, imported on first use).

        Parameters
        ----------
        q, dq : list of (n_i,) arrays
        c_hat : (N,) array
        """
        return self.evaluate_state(np.concatenate(q), np.concatenate(dq), c_hat)

    def evaluate_state(self, q_all: F64, v_all: F64, c_hat: npt.ArrayLike) -> TeamEval:
        """:meth:`evaluate` from team vectors q (Σ n_i,), q̇ (Σ n_i,) and ĉ (N,)."""
        ev: TeamEval = self.kernel.evaluate(q_all, v_all, c_hat)
        return ev

    @property
    def kernel(self) -> TeamKernel:
        """The compiled evaluation (:class:`ltlabs.control.team_kernel.TeamKernel`), built on first
        use (numba is imported then, not by ``ltlabs check`` or ``plan``)."""
        if self._kernel is None:
            from ltlabs.control.team_kernel import TeamKernel

            self._kernel = TeamKernel(self)
        return self._kernel

    def evaluate_reference(
        self,
        q: Sequence[F64],
        dq: Sequence[F64],
        c_hat: npt.ArrayLike,
        *,
        kin: Sequence[Kinematics] | None = None,
        q_sensed: Sequence[F64] | None = None,
    ) -> TeamEval:
        """The same as :meth:`evaluate` in numpy (the reference the kernel is tested against).

        Parameters
        ----------
        q, dq : list of (n_i,) arrays
        c_hat : (N,) array
        kin : list of ``Robot.kinematics`` results, optional (else computed here)
        q_sensed : list of (n_i,) arrays, optional: the configurations the agents sense of each
            other (sensing noise on neighbours, :meth:`evaluate_views`)
        """
        if q_sensed is not None:
            return self.evaluate_views(q, dq, c_hat, q_sensed)
        g, N = self.gains, self.N
        if kin is None:
            poses = [r.link_poses(qi) for r, qi in zip(self.robots, q, strict=True)]
            centers = np.concatenate([p[0] for p in poses])
            rotations = np.concatenate([p[1] for p in poses])
        else:
            centers = np.concatenate([k.centers for k in kin])
            rotations = np.concatenate([k.rotations for k in kin])
        qa = np.concatenate(q)
        base = self.base0.copy()
        base[:, :2] = qa[self.base_idx].reshape(N, 2)
        sensed = self._sensing(base)
        near = self._near_pairs(centers, sensed)
        ln_beta = np.zeros(N)
        B = self._add_pair_factors(ln_beta, near, centers, rotations)
        G_base = self._add_base_factors(ln_beta, base)
        man, man_grad = self._add_manipulability_factors(ln_beta, q)
        beta = np.exp(ln_beta)
        err = qa - self.round.goal_all
        gamma = np.bincount(
            self.coord_agent, weights=self.round.scale2_all * err * err, minlength=N
        )
        phi, dphi_dg, dphi_db = navigation(gamma, beta, k=g.k, rho=g.rho, E0=self.round.E0)
        w = dphi_db * beta  # coefficient of ∇ ln β_i in ∇φ_i
        grad_all = (dphi_dg[self.coord_agent] * 2.0 * self.round.scale2_all) * err
        self._add_beta_gradient(grad_all, w, G_base, man_grad, near, B, q, kin)
        tau_all, c_dot, qn = self._control_law(q, qa, np.concatenate(dq), c_hat, grad_all)
        return TeamEval(
            tau_all=tau_all,
            c_hat_dot=c_dot,
            beta=beta,
            gamma=gamma,
            phi=phi,
            grad_all=grad_all,
            centers=centers,
            rotations=rotations,
            base=base,
            sensed_pairs=np.stack([self.ap_i[sensed], self.ap_j[sensed]], axis=1),
            manipulability=man,
            q_norm=qn,
            q_off=self.q_off,
        )

    def evaluate_views(
        self,
        q: Sequence[npt.ArrayLike],
        dq: Sequence[npt.ArrayLike],
        c_hat: npt.ArrayLike,
        q_sensed: Sequence[npt.ArrayLike],
    ) -> TeamEval:
        """The team under sensing noise on neighbours only, by the decentralized law itself:
        agent i computes :meth:`local_potential` from its true q_i and the sensed q̃_j of the
        others, and τ_i (:meth:`agent_torque`) from the messages ∇_{q_i}φ_j each agent j
        computed in its own view. The kernel's ``evaluate_raw(q, q̇, ĉ, q_sensed)`` equals it."""
        N = self.N
        q = [np.asarray(x, float) for x in q]
        c_hat = np.asarray(c_hat, float)
        local = [
            self.local_potential(i, q[i], {j: q_sensed[j] for j in range(N) if j != i})
            for i in range(N)
        ]
        taus, grads = [], []
        for i in range(N):
            msgs = {
                j: local[j].grad_neighbours[i] for j in range(N) if i in local[j].grad_neighbours
            }
            taus.append(self.agent_torque(i, q[i], dq[i], float(c_hat[i]), local[i], msgs))
            grads.append(local[i].grad_self + sum(msgs.values(), np.zeros_like(q[i])))
        pairs = [
            (i, j)
            for i in range(N)
            for j in range(i + 1, N)
            if j in local[i].grad_neighbours or i in local[j].grad_neighbours
        ]
        poses = [r.link_poses(qi) for r, qi in zip(self.robots, q, strict=True)]
        base = self.base0.copy()
        base[:, :2] = np.concatenate(q)[self.base_idx].reshape(N, 2)
        return TeamEval(
            tau_all=np.concatenate(taus),
            c_hat_dot=np.array([self.adaptation(q[i], dq[i]) for i in range(N)]),
            beta=np.array([lp.beta for lp in local]),
            gamma=np.array([lp.gamma for lp in local]),
            phi=np.array([lp.phi for lp in local]),
            grad_all=np.concatenate(grads),
            centers=np.concatenate([p[0] for p in poses]),
            rotations=np.concatenate([p[1] for p in poses]),
            base=base,
            sensed_pairs=np.array(pairs, int).reshape(-1, 2),
            manipulability=np.array(
                [r.manipulability(x)[0] for r, x in zip(self.robots, q, strict=True)]
            ),
            q_norm=np.array([np.linalg.norm(x) for x in q]),
            q_off=self.q_off,
        )

    def beta_factors(self, q: Sequence[F64]) -> BetaFactors:
        """Every factor of every agent's β_i (paper eq. betas) at configuration ``q`` (list of
        (n_i,) arrays), as ln values from the same pieces the numpy law uses: Σ of an agent's
        terms is its ln β_i (:mod:`ltlabs.sim.start_torque` names the smallest)."""
        N = self.N
        poses = [r.link_poses(qi) for r, qi in zip(self.robots, q, strict=True)]
        centers = np.concatenate([p[0] for p in poses])
        rotations = np.concatenate([p[1] for p in poses])
        base = self.base0.copy()
        base[:, :2] = np.concatenate(q)[self.base_idx].reshape(N, 2)
        near = self._near_pairs(centers, self._sensing(base))
        G = self._add_pair_factors(np.zeros(N), near, centers, rotations)
        si = self.round.stay_agent
        manip_ln = np.zeros(N)
        manip, _ = self._add_manipulability_factors(manip_ln, q)
        return BetaFactors(
            near=near,
            pair_ln=np.zeros(0) if G is None else G.ln,
            workspace_ln=_disc_log_factors(base, self.ws_R2)[0],
            connectivity_ln=self._connectivity_factors(base)[0]
            if self.conn_i.size
            else np.zeros(0),
            stay_ln=_disc_log_factors(base[si] - self.round.stay_c, self.round.stay_R2)[0]
            if si.size
            else np.zeros(0),
            manipulability_ln=manip_ln,
            manipulability=manip,
            centers=centers,
            rotations=rotations,
            base=base,
        )

    def _sensing(self, base: F64) -> I64:
        """Indices (dense order i < j) of the agent pairs whose bases are within d_con_ij. Large
        teams: candidates from a k-d tree of the bases (no all-pairs distance)."""
        if self.use_tree:
            from scipy.spatial import cKDTree

            cand = cKDTree(base).query_pairs(self.d_con_max, output_type="ndarray")
            if not len(cand):
                return np.zeros(0, int)
            i, j = cand.min(axis=1), cand.max(axis=1)
            p = i * self.N - (i * (i + 1)) // 2 + (j - i - 1)
            e = base[i] - base[j]
            return np.sort(p[np.einsum("pd,pd->p", e, e) <= self.ap_dcon2[p]])
        e = base[self.ap_i] - base[self.ap_j]
        return np.flatnonzero(np.einsum("pd,pd->p", e, e) <= self.ap_dcon2)

    def _near_pairs(self, centers: F64, sensed: I64) -> NearPairs:
        """The pair factors that act: link pairs of sensed agents, own link pairs and link–region
        pairs whose bounding spheres are closer than ``activation``. The others are saturated
        (factor 1, no gradient: see :mod:`ltlabs.control.dbar`) and skipped."""
        ia, cand = self._range_pairs(sensed)
        ib = self.inter_b[cand]
        dc = centers[ia] - centers[ib]
        act = np.einsum("pd,pd->p", dc, dc) < self.inter_act2[cand]
        a_parts, b_parts, bars = [ia[act]], [ib[act]], [self.inter_bar[cand[act]]]
        acts, rhos = [self.inter_act[cand[act]]], [self.inter_rho[cand[act]]]
        n_inter = len(a_parts[0])
        if len(self.self_a):
            ds = centers[self.self_a] - centers[self.self_b]
            s_act = np.einsum("pd,pd->p", ds, ds) < self.self_act2
            a_parts.append(self.self_a[s_act])
            b_parts.append(self.self_b[s_act])
            bars.append(self.self_bar[s_act])
            acts.append(self.self_act[s_act])
            rhos.append(self.self_rho[s_act])
        region = self.round.reg_k[:0]
        if len(self.round.reg_link):
            dr = centers[self.round.reg_link] - self.round.reg_center
            r_act = np.einsum("pd,pd->p", dr, dr) < self.round.reg_act2
            a_parts.append(self.round.reg_link[r_act])
            region = self.round.reg_k[r_act]
            bars.append(self.round.reg_bar[r_act])
            acts.append(np.full(len(region), self.gains.activation))
            rhos.append(self.rho[self.round.reg_link[r_act]] + self.region_r[region])
        return NearPairs(
            a=np.concatenate(a_parts),
            b=np.concatenate(b_parts),
            region=region,
            bar=np.concatenate(bars),
            act=np.concatenate(acts),
            rho_sum=np.concatenate(rhos),
            n_inter=n_inter,
        )

    def _add_pair_factors(
        self, ln_beta: F64, near: NearPairs, centers: F64, rotations: F64
    ) -> PairFactors | None:
        """Add ln F of every acting pair (F = 1 − (1 − φ_a(Δ/Δ̄)) w(gap/a_ab),
        :mod:`ltlabs.control.dbar`) to ln β of the agents it belongs to (an inter-agent pair to
        both, an own pair once); return the pose gradients of ln F."""
        if not near.size:
            return None
        d, rk, pb = self.dim, near.region, near.b
        cb, Rb, sb = centers[pb], rotations[pb], self.semi[pb]
        if len(rk):
            cb = np.concatenate([cb, self.region_c[rk]])
            Rb = np.concatenate([Rb, np.broadcast_to(np.eye(d), (len(rk), d, d))])
            sb = np.concatenate([sb, np.repeat(self.region_r[rk][:, None], d, 1)])
        pa = near.a
        B = pair_barrier(centers[pa], rotations[pa], self.semi[pa], cb, Rb, sb)
        G = pair_log_factors(B, near.bar, centers[pa], cb, near.rho_sum, near.act)
        inter = slice(0, near.n_inter)
        ln_beta += np.bincount(self.link_agent[pa], weights=G.ln, minlength=self.N)
        ln_beta += np.bincount(self.link_agent[pb[inter]], weights=G.ln[inter], minlength=self.N)
        return G

    def _add_base_factors(self, ln_beta: F64, base: F64) -> tuple[F64, F64 | None]:
        """Add ln β_iw (workspace) and ln β_{ij,c} (connectivity) to ln β; return the gradient
        of each agent's ln β in its base position as (own term (N, d), connectivity terms)."""
        ln_w, G_own = _disc_log_factors(base, self.ws_R2)
        ln_beta += ln_w
        G_conn = None
        if self.conn_i.size:
            ln_c, G_conn = self._connectivity_factors(base)
            ln_beta += np.bincount(self.conn_i, weights=ln_c, minlength=self.N)
        self._add_stay_factors(ln_beta, base, G_own)
        return G_own, G_conn

    def _connectivity_factors(self, base: F64) -> tuple[F64, F64]:
        """ln β_{ij,c} of every connectivity term (i, j) = (``conn_i``, ``conn_j``) and its
        gradient in p_Bi (−∞ and zeros where the factor is ≤ 0: connectivity lost)."""
        e = base[self.conn_i] - base[self.conn_j]
        d2 = self.conn_d2
        fc, fpc = phi_conn(1.0 - np.einsum("pd,pd->p", e, e) / d2, self.conn_m)
        okc = fc > 0.0
        fs = np.where(okc, fc, 1.0)
        return np.where(okc, np.log(fs), _NEG_INF), np.where(okc, fpc / fs * (-2.0 / d2), 0.0)[
            :, None
        ] * e

    def _add_stay_factors(self, ln_beta: F64, base: F64, G_own: F64) -> None:
        """Add ln β_i,stay of the staying agents to ln β and its base gradient to ``G_own``."""
        si = self.round.stay_agent
        if not si.size:
            return
        ln_s, G_s = _disc_log_factors(base[si] - self.round.stay_c, self.round.stay_R2)
        ln_beta[si] += ln_s
        G_own[si] += G_s

    def _add_manipulability_factors(
        self, ln_beta: F64, q: Sequence[F64]
    ) -> tuple[F64, dict[int, F64]]:
        """Add ln (det J_i J_iᵀ)² to ln β; return det J Jᵀ of every agent and the gradient of
        its ln² for the agents where it varies."""
        ln_beta += self.const_ln_man
        man = self.const_man.copy()
        man_grad: dict[int, F64] = {}
        for i in self.varying_manip.tolist():
            m, gm = self.robots[i].manipulability(q[i])
            man[i] = m
            if m > 0.0:
                ln_beta[i] += 2.0 * np.log(m)
                man_grad[i] = 2.0 * gm / m
            else:
                ln_beta[i] = _NEG_INF
        return man, man_grad

    def _add_beta_gradient(
        self,
        grad: F64,
        w: F64,
        G_base: tuple[F64, F64 | None],
        man_grad: Mapping[int, F64],
        near: NearPairs,
        B: PairFactors | None,
        q: Sequence[F64],
        kin: Sequence[Kinematics] | None,
    ) -> None:
        """Add Σ_j w_j ∇_{q_i} ln β_j of every agent i to ``grad`` (team vector): the base
        factors through the base coordinates, the pair factors through the link frame
        Jacobians."""
        G_own, G_conn = G_base
        Gb = w[:, None] * G_own
        if G_conn is not None:
            wc = w[self.conn_i][:, None] * G_conn
            Gb += self._conn_scatter @ wc
        # p_B = (q_0, q_1[, h]): ∇_q of a base term is its x, y components (robot contract)
        grad[self.base_idx] += Gb[:, :2].ravel()
        for i, gm in man_grad.items():
            grad[self.q_off[i] : self.q_off[i + 1]] += w[i] * gm
        if not near.size:
            return
        assert B is not None  # rows act, so _add_pair_factors gave their factors
        pa, pb, nl = near.a, near.b, near.n_link
        inter = slice(0, near.n_inter)
        coef = w[self.link_agent[pa]]
        coef[inter] += w[self.link_agent[pb[inter]]]
        s = coef[:, None]  # B: gradients of ln F (pair_log_factors)
        links = np.concatenate([pa, pb])
        Gc = np.concatenate([s * B.d_ca, s[:nl] * B.d_cb[:nl]])
        Gw = np.concatenate([s * B.d_wa, s[:nl] * B.d_wb[:nl]])
        ag = self.link_agent[links]
        for i in np.unique(ag):
            mine = ag == i
            loc = links[mine] - self.l_off[i]
            if kin is None:  # Jacobians of the acting links only
                J_lin, J_ang = self.robots[i].link_jacobians(q[i], loc)
            else:
                J_lin, J_ang = kin[i].J_lin[loc], kin[i].J_ang[loc]
            grad[self.q_off[i] : self.q_off[i + 1]] += np.einsum(
                "pdn,pd->n", J_lin, Gc[mine]
            ) + np.einsum("pwn,pw->n", J_ang, Gw[mine])

    def _control_law(
        self, q: Sequence[F64], qa: F64, v_all: F64, c_hat: npt.ArrayLike, grad_all: F64
    ) -> tuple[F64, F64, F64]:
        """τ (eq. control law) and ĉ̇ (eq. adaptation law) of every agent, and ‖q_i‖."""
        g, N, ca = self.gains, self.N, self.coord_agent
        c_hat = np.asarray(c_hat, float)
        qn = np.sqrt(np.bincount(ca, weights=qa * qa, minlength=N))
        vv = np.bincount(ca, weights=v_all * v_all, minlength=N)
        c_dot = g.sigma * vv * qn
        tau_all = -grad_all - (c_hat * qn)[ca] * v_all - self.damping(q, v_all)
        if self.dim == 3:
            tau_all += np.concatenate([r.gravity(x) for r, x in zip(self.robots, q, strict=True)])
        return tau_all, c_dot, qn

    # ------------------------------------------------------------------ decentralized form
    def local_potential(
        self, i: int, q_i: npt.ArrayLike, others: Mapping[int, npt.ArrayLike]
    ) -> LocalPotential:
        """φ_i, β_i, γ_i and their gradients, computed by agent i from what it senses.

        ``others`` maps agent index → q_j for agents whose state i may receive; any whose base is
        beyond d_con_ij is ignored (agent i cannot sense it), so the result depends only on agents
        within the sensing radius.
        """
        g = self.gains
        k_i = self.robots[i].kinematics(q_i)
        kin_j = self._local_sensed(i, k_i, others)
        d_self = np.zeros(self.n[i])  # d ln β_i / d q_i
        d_nb = {j: np.zeros(self.n[j]) for j in kin_j}
        ln_beta = self._local_pair_terms(i, k_i, kin_j, 0.0, d_self, d_nb)
        ln_beta = self._local_base_terms(i, q_i, k_i, kin_j, ln_beta, d_self, d_nb)
        beta = float(np.exp(ln_beta))
        gamma, dgam = self._gamma(i, np.asarray(q_i, float))
        phi, dg, db = navigation(
            np.array(gamma), np.array(beta), k=g.k, rho=g.rho, E0=self.round.E0[i]
        )
        w = float(db) * beta
        return LocalPotential(
            phi=float(phi),
            beta=beta,
            gamma=gamma,
            grad_self=float(dg) * dgam + w * d_self,
            grad_neighbours={j: w * v for j, v in d_nb.items()},
        )

    def _local_sensed(
        self, i: int, k_i: Kinematics, others: Mapping[int, npt.ArrayLike]
    ) -> dict[int, Kinematics]:
        """Kinematics of the agents agent i senses (base within d_con_ij), by index, in order."""
        kin_j = {}
        for j, q_j in sorted(others.items()):
            if j == i:
                continue
            p_j = self.robots[j].base_position(q_j)
            if np.linalg.norm(k_i.base - p_j) <= self.d_con[i, j]:
                kin_j[j] = self.robots[j].kinematics(q_j)
        return kin_j

    def _local_rows(self, i: int, sensed: Sequence[int]) -> list[LocalRow]:
        """Agent i's pair factors: own links vs sensed agents' links, own monitored pairs,
        avoided regions, as (own link m, source j | i | −1 for a region, link l | region k,
        Δ̄, activation distance)."""
        g, r_i = self.gains, self.robots[i]
        L_i = len(r_i.link_names)
        rows = []  # (m, source, l_or_k, Δ̄, activation distance)
        for j in sensed:
            for m in range(L_i):
                for l in range(len(self.robots[j].link_names)):
                    a, b = self.l_off[i] + m, self.l_off[j] + l
                    p = np.flatnonzero(
                        ((self.inter_a == a) & (self.inter_b == b))
                        | ((self.inter_a == b) & (self.inter_b == a))
                    )[0]
                    rows.append((m, j, l, self.inter_bar[p], self.inter_act[p]))
        for p, (a, b) in enumerate(zip(self.self_a, self.self_b, strict=True)):
            if self.link_agent[a] == i:
                rows.append(
                    (a - self.l_off[i], i, b - self.l_off[i], self.self_bar[p], self.self_act[p])
                )
        for p, (a, k) in enumerate(zip(self.round.reg_link, self.round.reg_k, strict=True)):
            if self.link_agent[a] == i:
                rows.append((a - self.l_off[i], -1, k, self.round.reg_bar[p], g.activation))
        return rows

    def _local_pair_terms(
        self,
        i: int,
        k_i: Kinematics,
        kin_j: Mapping[int, Kinematics],
        ln_beta: float,
        d_self: F64,
        d_nb: dict[int, F64],
    ) -> float:
        """Add agent i's pair factors to ``ln_beta`` (returned) and their gradients to
        ``d_self`` (in q_i) and ``d_nb[j]`` (in q_j, the messages), in place."""
        d = self.dim
        rows = self._local_rows(i, list(kin_j))
        if rows:
            m_idx = np.array([r[0] for r in rows])
            cb, Rb, sb = [], [], []
            for _m, src, l, *_ in rows:
                if src == -1:
                    cb.append(self.region_c[l])
                    Rb.append(np.eye(d))
                    sb.append(np.full(d, self.region_r[l]))
                else:
                    kk = k_i if src == i else kin_j[src]
                    cb.append(kk.centers[l])
                    Rb.append(kk.rotations[l])
                    sb.append(self.semi[self.l_off[src] + l])
            cb_all = np.array(cb)
            bar = pair_barrier(
                k_i.centers[m_idx],
                k_i.rotations[m_idx],
                self.semi[self.l_off[i] + m_idx],
                cb_all,
                np.array(Rb),
                np.array(sb),
            )
            B = pair_log_factors(
                bar,
                np.array([r[3] for r in rows]),
                k_i.centers[m_idx],
                cb_all,
                self.rho[self.l_off[i] + m_idx] + np.array([np.max(x) for x in sb]),
                np.array([r[4] for r in rows]),
            )
            ln_beta += float(np.sum(B.ln))
            for p, (m, src, l, *_) in enumerate(rows):
                d_self += k_i.J_lin[m].T @ B.d_ca[p] + k_i.J_ang[m].T @ B.d_wa[p]
                if src == -1:
                    continue
                kk = k_i if src == i else kin_j[src]
                gb = kk.J_lin[l].T @ B.d_cb[p] + kk.J_ang[l].T @ B.d_wb[p]
                if src == i:
                    d_self += gb
                else:
                    d_nb[src] += gb
        return ln_beta

    def _local_base_terms(
        self,
        i: int,
        q_i: npt.ArrayLike,
        k_i: Kinematics,
        kin_j: Mapping[int, Kinematics],
        ln_beta: float,
        d_self: F64,
        d_nb: dict[int, F64],
    ) -> float:
        """Add agent i's workspace, stay, manipulability and connectivity factors to
        ``ln_beta`` (returned) and their gradients to ``d_self`` and ``d_nb``, in place."""
        r_i = self.robots[i]
        lw, gw = self._workspace(i, k_i.base, k_i.J_base)
        ln_beta += lw
        d_self += gw
        ls, gs = self._stay(i, k_i.base, k_i.J_base)
        ln_beta += ls
        d_self += gs
        cm = self.const_manip[i]
        m_val, gm = cm if cm is not None else r_i.manipulability(q_i)
        if m_val > 0.0:
            ln_beta += 2.0 * np.log(m_val)
            d_self += 2.0 * gm / m_val
        else:
            ln_beta = _NEG_INF
        for j in np.flatnonzero(self.must[i]).tolist():
            if j not in kin_j:
                ln_beta = _NEG_INF  # a must-stay neighbour out of range: connectivity lost
                continue
            lc, gc = self._connect(i, j, k_i.base, kin_j[j].base)
            ln_beta += lc
            d_self += gc @ k_i.J_base
            d_nb[j] -= gc @ kin_j[j].J_base
        return ln_beta

    def agent_torque(
        self,
        i: int,
        q_i: npt.ArrayLike,
        dq_i: npt.ArrayLike,
        c_hat_i: float,
        local: LocalPotential,
        messages: Mapping[int, F64],
    ) -> F64:
        """τ_i of eq. (control law):
        g_i − ∇_{q_i}φ_i − Σ_{j∈N_i} ∇_{q_i}φ_j − ĉ_i‖q_i‖q̇_i − Λ_i(q_i) q̇_i
        (Λ_i = λ_i I unless a light mode is capped, :mod:`ltlabs.control.scaling`).

        ``messages`` maps each sensed agent j to the ∇_{q_i}φ_j it sent (from its own
        :meth:`local_potential`).
        """
        q_i = np.asarray(q_i, float)
        v = np.asarray(dq_i, float)
        gr = local.grad_self + sum(messages.values(), np.zeros_like(q_i))
        grav = self.robots[i].gravity(q_i) if self.dim == 3 else 0.0
        tau: F64 = grav - gr - c_hat_i * np.linalg.norm(q_i) * v - self.damping.agent(i, q_i, v)
        return tau

    def adaptation(self, q_i: npt.ArrayLike, dq_i: npt.ArrayLike) -> float:
        """ĉ̇_i = σ_i ‖q̇_i‖² ‖q_i‖ (eq. adaptation law)."""
        v = np.asarray(dq_i, float)
        return self.gains.sigma * float(v @ v) * float(np.linalg.norm(q_i))
