"""The control law in numpy: the oracle the compiled kernel (:mod:`ltlabs.control.kernel`) is
tested against. Not shipped: the law lives once, in the kernel; this is the same equations
written independently (vectorised numpy over the acting pairs, the geometry layer's numpy
``pair_barrier``, Pinocchio's ``Robot.manipulability`` and kinematics), for tests only.

- :func:`evaluate_reference`: the whole team (``TeamController.evaluate``'s twin);
- :func:`local_potential`: agent i alone from what it senses (``TeamController.local_potential``'s
  twin), and :func:`evaluate_views` the team from the agents' own views (sensing noise);
- :func:`beta_factors`: every factor of β_i (``TeamController.beta_factors``'s twin).

The factors are those of the module docstring of :mod:`ltlabs.control.controller`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ltlabs.control.controller import LocalRow, TeamController
from ltlabs.control.dbar import PairFactors, pair_log_factors
from ltlabs.control.evaluation import BetaFactors, LocalPotential, NearPairs, TeamEval
from ltlabs.control.navigation import navigation
from ltlabs.control.round import F64, I64
from ltlabs.control.saturation import phi_conn
from ltlabs.geometry import pair_barrier

if TYPE_CHECKING:
    from ltlabs.robots.robot import Kinematics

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


def _gamma(ctrl: TeamController, i: int, q: F64) -> tuple[float, F64]:
    e = q - ctrl.round.goals[i]
    s2 = ctrl.round.scale2[i]
    return float(np.sum(s2 * e * e)), 2.0 * s2 * e


def _workspace(ctrl: TeamController, i: int, p: F64, Jb: F64) -> tuple[float, F64]:
    """ln β_iw and its gradient in q_i."""
    return _disc_log_factor(p, ctrl.ws_R2[i], Jb)


def _stay(ctrl: TeamController, i: int, p: F64, Jb: F64) -> tuple[float, F64]:
    """ln β_i,stay and its gradient in q_i (0 and zeros when agent i does not stay)."""
    s = np.flatnonzero(ctrl.round.stay_agent == i)
    if not s.size:
        return 0.0, np.zeros(Jb.shape[1])
    return _disc_log_factor(p - ctrl.round.stay_c[s[0]], ctrl.round.stay_R2[s[0]], Jb)


def _connect(ctrl: TeamController, i: int, j: int, pi: F64, pj: F64) -> tuple[float, F64]:
    """ln β_{ij,c} and d ln / d p_Bi (d ln / d p_Bj is its negative)."""
    d2 = ctrl.d_con[i, j] ** 2
    e = pi - pj
    u = 1.0 - float(e @ e) / d2
    m = ctrl.conn_m[np.flatnonzero((ctrl.conn_i == i) & (ctrl.conn_j == j))[0]]
    f_arr, fp_arr = phi_conn(np.array(u), m)
    f, fp = float(f_arr), float(fp_arr)
    if f <= 0.0:
        return _NEG_INF, np.zeros_like(e)
    return np.log(f), (fp / f) * (-2.0 / d2) * e


def evaluate_reference(
    ctrl: TeamController,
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
        return evaluate_views(ctrl, q, dq, c_hat, q_sensed)
    g, N = ctrl.gains, ctrl.N
    if kin is None:
        poses = [r.link_poses(qi) for r, qi in zip(ctrl.robots, q, strict=True)]
        centers = np.concatenate([p[0] for p in poses])
        rotations = np.concatenate([p[1] for p in poses])
    else:
        centers = np.concatenate([k.centers for k in kin])
        rotations = np.concatenate([k.rotations for k in kin])
    qa = np.concatenate(q)
    base = ctrl.base0.copy()
    base[:, :2] = qa[ctrl.base_idx].reshape(N, 2)
    sensed = sensing(ctrl, base)
    near = _near_pairs(ctrl, centers, sensed)
    ln_beta = np.zeros(N)
    B = _add_pair_factors(ctrl, ln_beta, near, centers, rotations)
    G_base = _add_base_factors(ctrl, ln_beta, base)
    man, man_grad = _add_manipulability_factors(ctrl, ln_beta, q)
    beta = np.exp(ln_beta)
    err = qa - ctrl.round.goal_all
    gamma = np.bincount(ctrl.coord_agent, weights=ctrl.round.scale2_all * err * err, minlength=N)
    phi, dphi_dg, dphi_db = navigation(gamma, beta, k=g.k, rho=g.rho, E0=ctrl.round.E0)
    w = dphi_db * beta  # coefficient of ∇ ln β_i in ∇φ_i
    grad_all = (dphi_dg[ctrl.coord_agent] * 2.0 * ctrl.round.scale2_all) * err
    _add_beta_gradient(ctrl, grad_all, w, G_base, man_grad, near, B, q, kin)
    tau_all, c_dot, qn = _control_law(ctrl, q, qa, np.concatenate(dq), c_hat, grad_all)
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
        sensed_pairs=np.stack([ctrl.ap_i[sensed], ctrl.ap_j[sensed]], axis=1),
        manipulability=man,
        q_norm=qn,
        q_off=ctrl.q_off,
    )


def evaluate_views(
    ctrl: TeamController,
    q: Sequence[npt.ArrayLike],
    dq: Sequence[npt.ArrayLike],
    c_hat: npt.ArrayLike,
    q_sensed: Sequence[npt.ArrayLike],
) -> TeamEval:
    """The team under sensing noise on neighbours only, by the decentralized law itself:
    agent i computes :meth:`local_potential` from its true q_i and the sensed q̃_j of the
    others, and τ_i (:meth:`agent_torque`) from the messages ∇_{q_i}φ_j each agent j
    computed in its own view. The kernel's ``evaluate_raw(q, q̇, ĉ, q_sensed)`` equals it."""
    N = ctrl.N
    q = [np.asarray(x, float) for x in q]
    c_hat = np.asarray(c_hat, float)
    local = [
        local_potential(ctrl, i, q[i], {j: q_sensed[j] for j in range(N) if j != i})
        for i in range(N)
    ]
    taus, grads = [], []
    for i in range(N):
        msgs = {j: local[j].grad_neighbours[i] for j in range(N) if i in local[j].grad_neighbours}
        taus.append(ctrl.agent_torque(i, q[i], dq[i], float(c_hat[i]), local[i], msgs))
        grads.append(local[i].grad_self + sum(msgs.values(), np.zeros_like(q[i])))
    pairs = [
        (i, j)
        for i in range(N)
        for j in range(i + 1, N)
        if j in local[i].grad_neighbours or i in local[j].grad_neighbours
    ]
    poses = [r.link_poses(qi) for r, qi in zip(ctrl.robots, q, strict=True)]
    base = ctrl.base0.copy()
    base[:, :2] = np.concatenate(q)[ctrl.base_idx].reshape(N, 2)
    return TeamEval(
        tau_all=np.concatenate(taus),
        c_hat_dot=np.array([ctrl.adaptation(q[i], dq[i]) for i in range(N)]),
        beta=np.array([lp.beta for lp in local]),
        gamma=np.array([lp.gamma for lp in local]),
        phi=np.array([lp.phi for lp in local]),
        grad_all=np.concatenate(grads),
        centers=np.concatenate([p[0] for p in poses]),
        rotations=np.concatenate([p[1] for p in poses]),
        base=base,
        sensed_pairs=np.array(pairs, int).reshape(-1, 2),
        manipulability=np.array(
            [r.manipulability(x)[0] for r, x in zip(ctrl.robots, q, strict=True)]
        ),
        q_norm=np.array([np.linalg.norm(x) for x in q]),
        q_off=ctrl.q_off,
    )


