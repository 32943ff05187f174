"""Monitors of the paper's guarantees, checked on every sample independently of the controller.

The controller's own barrier values are not trusted here: collisions are checked with the exact
separation test (``pair_separated``) and the signed clearance (coal, ``clearance``) of the link
ellipsoids; region intrusion, the workspace boundary and connectivity from the base positions and
ellipsoids; singularity from det J Jᵀ of the robot model (``Robot.ee_jacobian`` on its task rows,
the value of ``Robot.manipulability``, per sample, not taken from the controller). Only β_i > 0
and V(t) come from the controller's evaluation (they are what the paper claims about it).

Each guarantee is written once, as a function over a window of T samples that returns the first
sample breaking it (and the :class:`~ltlabs.sim.trace.Violation` it reports there); they are
listed in :data:`GUARANTEES`, in the order that decides which one is reported when several break
on the same sample. :meth:`Monitor.check_samples` runs them on a round's samples and
:meth:`Monitor.check` is the same call with T = 1, so a guarantee cannot be in one path and not in
the other. Adding one is its function here plus its row of :data:`GUARANTEES`.

Guarantee names (``Violation.guarantee``): ``"inter-agent collision"``, ``"self collision"``,
``"region intrusion"``, ``"workspace boundary"``, ``"connectivity"``, ``"singularity"``,
``"beta positive"``, ``"lyapunov"`` (V increased within a round by more than the tolerance),
``"decentralization"`` (a pair the controller skips as saturated — beyond the sensing radius or
with bounding spheres ≥ its activation distance apart — has a factor F < 1, see
:mod:`ltlabs.control.dbar`; checked for the skipped pairs within 10 × ``activation``, and for
inter-agent pairs within d_con),
``"stay in region"`` (an agent whose round keeps it in its region, source = target, is outside
that region's Definition-1 disc, ‖p_B − p_k‖ > r_k − d̄_B; the stay factor of the controller
guarantees it). The run adds ``"time limit"`` (a round did not end within
``max_time_per_round``, :mod:`ltlabs.sim.execute`) and, in action rounds, ``"action reachable"``
and ``"end effector held"`` (:mod:`ltlabs.sim.actions`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs import rules
from ltlabs.control.dbar import pair_log_factors
from ltlabs.geometry import Barrier, Ellipsoid, clearance, pair_separated
from ltlabs.robots.robot import SINGULAR as MIN_MANIPULABILITY
from ltlabs.sim.trace import Violation

if TYPE_CHECKING:
    from ltlabs.control.controller import TeamController
    from ltlabs.control.round import RoundSetup
    from ltlabs.robots.robot import Robot
    from ltlabs.robots.team import Team


def _barrier(ca: Any, Ra: Any, sa: Any, cb: Any, Rb: Any, sb: Any) -> Barrier:
    """``pair_barrier`` (kind "auto") by its compiled twins (``ltlabs.geometry.compiled``, tested
    equal to it): the decentralization checks run it on every sample."""
    from ltlabs.geometry.compiled import pair_barriers

    f = np.ascontiguousarray
    return Barrier(*pair_barriers(f(ca), f(Ra), f(sa), f(cb), f(Rb), f(sb)))


def _link_ellipsoid(semi_axes: Any, rotation: Any, center: Any) -> Ellipsoid:
    """An :class:`Ellipsoid` of a link pose from Pinocchio (a proper rotation by construction)
    without the constructor's RᵀR = I check, which costs more than coal's distance query."""
    e = object.__new__(Ellipsoid)
    object.__setattr__(e, "semi_axes", np.asarray(semi_axes, float))
    object.__setattr__(e, "rotation", np.asarray(rotation, float))
    object.__setattr__(e, "center", np.asarray(center, float))
    return e


@dataclass
class SampleCheck:
    """Minima found on one sample, and the first violation (or None)."""

    min_clearance: float
    min_connectivity_margin: float
    violation: Violation | None


SCREEN_CHUNK = 32  # samples checked at once by Monitor.check_samples


@dataclass
class SamplesCheck:
    """Minima over the samples of :meth:`Monitor.check_samples` up to ``end`` (the first sample
    with a violation, or the last one), and that violation (or None)."""

    min_clearance: float
    min_connectivity_margin: float
    violation: Violation | None
    end: int


def model_manipulability(robot: Robot, Q: Any) -> np.ndarray:
    """det(J Jᵀ) on the robot's task rows (``Robot.task_rows``) at each configuration of ``Q``
    (T, n), J the end effector's Jacobian from :meth:`ltlabs.robots.robot.Robot.ee_jacobian`:
    the value of :meth:`~ltlabs.robots.robot.Robot.manipulability` (tested equal) without its
    exact gradient, which costs 4–5× the Jacobian (``sim_bench --quick``, 24 paper agents:
    2.63 → 2.96 s CPU when the monitors called ``manipulability``). The monitors do not trust
    the controller's value, which it may cache."""
    Q = np.asarray(Q, float)
    rows = np.asarray(robot.task_rows, int)
    J = np.array([robot.ee_jacobian(q)[rows] for q in Q]).reshape(len(Q), len(rows), -1)
    out: np.ndarray = np.linalg.det(J @ J.transpose(0, 2, 1))
    return out


