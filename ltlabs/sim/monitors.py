"""Monitors of the paper's guarantees, checked on every sample independently of the controller.

The controller's own barrier values are not trusted here: collisions are checked with the exact
separation test (``pair_separated``) and the signed clearance (coal, ``clearance``) of the link
ellipsoids; region intrusion, the workspace boundary and connectivity from the base positions and
ellipsoids; singularity from det J Jᵀ of the robot model (the simulator computes it per sample,
not taken from the controller). Only β_i > 0 and V(t) come from the controller's evaluation (they
are what the paper claims about it).

Guarantee names (``Violation.guarantee``): ``"inter-agent collision"``, ``"self collision"``,
``"region intrusion"``, ``"workspace boundary"``, ``"connectivity"``, ``"singularity"``,
``"beta positive"``, ``"lyapunov"`` (V increased within a round by more than the tolerance),
``"decentralization"`` (a pair the controller skips as saturated — beyond the sensing radius or
with bounding spheres ≥ its activation distance apart — has a factor F < 1, see
:mod:`ltlabs.control.dbar`; checked for the skipped pairs within 10 × ``activation``, and for
inter-agent pairs within d_con),
``"time limit"`` (a round did not end within ``max_time_per_round``),
``"stay in region"`` (an agent whose round keeps it in its region, source = target, is outside
that region's Definition-1 disc, ‖p_B − p_k‖ > r_k − d̄_B; the stay factor of the controller
guarantees it, :meth:`Monitor.stay_violation`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlabs import rules
from ltlabs.control.dbar import pair_log_factors
from ltlabs.geometry import Barrier, Ellipsoid, clearance, pair_separated
from ltlabs.robots.robot import SINGULAR as MIN_MANIPULABILITY
from ltlabs.sim.trace import Violation


def _barrier(ca, Ra, sa, cb, Rb, sb) -> Barrier:
    """``pair_barrier`` (kind "auto") by its compiled twins (``ltlabs.geometry.compiled``, tested
    equal to it): the decentralization checks run it on every sample."""
    from ltlabs.geometry.compiled import pair_barriers

    f = np.ascontiguousarray
    return Barrier(*pair_barriers(f(ca), f(Ra), f(sa), f(cb), f(Rb), f(sb)))


def _link_ellipsoid(semi_axes, rotation, center) -> Ellipsoid:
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


SCREEN_CHUNK = 32  # samples screened at once by Monitor.check_samples


@dataclass
class SamplesCheck:
    """Minima over the samples of :meth:`Monitor.check_samples` up to ``end`` (the first sample
    with a violation, or the last one), and that violation (or None)."""

    min_clearance: float
    min_connectivity_margin: float
    violation: Violation | None
    end: int


def model_manipulability(robot, Q) -> np.ndarray:
    """det(J Jᵀ) on the robot's task rows at each configuration of ``Q`` (T, n), from its
    Pinocchio model (the value of :meth:`ltlabs.robots.robot.Robot.manipulability`, without the
    gradient; the monitors do not trust the controller's value, which it may cache)."""
    import pinocchio as pin

    model, data, frame = robot.model, robot.data, robot.ee_frame
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = np.asarray(robot.task_rows, int)
    Q = np.asarray(Q, float)
    J = np.empty((len(Q), len(rows), Q.shape[1]))
    for k, q in enumerate(Q):
        pin.computeJointJacobians(model, data, q)
        J[k] = pin.getFrameJacobian(model, data, frame, lwa)[rows]
    return np.linalg.det(J @ J.transpose(0, 2, 1))


def kinetic_energies(robot, Q, dQ) -> np.ndarray:
    """½ q̇ᵀ M(q) q̇ at each sample of ``Q``, ``dQ`` (T, n), M from the robot's model (crba)."""
    import pinocchio as pin

    model, data = robot.model, robot.data
    Q, dQ = np.asarray(Q, float), np.asarray(dQ, float)
    M = np.empty((len(Q), Q.shape[1], Q.shape[1]))
    for k, q in enumerate(Q):
        M[k] = pin.crba(model, data, q)
    return 0.5 * np.einsum("ti,tij,tj->t", dQ, M, dQ)


class Monitor:
    """Stateful checker of one run (V is compared with the previous sample of the same round)."""

    def __init__(self, controller, *, v_rtol=1e-5, check_lyapunov=True):
        self.m = mission = controller.mission
        self.c = controller
        self.names = mission.agent_names
        self.rho = controller.rho  # bounding radius of each link
        self.v_rtol = v_rtol
        # False outside the paper's assumptions (σ = 0, disturbance, noise): V only recorded
        self.check_lyapunov = check_lyapunov
        self.start_round(controller.round)
        pa, pb = [], []
        pa.extend(controller.inter_a.tolist())
        pb.extend(controller.inter_b.tolist())
        self.n_inter = len(pa)
        pa.extend(controller.self_a.tolist())
        pb.extend(controller.self_b.tolist())
        self.pa, self.pb = np.array(pa, int), np.array(pb, int)
        self.bar = np.concatenate([controller.inter_bar, controller.self_bar])
        self.pair_act = np.concatenate([controller.inter_act, controller.self_act])
        self.must_pairs = [
            (i, j) for i in range(controller.N) for j in np.flatnonzero(controller.must[i]) if i < j
        ] + [
            (i, j)
            for i in range(controller.N)
            for j in np.flatnonzero(controller.must[i])
            if i > j and not controller.must[j, i]
        ]

    def start_round(self, setup) -> None:
        """Check the round of the set-up ``setup`` (:class:`ltlabs.control.round.RoundSetup`, the
        one the controller uses): its avoided link–region pairs with their Δ̄, and its stays (a
        staying agent that starts the round outside its stay factor's open disc is not checked:
        the paper's argument needs β_i > 0 at the start; the run records a "stay unguaranteed"
        event). V is compared within the round only."""
        self.prev_V: float | None = None
        self.avoid_link, self.avoid_k, self.reg_bar = setup.reg_link, setup.reg_k, setup.reg_bar
        self.stays = setup.stays

    def stay_violation(self, t, base) -> Violation | None:
        """The first staying agent outside its region's Definition-1 disc at this sample."""
        for i, c, R, name in self.stays:
            dist = float(np.linalg.norm(base[i] - c))
            if not rules.in_region(base[i], c, R, 0.0):  # R is r − d̄_B already
                return Violation(
                    self.names[i],
                    float(t),
                    "stay in region",
                    f"base {dist:.4f} m from the centre of {name}, beyond r − d̄_B = {R:.4f} m",
                )
        return None

    def check_samples(self, ts, centers, rotations, base, beta, manip, V) -> SamplesCheck:
        """:meth:`check` of every sample of a round at once (arrays with a leading axis of T
        samples), with the same conditions: the first sample that breaks any of them ends the
        batch, and :meth:`check` itself is run on it for the violation it reports (the same
        guarantee and message as a sample-by-sample loop). The minima are those of the samples
        up to that one: the smallest clearance over every link pair and sample by coal, in the
        order of the bounding-sphere lower bound (a pair whose bound is above the best clearance
        found cannot be nearer)."""
        T = len(ts)
        if T == 0:
            return SamplesCheck(np.inf, np.inf, None, -1)
        # the screens hold (samples, link pairs, d) arrays: in chunks, so memory does not grow
        # with the round's length (100 paper agents, 19,800 pairs: 262 MB for 200 samples at
        # once), and a violation ends the screening at its chunk
        best, margin = np.inf, np.inf
        for a in range(0, T, SCREEN_CHUNK):
            b = min(T, a + SCREEN_CHUNK)
            part = self._check_chunk(
                ts[a:b], centers[a:b], rotations[a:b], base[a:b], beta[a:b], manip[a:b], V[a:b]
            )
            best = min(best, part.min_clearance)
            margin = min(margin, part.min_connectivity_margin)
            if part.violation is not None:
                return SamplesCheck(best, margin, part.violation, a + part.end)
        return SamplesCheck(best, margin, None, T - 1)

    def _check_chunk(self, ts, centers, rotations, base, beta, manip, V) -> SamplesCheck:
        """:meth:`check_samples` on consecutive samples (one chunk), ``prev_V`` carried over."""
        T = len(ts)
        centers, rotations = np.asarray(centers, float), np.asarray(rotations, float)
        base, beta = np.asarray(base, float), np.asarray(beta, float)
        manip, V = np.asarray(manip, float), np.asarray(V, float)
        lb, bad, known = self._link_pair_screen(centers, rotations, base)
        bad |= self._region_screen(centers, rotations)
        bad |= self._agent_screen(base, beta, manip, V)
        margins = self._connectivity_margins(base)
        if margins.size:
            bad |= np.any(margins < 0.0, axis=1)
        end, violation = T - 1, None
        prev_V = self.prev_V
        for k in np.flatnonzero(bad):
            self.prev_V = V[k - 1] if k > 0 else prev_V
            chk = self.check(ts[k], centers[k], rotations[k], base[k], beta[k], manip[k], V[k])
            if chk.violation is not None:
                end, violation = int(k), chk.violation
                break
        self.prev_V = float(V[end])
        margin = float(margins[: end + 1].min()) if margins.size else np.inf
        best = self._min_clearance(centers, rotations, lb[: end + 1], known)
        return SamplesCheck(best, margin, violation, end)

    def _link_pair_screen(self, centers, rotations, base):
        """The bounding-sphere lower bounds (T, P) of the link pairs' clearance; per sample
        whether a pair is not separated (exact test, and coal where the bound allows contact) or
        a skipped pair is not saturated (:meth:`check`'s conditions); the coal clearances
        computed on the way, {(sample, pair): clearance}."""
        c, pa, pb = self.c, self.pa, self.pb
        T = len(centers)
        bad = np.zeros(T, bool)
        known: dict[tuple[int, int], float] = {}
        if pa.size == 0:
            return np.zeros((T, 0)), bad, known
        dc = np.linalg.norm(centers[:, pa] - centers[:, pb], axis=-1)
        lb = dc - self.rho[pa] - self.rho[pb]
        sep = lb > 0.0
        t, p = np.nonzero(~sep)
        if t.size:
            a, b = pa[p], pb[p]
            sep[t, p] = pair_separated(
                centers[t, a], rotations[t, a], c.semi[a], centers[t, b], rotations[t, b], c.semi[b]
            )
            # check() also reports a separated pair whose coal clearance is ≤ 0
            for tk, pk in zip(t.tolist(), p.tolist(), strict=True):
                if sep[tk, pk] and not bad[tk]:
                    known[tk, pk] = cl = self._pair_clearance(centers[tk], rotations[tk], pk)
                    bad[tk] |= cl <= 0.0
        bad |= ~np.all(sep, axis=1)
        # skipped pairs (beyond the sensing radius, or bounding spheres ≥ 2 a apart) near enough
        # to be checked: their factor must be exactly 1
        act, n = c.gains.activation, self.n_inter
        ia, ib = c.link_agent[pa[:n]], c.link_agent[pb[:n]]
        sensed = np.ones(lb.shape, bool)
        sensed[:, :n] = np.linalg.norm(base[:, ia] - base[:, ib], axis=-1) <= c.d_con[ia, ib]
        window = np.full(len(pa), 10.0 * act)
        window[:n] = np.maximum(window[:n], c.d_con[ia, ib])
        skipped = (~sensed | (lb >= 2.0 * self.pair_act)) & (lb < window) & sep
        t, p = np.nonzero(skipped)
        if t.size:
            a, b = pa[p], pb[p]
            B = _barrier(
                centers[t, a], rotations[t, a], c.semi[a], centers[t, b], rotations[t, b], c.semi[b]
            )
            F = pair_log_factors(
                B,
                self.bar[p],
                centers[t, a],
                centers[t, b],
                self.rho[a] + self.rho[b],
                self.pair_act[p],
            ).ln
            bad[t[F < 0.0]] = True
        return lb, bad, known

    def _region_log_factors(self, centers, rotations, p):
        """The barrier (``_barrier``) and ln factor of the link–region pairs ``p`` (indices into
        ``avoid_link``/``avoid_k``), their links at ``centers``, ``rotations`` (one row each)."""
        c = self.c
        a, k = self.avoid_link[p], self.avoid_k[p]
        B = _barrier(
            centers,
            rotations,
            c.semi[a],
            c.region_c[k],
            np.broadcast_to(np.eye(c.dim), (len(p), c.dim, c.dim)),
            np.repeat(c.region_r[k][:, None], c.dim, axis=1),
        )
        F = pair_log_factors(
            B,
            self.reg_bar[p],
            centers,
            c.region_c[k],
            self.rho[a] + c.region_r[k],
            np.full(len(p), c.gains.activation),
        ).ln
        return B, F

    def _region_screen(self, centers, rotations):
        """Per sample: a link meets a region other than its agent's current and target one, or
        a skipped link–region factor is not saturated (:meth:`check`'s conditions)."""
        c, al, ak = self.c, self.avoid_link, self.avoid_k
        T = len(centers)
        bad = np.zeros(T, bool)
        if al.size == 0:
            return bad
        act = c.gains.activation
        gap = (
            np.linalg.norm(centers[:, al] - c.region_c[ak], axis=-1) - self.rho[al] - c.region_r[ak]
        )
        t, p = np.nonzero((gap >= 2.0 * act) & (gap < 10.0 * act))
        if t.size:
            a = al[p]
            _B, F = self._region_log_factors(centers[t, a], rotations[t, a], p)
            bad[t[F < 0.0]] = True
        for tk, pk in zip(*np.nonzero(gap <= 0.0), strict=True):
            if bad[tk]:
                continue
            link, k = al[pk], ak[pk]
            reg = Ellipsoid(np.full(c.dim, c.region_r[k]), np.eye(c.dim), c.region_c[k])
            bad[tk] = clearance(self._ell(centers[tk], rotations[tk], link), reg) <= 0.0
        return bad

    def _agent_screen(self, base, beta, manip, V):
        """Per sample: workspace boundary, singularity, a staying agent outside its region's
        Definition-1 disc (:meth:`stay_violation`), β_i > 0 and V non-increasing within the
        round (:meth:`check`'s conditions, V against the previous sample)."""
        c = self.c
        bad = np.any(np.linalg.norm(base, axis=-1) + c.d_B >= c.r0, axis=1)
        for i, centre, R, _name in self.stays:
            bad |= ~rules.in_region(base[:, i], centre, R, 0.0)
        bad |= np.any(manip <= MIN_MANIPULABILITY, axis=1)
        bad |= ~np.all(beta > 0.0, axis=1)
        if self.check_lyapunov:
            prev = np.concatenate(([np.nan if self.prev_V is None else self.prev_V], V[:-1]))
            with np.errstate(invalid="ignore"):
                bad |= V > prev + self.v_rtol * (1.0 + np.abs(prev))
        return bad

    def _connectivity_margins(self, base) -> np.ndarray:
        """d_con − ‖p_Bi − p_Bj‖ of every must-stay pair at every sample (T, M)."""
        if not self.must_pairs:
            return np.zeros((len(base), 0))
        i, j = np.array(self.must_pairs, int).T
        return self.c.d_con[i, j] - np.linalg.norm(base[:, i] - base[:, j], axis=-1)

    def _pair_clearance(self, centers, rotations, p) -> float:
        """coal's signed clearance of link pair ``p`` at one sample."""
        a, b = self.pa[p], self.pb[p]
        return clearance(self._ell(centers, rotations, a), self._ell(centers, rotations, b))

    def _min_clearance(self, centers, rotations, lb, known) -> float:
        """The smallest coal clearance over every link pair and sample of ``lb`` (T, P, the
        pairs' lower bounds), in the order of the bound, stopping at the first bound above the
        best found; ``known``: clearances already computed."""
        best = np.inf
        flat = lb.ravel()
        P = lb.shape[1]
        for f in np.argsort(flat, kind="stable").tolist():
            if flat[f] >= best:
                break
            t, p = divmod(f, P)
            cl = known.get((t, p))
            if cl is None:
                cl = self._pair_clearance(centers[t], rotations[t], p)
            best = min(best, cl)
        return float(best)

    def _ell(self, centers, rotations, a):
        return _link_ellipsoid(self.c.semi[a], rotations[a], centers[a])

    def check(self, t, centers, rotations, base, beta, manip, V) -> SampleCheck:
        """Check one sample (time ``t``) and return its minima and first violation. The first
        violation in this order is reported: collisions (exact separation, then coal's
        clearance), region intrusion, workspace boundary and singularity, connectivity, stay in
        region, decentralization, β_i > 0, V non-increasing."""
        t = float(t)
        lb, sep, viol = self._separation(t, centers, rotations)
        dviol = self._skipped_pairs(t, centers, rotations, base, lb, sep)
        best, cviol = self._min_clearance_of_sample(t, centers, rotations, lb)
        viol = viol or cviol
        rviol, dviol = self._regions_of_sample(t, centers, rotations, dviol)
        viol = viol or rviol
        margin, aviol = self._agents_of_sample(t, base, manip)
        viol = viol or aviol or self.stay_violation(t, base) or dviol
        # --- the controller's own claims: β_i > 0, V non-increasing within the round
        for i in range(self.c.N):
            if not (beta[i] > 0.0) and viol is None:
                viol = Violation(self.names[i], t, "beta positive", f"β = {beta[i]:.3g}")
        if self.check_lyapunov and self.prev_V is not None and viol is None:
            tol = self.v_rtol * (1.0 + abs(self.prev_V))
            if V > self.prev_V + tol:
                viol = Violation("team", t, "lyapunov", f"V rose from {self.prev_V:.9g} to {V:.9g}")
        self.prev_V = V
        return SampleCheck(best, margin, viol)

    def _separation(self, t, centers, rotations):
        """Link pairs of one sample: the bounding-sphere lower bounds of their clearance, whether
        each is separated (disjoint spheres prove it, the exact test decides the others) and the
        first collision."""
        c, names = self.c, self.names
        dc = np.linalg.norm(centers[self.pa] - centers[self.pb], axis=1)
        lb = dc - self.rho[self.pa] - self.rho[self.pb]
        sep = lb > 0.0
        near = np.flatnonzero(~sep)
        if near.size:
            a, b = self.pa[near], self.pb[near]
            sep[near] = pair_separated(
                centers[a], rotations[a], c.semi[a], centers[b], rotations[b], c.semi[b]
            )
        bad = np.flatnonzero(~sep)
        if not bad.size:
            return lb, sep, None
        p = bad[0]
        a, b = self.pa[p], self.pb[p]
        kind = "inter-agent collision" if p < self.n_inter else "self collision"
        return (
            lb,
            sep,
            Violation(
                names[c.link_agent[a]],
                t,
                kind,
                f"links {a} and {b} ({names[c.link_agent[a]]}, {names[c.link_agent[b]]}) "
                "are not separated",
            ),
        )

    def _skipped_pairs(self, t, centers, rotations, base, lb, sep):
        """The controller's skipping is sound at this sample: every link pair it skips
        (beyond the sensing radius, or bounding spheres ≥ 2 a apart) within the checked window
        has factor 1; the first that does not, as a "decentralization" violation."""
        c, names = self.c, self.names
        act = c.gains.activation
        sensed = np.ones(len(self.pa), bool)
        base_d = np.linalg.norm(base[:, None] - base[None], axis=-1)
        ia, ib = c.link_agent[self.pa[: self.n_inter]], c.link_agent[self.pb[: self.n_inter]]
        sensed[: self.n_inter] = base_d[ia, ib] <= c.d_con[ia, ib]
        # window: near pairs, and pairs of agents just beyond the sensing radius
        window = np.full(len(self.pa), 10.0 * act)
        window[: self.n_inter] = np.maximum(window[: self.n_inter], c.d_con[ia, ib])
        skipped = (~sensed | (lb >= 2.0 * self.pair_act)) & (lb < window) & sep
        chk = np.flatnonzero(skipped)
        if not chk.size:
            return None
        a, b = self.pa[chk], self.pb[chk]
        B = _barrier(centers[a], rotations[a], c.semi[a], centers[b], rotations[b], c.semi[b])
        F = pair_log_factors(
            B, self.bar[chk], centers[a], centers[b], self.rho[a] + self.rho[b], self.pair_act[chk]
        ).ln
        low = np.flatnonzero(F < 0.0)
        if not low.size:
            return None
        p = chk[low[0]]
        return Violation(
            names[c.link_agent[self.pa[p]]],
            t,
            "decentralization",
            f"skipped pair {self.pa[p]}, {self.pb[p]} is not saturated "
            f"(factor {np.exp(F[low[0]]):.6g} < 1, Δ = {B.value[low[0]]:.3g})",
        )

    def _min_clearance_of_sample(self, t, centers, rotations, lb):
        """The smallest clearance over the link pairs (coal, in the order of the bounding lower
        bound ``lb``: a pair whose bound is above the best found cannot be nearer) and the first
        pair found at clearance ≤ 0."""
        c, names = self.c, self.names
        best, viol = np.inf, None
        for p in np.argsort(lb):
            if lb[p] >= best:
                break
            a, b = self.pa[p], self.pb[p]
            cl = clearance(self._ell(centers, rotations, a), self._ell(centers, rotations, b))
            best = min(best, cl)
            if cl <= 0.0 and viol is None:
                kind = "inter-agent collision" if p < self.n_inter else "self collision"
                viol = Violation(
                    names[c.link_agent[a]], t, kind, f"clearance {cl:.3g} m between links {a}, {b}"
                )
        return best, viol

    def _regions_of_sample(self, t, centers, rotations, dviol):
        """Regions other than current and target: the first intrusion, and (if ``dviol`` is
        None) a skipped link–region pair that is not saturated."""
        c, names = self.c, self.names
        act = c.gains.activation
        al, ak = self.avoid_link, self.avoid_k
        gap = np.linalg.norm(centers[al] - c.region_c[ak], axis=1) - self.rho[al] - c.region_r[ak]
        rchk = np.flatnonzero((gap >= 2.0 * act) & (gap < 10.0 * act))
        if rchk.size and dviol is None:
            al_ = al[rchk]
            B, F = self._region_log_factors(centers[al_], rotations[al_], rchk)
            low = np.flatnonzero(F < 0.0)
            if low.size:
                dviol = Violation(
                    names[c.link_agent[al_[low[0]]]],
                    t,
                    "decentralization",
                    f"skipped link–region pair is not saturated (Δ = {B.value[low[0]]:.3g})",
                )
        viol = None
        for p in np.flatnonzero(gap <= 0.0):
            link, k = al[p], ak[p]
            i = c.link_agent[link]
            e = self._ell(centers, rotations, link)
            reg = Ellipsoid(np.full(c.dim, c.region_r[k]), np.eye(c.dim), c.region_c[k])
            cl = clearance(e, reg)
            if cl <= 0.0 and viol is None:
                viol = Violation(
                    names[i],
                    t,
                    "region intrusion",
                    f"link {c.robots[i].link_names[link - c.l_off[i]]} enters region "
                    f"{self.m.regions[k].name} (clearance {cl:.3g} m)",
                )
        return viol, dviol

    def _agents_of_sample(self, t, base, manip):
        """Workspace boundary (Problem 1, item 2), singularity (item 4) and connectivity
        (item 3) of one sample: the smallest connectivity margin and the first violation."""
        c, names = self.c, self.names
        viol = None
        for i in range(c.N):
            r = np.linalg.norm(base[i]) + c.d_B[i]
            if r >= c.r0 and viol is None:
                viol = Violation(names[i], t, "workspace boundary", f"‖p_B‖ + d̄_B = {r:.3f}")
            if manip[i] <= MIN_MANIPULABILITY and viol is None:
                viol = Violation(names[i], t, "singularity", f"det(J Jᵀ) = {manip[i]:.3g}")
        margin = np.inf
        for i, j in self.must_pairs:
            mg = c.d_con[i, j] - np.linalg.norm(base[i] - base[j])
            margin = min(margin, mg)
            if mg < 0.0 and viol is None:
                viol = Violation(
                    names[i], t, "connectivity", f"{names[i]}–{names[j]} {-mg:.3f} m beyond d_con"
                )
        return margin, viol
