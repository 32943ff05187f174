"""The typed tables of the compiled control law (:mod:`ltlabs.control.kernel`): the team's
(:class:`TeamTables`, built once per controller) and the names of the tuples the ``@njit``
functions take (numba takes tuples of arrays, not objects; the aliases say which tuple is which,
in the order :class:`ltlabs.control.team_kernel.TeamKernel` builds them). No numba here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from ltlabs.control.params import Gains
    from ltlabs.control.scaling import TeamDamping
    from ltlabs.robots.robot import Robot

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
#: the kinematic tables of ``TeamKinematics`` (``tables_j``, ``tables_l``)
Tables = tuple[npt.NDArray[np.generic], ...]
#: ap_start, ap_count, inter_a, inter_b, inter_bar, inter_act, inter_rho, inter_act2
InterPairTable = tuple[I64, I64, I64, I64, F64, F64, F64, F64]
#: self_a, self_b, self_bar, self_act, self_rho, self_act2
OwnPairTable = tuple[I64, I64, F64, F64, F64, F64]
#: (inter-agent pairs, own pairs, (bounding radius ρ of every link,))
PairTables = tuple[InterPairTable, OwnPairTable, tuple[F64]]
#: g_start, g_count, g_reach2, group_of, order, axis_at, region_c, reach, axis (``region_groups``)
RegionGroups = tuple[I64, I64, F64, I64, I64, F64, F64, float, int]
#: reg_link, reg_k, reg_center, reg_act2, reg_bar, activation, region_r, region groups
RegionTables = tuple[I64, I64, F64, F64, F64, float, F64, RegionGroups]
#: row_a, row_b, row_reg, row_bar, row_act, row_rho (the acting pair factors, :func:`near_rows`)
Rows = tuple[I64, I64, I64, F64, F64, F64]
#: ca, Ra, sa, cb, Rb, sb (barrier inputs of the rows)
BarrierInputs = tuple[F64, F64, F64, F64, F64, F64]
#: value, d_ca, d_wa, d_cb, d_wb (barrier outputs of the rows)
BarrierOutputs = tuple[F64, F64, F64, F64, F64]
#: gca, gwa, gcb, gwb (pose gradients of ln F of the rows)
PoseGradients = tuple[F64, F64, F64, F64]
#: oR, ot, rotations, centers, J_lin, J_ang (``TeamKinematics`` buffers)
KinematicsBuffers = tuple[F64, F64, F64, F64, F64, F64]
#: ln (det)², ∇ ln (det)², det, varying agents, task rows, number of task rows, Lt
ManipulabilityTables = tuple[F64, F64, F64, I64, I64, I64, int]
#: q_off, l_off, link_agent, coord_agent, scale2, goal, E0, ws_R2, conn_i, conn_j, conn_d2, conn_m
LawTables = tuple[I64, I64, I64, I64, F64, F64, F64, F64, I64, I64, F64, F64]
#: (law tables, (k, ρ, σ, λ), (stay_agent, stay_c, stay_R2))
Constants = tuple[LawTables, tuple[float, float, float, float], tuple[I64, F64, F64]]
#: tables_j, tables_l, kinematics buffers, base0, base, (ap_i, ap_j, ap_dcon2), sensed, d
KinematicsInputs = tuple[
    Tables,
    Tables,
    KinematicsBuffers,
    F64,
    F64,
    tuple[I64, I64, F64],
    I64,
    int,
]
#: pair tables, rows, semi-axes, region centres, barrier inputs, barrier outputs, gradients
Work = tuple[PairTables, Rows, F64, F64, BarrierInputs, BarrierOutputs, PoseGradients]
#: (kinematics buffers of the true and the sensed rows, sensed bases, offset of the sensed rows)
ViewTables = tuple[KinematicsBuffers, F64, int]
#: tau, c_dot, beta, gamma, phi, grad, q_norm, G_own, G_conn, dphi_dg, dphi_db
Outputs = tuple[F64, F64, F64, F64, F64, F64, F64, F64, F64, F64, F64]


@dataclass(frozen=True, eq=False)
class TeamTables:
    """The team's tables of the law, built once per controller (``TeamController.tables``, from
    the :class:`~ltlabs.robots.team.Team` and the gains): what the compiled kernel's driver
    reads, typed, instead of the controller's attributes. Arrays over agents (N), coordinates
    (Σ n_i), links (Lt), agent pairs i < j (``ap_*``, dense order), candidate inter-agent link
    pairs (``inter_*``, by agent pair from ``ap_start``, ``ap_count``), monitored own pairs
    (``self_*``) and connectivity terms (``conn_*``: i must stay connected to j); ``*_bar`` Δ̄,
    ``*_act`` activation distances, ``*_rho`` bounding-radius sums, ``*_act2`` the squared
    centre distance from which a pair's factor is exactly 1 (``ltlabs.control.dbar``)."""

    N: int
    dim: int
    robots: list[Robot]
    gains: Gains
    damping: TeamDamping
    q_off: I64
    l_off: I64
    link_agent: I64
    coord_agent: I64
    base0: F64  # (N, d) base position at q = 0 (the base height in 3-D)
    semi: F64  # (Lt, d) link semi-axes
    rho: F64  # (Lt,) bounding-sphere radius of every link
    region_c: F64  # (K, d)
    region_r: F64  # (K,)
    d_B: F64  # (N,) d̄_B
    ws_R2: F64  # (N,) (r0 − d̄_B)²: the workspace factor's disc
    ap_i: I64
    ap_j: I64
    ap_dcon2: F64
    ap_start: I64
    ap_count: I64
    inter_a: I64
    inter_b: I64
    inter_bar: F64
    inter_act: F64
    inter_rho: F64
    inter_act2: F64
    self_a: I64
    self_b: I64
    self_bar: F64
    self_act: F64
    self_rho: F64
    self_act2: F64
    conn_i: I64
    conn_j: I64
    conn_d2: F64
    conn_m: F64  # degree m of 1 − (1 − η/d_con²)^m
    const_ln_man: F64  # (N,) ln (det J Jᵀ)² of the agents where it is constant (0 elsewhere)
    const_man: F64  # (N,) their det J Jᵀ (nan elsewhere)
    varying_manip: I64  # the agents whose det J Jᵀ varies

    def split(self, y_q: F64) -> list[F64]:
        """The per-agent views of a team vector of coordinates."""
        return [y_q[self.q_off[i] : self.q_off[i + 1]] for i in range(self.N)]