def kinetic_energies(robot: Robot, Q: Any, dQ: Any) -> np.ndarray:
    """½ q̇ᵀ M(q) q̇ at each sample of ``Q``, ``dQ`` (T, n), M from the robot's
    :meth:`~ltlabs.robots.robot.Robot.mass_matrix`."""
    Q, dQ = np.asarray(Q, float), np.asarray(dQ, float)
    if not len(Q):
        return np.zeros(0)
    M = np.array([robot.mass_matrix(q) for q in Q])
    out: np.ndarray = 0.5 * np.einsum("ti,tij,tj->t", dQ, M, dQ)
    return out


def lyapunov(
    ctrl: TeamController,
    q: Sequence[np.ndarray],
    dq: Sequence[np.ndarray],
    c_hat: np.ndarray,
    c_true: np.ndarray,
    phi: np.ndarray,
) -> float:
    """V = Σ φ_i + ½ q̇_iᵀ M_i q̇_i + c̃_i² / (2σ_i) (paper, proof of the theorem).

    With σ = 0 (no adaptation, ĉ constant) the last term is dropped: V is then only recorded,
    the paper's argument does not cover that case (:func:`lyapunov_applies`)."""
    V = lyapunov_samples(
        ctrl,
        [np.asarray(x, float)[None] for x in q],
        [np.asarray(x, float)[None] for x in dq],
        np.asarray(c_hat, float)[None],
        c_true,
        np.asarray(phi, float)[None],
    )
    return float(V[0])


def task_energy(
    ctrl: TeamController, q: Sequence[np.ndarray], dq: Sequence[np.ndarray], phi: np.ndarray
) -> float:
    """Σ φ_i + ½ q̇_iᵀ M_i q̇_i: V without the parameter error c̃_i²/(2σ_i), the part of V that
    vanishes when every agent rests at its goal (what the stall detector measures)."""
    return float(
        np.sum(phi)
        + sum(
            kinetic_energies(r, np.asarray(qi, float)[None], np.asarray(vi, float)[None])[0]
            for r, qi, vi in zip(ctrl.robots, q, dq, strict=True)
        )
    )


def lyapunov_samples(
    ctrl: TeamController,
    q: Sequence[np.ndarray],
    dq: Sequence[np.ndarray],
    c_hat: np.ndarray,
    c_true: np.ndarray,
    phi: np.ndarray,
) -> np.ndarray:
    """:func:`lyapunov` at T samples: ``q``, ``dq`` per agent (T, n_i), ``c_hat`` and ``phi``
    (T, N); M_i(q_i) from each robot's model."""
    V: np.ndarray = np.sum(phi, axis=1) + sum(
        kinetic_energies(r, qi, vi) for r, qi, vi in zip(ctrl.robots, q, dq, strict=True)
    )
    if ctrl.gains.sigma <= 0.0:
        return V
    ct = np.asarray(c_hat) - c_true
    out: np.ndarray = V + np.sum(ct * ct, axis=1) / (2.0 * ctrl.gains.sigma)
    return out