def beta_factors(ctrl: TeamController, q: Sequence[F64]) -> BetaFactors:
    """Every factor of every agent's β_i (paper eq. betas) at configuration ``q`` (list of
    (n_i,) arrays), as ln values from the same pieces the numpy law uses: Σ of an agent's
    terms is its ln β_i (:mod:`ltlabs.sim.start_torque` names the smallest)."""
    N = ctrl.N
    poses = [r.link_poses(qi) for r, qi in zip(ctrl.robots, q, strict=True)]
    centers = np.concatenate([p[0] for p in poses])
    rotations = np.concatenate([p[1] for p in poses])
    base = ctrl.base0.copy()
    base[:, :2] = np.concatenate(q)[ctrl.base_idx].reshape(N, 2)
    near = _near_pairs(ctrl, centers, sensing(ctrl, base))
    G = _add_pair_factors(ctrl, np.zeros(N), near, centers, rotations)
    si = ctrl.round.stay_agent
    manip_ln = np.zeros(N)
    manip, _ = _add_manipulability_factors(ctrl, manip_ln, q)
    g, zero = ctrl.gains, [np.zeros_like(x) for x in q]
    ev = evaluate_reference(ctrl, q, zero, np.zeros(N))
    return BetaFactors(
        near=near,
        pair_ln=np.zeros(0) if G is None else G.ln,
        workspace_ln=_disc_log_factors(base, ctrl.ws_R2)[0],
        connectivity_ln=_connectivity_factors(ctrl, base)[0] if ctrl.conn_i.size else np.zeros(0),
        stay_ln=_disc_log_factors(base[si] - ctrl.round.stay_c, ctrl.round.stay_R2)[0]
        if si.size
        else np.zeros(0),
        manipulability_ln=manip_ln,
        manipulability=manip,
        centers=centers,
        rotations=rotations,
        base=base,
        dphi_dgamma=navigation(ev.gamma, ev.beta, k=g.k, rho=g.rho, E0=ctrl.round.E0)[1],
    )


