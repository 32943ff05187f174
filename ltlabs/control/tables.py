"""The names of the typed tables the compiled control law reads (:mod:`ltlabs.control.kernel`).

numba takes tuples of arrays, not objects; these aliases say which tuple is which, in the order
:class:`ltlabs.control.team_kernel.TeamKernel` builds them. Types only: no numba here.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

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