@dataclass(frozen=True)
class Samples:
    """T consecutive samples of one round, each array with a leading axis of T: times ``t``,
    link ``centers`` (T, L, d) and ``rotations`` (T, L, d, d), ``base`` positions (T, N, d), the
    controller's ``beta`` (T, N), det J Jᵀ ``manip`` (T, N) and ``V`` (T,); ``prev_V`` is V at
    the round's sample before the first (None: the first sample of the round)."""

    t: np.ndarray
    centers: np.ndarray
    rotations: np.ndarray
    base: np.ndarray
    beta: np.ndarray
    manip: np.ndarray
    V: np.ndarray
    prev_V: float | None = None

    @staticmethod
    def of(cols: Sequence[Any], prev_V: float | None) -> Samples:
        """From the columns (t, centers, rotations, base, beta, manip, V) as float arrays."""
        t, centers, rotations, base, beta, manip, V = (np.asarray(x, float) for x in cols)
        return Samples(t, centers, rotations, base, beta, manip, V, prev_V)


@dataclass
class Window:
    """The samples checked together and what the guarantees share on them, computed once: the
    link pairs' bounding-sphere lower bounds of clearance and exact separation, the link–region
    gaps, the connectivity margins and the coal clearances computed so far."""

    mon: Monitor
    s: Samples
    clearances: dict[tuple[int, int], float] = field(default_factory=dict)

    @property
    def T(self) -> int:
        return len(self.s.t)

    def time(self, k: int) -> float:
        return float(self.s.t[k])

    @cached_property
    def lb(self) -> np.ndarray:
        """Bounding-sphere lower bound of every link pair's clearance (T, P)."""
        m, c = self.mon, self.s.centers
        dc = np.linalg.norm(c[:, m.pa] - c[:, m.pb], axis=-1)
        out: np.ndarray = dc - m.rho[m.pa] - m.rho[m.pb]
        return out

    @cached_property
    def sep(self) -> np.ndarray:
        """Whether each link pair is separated (T, P): disjoint spheres prove it, the exact test
        decides the others."""
        m, c, R = self.mon, self.s.centers, self.s.rotations
        sep: np.ndarray = self.lb > 0.0
        t, p = np.nonzero(~sep)
        if t.size:
            a, b = m.pa[p], m.pb[p]
            sep[t, p] = pair_separated(c[t, a], R[t, a], m.semi[a], c[t, b], R[t, b], m.semi[b])
        return sep

    @cached_property
    def region_gap(self) -> np.ndarray:
        """Bounding-sphere gap of every avoided link–region pair (T, A)."""
        m = self.mon
        al, ak = m.avoid_link, m.avoid_k
        if al.size == 0:
            return np.zeros((self.T, 0))
        d = np.linalg.norm(self.s.centers[:, al] - m.region_c[ak], axis=-1)
        out: np.ndarray = d - m.rho[al] - m.region_r[ak]
        return out

    @cached_property
    def margins(self) -> np.ndarray:
        """d_con − ‖p_Bi − p_Bj‖ of every must-stay pair (T, M)."""
        m, base = self.mon, self.s.base
        if not m.must_pairs:
            return np.zeros((self.T, 0))
        i, j = np.array(m.must_pairs, int).T
        out: np.ndarray = m.d_con[i, j] - np.linalg.norm(base[:, i] - base[:, j], axis=-1)
        return out

    def ellipsoid(self, k: int, link: int) -> Ellipsoid:
        return _link_ellipsoid(
            self.mon.semi[link], self.s.rotations[k, link], self.s.centers[k, link]
        )

    def clearance(self, k: int, p: int) -> float:
        """coal's signed clearance of link pair ``p`` at sample ``k`` (computed once)."""
        cl = self.clearances.get((k, p))
        if cl is None:
            a, b = int(self.mon.pa[p]), int(self.mon.pb[p])
            cl = self.clearances[k, p] = clearance(self.ellipsoid(k, a), self.ellipsoid(k, b))
        return cl

    def min_clearance(self, n: int) -> float:
        """The smallest coal clearance over every link pair of the first ``n`` samples, in the
        order of the lower bound: a pair whose bound is above the best found cannot be nearer."""
        lb = self.lb[:n]
        best, flat, P = np.inf, lb.ravel(), lb.shape[1]
        for f in np.argsort(flat, kind="stable").tolist():
            if flat[f] >= best:
                break
            best = min(best, self.clearance(*divmod(f, P)))
        return float(best)