def sensing(ctrl: TeamController, base: F64) -> I64:
    """Indices (dense order i < j) of the agent pairs whose bases are within d_con_ij. Large
    teams: candidates from a k-d tree of the bases (no all-pairs distance)."""
    if ctrl.N > KD_TREE_AGENTS or getattr(ctrl, "use_tree", False):  # a test forces the tree
        from scipy.spatial import cKDTree

        cand = cKDTree(base).query_pairs(float(ctrl.d_con.max()), output_type="ndarray")
        if not len(cand):
            return np.zeros(0, int)
        i, j = cand.min(axis=1), cand.max(axis=1)
        p = i * ctrl.N - (i * (i + 1)) // 2 + (j - i - 1)
        e = base[i] - base[j]
        return np.sort(p[np.einsum("pd,pd->p", e, e) <= ctrl.ap_dcon2[p]])
    e = base[ctrl.ap_i] - base[ctrl.ap_j]
    return np.flatnonzero(np.einsum("pd,pd->p", e, e) <= ctrl.ap_dcon2)


def _near_pairs(ctrl: TeamController, centers: F64, sensed: I64) -> NearPairs:
    """The pair factors that act: link pairs of sensed agents, own link pairs and link–region
    pairs whose bounding spheres are closer than ``activation``. The others are saturated
    (factor 1, no gradient: see :mod:`ltlabs.control.dbar`) and skipped."""
    ia, cand = ctrl._range_pairs(sensed)
    ib = ctrl.inter_b[cand]
    dc = centers[ia] - centers[ib]
    act = np.einsum("pd,pd->p", dc, dc) < ctrl.inter_act2[cand]
    a_parts, b_parts, bars = [ia[act]], [ib[act]], [ctrl.inter_bar[cand[act]]]
    acts, rhos = [ctrl.inter_act[cand[act]]], [ctrl.inter_rho[cand[act]]]
    n_inter = len(a_parts[0])
    if len(ctrl.self_a):
        ds = centers[ctrl.self_a] - centers[ctrl.self_b]
        s_act = np.einsum("pd,pd->p", ds, ds) < ctrl.self_act2
        a_parts.append(ctrl.self_a[s_act])
        b_parts.append(ctrl.self_b[s_act])
        bars.append(ctrl.self_bar[s_act])
        acts.append(ctrl.self_act[s_act])
        rhos.append(ctrl.self_rho[s_act])
    region = ctrl.round.reg_k[:0]
    if len(ctrl.round.reg_link):
        dr = centers[ctrl.round.reg_link] - ctrl.round.reg_center
        r_act = np.einsum("pd,pd->p", dr, dr) < ctrl.round.reg_act2
        a_parts.append(ctrl.round.reg_link[r_act])
        region = ctrl.round.reg_k[r_act]
        bars.append(ctrl.round.reg_bar[r_act])
        acts.append(np.full(len(region), ctrl.gains.activation))
        rhos.append(ctrl.rho[ctrl.round.reg_link[r_act]] + ctrl.region_r[region])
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
    ctrl: TeamController, ln_beta: F64, near: NearPairs, centers: F64, rotations: F64
) -> PairFactors | None:
    """Add ln F of every acting pair (F = 1 − (1 − φ_a(Δ/Δ̄)) w(gap/a_ab),
    :mod:`ltlabs.control.dbar`) to ln β of the agents it belongs to (an inter-agent pair to
    both, an own pair once); return the pose gradients of ln F."""
    if not near.size:
        return None
    d, rk, pb = ctrl.dim, near.region, near.b
    cb, Rb, sb = centers[pb], rotations[pb], ctrl.semi[pb]
    if len(rk):
        cb = np.concatenate([cb, ctrl.region_c[rk]])
        Rb = np.concatenate([Rb, np.broadcast_to(np.eye(d), (len(rk), d, d))])
        sb = np.concatenate([sb, np.repeat(ctrl.region_r[rk][:, None], d, 1)])
    pa = near.a
    B = pair_barrier(centers[pa], rotations[pa], ctrl.semi[pa], cb, Rb, sb)
    G = pair_log_factors(B, near.bar, centers[pa], cb, near.rho_sum, near.act)
    inter = slice(0, near.n_inter)
    ln_beta += np.bincount(ctrl.link_agent[pa], weights=G.ln, minlength=ctrl.N)
    ln_beta += np.bincount(ctrl.link_agent[pb[inter]], weights=G.ln[inter], minlength=ctrl.N)
    return G


