"""Predicted inputs at a round's start: ‖τ_i‖ of the controller at the start state, what drives
it, and the start margin that would bring it under ``simulation.torque_alarm`` (issue 15).

The paper's τ_i grows without bound as β_i → 0: a start 0.1 m inside the sensing radius gave
‖τ(0)‖ = 1.67·10⁶. One evaluation of the controller at the start state says so before anything
is integrated. Everything here is the controller's own law, the compiled kernel
(:meth:`TeamController.evaluate` for τ, :meth:`TeamController.beta_factors` for the factors,
from the kernel's own factor functions); nothing of the law is written again. ``ltlabs check``
and ``plan`` therefore load the kernels (numba's cache; compiled once per version of ltlabs).

Per agent: ‖τ_i‖; the *driver*, either the smallest factor of β_i (paper eq. betas: a link pair
with a sensed agent's link, an own link pair, a link–region pair, connectivity with a must-stay
neighbour, the workspace, the stay factor, or the manipulability) when the β part of ∇φ
dominates τ_i, or the pull toward the goal (the γ_i part); and for a driver that a start
position changes, the margin of that constraint now (connectivity d_con − ‖p_Bi − p_Bj‖,
workspace / stay disc margin, link clearance) and the margin at which ‖τ_i‖ would fall to the
alarm: agent i's base is moved away from the constraint (the goals and the round's constants
kept) and the controller evaluated again, a bracket then bisection on the distance moved.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from ltlabs.control.controller import TeamController
    from ltlabs.control.evaluation import TeamEval
    from ltlabs.planning import TeamPlan
    from ltlabs.spec.model import Mission

F64 = npt.NDArray[np.float64]

__all__ = ["StartTorque", "format_start_torques", "predict_plan_start", "predict_start_torques"]

#: Drivers that are not a factor of β_i.
NOT_A_FACTOR = ("goal pull", "gravity and damping")
#: Bisection steps on the distance an agent's base is moved (2⁻²⁴ of the bracket).
BISECTION_STEPS = 24


@dataclass
class StartTorque:
    """The prediction for one agent. ``driver_kind``: ``pair``, ``own pair``, ``region``,
    ``connectivity``, ``workspace``, ``stay``, ``singularity``, ``goal pull`` or ``gravity and
    damping``; ``factor``: that factor of β_i (1 for the last two); ``margin_name`` /
    ``margin`` [m]: the constraint's margin now (None where no base position changes it);
    ``needed_margin`` [m]: the margin at which ‖τ_i‖ would be at ``alarm`` (None: already
    under it, or no position along the way brings it under)."""

    agent: str
    tau_norm: float
    beta: float
    alarm: float
    driver_kind: str
    driver: str
    factor: float
    margin_name: str | None = None
    margin: float | None = None
    needed_margin: float | None = None

    @property
    def over_alarm(self) -> bool:
        return not self.tau_norm <= self.alarm

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["over_alarm"] = self.over_alarm
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()
        }

    def text(self) -> str:
        head = f"{self.agent}: ‖τ‖ = {self.tau_norm:.4g}"
        if self.over_alarm:
            head += f" > alarm {self.alarm:g}"
        what = (
            self.driver
            if self.driver_kind in NOT_A_FACTOR
            else (f"{self.driver} (factor {self.factor:.3g} of β = {self.beta:.3g})")
        )
        out = f"{head}; driven by {what}"
        if self.margin is not None:
            out += f"; {self.margin_name} {self.margin:.3f} m now"
            if self.over_alarm:
                out += (
                    f", ≥ {self.needed_margin:.3f} m would bring it under the alarm"
                    if self.needed_margin is not None
                    else ", and no start farther along brings it under the alarm"
                )
        return out


def format_start_torques(preds: list[StartTorque], where: str) -> str:
    """``predicted start torques (WHERE): …``, one line per agent."""
    lines = [f"predicted start torques ({where}; simulation.torque_alarm {preds[0].alarm:g}):"]
    lines += [f"  {p.text()}" for p in preds]
    return "\n".join(lines)


# ------------------------------------------------------------------------ the factors of β_i
@dataclass(frozen=True)
class Factor:
    """One factor of agent i's β_i: its ln value, kind (as :attr:`StartTorque.driver_kind`),
    name, and what moving the base changes: ``margin`` [m] (connectivity, workspace, stay),
    ``j`` the connectivity neighbour, ``c`` the stay region's centre, and for a pair or region
    factor agent i's ``link``, the ``other`` end (``("link", b)`` or ``("region", k)``) and its
    centre ``other_center``."""

    ln: float
    kind: str
    name: str
    margin: float | None = None
    j: int | None = None
    c: F64 | None = None
    link: int | None = None
    other: tuple[str, int] | None = None
    other_center: F64 | None = None


def _factors(
    ctrl: TeamController, q: Sequence[F64]
) -> tuple[list[list[Factor]], F64, F64, F64, F64]:
    """Every factor of every agent's β (ln value, kind, name, details) at configuration q
    (list of (n_i,) arrays), from the controller's own terms (``TeamController.beta_factors``);
    Σ of an agent's ln is ln β_i."""
    N, names = ctrl.N, ctrl.names
    link_name = ctrl.team.link_names
    region_names = ctrl.mission.region_names
    F = ctrl.beta_factors(q)
    near, centers, base = F.near, F.centers, F.base
    out: list[list[Factor]] = [[] for _ in range(N)]
    nl = near.n_link
    for p in range(near.size):
        a = int(near.a[p])
        i = int(ctrl.link_agent[a])
        ln = float(F.pair_ln[p])
        if p < near.n_inter:
            b = int(near.b[p])
            j = int(ctrl.link_agent[b])
            name = f"links {link_name[a]} – {link_name[b]}"
            out[i].append(
                Factor(ln, "pair", name, link=a, other=("link", b), other_center=centers[b])
            )
            name = f"links {link_name[b]} – {link_name[a]}"
            out[j].append(
                Factor(ln, "pair", name, link=b, other=("link", a), other_center=centers[a])
            )
        elif p < nl:
            b = int(near.b[p])
            out[i].append(Factor(ln, "own pair", f"own links {link_name[a]} – {link_name[b]}"))
        else:
            k = int(near.region[p - nl])
            name = f"link {link_name[a]} – region {region_names[k]}"
            out[i].append(
                Factor(
                    ln, "region", name, link=a, other=("region", k), other_center=ctrl.region_c[k]
                )
            )
    for i in range(N):
        margin = math.sqrt(ctrl.ws_R2[i]) - float(np.linalg.norm(base[i]))
        out[i].append(
            Factor(float(F.workspace_ln[i]), "workspace", "the workspace boundary", margin=margin)
        )
    for c, (ci, cj, d2) in enumerate(zip(ctrl.conn_i, ctrl.conn_j, ctrl.conn_d2, strict=True)):
        margin = math.sqrt(d2) - float(np.linalg.norm(base[ci] - base[cj]))
        what = f"connectivity {names[ci]}–{names[cj]}"
        ln = float(F.connectivity_ln[c])
        out[ci].append(Factor(ln, "connectivity", what, margin=margin, j=int(cj)))
    r = ctrl.round
    for s, i in enumerate(r.stay_agent):
        centre = r.stay_c[s]
        margin = float(r.stay_R[s]) - float(np.linalg.norm(base[i] - centre))
        what = "its stay region's Definition-1 edge"
        out[i].append(Factor(float(F.stay_ln[s]), "stay", what, margin=margin, c=centre))
    for i in range(N):
        what = f"its manipulability (det J Jᵀ = {F.manipulability[i]:.3g})"
        out[i].append(Factor(float(F.manipulability_ln[i]), "singularity", what))
    return out, base, centers, F.rotations, F.dphi_dgamma