#: (sample index in the window, the violation there)
Finding = tuple[int, Violation]


def _first(bad: np.ndarray, n: int) -> tuple[int, int] | None:
    """(sample, column) of the first True of ``bad`` (T, K) among the first ``n`` samples."""
    rows = np.flatnonzero(bad[:n].any(axis=1))
    if not rows.size:
        return None
    k = int(rows[0])
    return k, int(np.flatnonzero(bad[k])[0])


def _pair_agent(w: Window, p: int) -> str:
    return w.mon.names[int(w.mon.link_agent[w.mon.pa[p]])]


def not_separated(w: Window, n: int) -> Finding | None:
    """Collision: a link pair that the exact separation test does not separate."""
    hit = _first(~w.sep, n)
    if hit is None:
        return None
    k, p = hit
    m = w.mon
    a, b = m.pa[p], m.pb[p]
    na, nb = m.names[m.link_agent[a]], m.names[m.link_agent[b]]
    return k, Violation(
        na, w.time(k), m.pair_kind(p), f"links {a} and {b} ({na}, {nb}) are not separated"
    )


def in_contact(w: Window, n: int) -> Finding | None:
    """Collision: a separated link pair at coal clearance ≤ 0 (the first in the order of the
    pairs' lower bounds)."""
    near = w.sep & (w.lb <= 0.0)
    for k in np.flatnonzero(near[:n].any(axis=1)).tolist():
        lb = w.lb[k]
        for p in np.argsort(lb).tolist():
            if lb[p] > 0.0:
                break
            if near[k, p] and (cl := w.clearance(k, p)) <= 0.0:
                a, b = w.mon.pa[p], w.mon.pb[p]
                msg = f"clearance {cl:.3g} m between links {a}, {b}"
                return k, Violation(_pair_agent(w, p), w.time(k), w.mon.pair_kind(p), msg)
    return None


def region_intrusion(w: Window, n: int) -> Finding | None:
    """A link meets a region other than its agent's current and target one (coal clearance of
    the link ellipsoid and the region's disc or ball ≤ 0)."""
    m = w.mon
    for k, p in zip(*np.nonzero(w.region_gap[:n] <= 0.0), strict=True):
        link, r = int(m.avoid_link[p]), int(m.avoid_k[p])
        reg = Ellipsoid(np.full(m.dim, m.region_r[r]), np.eye(m.dim), m.region_c[r])
        cl = clearance(w.ellipsoid(k, link), reg)
        if cl <= 0.0:
            i = int(m.link_agent[link])
            return int(k), Violation(
                m.names[i],
                w.time(k),
                "region intrusion",
                f"link {m.robots[i].link_names[link - m.l_off[i]]} enters region "
                f"{m.mission.regions[r].name} (clearance {cl:.3g} m)",
            )
    return None


def workspace_or_singular(w: Window, n: int) -> Finding | None:
    """Workspace boundary (Problem 1, item 2: ‖p_B‖ + d̄_B < r0) and singularity (item 4:
    det J Jᵀ > SINGULAR), agent by agent."""
    m = w.mon
    reach = np.linalg.norm(w.s.base[:n], axis=-1) + m.d_B
    out = reach >= m.r0
    singular = w.s.manip[:n] <= MIN_MANIPULABILITY
    hit = _first(out | singular, n)
    if hit is None:
        return None
    k, i = hit
    if out[k, i]:
        return k, Violation(
            m.names[i], w.time(k), "workspace boundary", f"‖p_B‖ + d̄_B = {reach[k, i]:.3f}"
        )
    det = w.s.manip[k, i]
    return k, Violation(m.names[i], w.time(k), "singularity", f"det(J Jᵀ) = {det:.3g}")


