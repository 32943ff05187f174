"""Two views of the compiled control law (:mod:`ltlabs.control.kernel`) besides the team's τ: one
agent's potential with its messages, and every factor of β. Both run the kernel's own compiled
steps on the :class:`~ltlabs.control.team_kernel.TeamKernel`'s tables and work arrays, so the law
is written once (the numpy form is the tests' oracle, ``tests/control/reference_law.py``):

- :func:`agent_potential`: φ_i, β_i, γ_i, ∇_{q_i}φ_i and the messages ∇_{q_j}φ_i of agent i from
  its own state and the states it senses (``TeamController.local_potential``): the team pass
  (the kernel's ``evaluate_team``) at the configuration agent i sees, then its step 8
  (``beta_gradient``) again with the weight of agent i alone (w_j = 0 for j ≠ i), which is
  Σ_j w_j ∇ ln β_j = w_i ∇ ln β_i;
- :func:`factor_values`: ln of every factor of every β_i (``TeamController.beta_factors``): each
  factor kind's compiled function (``pair_factors``, ``base_factors``, ``stay_factors``) applied
  to one row or term at a time, so that each sum holds one factor.

Agents agent i does not sense are placed :data:`FAR` away (beyond every sensing radius): their
terms in β_i are exactly 1 and their own values are not read.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ltlabs.control.evaluation import BetaFactors, LocalPotential, NearPairs
from ltlabs.control.kernel import (
    base_factors,
    beta_gradient,
    evaluate_team,
    pair_factors,
    stay_factors,
)

if TYPE_CHECKING:
    from ltlabs.control.tables import F64, ManipulabilityTables, Outputs, TeamTables
    from ltlabs.control.team_kernel import TeamKernel

__all__ = ["FAR", "agent_potential", "factor_values"]

#: [m] where the agents agent i does not sense are put (x and y of their bases, apart by FAR)
FAR = 1e7


@dataclass
class TeamPass:
    """What steps 1–7 of the kernel left in the work arrays: the row counts, the sensed pairs,
    the outputs and the manipulability tables of this pass."""

    S: int
    P: int
    n_inter: int
    n_link: int
    out: Outputs
    man: ManipulabilityTables


def team_pass(kern: TeamKernel, q_all: F64, v_all: F64, c_hat: F64) -> TeamPass:
    """The kernel's evaluation (``evaluate_team``, the simulator's one call, already loaded in a
    run) on its own work arrays, and the row counts it left: rows [0, n_inter) pair links of two
    agents, [n_inter, n_link) of one agent, [n_link, P) a link with a region (row b = −1); the
    first unwritten row keeps the −1 it is given here."""
    rows = kern.work[1]
    rows[0][:] = -1
    man: ManipulabilityTables = (*kern.man[:2], kern.man_val.copy(), *kern.man[3:])
    N, nq = kern.N, kern.nq
    out: Outputs = (
        np.empty(nq),
        np.empty(N),
        np.empty(N),
        np.empty(N),
        np.empty(N),
        np.empty(nq),
        np.empty(N),
        *kern.scratch,
    )
    S = evaluate_team(q_all, v_all, c_hat, kern.K, kern.R, kern.C, kern.work, man, out)
    row_a, row_b = rows[0], rows[1]
    P = int(np.argmax(row_a < 0)) if np.any(row_a < 0) else len(row_a)
    n_link = int(np.count_nonzero(row_b[:P] >= 0))
    link_agent = kern.C[0][2]
    own = link_agent[row_a[:n_link]] == link_agent[row_b[:n_link]]
    n_inter = int(np.argmax(own)) if np.any(own) else n_link
    return TeamPass(int(S), P, n_inter, n_link, out, man)


def _team_vector(kern: TeamKernel, i: int, q_i: F64, others: Mapping[int, npt.ArrayLike]) -> F64:
    """The team configuration agent i sees: its own q_i, the others it may receive, the rest
    :data:`FAR` away."""
    q_all = np.zeros(kern.nq)
    for j in range(kern.N):
        sl = slice(int(kern.q_off[j]), int(kern.q_off[j + 1]))
        if j == i:
            q_all[sl] = q_i
        elif j in others:
            q_all[sl] = np.asarray(others[j], float)
        else:
            q_all[sl] = 0.0
            q_all[sl.start : sl.start + 2] = FAR * (1.0 + j), FAR
    return q_all


def agent_potential(
    kern: TeamKernel, i: int, q_i: npt.ArrayLike, others: Mapping[int, npt.ArrayLike]
) -> LocalPotential:
    """φ_i, β_i, γ_i and their gradients computed by agent i from what it senses (agents in
    ``others`` whose base is beyond d_con_ij are not sensed), by the compiled law."""
    q_i = np.asarray(q_i, float)
    q_all = _team_vector(kern, i, q_i, {j: q for j, q in others.items() if j != i})
    N, nq = kern.N, kern.nq
    tp = team_pass(kern, q_all, np.zeros(nq), np.zeros(N))
    _tau, _c_dot, beta, gamma, phi, _grad, _qn, G_own, G_conn, dphi_dg, dphi_db = tp.out
    q_off, l_off, link_agent, _ca, scale2, goal = kern.C[0][:6]
    conn_i, conn_j = kern.C[0][8], kern.C[0][9]
    w = np.zeros(N)
    w[i] = dphi_db[i] * beta[i]  # agent i's weight alone: Σ_j w_j ∇ ln β_j = w_i ∇ ln β_i
    grad = np.zeros(nq)
    sl = slice(int(q_off[i]), int(q_off[i + 1]))
    grad[sl] = dphi_dg[i] * 2.0 * scale2[sl] * (q_all[sl] - goal[sl])
    _T, rows, _semi, _rc, _g, _bo, G = kern.work
    kin = kern.K[2]
    pairs = (tp.P, tp.n_inter, tp.n_link, rows, G, kin[4], kin[5])
    beta_gradient(
        w, q_off, l_off, link_agent, G_own, G_conn, conn_i, conn_j, tp.man[1], pairs, grad
    )
    tables: TeamTables = kern.ctrl.tables
    ap_i, ap_j = tables.ap_i, tables.ap_j
    sensed = kern.sensed[: tp.S]
    nb = [int(ap_j[p]) if ap_i[p] == i else int(ap_i[p]) for p in sensed if i in (ap_i[p], ap_j[p])]
    return LocalPotential(
        phi=float(phi[i]),
        beta=float(beta[i]),
        gamma=float(gamma[i]),
        grad_self=grad[sl].copy(),
        grad_neighbours={
            j: grad[int(q_off[j]) : int(q_off[j + 1])].copy() for j in sorted(nb) if j in others
        },
    )


def factor_values(kern: TeamKernel, q: Sequence[npt.ArrayLike]) -> BetaFactors:
    """ln of every factor of every agent's β_i at configuration ``q`` (list of (n_i,) arrays),
    each from its own compiled function; Σ of an agent's factors is its ln β_i."""
    dim = kern.d
    N, nq = kern.N, kern.nq
    q_all = np.ascontiguousarray(np.concatenate([np.asarray(x, float) for x in q]))
    tp = team_pass(kern, q_all, np.zeros(nq), np.zeros(N))
    rows = kern.work[1]
    P, n_link = tp.P, tp.n_link
    near = NearPairs(
        a=rows[0][:P].copy(),
        b=rows[1][:n_link].copy(),
        region=rows[2][n_link:P].copy(),
        bar=rows[3][:P].copy(),
        act=rows[4][:P].copy(),
        rho_sum=rows[5][:P].copy(),
        n_inter=tp.n_inter,
    )
    base = kern.K[4]
    workspace_ln, conn_ln, stay_ln = _base_log_factors(kern, base)
    K = kern.kinematics
    return BetaFactors(
        near=near,
        pair_ln=_pair_log_factors(kern, P),
        workspace_ln=workspace_ln,
        connectivity_ln=conn_ln,
        stay_ln=stay_ln,
        manipulability_ln=tp.man[0].copy(),
        manipulability=tp.man[2].copy(),
        centers=K.centers[: kern.Lt, :dim].copy(),
        rotations=K.rotations[: kern.Lt, :dim, :dim].copy(),
        base=base.copy(),
        dphi_dgamma=tp.out[9].copy(),
    )