# ------------------------------------------------------------------------ the prediction
def _tau_norms(
    ctrl: TeamController, q: Sequence[F64], dq: Sequence[F64], c_hat: F64
) -> tuple[F64, TeamEval]:
    ev = ctrl.evaluate(q, dq, c_hat)
    return np.array([float(np.linalg.norm(t)) for t in ev.tau]), ev


def _shifted(q: Sequence[F64], i: int, shift_xy: F64) -> list[F64]:
    q2 = [x.copy() for x in q]
    q2[i][:2] += shift_xy
    return q2


def _direction(f: Factor, i: int, base: F64, centers: F64) -> F64 | None:
    """Unit xy direction in which agent i's base moves to gain margin on the factor ``f``."""
    if f.kind == "connectivity" and f.j is not None:
        u = base[f.j, :2] - base[i, :2]
    elif f.kind == "workspace":
        u = -base[i, :2]
    elif f.kind == "stay" and f.c is not None:
        u = f.c[:2] - base[i, :2]
    elif f.kind in ("pair", "region") and f.link is not None and f.other_center is not None:
        u = centers[f.link, :2] - np.asarray(f.other_center)[:2]
    else:
        return None
    n = float(np.linalg.norm(u))
    return u / n if n > 0.0 else None


def _margin_after(ctrl: TeamController, f: Factor, i: int, q: Sequence[F64]) -> float | None:
    """The factor's margin [m] at configuration q (the same measure as reported)."""
    facs, *_ = _factors(ctrl, q)
    if f.kind in ("connectivity", "workspace", "stay"):
        for now in facs[i]:
            if now.kind == f.kind and (f.kind != "connectivity" or now.j == f.j):
                return now.margin
        return None
    return _clearance(ctrl, f, q)