def _add_base_factors(ctrl: TeamController, ln_beta: F64, base: F64) -> tuple[F64, F64 | None]:
    """Add ln β_iw (workspace) and ln β_{ij,c} (connectivity) to ln β; return the gradient
    of each agent's ln β in its base position as (own term (N, d), connectivity terms)."""
    ln_w, G_own = _disc_log_factors(base, ctrl.ws_R2)
    ln_beta += ln_w
    G_conn = None
    if ctrl.conn_i.size:
        ln_c, G_conn = _connectivity_factors(ctrl, base)
        ln_beta += np.bincount(ctrl.conn_i, weights=ln_c, minlength=ctrl.N)
    _add_stay_factors(ctrl, ln_beta, base, G_own)
    return G_own, G_conn


def _connectivity_factors(ctrl: TeamController, base: F64) -> tuple[F64, F64]:
    """ln β_{ij,c} of every connectivity term (i, j) = (``conn_i``, ``conn_j``) and its
    gradient in p_Bi (−∞ and zeros where the factor is ≤ 0: connectivity lost)."""
    e = base[ctrl.conn_i] - base[ctrl.conn_j]
    d2 = ctrl.conn_d2
    fc, fpc = phi_conn(1.0 - np.einsum("pd,pd->p", e, e) / d2, ctrl.conn_m)
    okc = fc > 0.0
    fs = np.where(okc, fc, 1.0)
    return np.where(okc, np.log(fs), _NEG_INF), np.where(okc, fpc / fs * (-2.0 / d2), 0.0)[
        :, None
    ] * e


def _add_stay_factors(ctrl: TeamController, ln_beta: F64, base: F64, G_own: F64) -> None:
    """Add ln β_i,stay of the staying agents to ln β and its base gradient to ``G_own``."""
    si = ctrl.round.stay_agent
    if not si.size:
        return
    ln_s, G_s = _disc_log_factors(base[si] - ctrl.round.stay_c, ctrl.round.stay_R2)
    ln_beta[si] += ln_s
    G_own[si] += G_s


def _add_manipulability_factors(
    ctrl: TeamController, ln_beta: F64, q: Sequence[F64]
) -> tuple[F64, dict[int, F64]]:
    """Add ln (det J_i J_iᵀ)² to ln β; return det J Jᵀ of every agent and the gradient of
    its ln² for the agents where it varies."""
    ln_beta += ctrl.const_ln_man
    man = ctrl.const_man.copy()
    man_grad: dict[int, F64] = {}
    for i in ctrl.varying_manip.tolist():
        m, gm = ctrl.robots[i].manipulability(q[i])
        man[i] = m
        if m > 0.0:
            ln_beta[i] += 2.0 * np.log(m)
            man_grad[i] = 2.0 * gm / m
        else:
            ln_beta[i] = _NEG_INF
    return man, man_grad


