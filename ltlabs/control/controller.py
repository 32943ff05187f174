"""The paper's decentralized controller (Section IV): γ_i, β_i, φ_i, τ_i and ĉ̇_i.

The law is written once, in the compiled kernel (:mod:`ltlabs.control.kernel`, numba, built on
first use), and read three ways:

- :meth:`TeamController.evaluate`: the whole team at once in one compiled call; what the
  simulator calls;
- :meth:`TeamController.local_potential` / :meth:`TeamController.agent_torque`: agent i alone,
  called with its own state and the states of the agents it senses (base within d_con), and with
  the messages ∇_{q_i}φ_j those agents send it: the decentralized form of eq. (control law),
  the kernel for one agent (:mod:`ltlabs.control.compiled_views`);
- :meth:`TeamController.beta_factors`: every factor of β_i (:mod:`ltlabs.sim.start_torque`).

The same law in numpy, written independently, is the tests' oracle
(``tests/control/reference_law.py``); tests prove the three equal to it.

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

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ltlabs.control.dbar import activation_bars, inter_activation, reach, self_activation, self_bar
from ltlabs.control.evaluation import BetaFactors, LocalPotential, TeamEval
from ltlabs.control.params import Gains
from ltlabs.control.round import F64, I64, RoundSetup, round_setup
from ltlabs.control.saturation import connectivity_degree
from ltlabs.control.scaling import TeamDamping
from ltlabs.control.tables import TeamTables
from ltlabs.geometry import pair_barrier

if TYPE_CHECKING:
    from ltlabs.control.team_kernel import TeamKernel
    from ltlabs.robots.robot import Robot
    from ltlabs.robots.team import Team

#: agent i's pair factors in the numpy oracle's ``local_potential``: (own link m, source j | i |
#: −1 for a region, link l | region k, Δ̄, activation distance)
LocalRow = tuple[int, int, int, float, float]

# ln of a factor ≤ 0 (collision, connectivity loss, singularity): β_i = 0, outside D_i.
_NEG_INF = -np.inf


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
        self._build_pairs()
        self._build_sensing()
        self._build_manipulability()
        # Λ_i(q) q̇_i: λ_i I, capped along light modes (ltlabs.control.scaling)
        self.damping = TeamDamping(self.robots, g.lambda_, g.damping_rate_cap, self.q_off)
        self.tables = self._tables()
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

    def _tables(self) -> TeamTables:
        """The team's tables of the law as one typed, frozen object (what the kernel reads)."""
        names = [f.name for f in dataclasses.fields(TeamTables)]
        return TeamTables(**{n: getattr(self, n) for n in names})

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

    def beta_factors(self, q: Sequence[npt.ArrayLike]) -> BetaFactors:
        """Every factor of every agent's β_i (paper eq. betas) at configuration ``q`` (list of
        (n_i,) arrays) as ln values, each from the kernel's own function of its kind: Σ of an
        agent's terms is its ln β_i (:mod:`ltlabs.sim.start_torque` names the smallest)."""
        from ltlabs.control.compiled_views import factor_values

        return factor_values(self.kernel, q)

    # ------------------------------------------------------------------ decentralized form
    def local_potential(
        self, i: int, q_i: npt.ArrayLike, others: Mapping[int, npt.ArrayLike]
    ) -> LocalPotential:
        """φ_i, β_i, γ_i and their gradients, computed by agent i from what it senses: the
        compiled law for agent i alone (:func:`ltlabs.control.compiled_views.agent_potential`).

        ``others`` maps agent index → q_j for agents whose state i may receive; any whose base is
        beyond d_con_ij is ignored (agent i cannot sense it), so the result depends only on agents
        within the sensing radius.
        """
        from ltlabs.control.compiled_views import agent_potential

        return agent_potential(self.kernel, i, q_i, others)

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
