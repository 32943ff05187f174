"""The whole team's controller evaluation (``TeamController.evaluate``) as compiled numba calls.

The law, written once (its numpy oracle is ``tests/control/reference_law.py``), in the named
steps, each a small ``@njit`` function:

1. ``team_kinematics_into`` (:mod:`ltlabs.robots.compiled`): link frames and Jacobians;
2. :func:`base_positions`, :func:`sense`: p_Bi and the agent pairs within d_con_ij (every
   pair up to ``SWEEP_AGENTS`` agents; above, sort and sweep along the axis of larger spread);
3. :func:`near_rows`: the acting pair factors (link pairs of sensed agents, own monitored pairs,
   link–region pairs closer than their activation distance), gathered as barrier rows;
4. the barrier Δ of every row with its pose gradients (the geometry layer's ``pair_barrier``:
   compiled per-row functions when ``ltlabs.geometry.compiled`` provides them, else the numpy
   ``pair_barrier`` between two compiled calls);
5. :func:`pair_factors`: ln F and its gradients (``control/dbar.py:pair_log_factors``);
6. :func:`base_factors`: workspace and connectivity factors; :func:`stay_factors`: the stay
   factor of an agent whose round keeps it in its region; manipulability (computed by the
   robot in Python for the agents where det J Jᵀ varies, passed in);
7. :func:`navigation_values`: φ_i and its partials (``control/navigation.py``, same Horner form);
8. :func:`beta_gradient`: Σ_j w_j ∇_{q_i} ln β_j through the base coordinates and the Jacobians;
9. :func:`control_law`: τ (eq. control law, the λ I part of the damping) and ĉ̇ (eq. adaptation
   law). The capped damping of light modes and gravity (3-D) are Pinocchio calls and are added
   by the caller.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ltlabs.geometry.compiled import barrier_row_2d, barrier_row_3d
from ltlabs.geometry.jit import njit  # numba, with the shared cache (jit.py)
from ltlabs.robots.compiled import team_kinematics_into

if TYPE_CHECKING:  # the names of the typed tables (numba takes tuples of arrays)
    from ltlabs.control.tables import (
        F64,
        I64,
        BarrierInputs,
        BarrierOutputs,
        Constants,
        InterPairTable,
        KinematicsBuffers,
        KinematicsInputs,
        ManipulabilityTables,
        Outputs,
        PairTables,
        PoseGradients,
        RegionGroups,
        RegionTables,
        Rows,
        Tables,
        ViewTables,
        Work,
    )

NEG_INF = -np.inf
#: teams above this many agents find their sensed pairs by sort and sweep (:func:`sense`)
SWEEP_AGENTS = 32


# ---------------------------------------------------------------------------- saturations
@njit(cache=True, inline="always")
def phi_a(u: float) -> tuple[float, float]:
    """Cubic saturation 1 − (1 − u)³ on [0, 1] and its slope (``control/saturation.py``)."""
    if u < 0.0:
        return 0.0, 0.0
    w = min(max(1.0 - u, 0.0), 1.0)
    return 1.0 - w * w * w, 3.0 * w * w


@njit(cache=True, inline="always")
def phi_c(u: float) -> tuple[float, float]:
    """Quintic smoothstep clipped to [0, 1] and its slope (``control/saturation.py``)."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u), 30.0 * u * u * (1.0 - u) * (1.0 - u)


@njit(cache=True, inline="always")
def phi_conn(u: float, m: float) -> tuple[float, float]:
    """Connectivity saturation 1 − (1 − u)^m on [0, 1] and its slope (``control/saturation.py``)."""
    if u < 0.0:
        return 0.0, 0.0
    w = min(max(1.0 - u, 0.0), 1.0)
    return 1.0 - w**m, m * w ** (m - 1.0)


# ---------------------------------------------------------------------------- 2. sensing
@njit(cache=True)
def base_positions(q_all: F64, q_off: I64, base0: F64, base: F64) -> None:
    """p_Bi = (q_i0, q_i1[, base height]) (the robot contract: base coordinates first)."""
    for i in range(base.shape[0]):
        for k in range(base.shape[1]):
            base[i, k] = base0[i, k]
        base[i, 0] = q_all[q_off[i]]
        base[i, 1] = q_all[q_off[i] + 1]


