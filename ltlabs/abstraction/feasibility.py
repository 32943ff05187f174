"""Connectivity feasibility of a team round (issue 2 §4).

A round moves every agent to a target region; for every must-stay pair (i, j ∈ Ñ_i) the targets
(π_k'i, π_k'j) must allow agent i and agent j to end the round connected. Two tests:

``strict`` — paper Problem 1, as written: ‖p_k'i − p_k'j‖ + r_k'i + r_k'j ≤ d_con. Any two points
of the two regions are within d_con (a worst case: it fails for the paper's own first transition,
11.05 + 8 > 8).

``exists`` (default) — goal configurations exist: agent i's goal base lies in the disc
D_i = B(p_k'i, ρ_i), ρ_i = r_k'i − d̄_B_i − ε (Definition 1 with the ε margin of the goal
configuration condition under paper eq. (gamma_i)), likewise for j; the round is feasible iff there
are b_i ∈ D_i, b_j ∈ D_j with

    d̄_B_i + d̄_B_j ≤ ‖b_i − b_j‖ ≤ d_con − margin.

The upper bound is connectivity with a safety margin. The lower bound keeps the two agents'
volumes apart (each lies within d̄_B of its base); it only matters when both target the same
region, since distinct regions are separated by more than 2 d̄_B (Assumption 2(ii)). Distances
between points of two discs at centre distance D fill the interval
[max(0, D − ρ_i − ρ_j), D + ρ_i + ρ_j], so the test is

    ρ_i ≥ 0, ρ_j ≥ 0,  D − ρ_i − ρ_j ≤ d_con − margin,  D + ρ_i + ρ_j ≥ d̄_B_i + d̄_B_j,
    d̄_B_i + d̄_B_j ≤ d_con − margin,

which for D > 0 (distinct regions) is ‖p_k'i − p_k'j‖ − (r_k'i − d̄_i − ε) − (r_k'j − d̄_j − ε)
≤ d_con − margin, and for the same region (D = 0) asks that the region's discs let the two bases
be d̄_B_i + d̄_B_j apart. With three or more agents in one region the pairwise test does not
prove that all of them fit; that is Assumption 2(i), checked with the spec.

d_con of a pair is min(d_con_i, d_con_j): Ñ is symmetric (see
:func:`ltlabs.abstraction.system.must_stay_neighbours`), so j must be within agent i's
sensing radius and i within agent j's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, cast

import numpy as np
import numpy.typing as npt

from ltlabs import rules
from ltlabs.errors import SpecError
from ltlabs.spec.model import Mission

if TYPE_CHECKING:
    from ltlabs.robots.robot import Robot

#: agent → d̄_B_i (a float) or a ``Robot`` (its ``d_B_bar``)
DBars = Mapping[str, "float | Robot"]

MODES = ("exists", "strict")


def d_bar_of(robots: DBars, agent: str) -> float:
    """d̄_B of ``agent``: the float given, or the ``d_B_bar`` of the ``Robot`` given."""
    r = robots[agent]
    # a Robot's d_B_bar, else the float itself
    return float(cast("float", getattr(r, "d_B_bar", r)))


def _mode(mission: Mission, mode: str | None) -> str:
    mode = mode or mission.planner.connectivity
    if mode not in MODES:
        raise SpecError(
            "planner.connectivity",
            f"expected one of {', '.join(MODES)}, got {mode!r}",
            source=mission.source,
        )
    return mode


def pair_d_con(mission: Mission, i: str, j: str) -> float:
    """d_con of the pair: min of the two sensing radii."""
    return float(rules.pair_d_con(mission.agent(i).sensing_radius, mission.agent(j).sensing_radius))


def feasibility_matrix(
    mission: Mission, robots: DBars, i: str, j: str, mode: str | None = None
) -> np.ndarray:
    """(K, K) bool: entry [k, k'] says whether agent i in region k and agent j in region k' is a
    feasible end of a round (regions in spec order). ``robots`` maps agent → d̄_B_i (a float) or
    a ``Robot`` (its ``d_B_bar``)."""
    mode = _mode(mission, mode)
    p = np.array([r.center for r in mission.regions], dtype=float)
    r = np.array([r.radius for r in mission.regions], dtype=float)
    dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    d_con = pair_d_con(mission, i, j)
    if mode == "strict":
        # paper Problem 1: ‖p_k'i − p_k'j‖ + r_k'i + r_k'j ≤ d_con_i
        ok: npt.NDArray[np.bool_] = dist + r[:, None] + r[None, :] <= d_con + 1e-12
        return ok
    margin = mission.planner.connectivity_margin
    di, dj = d_bar_of(robots, i), d_bar_of(robots, j)
    ci, rho_i, hi = goal_discs(mission, robots, i)
    cj, rho_j, hj = goal_discs(mission, robots, j)
    plane = np.linalg.norm(ci[:, None, :] - cj[None, :, :], axis=-1)  # between disc centres
    reach = d_con - margin
    # distances between points of the two discs: [√(lo² + Δh²), √(hi² + Δh²)] (Δh = 0 in 2D)
    lo = np.maximum(0.0, plane - rho_i[:, None] - rho_j[None, :])
    up = plane + rho_i[:, None] + rho_j[None, :]
    dh2 = (hi - hj) ** 2
    ok = (rho_i[:, None] >= 0) & (rho_j[None, :] >= 0)
    ok &= np.sqrt(lo**2 + dh2) <= reach + 1e-12
    ok &= np.sqrt(up**2 + dh2) >= di + dj - 1e-12
    ok &= di + dj <= reach + 1e-12
    return ok


def goal_discs(
    mission: Mission, robots: DBars, agent: str
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]:
    """Where agent ``agent``'s goal base may lie in each region: ``(centres (K, 2), radii (K,),
    height)``. The base keeps to its plane (2D: the workspace; 3D: z = ``robot.base_height``), so
    the disc is the plane's cut of the ball B(p_k, r_k − d̄_B − ε) (Definition 1 with the ε of
    the goal condition under paper eq. (gamma_i)); radius −1 when the plane misses the ball.
    """
    eps = mission.controller.epsilon
    p = np.array([r.center for r in mission.regions], dtype=float)
    radii = np.array([r.radius for r in mission.regions], dtype=float)
    if mission.workspace.dim == 2:
        return p, rules.goal_disc_radius(radii, d_bar_of(robots, agent), eps), 0.0
    h = float(mission.agent(agent).robot.base_height)
    cut = rules.goal_disc_radius(radii, d_bar_of(robots, agent), eps, height_offset=p[:, 2] - h)
    return p[:, :2], cut, h


def round_feasible(
    mission: Mission,
    robots: DBars,
    i: str,
    j: str,
    region_i: str,
    region_j: str,
    mode: str | None = None,
) -> bool:
    """Whether a round that ends with agent i in ``region_i`` and agent j in ``region_j`` keeps
    the pair connectable (module docstring; ``mode`` defaults to ``mission.planner.connectivity``).

    >>> from ltlabs.spec.model import AgentSpec, Mission, Region, RobotSpec, Workspace
    >>> rs = (Region("p1", (-5.0, -5.0), 4.0, frozenset({"p1"})),
    ...       Region("p2", (6.0, -4.0), 4.0, frozenset({"p2"})))
    >>> ag = lambda n: AgentSpec(n, RobotSpec(), (0.0, 0.0), (0.0,), 8.0)
    >>> m = Mission("paper", Workspace(12.0, 2), rs, (ag("a1"), ag("a2")))
    >>> d = {"a1": 1.0, "a2": 1.0}
    >>> round_feasible(m, d, "a1", "a2", "p1", "p2", "exists")   # 11.05 - 2.75 - 2.75 <= 7.9
    True
    >>> round_feasible(m, d, "a1", "a2", "p1", "p2", "strict")   # 11.05 + 4 + 4 > 8
    False
    """
    k = mission.region_names.index(region_i)
    kk = mission.region_names.index(region_j)
    return bool(feasibility_matrix(mission, robots, i, j, mode)[k, kk])


def explain_pair(
    mission: Mission,
    robots: DBars,
    i: str,
    j: str,
    region_i: str,
    region_j: str,
    mode: str | None = None,
) -> str:
    """One line saying why (or that) the pair's round end is infeasible, with the numbers."""
    mode = _mode(mission, mode)
    ri, rj = mission.region(region_i), mission.region(region_j)
    dist = float(np.linalg.norm(np.subtract(ri.center, rj.center)))
    d_con = pair_d_con(mission, i, j)
    if mode == "strict":
        lhs = dist + ri.radius + rj.radius
        return (
            f"{i} in {region_i}, {j} in {region_j}: ‖p − p'‖ + r + r' = {dist:.2f} + "
            f"{ri.radius:g} + {rj.radius:g} = {lhs:.2f} > d_con = {d_con:g} (strict)"
        )
    margin = mission.planner.connectivity_margin
    di, dj = d_bar_of(robots, i), d_bar_of(robots, j)
    names = mission.region_names
    ki, kj = names.index(region_i), names.index(region_j)
    ci, cut_i, hi = goal_discs(mission, robots, i)
    cj, cut_j, hj = goal_discs(mission, robots, j)
    rho_i, rho_j = float(cut_i[ki]), float(cut_j[kj])
    if rho_i < 0 or rho_j < 0:
        return (
            f"{i} in {region_i} / {j} in {region_j}: a region is too small for the agent "
            "(or, in 3D, out of reach of the base's plane)"
        )
    if region_i == region_j:
        return (
            f"{i} and {j} both in {region_i}: bases cannot be {di + dj:g} apart "
            f"(2ρ = {rho_i + rho_j:.2f}) within d_con − margin = {d_con - margin:g}"
        )
    # closest goal bases, as in feasibility_matrix (in 3D: in the base planes)
    plane = float(np.linalg.norm(ci[ki] - cj[kj]))
    lhs = float(np.hypot(max(0.0, plane - rho_i - rho_j), hi - hj))
    return (
        f"{i} in {region_i}, {j} in {region_j}: closest goal bases are {lhs:.2f} apart "
        f"(‖p − p'‖ = {dist:.2f} minus ρ = {rho_i:.2f}, {rho_j:.2f}) > d_con − margin = "
        f"{d_con - margin:g}"
    )
