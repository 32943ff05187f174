"""Monitors of the paper's guarantees, checked on every sample independently of the controller.

The controller's own barrier values are not trusted here: collisions are checked with the exact
separation test (``pair_separated``) and the signed clearance (coal, ``clearance``) of the link
ellipsoids; region intrusion, the workspace boundary and connectivity from the base positions and
ellipsoids. Only β_i > 0 and V(t) come from the controller's evaluation (they are what the paper
claims about it).

Guarantee names (``Violation.guarantee``): ``"inter-agent collision"``, ``"self collision"``,
``"region intrusion"``, ``"workspace boundary"``, ``"connectivity"``, ``"singularity"``,
``"beta positive"``, ``"lyapunov"`` (V increased within a round by more than the tolerance),
``"time limit"`` (a round did not end within ``max_time_per_round``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlabs.geometry import Ellipsoid, clearance, pair_separated
from ltlabs.sim.trace import Violation

MIN_MANIPULABILITY = 1e-9


@dataclass
class SampleCheck:
    """Minima found on one sample, and the first violation (or None)."""

    min_clearance: float
    min_connectivity_margin: float
    violation: Violation | None


class Monitor:
    """Stateful checker of one run (V is compared with the previous sample of the same round)."""

    def __init__(self, mission, controller, *, v_rtol=1e-5):
        self.m = mission
        self.c = controller
        self.names = mission.agent_names
        self.rho = np.max(controller.semi, axis=1)  # bounding radius of each link
        self.v_rtol = v_rtol
        self.prev_V = None
        pa, pb = [], []
        pa.extend(controller.inter_a.tolist())
        pb.extend(controller.inter_b.tolist())
        self.n_inter = len(pa)
        pa.extend(controller.self_a.tolist())
        pb.extend(controller.self_b.tolist())
        self.pa, self.pb = np.array(pa, int), np.array(pb, int)
        self.must_pairs = [
            (i, j) for i in range(controller.N) for j in np.flatnonzero(controller.must[i]) if i < j
        ] + [
            (i, j)
            for i in range(controller.N)
            for j in np.flatnonzero(controller.must[i])
            if i > j and not controller.must[j, i]
        ]

    def new_round(self, sources, targets):
        self.prev_V = None
        regs = self.m.region_names
        links, ks = [], []
        for i, n in enumerate(self.names):
            for k, r in enumerate(regs):
                if r in (sources[n], targets[n]):
                    continue
                for link in range(self.c.l_off[i], self.c.l_off[i + 1]):
                    links.append(link)
                    ks.append(k)
        self.avoid_link = np.array(links, int)
        self.avoid_k = np.array(ks, int)

    def _ell(self, centers, rotations, a):
        return Ellipsoid(self.c.semi[a], rotations[a], centers[a])

    def check(self, t, centers, rotations, base, beta, manip, V) -> SampleCheck:
        c, names = self.c, self.names
        # --- link pairs: exact separation, then clearance in order of the bounding lower bound
        sep = pair_separated(
            centers[self.pa],
            rotations[self.pa],
            c.semi[self.pa],
            centers[self.pb],
            rotations[self.pb],
            c.semi[self.pb],
        )
        dc = np.linalg.norm(centers[self.pa] - centers[self.pb], axis=1)
        lb = dc - self.rho[self.pa] - self.rho[self.pb]
        viol = None
        bad = np.flatnonzero(~sep)
        if bad.size:
            p = bad[0]
            a, b = self.pa[p], self.pb[p]
            kind = "inter-agent collision" if p < self.n_inter else "self collision"
            viol = Violation(
                names[c.link_agent[a]],
                t,
                kind,
                f"links {a} and {b} ({names[c.link_agent[a]]}, {names[c.link_agent[b]]}) "
                "are not separated",
            )
        best = np.inf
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
        # --- regions other than current and target
        al, ak = self.avoid_link, self.avoid_k
        gap = (
            np.linalg.norm(centers[al] - c.region_c[ak], axis=1) - self.rho[al] - c.region_r[ak]
        )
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
        # --- workspace boundary (Problem 1, item 2), connectivity (item 3), singularity (item 4)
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
        # --- the controller's own claims: β_i > 0, V non-increasing within the round
        for i in range(c.N):
            if not (beta[i] > 0.0) and viol is None:
                viol = Violation(names[i], t, "beta positive", f"β = {beta[i]:.3g}")
        if self.prev_V is not None and viol is None:
            tol = self.v_rtol * (1.0 + abs(self.prev_V))
            if V > self.prev_V + tol:
                viol = Violation(
                    "team", t, "lyapunov", f"V rose from {self.prev_V:.9g} to {V:.9g}"
                )
        self.prev_V = V
        return SampleCheck(best, margin, viol)