@njit(cache=True)
def sense(base: F64, ap_i: I64, ap_j: I64, ap_dcon2: F64, sensed: I64) -> int:
    """Indices (dense order i < j, ascending) of the agent pairs within d_con_ij into ``sensed``;
    their count.

    Sort and sweep along the horizontal axis (x or y) of the larger spread of the bases: only
    pairs closer than the largest d_con_ij along it are tested, O(N log N + N·neighbours) for
    teams spread over more than d_con instead of all N(N−1)/2 pairs (above :data:`SWEEP_AGENTS`
    agents; measured on the swap scenarios, same minutes: 24 agents 2.2 µs all pairs, 3.4 µs
    sweep; 100 agents 26.7 µs all pairs, 16.1 µs sweep). The dense index of pair (i, j), i < j, is
    i N − i(i+1)/2 + j − i − 1 (``ap_i``, ``ap_j`` are ``np.triu_indices(N, 1)``)."""
    N, d = base.shape
    if N <= SWEEP_AGENTS:  # every pair: fewer operations than sorting for small teams
        S = 0
        for p in range(len(ap_i)):
            e2 = 0.0
            for k in range(d):
                x = base[ap_i[p], k] - base[ap_j[p], k]
                e2 += x * x
            if e2 <= ap_dcon2[p]:
                sensed[S] = p
                S += 1
        return S
    reach = np.sqrt(np.max(ap_dcon2))
    spread_x = np.max(base[:, 0]) - np.min(base[:, 0])
    spread_y = np.max(base[:, 1]) - np.min(base[:, 1])
    axis = 0 if spread_x >= spread_y else 1
    order = np.argsort(base[:, axis])
    S = 0
    for a in range(N):
        u = order[a]
        xu = base[u, axis]
        for b in range(a + 1, N):
            w = order[b]
            if base[w, axis] - xu > reach:
                break
            i, j = (u, w) if u < w else (w, u)
            p = i * N - (i * (i + 1)) // 2 + j - i - 1
            e2 = 0.0
            for k in range(d):
                x = base[i, k] - base[j, k]
                e2 += x * x
            if e2 <= ap_dcon2[p]:
                sensed[S] = p
                S += 1
    sensed[:S].sort()
    return S


@njit(cache=True)
def sense_views(
    base: F64, base_s: F64, ap_i: I64, ap_j: I64, ap_dcon2: F64, T0: InterPairTable, centers: F64,
    d: int, off: int, sensed: I64, rows: Rows,
) -> tuple[int, int]:  # fmt: skip
    """Sensing noise on the neighbours only: agent i sees agent j at its sensed base p̃_Bj and
    links (the rows ``off`` + m of ``centers``), itself at the true ones. Each link pair of two
    agents gives one row per agent that senses the other (‖p_Bi − p̃_Bj‖ ≤ d_con_ij): own link
    first, the other's sensed copy second, a factor of ln β_i alone (like an own pair, so the
    gradient reaches j through the Jacobian of its sensed copy: the message ∇_{q_j}φ_i that i
    computes). Returns (S, D): agent pairs sensed by either agent into ``sensed``, rows
    written."""
    ap_start, ap_count, inter_a, inter_b, inter_bar, inter_act, inter_rho, inter_act2 = T0
    row_a, row_b, row_reg, row_bar, row_act, row_rho = rows
    S = 0
    D = 0
    for p in range(len(ap_i)):
        seen = False
        for view in range(2):
            me, other = (ap_i[p], ap_j[p]) if view == 0 else (ap_j[p], ap_i[p])
            e2 = 0.0
            for k in range(d):
                x = base[me, k] - base_s[other, k]
                e2 += x * x
            if e2 > ap_dcon2[p]:
                continue
            seen = True
            for c in range(ap_start[p], ap_start[p] + ap_count[p]):
                own, oth = (inter_a[c], inter_b[c]) if view == 0 else (inter_b[c], inter_a[c])
                s2 = 0.0
                for k in range(d):
                    x = centers[own, k] - centers[off + oth, k]
                    s2 += x * x
                if s2 < inter_act2[c]:
                    row_a[D], row_b[D], row_reg[D] = own, off + oth, -1
                    row_bar[D], row_act[D], row_rho[D] = inter_bar[c], inter_act[c], inter_rho[c]
                    D += 1
        if seen:
            sensed[S] = p
            S += 1
    return S, D


# ---------------------------------------------------------------------------- 3. near rows
@njit(cache=True, inline="always")
def _dist2(c: F64, a: int, b: int, d: int) -> float:
    s = 0.0
    for k in range(d):
        x = c[a, k] - c[b, k]
        s += x * x
    return s