def _clearance(ctrl: TeamController, f: Factor, q: Sequence[F64]) -> float:
    from ltlabs.geometry import Ellipsoid, clearance

    assert f.link is not None and f.other is not None  # a pair or region factor
    poses = [r.link_poses(qi) for r, qi in zip(ctrl.robots, q, strict=True)]
    C = np.concatenate([p[0] for p in poses])
    R = np.concatenate([p[1] for p in poses])
    a = f.link
    ea = Ellipsoid(ctrl.semi[a], R[a], C[a])
    kind, b = f.other
    if kind == "link":
        eb = Ellipsoid(ctrl.semi[b], R[b], C[b])
    else:
        dim = ctrl.dim
        eb = Ellipsoid(np.full(dim, ctrl.region_r[b]), np.eye(dim), ctrl.region_c[b])
    return float(clearance(ea, eb))


def predict_start_torques(
    ctrl: TeamController,
    q_start: Sequence[npt.ArrayLike],
    dq_start: Sequence[npt.ArrayLike],
    c_hat_start: npt.ArrayLike,
    alarm: float,
) -> list[StartTorque]:
    """The prediction for every agent of ``ctrl`` (a :class:`TeamController` whose round is
    set) at state (q, q̇, ĉ) (lists of (n_i,) arrays, (N,))."""
    q = [np.asarray(x, float) for x in q_start]
    dq = [np.asarray(x, float) for x in dq_start]
    c_hat = np.asarray(c_hat_start, float)
    norms, ev = _tau_norms(ctrl, q, dq, c_hat)
    facs, base, centers, _, dphi_dg = _factors(ctrl, q)
    out = []
    for i, name in enumerate(ctrl.names):
        sl = slice(ctrl.q_off[i], ctrl.q_off[i + 1])
        pull = dphi_dg[i] * 2.0 * ctrl.round.scale2_all[sl] * (ctrl.round.goal_all[sl] - q[i])
        grad = ev.grad_all[sl]
        low = min(facs[i], key=lambda f: f.ln)
        kind, ln = low.kind, low.ln
        pred = StartTorque(
            name,
            float(norms[i]),
            float(ev.beta[i]),
            float(alarm),
            kind,
            low.name,
            float(math.exp(ln)) if ln > -math.inf else 0.0,
        )
        rest = ev.tau_all[sl] + grad  # g_i − ĉ_i‖q_i‖q̇_i − Λ_i q̇_i: not the potential
        if float(np.linalg.norm(rest)) > float(np.linalg.norm(grad)):
            pred.driver_kind, pred.factor = "gravity and damping", 1.0
            pred.driver = "gravity compensation and damping (‖g_i − ĉ_i‖q_i‖q̇_i − Λ_i q̇_i‖ > ‖∇φ‖)"
            out.append(pred)
            continue
        if float(np.linalg.norm(pull)) >= float(np.linalg.norm(grad + pull)):
            # the goal's pull is the larger part of ∇φ (the β part is smaller): no factor drives it
            pred.driver_kind, pred.factor = "goal pull", 1.0
            pred.driver = f"the pull toward its goal (γ_i = {ev.gamma[i]:.3g})"
            out.append(pred)
            continue
        u = _direction(low, i, base, centers)
        if u is not None:
            pred.margin_name = {
                "connectivity": "connectivity margin d_con − ‖p_Bi − p_Bj‖ =",
                "workspace": "workspace margin",
                "stay": "stay margin",
            }.get(kind, "clearance")
            pred.margin = _margin_after(ctrl, low, i, q)
            if pred.over_alarm:
                state = (q, dq, c_hat)
                pred.needed_margin = _needed_margin(ctrl, state, i, u, low, base, alarm)
        out.append(pred)
    return out