def connectivity(w: Window, n: int) -> Finding | None:
    """Problem 1, item 3: a must-stay pair farther apart than d_con."""
    hit = _first(w.margins < 0.0, n)
    if hit is None:
        return None
    k, e = hit
    i, j = w.mon.must_pairs[e]
    names = w.mon.names
    msg = f"{names[i]}–{names[j]} {-w.margins[k, e]:.3f} m beyond d_con"
    return k, Violation(names[i], w.time(k), "connectivity", msg)


def stay_in_region(w: Window, n: int) -> Finding | None:
    """A staying agent outside its region's Definition-1 disc (the round's stays)."""
    stays, base = w.mon.stays, w.s.base[:n]
    if not stays:
        return None
    out = np.stack([~rules.in_region(base[:, i], c, R, 0.0) for i, c, R, _ in stays], axis=1)
    hit = _first(out, n)
    if hit is None:
        return None
    k, e = hit
    i, c, R, name = stays[e]
    dist = float(np.linalg.norm(base[k, i] - c))
    return k, Violation(
        w.mon.names[i],
        w.time(k),
        "stay in region",
        f"base {dist:.4f} m from the centre of {name}, beyond r − d̄_B = {R:.4f} m",
    )


def unsaturated_skipped_pair(w: Window, n: int) -> Finding | None:
    """Decentralization: a link pair the controller skips (beyond the sensing radius, or bounding
    spheres ≥ 2 a apart), within the checked window, with factor < 1."""
    m = w.mon
    pa, pb, ni = m.pa, m.pb, m.n_inter
    if pa.size == 0:
        return None
    lb, base = w.lb[:n], w.s.base[:n]
    ia, ib = m.link_agent[pa[:ni]], m.link_agent[pb[:ni]]
    sensed = np.ones(lb.shape, bool)
    sensed[:, :ni] = np.linalg.norm(base[:, ia] - base[:, ib], axis=-1) <= m.d_con[ia, ib]
    # window: near pairs, and pairs of agents just beyond the sensing radius
    reach = np.full(len(pa), 10.0 * m.activation)
    reach[:ni] = np.maximum(reach[:ni], m.d_con[ia, ib])
    skipped = (~sensed | (lb >= 2.0 * m.pair_act)) & (lb < reach) & w.sep[:n]
    t, p = np.nonzero(skipped)
    if not t.size:
        return None
    c, R = w.s.centers, w.s.rotations
    a, b = pa[p], pb[p]
    B = _barrier(c[t, a], R[t, a], m.semi[a], c[t, b], R[t, b], m.semi[b])
    F = pair_log_factors(B, m.bar[p], c[t, a], c[t, b], m.rho[a] + m.rho[b], m.pair_act[p]).ln
    low = np.flatnonzero(F < 0.0)
    if not low.size:
        return None
    r = int(low[0])
    k, q = int(t[r]), int(p[r])
    return k, Violation(
        _pair_agent(w, q),
        w.time(k),
        "decentralization",
        f"skipped pair {pa[q]}, {pb[q]} is not saturated "
        f"(factor {np.exp(F[r]):.6g} < 1, Δ = {B.value[r]:.3g})",
    )


def unsaturated_skipped_region(w: Window, n: int) -> Finding | None:
    """Decentralization: an avoided link–region pair the controller skips (bounding gap ≥ 2 a),
    within 10 a, with factor < 1."""
    m, gap = w.mon, w.region_gap[:n]
    t, p = np.nonzero((gap >= 2.0 * m.activation) & (gap < 10.0 * m.activation))
    if not t.size:
        return None
    links = m.avoid_link[p]
    B, F = m.region_log_factors(w.s.centers[t, links], w.s.rotations[t, links], p)
    low = np.flatnonzero(F < 0.0)
    if not low.size:
        return None
    r = int(low[0])
    return int(t[r]), Violation(
        m.names[int(m.link_agent[links[r]])],
        w.time(int(t[r])),
        "decentralization",
        f"skipped link–region pair is not saturated (Δ = {B.value[r]:.3g})",
    )


def beta_positive(w: Window, n: int) -> Finding | None:
    """The controller's claim β_i > 0."""
    beta = w.s.beta
    hit = _first(~(beta > 0.0), n)
    if hit is None:
        return None
    k, i = hit
    return k, Violation(w.mon.names[i], w.time(k), "beta positive", f"β = {beta[k, i]:.3g}")