@njit(cache=True)
def near_rows(
    centers: F64, d: int, sensed: I64, S: int, T: PairTables, R: RegionTables, rows: Rows, base: F64
) -> tuple[int, int, int]:
    """Gather the acting pair factors as rows: link a, link b (−1 for a region row), region (−1
    for a link row), Δ̄, activation distance, sum of the bounding radii. Returns (P, n_inter,
    n_link).

    Link–region pairs are visited through :func:`region_groups` (``R[7]``): per agent the
    regions near its base p_B (``base``), O(N·nearby regions) instead of every link against
    every avoided region (100 paper agents: 19,600 pairs an evaluation)."""
    (ap_start, ap_count, inter_a, inter_b, inter_bar, inter_act, inter_rho, inter_act2) = T[0]
    self_a, self_b, self_bar, self_act, self_rho, self_act2 = T[1]
    rho = T[2][0]
    row_a, row_b, row_reg, row_bar, row_act, row_rho = rows
    P = 0
    for s in range(S):
        p = sensed[s]
        for c in range(ap_start[p], ap_start[p] + ap_count[p]):
            a, b = inter_a[c], inter_b[c]
            if _dist2(centers, a, b, d) < inter_act2[c]:
                row_a[P], row_b[P], row_reg[P] = a, b, -1
                row_bar[P], row_act[P], row_rho[P] = inter_bar[c], inter_act[c], inter_rho[c]
                P += 1
    n_inter = P
    for c in range(len(self_a)):
        a, b = self_a[c], self_b[c]
        if _dist2(centers, a, b, d) < self_act2[c]:
            row_a[P], row_b[P], row_reg[P] = a, b, -1
            row_bar[P], row_act[P], row_rho[P] = self_bar[c], self_act[c], self_rho[c]
            P += 1
    n_link = P
    P = _region_rows(centers, d, R, rho, rows, base, P)
    return P, n_inter, n_link


@njit(cache=True, inline="always")
def _region_rows(
    centers: F64, d: int, R: RegionTables, rho: F64, rows: Rows, base: F64, P: int
) -> int:
    """:func:`near_rows`' link–region rows from row ``P`` on; the new row count. The pairs are
    grouped by (agent i, region k) in pair order: only the groups of :func:`_near_groups`, and
    of those only the groups whose bound ‖p_Bi − p_k‖ < d̄_B,i + max activation distance holds
    (a link centre is within d̄_B,i of p_Bi, so outside it no pair of the group acts)."""
    reg_link, reg_k, reg_center, reg_act2, reg_bar, activation, region_r = R[:7]
    g_start, g_count, g_reach2, _group_of, order, _axis_at, region_c, _reach, axis = R[7]
    row_a, row_b, row_reg, row_bar, row_act, row_rho = rows
    cand = np.empty(max(len(order), 1), np.int64)
    for i in range(base.shape[0]):
        m = _near_groups(i, base[i, axis], R[7], cand)
        for t in range(m):
            gi = cand[t]
            k = reg_k[g_start[gi]]
            e2 = 0.0
            for x in range(d):
                y = base[i, x] - region_c[k, x]
                e2 += y * y
            if e2 >= g_reach2[gi]:
                continue
            for c in range(g_start[gi], g_start[gi] + g_count[gi]):
                a = reg_link[c]
                e2 = 0.0
                for x in range(d):
                    y = centers[a, x] - reg_center[c, x]
                    e2 += y * y
                if e2 < reg_act2[c]:
                    row_a[P], row_b[P], row_reg[P] = a, -1, k
                    row_bar[P], row_act[P] = reg_bar[c], activation
                    row_rho[P] = rho[a] + region_r[k]
                    P += 1
    return P


@njit(cache=True, inline="always")
def _near_groups(i: int, b: float, G: RegionGroups, cand: I64) -> int:
    """The groups (agent i, region k) of the regions within the largest group reach of agent
    i's base coordinate ``b`` along the sorted axis, into ``cand`` in pair order; their count."""
    _g_start, _g_count, _g_reach2, group_of, order, axis_at, _region_c, reach, _axis = G
    lo = np.searchsorted(axis_at, b - reach)
    hi = np.searchsorted(axis_at, b + reach, side="right")
    m = 0
    for t in range(lo, hi):
        gi = group_of[i, order[t]]
        if gi >= 0:
            cand[m] = gi
            m += 1
    for t in range(1, m):  # insertion sort (a few groups): pair order, as a full scan
        g_t, u = cand[t], t - 1
        while u >= 0 and cand[u] > g_t:
            cand[u + 1] = cand[u]
            u -= 1
        cand[u + 1] = g_t
    return m


@njit(cache=True)
def gather_rows(
    P: int, centers: F64, rotations: F64, semi: F64, region_c: F64, region_r: F64, rows: Rows,
    g: BarrierInputs,
) -> None:  # fmt: skip
    """The barrier inputs of rows [0, P): (ca, Ra, sa, cb, Rb, sb) into the arrays ``g``."""
    row_a, row_b, row_reg = rows[0], rows[1], rows[2]
    ca, Ra, sa, cb, Rb, sb = g
    d = ca.shape[1]
    for p in range(P):
        a = row_a[p]
        for x in range(d):
            ca[p, x] = centers[a, x]
            sa[p, x] = semi[a, x]
            for y in range(d):
                Ra[p, x, y] = rotations[a, x, y]
        b = row_b[p]
        if b >= 0:
            for x in range(d):
                cb[p, x] = centers[b, x]
                sb[p, x] = semi[b, x]
                for y in range(d):
                    Rb[p, x, y] = rotations[b, x, y]
        else:
            k = row_reg[p]
            for x in range(d):
                cb[p, x] = region_c[k, x]
                sb[p, x] = region_r[k]
                for y in range(d):
                    Rb[p, x, y] = 1.0 if x == y else 0.0