def _needed_margin(
    ctrl: TeamController,
    state: tuple[Sequence[F64], Sequence[F64], F64],
    i: int,
    u: F64,
    f: Factor,
    base: F64,
    alarm: float,
) -> float | None:
    """Move agent i's base along u from ``state`` (q, q̇, ĉ) until ‖τ_i‖ ≤ alarm (bracket by
    doubling, then bisection); the factor's margin there, or None."""
    q, dq, c_hat = state

    def over(s: float) -> bool:
        return not _tau_norms(ctrl, _shifted(q, i, s * u), dq, c_hat)[0][i] <= alarm

    s_max = 2.0 * float(ctrl.d_B[i]) + 1.0
    if f.kind == "connectivity" and f.j is not None:
        s_max = float(np.linalg.norm(base[f.j, :2] - base[i, :2]))
    lo, hi = 0.0, 1e-3
    while over(hi):
        lo, hi = hi, 2.0 * hi
        if hi > s_max:
            return None
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if over(mid) else (lo, mid)
    return _margin_after(ctrl, f, i, _shifted(q, i, hi * u))


def first_moving_round(
    mission: Mission, plan: TeamPlan
) -> tuple[int, dict[str, str], dict[str, str]] | None:
    """(index, sources, targets) of the first round of ``plan`` in which some agent moves."""
    from ltlabs.abstraction.actions import split_site

    for k, sites in enumerate(plan.rounds()):
        # action sites π@a are their regions here (the prediction is of a region round)
        step = {a: (split_site(s)[0], split_site(t)[0]) for a, (s, t) in sites.items()}
        if any(s != t for s, t in step.values()):
            return k, {a: s for a, (s, _t) in step.items()}, {a: t for a, (_s, t) in step.items()}
    return None


def predict_plan_start(mission: Mission, plan: TeamPlan) -> tuple[int, list[StartTorque]] | None:
    """The prediction at the start of ``plan``'s first moving round, from the mission's start
    configuration at rest with ĉ = ĉ(0): the goals and round constants ``ltlabs run`` sets
    (:func:`ltlabs.sim.goals.goal_configurations` with the simulation seed). None when no agent
    ever moves."""
    from ltlabs.control.controller import TeamController
    from ltlabs.robots.team import build_team
    from ltlabs.sim.goals import goal_configurations

    first = first_moving_round(mission, plan)
    if first is None:
        return None
    index, sources, targets = first
    team = build_team(mission)
    ctrl = TeamController(team)
    q = team.start_configurations()
    q_now = dict(zip(team.names, q, strict=True))
    # goal_configurations is typed on another branch this session (issue 20): its type here
    place = cast("Callable[..., dict[str, F64]]", goal_configurations)
    goals = place(team, q_now, targets, gains=ctrl.gains, seed=mission.simulation.seed)
    ctrl.start_round(ctrl.round_setup(goals, sources, targets, q_now))
    dq = [np.zeros_like(x) for x in q]
    c_hat = np.full(team.N, ctrl.gains.c_hat0)
    return index, predict_start_torques(ctrl, q, dq, c_hat, mission.simulation.torque_alarm)