def lyapunov_decrease(w: Window, n: int) -> Finding | None:
    """The controller's claim V non-increasing within a round (to ``v_rtol`` (1 + |V|))."""
    m, V = w.mon, w.s.V[:n]
    if not m.check_lyapunov or not V.size:
        return None
    prev = np.concatenate(([np.nan if w.s.prev_V is None else w.s.prev_V], w.s.V[: n - 1]))
    with np.errstate(invalid="ignore"):
        rose = V > prev + m.v_rtol * (1.0 + np.abs(prev))
    k = np.flatnonzero(rose)
    if not k.size:
        return None
    j = int(k[0])
    msg = f"V rose from {prev[j]:.9g} to {V[j]:.9g}"
    return j, Violation("team", w.time(j), "lyapunov", msg)


@dataclass(frozen=True)
class Guarantee:
    """A monitored guarantee: the ``Violation.guarantee`` names it reports and its check, the
    first sample among a window's first ``n`` that breaks it (or None)."""

    names: tuple[str, ...]
    first: Callable[[Window, int], Finding | None]


_COLLISION = ("inter-agent collision", "self collision")
#: Every per-sample guarantee, in the order that decides which is reported on one sample.
GUARANTEES: tuple[Guarantee, ...] = (
    Guarantee(_COLLISION, not_separated),
    Guarantee(_COLLISION, in_contact),
    Guarantee(("region intrusion",), region_intrusion),
    Guarantee(("workspace boundary", "singularity"), workspace_or_singular),
    Guarantee(("connectivity",), connectivity),
    Guarantee(("stay in region",), stay_in_region),
    Guarantee(("decentralization",), unsaturated_skipped_pair),
    Guarantee(("decentralization",), unsaturated_skipped_region),
    Guarantee(("beta positive",), beta_positive),
    Guarantee(("lyapunov",), lyapunov_decrease),
)