# ---------------------------------------------------------------------------- 5. pair factors
@njit(cache=True)
def pair_factors(
    P: int, n_inter: int, link_agent: I64, rows: Rows, g: BarrierInputs, bar_out: BarrierOutputs,
    ln_beta: F64, G: PoseGradients,
) -> None:  # fmt: skip
    """ln F of every row (F = 1 − (1 − φ_a(Δ/Δ̄)) w(gap/a), ``dbar.pair_log_factors``) added to
    ln β of its agents (an inter-agent row to both); its pose gradients into ``G``."""
    row_a, row_b = rows[0], rows[1]
    row_bar, row_act, row_rho = rows[3], rows[4], rows[5]
    ca, cb = g[0], g[3]
    value, d_ca, d_wa, d_cb, d_wb = bar_out
    gca, gwa, gcb, gwb = G
    d = ca.shape[1]
    nw = d_wa.shape[1]
    for p in range(P):
        dist2 = 0.0
        for x in range(d):
            e = ca[p, x] - cb[p, x]
            dist2 += e * e
        dist = np.sqrt(dist2)
        act, rs, bar = row_act[p], row_rho[p], row_bar[p]
        u = 1.0 if dist >= rs + 2.0 * act else (dist - rs - act) / act
        s, ds = phi_c(u)
        w, dw = 1.0 - s, -ds
        f, fp = phi_a(value[p] / bar)
        F = 1.0 - (1.0 - f) * w
        if F > 0.0:
            ln = np.log(F)
            k_delta = w * fp / (bar * F)
            k_gap = -(1.0 - f) * dw / (act * F)
        else:
            ln = NEG_INF
            k_delta = 0.0
            k_gap = 0.0
        inv = 1.0 / dist if dist > 0.0 else 1.0
        for x in range(d):
            gc = k_gap * (ca[p, x] - cb[p, x]) * inv
            gca[p, x] = k_delta * d_ca[p, x] + gc
            gcb[p, x] = k_delta * d_cb[p, x] - gc
        for x in range(nw):
            gwa[p, x] = k_delta * d_wa[p, x]
            gwb[p, x] = k_delta * d_wb[p, x]
        ln_beta[link_agent[row_a[p]]] += ln
        if p < n_inter:
            ln_beta[link_agent[row_b[p]]] += ln


# ---------------------------------------------------------------------------- 6. base factors
@njit(cache=True)
def disc_log_factor(e2: float, R2: float) -> tuple[float, float]:
    """ln(1 − e2/R2) of a disc factor (workspace β_iw, stay β_i,stay: e2 = ‖p_Bi − c‖², R2 the
    disc's squared radius) and k with ∇_{p_Bi} ln = k (p_Bi − c); (−∞, 0) outside the disc."""
    val = 1.0 - e2 / R2
    if val > 0.0:
        return np.log(val), -2.0 / (R2 * val)
    return NEG_INF, 0.0


@njit(cache=True)
def base_factors(
    base: F64, base_other: F64, ws_R2: F64, conn_i: I64, conn_j: I64, conn_d2: F64, conn_m: F64,
    ln_beta: F64, G_own: F64, G_conn: F64,
) -> None:  # fmt: skip
    """ln β_iw (workspace) and ln β_{ij,c} (connectivity) added to ln β; their base gradients.
    Agent i's connectivity factor reads its own base from ``base`` and neighbour j's from
    ``base_other`` (the same array without sensing noise; the sensed bases with it)."""
    N, d = base.shape
    for i in range(N):
        b2 = 0.0
        for x in range(d):
            b2 += base[i, x] * base[i, x]
        ln, k = disc_log_factor(b2, ws_R2[i])
        ln_beta[i] += ln
        for x in range(d):
            G_own[i, x] = k * base[i, x]
    for c in range(len(conn_i)):
        i, j = conn_i[c], conn_j[c]
        e2 = 0.0
        for x in range(d):
            e = base[i, x] - base_other[j, x]
            e2 += e * e
        fc, fpc = phi_conn(1.0 - e2 / conn_d2[c], conn_m[c])
        if fc > 0.0:
            ln_beta[i] += np.log(fc)
            k = fpc / fc * (-2.0 / conn_d2[c])
        else:
            ln_beta[i] += NEG_INF
            k = 0.0
        for x in range(d):
            G_conn[c, x] = k * (base[i, x] - base_other[j, x])