def _pair_log_factors(kern: TeamKernel, P: int) -> F64:
    """ln F of each of the first ``P`` rows of the last team pass (``pair_factors`` on one row
    at a time: the ln β of its agent is that row's ln F)."""
    _T, rows, _semi, _rc, g, bar_out, G = kern.work
    link_agent = kern.C[0][2]
    out = np.zeros(P)
    for p in range(P):
        one, ln = slice(p, p + 1), np.zeros(kern.N)
        row, inputs, values, grads = (_rows(x, one) for x in (rows, g, bar_out, G))
        pair_factors(1, 0, link_agent, row, inputs, values, ln, grads)
        out[p] = ln[link_agent[rows[0][p]]]
    return out


def _base_log_factors(kern: TeamKernel, base: F64) -> tuple[F64, F64, F64]:
    """ln β_iw of every agent, ln β_{ij,c} of every connectivity term and ln β_i,stay of every
    stay at the bases ``base`` (``base_factors``, ``stay_factors`` on one term at a time)."""
    N, d = base.shape
    ws_R2, conn_i, conn_j, conn_d2, conn_m = kern.C[0][7:]
    stay_agent, stay_c, stay_R2 = kern.C[2]
    none_i, none_f = np.zeros(0, np.int64), np.zeros(0)
    ws = np.zeros(N)
    G_own = np.empty((N, d))
    base_factors(base, base, ws_R2, none_i, none_i, none_f, none_f, ws, G_own, np.empty((0, d)))
    no_disc = np.full(N, np.inf)  # ln(1 − e²/∞) = 0: the workspace factor drops out
    no_disc.flags.writeable = False  # as the kernel's ws_R2: the same compiled signature
    conn = np.zeros(len(conn_i))
    for k in range(len(conn_i)):
        ln, one = np.zeros(N), slice(k, k + 1)
        term = (conn_i[one], conn_j[one], conn_d2[one], conn_m[one])
        base_factors(base, base, no_disc, *term, ln, G_own, np.empty((1, d)))
        conn[k] = ln[conn_i[k]]
    stay = np.zeros(len(stay_agent))
    for s in range(len(stay_agent)):
        ln, one = np.zeros(N), slice(s, s + 1)
        stay_factors(base, stay_agent[one], stay_c[one], stay_R2[one], ln, np.zeros((N, d)))
        stay[s] = ln[stay_agent[s]]
    return ws, conn, stay


def _rows(arrays: tuple[F64, ...], one: slice) -> tuple[F64, ...]:
    """Row ``one`` of every array of a row tuple (views)."""
    return tuple(a[one] for a in arrays)