class Monitor:
    """Checker of one run (V is compared with the previous sample of the same round). The model
    (link pairs, radii, regions, d_con) is the controller's team; the skipped pairs' activation
    distances and Δ̄ are the controller's own (what the decentralization checks test)."""

    def __init__(
        self, controller: TeamController, *, v_rtol: float = 1e-5, check_lyapunov: bool = True
    ) -> None:
        team: Team = controller.team
        self.mission, self.names, self.robots = team.mission, team.names, team.robots
        self.dim, self.r0, self.d_B, self.d_con = team.dim, team.r0, team.d_B, team.d_con
        self.l_off, self.link_agent, self.semi, self.rho = (
            team.l_off,
            team.link_agent,
            team.semi,
            team.rho,
        )
        self.region_c, self.region_r = team.region_c, team.region_r
        self.activation = float(controller.gains.activation)
        self.v_rtol = v_rtol
        # False outside the paper's assumptions (σ = 0, disturbance, noise): V only recorded
        self.check_lyapunov = check_lyapunov
        self.start_round(controller.round)
        self.n_inter = len(team.inter_a)
        self.pa = np.concatenate([team.inter_a, team.self_a]).astype(int)
        self.pb = np.concatenate([team.inter_b, team.self_b]).astype(int)
        self.bar = np.concatenate([controller.inter_bar, controller.self_bar])
        self.pair_act = np.concatenate([controller.inter_act, controller.self_act])
        must, N = team.must, team.N
        self.must_pairs: list[tuple[int, int]] = [
            (i, int(j)) for i in range(N) for j in np.flatnonzero(must[i]) if i < j
        ] + [
            (i, int(j))
            for i in range(N)
            for j in np.flatnonzero(must[i])
            if i > j and not must[j, i]
        ]

    def start_round(self, setup: RoundSetup) -> None:
        """Check the round of the set-up ``setup`` (:class:`ltlabs.control.round.RoundSetup`, the
        one the controller uses): its avoided link–region pairs with their Δ̄, and its stays (a
        staying agent that starts the round outside its stay factor's open disc is not checked:
        the paper's argument needs β_i > 0 at the start; the run records a "stay unguaranteed"
        event). V is compared within the round only."""
        self.prev_V: float | None = None
        self.avoid_link, self.avoid_k, self.reg_bar = setup.reg_link, setup.reg_k, setup.reg_bar
        self.stays = setup.stays

    def pair_kind(self, p: int) -> str:
        """The guarantee a collision of link pair ``p`` breaks."""
        return "inter-agent collision" if p < self.n_inter else "self collision"

    def region_log_factors(
        self, centers: np.ndarray, rotations: np.ndarray, p: np.ndarray
    ) -> tuple[Barrier, np.ndarray]:
        """The barrier (``_barrier``) and ln factor of the link–region pairs ``p`` (indices into
        ``avoid_link``/``avoid_k``), their links at ``centers``, ``rotations`` (one row each)."""
        a, k = self.avoid_link[p], self.avoid_k[p]
        B = _barrier(
            centers,
            rotations,
            self.semi[a],
            self.region_c[k],
            np.broadcast_to(np.eye(self.dim), (len(p), self.dim, self.dim)),
            np.repeat(self.region_r[k][:, None], self.dim, axis=1),
        )
        F = pair_log_factors(
            B,
            self.reg_bar[p],
            centers,
            self.region_c[k],
            self.rho[a] + self.region_r[k],
            np.full(len(p), self.activation),
        ).ln
        return B, F

    def check(
        self, t: Any, centers: Any, rotations: Any, base: Any, beta: Any, manip: Any, V: Any
    ) -> SampleCheck:
        """Check one sample (time ``t``): :meth:`check_samples` of T = 1. The first violation in
        the order of :data:`GUARANTEES` is reported: collisions (exact separation, then coal's
        clearance), region intrusion, workspace boundary and singularity, connectivity, stay in
        region, decentralization, β_i > 0, V non-increasing."""
        one = [np.asarray(x, float)[None] for x in (t, centers, rotations, base, beta, manip, V)]
        chk = self._check_window(Samples.of(one, self.prev_V))
        return SampleCheck(chk.min_clearance, chk.min_connectivity_margin, chk.violation)

    def check_samples(
        self, ts: Any, centers: Any, rotations: Any, base: Any, beta: Any, manip: Any, V: Any
    ) -> SamplesCheck:
        """Every guarantee on the samples of a round at once (arrays with a leading axis of T
        samples): the first sample that breaks one ends the batch, with its violation. The minima
        are those of the samples up to that one: the smallest clearance over every link pair and
        sample by coal, in the order of the bounding-sphere lower bound."""
        T = len(ts)
        if T == 0:
            return SamplesCheck(np.inf, np.inf, None, -1)
        # windows of SCREEN_CHUNK samples: the pair arrays (samples, link pairs, d) do not grow
        # with the round's length (100 paper agents, 19,800 pairs: 262 MB for 200 samples at
        # once), and a violation ends the checks at its window
        best, margin = np.inf, np.inf
        for a in range(0, T, SCREEN_CHUNK):
            b = min(T, a + SCREEN_CHUNK)
            cols = (ts, centers, rotations, base, beta, manip, V)
            part = self._check_window(Samples.of([x[a:b] for x in cols], self.prev_V))
            best = min(best, part.min_clearance)
            margin = min(margin, part.min_connectivity_margin)
            if part.violation is not None:
                return SamplesCheck(best, margin, part.violation, a + part.end)
        return SamplesCheck(best, margin, None, T - 1)

    def _check_window(self, s: Samples) -> SamplesCheck:
        """Every guarantee of :data:`GUARANTEES` on the window ``s``: the first sample where one
        breaks (an earlier guarantee of the list wins on the same sample), the minima up to it."""
        w = Window(self, s)
        end, violation = w.T, None
        for g in GUARANTEES:
            hit = g.first(w, end)  # only samples before the earliest violation found so far
            if hit is not None:
                end, violation = hit
        last = end if violation is not None else w.T - 1
        self.prev_V = float(s.V[last])
        margins = w.margins[: last + 1]
        margin = float(margins.min()) if margins.size else np.inf
        return SamplesCheck(w.min_clearance(last + 1), margin, violation, last)