@njit(cache=True)
def stay_factors(
    base: F64, stay_agent: I64, stay_c: F64, stay_R2: F64, ln_beta: F64, G_own: F64
) -> None:
    """ln β_i,stay = ln(1 − ‖p_Bi − c_r‖² / (r − d̄_Bi)²) of every agent that stays in region r
    this round (its source and target), added to ln β and to the own base gradient ``G_own``."""
    d = base.shape[1]
    for s in range(len(stay_agent)):
        i = stay_agent[s]
        e2 = 0.0
        for x in range(d):
            e = base[i, x] - stay_c[s, x]
            e2 += e * e
        ln, k = disc_log_factor(e2, stay_R2[s])
        ln_beta[i] += ln
        for x in range(d):
            G_own[i, x] += k * (base[i, x] - stay_c[s, x])


@njit(cache=True)
def _det_adj(A: F64, r: int) -> tuple[float, F64]:
    """det A and adj A of the symmetric positive semidefinite r×r ``A`` (``Robot.manipulability``:
    cofactors for r = 3, else det·A⁻¹, or the eigen-decomposition where A is singular)."""
    adj = np.empty((r, r))
    if r == 3:
        a, b, c = A[0, 0], A[0, 1], A[0, 2]
        d, e, f = A[1, 0], A[1, 1], A[1, 2]
        g, h, i = A[2, 0], A[2, 1], A[2, 2]
        c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
        adj[0, 0], adj[0, 1], adj[0, 2] = c00, c * h - b * i, b * f - c * e
        adj[1, 0], adj[1, 1], adj[1, 2] = c01, a * i - c * g, c * d - a * f
        adj[2, 0], adj[2, 1], adj[2, 2] = c02, b * g - a * h, a * e - b * d
        return a * c00 + b * c01 + c * c02, adj
    det = np.linalg.det(A)
    tr = 0.0
    for k in range(r):
        tr += A[k, k]
    if det > 1e-10 * max(tr, 1e-300) ** r:
        return det, det * np.linalg.inv(A)
    w, V = np.linalg.eigh(A)
    for x in range(r):
        for y in range(r):
            acc = 0.0
            for k in range(r):
                p = 1.0
                for m in range(r):
                    if m != k:
                        p *= w[m]
                acc += V[x, k] * p * V[y, k]
            adj[x, y] = acc
    return det, adj


@njit(cache=True)
def manipulability_factors(M: ManipulabilityTables, q_off: I64, J_lin: F64, J_ang: F64) -> None:
    """det J_i J_iᵀ on the task rows and ln (det)², ∇ ln (det)² of the agents where it varies
    (``Robot.manipulability``: ∂det/∂q_k = 2 Σ_c G_c · ∂J_c/∂q_k, G = adj(J Jᵀ) J, with
    ∂J_c/∂q_k = (ω_k × v_c, ω_k × ω_c) for k ≤ c and (ω_c × v_k, 0) for k > c along the chain;
    columns off the end effector's chain are 0 and drop out)."""
    ln_man, man_grad, man, varying, rows, n_rows, Lt = M
    J6 = np.empty((6, J_lin.shape[2]))
    for i in varying:
        e = Lt + i
        n = q_off[i + 1] - q_off[i]
        for x in range(3):
            for col in range(n):
                J6[x, col] = J_lin[e, x, col]
                J6[3 + x, col] = J_ang[e, x, col]
        r = n_rows[i]
        Jr = np.empty((r, n))
        for x in range(r):
            for col in range(n):
                Jr[x, col] = J6[rows[i, x], col]
        A = np.empty((r, r))
        for x in range(r):
            for y in range(r):
                acc = 0.0
                for col in range(n):
                    acc += Jr[x, col] * Jr[y, col]
                A[x, y] = acc
        det, adj = _det_adj(A, r)
        G = np.ascontiguousarray(adj) @ Jr
        G6 = np.zeros((6, n))
        for x in range(r):
            for col in range(n):
                G6[rows[i, x], col] = G[x, col]
        o = q_off[i]
        man[i] = det
        if not det > 0.0:
            ln_man[i] = NEG_INF
            for col in range(n):
                man_grad[o + col] = 0.0
            continue
        ln_man[i] = 2.0 * np.log(det)
        for k in range(n):  # ∇ ln det² = 2 ∇det / det with ∇det = 2 Σ_c G_c · ∂J_c/∂q_k
            man_grad[o + k] = 4.0 * _det_slope(J6, G6, k, n) / det