def _add_beta_gradient(
    ctrl: TeamController,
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
        wc = w[ctrl.conn_i][:, None] * G_conn
        scatter = np.zeros((ctrl.N, len(ctrl.conn_i)))  # +1 at (i, c), −1 at (j, c)
        scatter[ctrl.conn_i, np.arange(len(ctrl.conn_i))] += 1.0
        scatter[ctrl.conn_j, np.arange(len(ctrl.conn_i))] -= 1.0
        Gb += scatter @ wc
    # p_B = (q_0, q_1[, h]): ∇_q of a base term is its x, y components (robot contract)
    grad[ctrl.base_idx] += Gb[:, :2].ravel()
    for i, gm in man_grad.items():
        grad[ctrl.q_off[i] : ctrl.q_off[i + 1]] += w[i] * gm
    if not near.size:
        return
    assert B is not None  # rows act, so _add_pair_factors gave their factors
    pa, pb, nl = near.a, near.b, near.n_link
    inter = slice(0, near.n_inter)
    coef = w[ctrl.link_agent[pa]]
    coef[inter] += w[ctrl.link_agent[pb[inter]]]
    s = coef[:, None]  # B: gradients of ln F (pair_log_factors)
    links = np.concatenate([pa, pb])
    Gc = np.concatenate([s * B.d_ca, s[:nl] * B.d_cb[:nl]])
    Gw = np.concatenate([s * B.d_wa, s[:nl] * B.d_wb[:nl]])
    ag = ctrl.link_agent[links]
    for i in np.unique(ag):
        mine = ag == i
        loc = links[mine] - ctrl.l_off[i]
        if kin is None:  # Jacobians of the acting links only
            J_lin, J_ang = ctrl.robots[i].link_jacobians(q[i], loc)
        else:
            J_lin, J_ang = kin[i].J_lin[loc], kin[i].J_ang[loc]
        grad[ctrl.q_off[i] : ctrl.q_off[i + 1]] += np.einsum(
            "pdn,pd->n", J_lin, Gc[mine]
        ) + np.einsum("pwn,pw->n", J_ang, Gw[mine])


def _control_law(
    ctrl: TeamController, q: Sequence[F64], qa: F64, v_all: F64, c_hat: npt.ArrayLike, grad_all: F64
) -> tuple[F64, F64, F64]:
    """τ (eq. control law) and ĉ̇ (eq. adaptation law) of every agent, and ‖q_i‖."""
    g, N, ca = ctrl.gains, ctrl.N, ctrl.coord_agent
    c_hat = np.asarray(c_hat, float)
    qn = np.sqrt(np.bincount(ca, weights=qa * qa, minlength=N))
    vv = np.bincount(ca, weights=v_all * v_all, minlength=N)
    c_dot = g.sigma * vv * qn
    tau_all = -grad_all - (c_hat * qn)[ca] * v_all - ctrl.damping(q, v_all)
    if ctrl.dim == 3:
        tau_all += np.concatenate([r.gravity(x) for r, x in zip(ctrl.robots, q, strict=True)])
    return tau_all, c_dot, qn


def local_potential(
    ctrl: TeamController, i: int, q_i: npt.ArrayLike, others: Mapping[int, npt.ArrayLike]
) -> LocalPotential:
    """φ_i, β_i, γ_i and their gradients, computed by agent i from what it senses.

    ``others`` maps agent index → q_j for agents whose state i may receive; any whose base is
    beyond d_con_ij is ignored (agent i cannot sense it), so the result depends only on agents
    within the sensing radius.
    """
    g = ctrl.gains
    k_i = ctrl.robots[i].kinematics(q_i)
    kin_j = _local_sensed(ctrl, i, k_i, others)
    d_self = np.zeros(ctrl.n[i])  # d ln β_i / d q_i
    d_nb = {j: np.zeros(ctrl.n[j]) for j in kin_j}
    ln_beta = _local_pair_terms(ctrl, i, k_i, kin_j, 0.0, d_self, d_nb)
    ln_beta = _local_base_terms(ctrl, i, q_i, k_i, kin_j, ln_beta, d_self, d_nb)
    beta = float(np.exp(ln_beta))
    gamma, dgam = _gamma(ctrl, i, np.asarray(q_i, float))
    phi, dg, db = navigation(np.array(gamma), np.array(beta), k=g.k, rho=g.rho, E0=ctrl.round.E0[i])
    w = float(db) * beta
    return LocalPotential(
        phi=float(phi),
        beta=beta,
        gamma=gamma,
        grad_self=float(dg) * dgam + w * d_self,
        grad_neighbours={j: w * v for j, v in d_nb.items()},
    )


def _local_sensed(
    ctrl: TeamController, i: int, k_i: Kinematics, others: Mapping[int, npt.ArrayLike]
) -> dict[int, Kinematics]:
    """Kinematics of the agents agent i senses (base within d_con_ij), by index, in order."""
    kin_j = {}
    for j, q_j in sorted(others.items()):
        if j == i:
            continue
        p_j = ctrl.robots[j].base_position(q_j)
        if np.linalg.norm(k_i.base - p_j) <= ctrl.d_con[i, j]:
            kin_j[j] = ctrl.robots[j].kinematics(q_j)
    return kin_j


def _local_rows(ctrl: TeamController, i: int, sensed: Sequence[int]) -> list[LocalRow]:
    """Agent i's pair factors: own links vs sensed agents' links, own monitored pairs,
    avoided regions, as (own link m, source j | i | −1 for a region, link l | region k,
    Δ̄, activation distance)."""
    g, r_i = ctrl.gains, ctrl.robots[i]
    L_i = len(r_i.link_names)
    rows = []  # (m, source, l_or_k, Δ̄, activation distance)
    for j in sensed:
        for m in range(L_i):
            for l in range(len(ctrl.robots[j].link_names)):
                a, b = ctrl.l_off[i] + m, ctrl.l_off[j] + l
                p = np.flatnonzero(
                    ((ctrl.inter_a == a) & (ctrl.inter_b == b))
                    | ((ctrl.inter_a == b) & (ctrl.inter_b == a))
                )[0]
                rows.append((m, j, l, ctrl.inter_bar[p], ctrl.inter_act[p]))
    for p, (a, b) in enumerate(zip(ctrl.self_a, ctrl.self_b, strict=True)):
        if ctrl.link_agent[a] == i:
            rows.append(
                (a - ctrl.l_off[i], i, b - ctrl.l_off[i], ctrl.self_bar[p], ctrl.self_act[p])
            )
    for p, (a, k) in enumerate(zip(ctrl.round.reg_link, ctrl.round.reg_k, strict=True)):
        if ctrl.link_agent[a] == i:
            rows.append((a - ctrl.l_off[i], -1, k, ctrl.round.reg_bar[p], g.activation))
    return rows


def _local_pair_terms(
    ctrl: TeamController,
    i: int,
    k_i: Kinematics,
    kin_j: Mapping[int, Kinematics],
    ln_beta: float,
    d_self: F64,
    d_nb: dict[int, F64],
) -> float:
    """Add agent i's pair factors to ``ln_beta`` (returned) and their gradients to
    ``d_self`` (in q_i) and ``d_nb[j]`` (in q_j, the messages), in place."""
    d = ctrl.dim
    rows = _local_rows(ctrl, i, list(kin_j))
    if rows:
        m_idx = np.array([r[0] for r in rows])
        cb, Rb, sb = [], [], []
        for _m, src, l, *_ in rows:
            if src == -1:
                cb.append(ctrl.region_c[l])
                Rb.append(np.eye(d))
                sb.append(np.full(d, ctrl.region_r[l]))
            else:
                kk = k_i if src == i else kin_j[src]
                cb.append(kk.centers[l])
                Rb.append(kk.rotations[l])
                sb.append(ctrl.semi[ctrl.l_off[src] + l])
        cb_all = np.array(cb)
        bar = pair_barrier(
            k_i.centers[m_idx],
            k_i.rotations[m_idx],
            ctrl.semi[ctrl.l_off[i] + m_idx],
            cb_all,
            np.array(Rb),
            np.array(sb),
        )
        B = pair_log_factors(
            bar,
            np.array([r[3] for r in rows]),
            k_i.centers[m_idx],
            cb_all,
            ctrl.rho[ctrl.l_off[i] + m_idx] + np.array([np.max(x) for x in sb]),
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
    ctrl: TeamController,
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
    r_i = ctrl.robots[i]
    lw, gw = _workspace(ctrl, i, k_i.base, k_i.J_base)
    ln_beta += lw
    d_self += gw
    ls, gs = _stay(ctrl, i, k_i.base, k_i.J_base)
    ln_beta += ls
    d_self += gs
    cm = ctrl.const_manip[i]
    m_val, gm = cm if cm is not None else r_i.manipulability(q_i)
    if m_val > 0.0:
        ln_beta += 2.0 * np.log(m_val)
        d_self += 2.0 * gm / m_val
    else:
        ln_beta = _NEG_INF
    for j in np.flatnonzero(ctrl.must[i]).tolist():
        if j not in kin_j:
            ln_beta = _NEG_INF  # a must-stay neighbour out of range: connectivity lost
            continue
        lc, gc = _connect(ctrl, i, j, k_i.base, kin_j[j].base)
        ln_beta += lc
        d_self += gc @ k_i.J_base
        d_nb[j] -= gc @ kin_j[j].J_base
    return ln_beta