@njit(cache=True, inline="always")
def _det_slope(J6: F64, G6: F64, k: int, n: int) -> float:
    """Σ_c G_c · ∂J_c/∂q_k (:func:`manipulability_factors`) for the 6-row Jacobian ``J6`` and
    G = adj(J Jᵀ) J on its rows ``G6``."""
    wk0, wk1, wk2 = J6[3, k], J6[4, k], J6[5, k]
    acc = 0.0
    for c in range(n):
        g0, g1, g2 = G6[0, c], G6[1, c], G6[2, c]
        u0, u1, u2 = J6[3, c], J6[4, c], J6[5, c]
        if c >= k:  # g_c · (ω_k × v_c) + h_c · (ω_k × ω_c)
            v0, v1, v2 = J6[0, c], J6[1, c], J6[2, c]
            acc += g0 * (wk1 * v2 - wk2 * v1)
            acc += g1 * (wk2 * v0 - wk0 * v2)
            acc += g2 * (wk0 * v1 - wk1 * v0)
            acc += G6[3, c] * (wk1 * u2 - wk2 * u1)
            acc += G6[4, c] * (wk2 * u0 - wk0 * u2)
            acc += G6[5, c] * (wk0 * u1 - wk1 * u0)
        else:  # g_c · (ω_c × v_k)
            v0, v1, v2 = J6[0, k], J6[1, k], J6[2, k]
            acc += g0 * (u1 * v2 - u2 * v1)
            acc += g1 * (u2 * v0 - u0 * v2)
            acc += g2 * (u0 * v1 - u1 * v0)
    return acc


# ---------------------------------------------------------------------------- 7. navigation
@njit(cache=True)
def navigation_values(
    gamma: F64, beta: F64, k: float, rho: float, E0: F64, phi: F64, dphi_dg: F64, dphi_db: F64
) -> None:
    """φ_i, ∂φ/∂γ, ∂φ/∂β (``control/navigation.py``; inf and zero derivatives where β ≤ 0)."""
    k_int = k == np.floor(k) and k >= 1.0
    for i in range(len(gamma)):
        g = gamma[i]
        if not beta[i] > 0.0:
            phi[i], dphi_dg[i], dphi_db[i] = np.inf, 0.0, 0.0
            continue
        b = beta[i]
        s = (g**k + rho * b) ** (1.0 / k)
        if k_int:
            # s − γ = ρβ / Σ_{m<k} s^{k−1−m} γ^m (Horner in s): no cancellation when γ^k ≫ ρβ
            total, g_m = 0.0, 1.0
            for _ in range(int(k)):
                total = total * s + g_m
                g_m = g_m * g
            D = rho * b / total
        else:
            D = s - g
        s_1k = s ** (1.0 - k)
        ds_dg = g ** (k - 1.0) * s_1k
        ds_db = (rho / k) * s_1k
        phi[i] = E0[i] * g / D
        dphi_dg[i] = E0[i] * (s - g * ds_dg) / (D * D)
        dphi_db[i] = -E0[i] * g * ds_db / (D * D)


# ---------------------------------------------------------------------------- 8. β gradient
@njit(cache=True)
def beta_gradient(
    w: F64, q_off: I64, l_off: I64, link_agent: I64, G_own: F64, G_conn: F64, conn_i: I64,
    conn_j: I64, man_grad: F64, pairs: tuple[int, int, int, Rows, PoseGradients, F64, F64],
    grad: F64,
) -> None:  # fmt: skip
    """Σ_j w_j ∇_{q_i} ln β_j of every agent into ``grad``: base factors through the base
    coordinates, manipulability, and the pair factors through the link frame Jacobians."""
    N = len(w)
    for i in range(N):
        o = q_off[i]
        grad[o] += w[i] * G_own[i, 0]
        grad[o + 1] += w[i] * G_own[i, 1]
        for c in range(o, q_off[i + 1]):
            grad[c] += w[i] * man_grad[c]
    for c in range(len(conn_i)):
        i, j = conn_i[c], conn_j[c]
        wc = w[i]
        for x in range(2):  # ∇_q of a base term: its x, y components
            grad[q_off[i] + x] += wc * G_conn[c, x]
            grad[q_off[j] + x] -= wc * G_conn[c, x]
    P, n_inter, n_link, rows, G, J_lin, J_ang = pairs
    row_a, row_b = rows[0], rows[1]
    gca, gwa, gcb, gwb = G
    d = gca.shape[1]
    nw = gwa.shape[1]
    a0 = 2 if nw == 1 else 0  # planar: the rate about z is row 2 of the angular Jacobian
    for p in range(P):
        a = row_a[p]
        ia = link_agent[a]
        coef = w[ia]
        if p < n_inter:
            coef += w[link_agent[row_b[p]]]
        oa, na = q_off[ia], q_off[ia + 1] - q_off[ia]
        _add_link_gradient(grad, oa, na, J_lin, J_ang, a, coef, gca, gwa, p, d, nw, a0)
        if p < n_link:
            b = row_b[p]
            ib = link_agent[b]
            ob, nb = q_off[ib], q_off[ib + 1] - q_off[ib]
            _add_link_gradient(grad, ob, nb, J_lin, J_ang, b, coef, gcb, gwb, p, d, nw, a0)


@njit(cache=True, inline="always")
def _add_link_gradient(
    grad: F64, o: int, n: int, J_lin: F64, J_ang: F64, m: int, coef: float, gc: F64, gw: F64,
    p: int, d: int, nw: int, a0: int,
) -> None:  # fmt: skip
    for col in range(n):
        acc = 0.0
        for x in range(d):
            acc += J_lin[m, x, col] * gc[p, x]
        for x in range(nw):
            acc += J_ang[m, a0 + x, col] * gw[p, x]
        grad[o + col] += coef * acc


# ---------------------------------------------------------------------------- 9. control law
@njit(cache=True)
def control_law(
    q_all: F64, v_all: F64, c_hat: F64, q_off: I64, grad: F64, sigma: float, lambda_: float,
    tau: F64, c_dot: F64, q_norm: F64,
) -> None:  # fmt: skip
    """τ = −∇ − ĉ_i‖q_i‖q̇_i − λ q̇_i (eq. control law without g and the capped damping) and
    ĉ̇_i = σ ‖q̇_i‖² ‖q_i‖ (eq. adaptation law)."""
    for i in range(len(c_hat)):
        qq = 0.0
        vv = 0.0
        for c in range(q_off[i], q_off[i + 1]):
            qq += q_all[c] * q_all[c]
            vv += v_all[c] * v_all[c]
        qn = np.sqrt(qq)
        q_norm[i] = qn
        c_dot[i] = sigma * vv * qn
        k = c_hat[i] * qn + lambda_
        for c in range(q_off[i], q_off[i + 1]):
            tau[c] = -grad[c] - k * v_all[c]


@njit(cache=True)
def capped_damping_force(M: F64, lambda_: float, rate_cap: float, v: F64, out: F64) -> None:
    """Λ(q) q̇ with Λ = V diag(min(λ, κ m_k)) Vᵀ, M = V diag(m_k) Vᵀ (``control/scaling.py``
    ``capped_damping``) into ``out``."""
    m, V = np.linalg.eigh(M)
    n = len(v)
    for k in range(n):
        gain = min(lambda_, rate_cap * m[k])
        proj = 0.0
        for r in range(n):
            proj += V[r, k] * v[r]
        for r in range(n):
            out[r] += gain * proj * V[r, k]


# ---------------------------------------------------------------------------- the two halves
@njit(cache=True)
def prepare(
    q_all: F64, q_off: I64, d: int, KJ: Tables, KL: Tables, kin: KinematicsBuffers, base0: F64,
    base: F64, A: tuple[I64, I64, F64], sensed: I64, T: PairTables, R: RegionTables, rows: Rows,
    semi: F64, region_c: F64, g: BarrierInputs,
) -> tuple[int, int, int, int]:  # fmt: skip
    """Steps 1–3: kinematics, sensing, acting rows and their barrier inputs; returns
    (S, P, n_inter, n_link)."""
    oR, ot, cR, cp, J_lin, J_ang = kin
    team_kinematics_into(q_all, q_off, KJ, KL, oR, ot, cR, cp, J_lin, J_ang)
    base_positions(q_all, q_off, base0, base)
    S = sense(base, A[0], A[1], A[2], sensed)
    P, n_inter, n_link = near_rows(cp, d, sensed, S, T, R, rows, base)
    gather_rows(P, cp, cR, semi, region_c, R[6], rows, g)
    return S, P, n_inter, n_link


@njit(cache=True)
def finish(
    counts: tuple[int, int, int], q_all: F64, v_all: F64, c_hat: F64, C: Constants, rows: Rows,
    g: BarrierInputs, bar_out: BarrierOutputs, G: PoseGradients, kin: KinematicsBuffers, base: F64,
    base_other: F64, man: ManipulabilityTables, out: Outputs,
) -> None:  # fmt: skip
    """Steps 5–9 from the barrier values of the rows; fills ``out`` (``base_other``: the
    neighbours' bases as sensed, :func:`base_factors`)."""
    P, n_inter, n_link = counts
    (q_off, l_off, link_agent, coord_agent, scale2, goal, E0, ws_R2) = C[0][:8]
    (conn_i, conn_j, conn_d2, conn_m) = C[0][8:]
    k, rho, sigma, lambda_ = C[1]
    ln_man, man_grad = man[0], man[1]
    tau, c_dot, beta, gamma, phi, grad, q_norm, G_own, G_conn, dphi_dg, dphi_db = out
    N = len(c_hat)
    ln_beta = ln_man.copy()
    pair_factors(P, n_inter, link_agent, rows, g, bar_out, ln_beta, G)
    base_factors(base, base_other, ws_R2, conn_i, conn_j, conn_d2, conn_m, ln_beta, G_own, G_conn)
    stay_agent, stay_c, stay_R2 = C[2]
    stay_factors(base, stay_agent, stay_c, stay_R2, ln_beta, G_own)
    for i in range(N):
        beta[i] = np.exp(ln_beta[i])
        gamma[i] = 0.0
    for c in range(len(q_all)):
        e = q_all[c] - goal[c]
        gamma[coord_agent[c]] += scale2[c] * e * e
    navigation_values(gamma, beta, k, rho, E0, phi, dphi_dg, dphi_db)
    w = dphi_db * beta  # coefficient of ∇ ln β_i in ∇φ_i
    for c in range(len(q_all)):
        grad[c] = dphi_dg[coord_agent[c]] * 2.0 * scale2[c] * (q_all[c] - goal[c])
    pairs = (P, n_inter, n_link, rows, G, kin[4], kin[5])
    beta_gradient(w, q_off, l_off, link_agent, G_own, G_conn, conn_i, conn_j, man_grad, pairs, grad)
    control_law(q_all, v_all, c_hat, q_off, grad, sigma, lambda_, tau, c_dot, q_norm)


# ---------------------------------------------------------------------------- 4. barriers
@njit(cache=True)
def barrier_rows(P: int, g: BarrierInputs, bar_out: BarrierOutputs) -> None:
    """Δ and its pose gradients of rows [0, P) (``ltlabs.geometry.compiled``, the compiled
    twins of ``pair_barrier(kind="auto")``)."""
    ca, Ra, sa, cb, Rb, sb = g
    value, d_ca, d_wa, d_cb, d_wb = bar_out
    for p in range(P):
        if ca.shape[1] == 2:
            barrier_row_2d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb)
        else:
            barrier_row_3d(p, ca, Ra, sa, cb, Rb, sb, value, d_ca, d_wa, d_cb, d_wb)


@njit(cache=True)
def evaluate_team(
    q_all: F64, v_all: F64, c_hat: F64, K: KinematicsInputs, R: RegionTables, C: Constants,
    work: Work, man: ManipulabilityTables, out: Outputs,
) -> int:  # fmt: skip
    """The whole evaluation (steps 1–9) in one call; returns the number of sensed agent pairs."""
    KJ, KL, kin, base0, base, A, sensed, d = K
    T, rows, semi, region_c, g, bar_out, G = work
    S: int  # (numba's njit is untyped for mypy: the count's type, no code)
    S, P, n_inter, n_link = prepare(
        q_all, C[0][0], d, KJ, KL, kin, base0, base, A, sensed, T, R, rows, semi, region_c, g
    )
    barrier_rows(P, g, bar_out)
    manipulability_factors(man, C[0][0], kin[4], kin[5])
    counts = (P, n_inter, n_link)
    finish(counts, q_all, v_all, c_hat, C, rows, g, bar_out, G, kin, base, base, man, out)
    return S


@njit(cache=True)
def evaluate_team_views(
    q_all: F64, q_sensed: F64, v_all: F64, c_hat: F64, K: KinematicsInputs, V: ViewTables,
    R: RegionTables, C: Constants, work: Work, man: ManipulabilityTables, out: Outputs,
) -> int:  # fmt: skip
    """:func:`evaluate_team` with sensing noise on the neighbours only: every agent's own terms
    (own links and pairs, regions, workspace, stay, singularity, γ_i, its law) at the true
    ``q_all``, the neighbours it senses at ``q_sensed`` (:func:`sense_views`). The kinematics
    of both go into one table of link rows, the sensed copy of row m at ``off + m``."""
    KJ, KL, _kin, base0, base, A, sensed, d = K
    kin, base_s, off = V
    T, rows, semi, region_c, g, bar_out, G = work
    q_off = C[0][0]
    oR, ot, cR, cp, J_lin, J_ang = kin
    team_kinematics_into(q_all, q_off, KJ, KL, oR, ot, cR[:off], cp[:off], J_lin[:off], J_ang[:off])
    team_kinematics_into(
        q_sensed, q_off, KJ, KL, oR, ot, cR[off:], cp[off:], J_lin[off:], J_ang[off:]
    )
    base_positions(q_all, q_off, base0, base)
    base_positions(q_sensed, q_off, base0, base_s)
    S: int
    S, D = sense_views(base, base_s, A[0], A[1], A[2], T[0], cp, d, off, sensed, rows)
    rest = (rows[0][D:], rows[1][D:], rows[2][D:], rows[3][D:], rows[4][D:], rows[5][D:])
    P, _n_inter, n_link = near_rows(cp, d, sensed, 0, T, R, rest, base)  # own pairs, regions
    P += D
    n_link += D
    gather_rows(P, cp, cR, semi, region_c, R[6], rows, g)
    barrier_rows(P, g, bar_out)
    manipulability_factors(man, q_off, J_lin, J_ang)
    counts = (P, 0, n_link)
    finish(counts, q_all, v_all, c_hat, C, rows, g, bar_out, G, kin, base, base_s, man, out)
    return S
