"""The paper's assumptions on a mission, checked one by one and reported by name.

Each check cites where the paper states it: Assumption 2 (``ass:validity``), Definition 1
(``def:in region``), the sensing-radius condition of Section III (d_con_i ≥ 2 max d̄_B + ε_d) and
the start conditions of Problem 1 (collision-free, non-singular, Ñ_i ⊆ N_i(q(0))). d̄_B always
comes from the robot model (``build_robot(agent.robot, dim).d_B_bar``), never from the spec.

Where the paper is vague, the sound reading is used and said so:

- Assumption 2(ii)'s boundary condition r0 − ‖p_k‖ ≥ 2 max d̄_B does not even keep a region inside
  the workspace when r_k > 2 d̄_B; the check "regions inside workspace" (r0 − ‖p_k‖ ≥ r_k) is
  added. (The gap r0 − ‖p_k‖ − r_k ≥ 2 d̄_B that would let an agent pass between a region and the
  boundary fails on the paper's own example, 0.93 m, and is not required.)
- "ε arbitrarily small positive" (ε_p, ε_d) makes those inequalities strict.
- Definition 1 states a link condition "⇒" the base condition ‖p_B − p_k‖ ≤ r_k − d̄_B; the base
  condition is the one that guarantees the whole agent lies in π_k, and is the one checked.
- Connectivity is symmetric: a must-stay pair (i, j) needs ‖p_Bi − p_Bj‖ ≤ min(d_con_i, d_con_j).

Comparisons allow 1e-9 m of rounding (:data:`TOL`), so an agent exactly on the Definition-1 limit
(agent 2 of the paper, 3.0 m from the centre of π2 with d̄_B = 1.0 m) is in the region.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from ltlabs.errors import LtlabsError, SpecError
from ltlabs.spec.model import AgentSpec, Mission

__all__ = ["TOL", "Check", "check_assumptions", "require_valid"]

#: Rounding allowance of every comparison, in metres.
TOL = 1e-9

#: det(J Jᵀ) at or below this is a singular start.
SINGULAR = 1e-9


@dataclass(frozen=True)
class Check:
    """One named check. ``failures`` lists (location in the spec file, message) per failing item;
    ``fatal`` failures make planning meaningless (:func:`require_valid` raises on them)."""

    name: str
    passed: bool
    detail: str
    fatal: bool = False
    failures: tuple[tuple[str, str], ...] = field(default=())

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "passed": self.passed,
            "detail": self.detail,
            "fatal": self.fatal,
            "failures": [{"location": loc, "message": msg} for loc, msg in self.failures],
        }


def _check(name: str, failures: list[tuple[str, str]], ok_detail: str, *, fatal=False) -> Check:
    if failures:
        return Check(name, False, "; ".join(m for _, m in failures), fatal, tuple(failures))
    return Check(name, True, ok_detail, fatal)


def _m(x: float) -> str:
    return f"{x:.3f} m"


def _n(count: int, noun: str) -> str:
    return f"{count} {noun}{'s' * (count != 1)}"


class _Agents:
    """Robot models and start configurations, built once per agent."""

    def __init__(self, mission: Mission):
        from ltlabs.robots.team import robot_of

        dim = mission.workspace.dim
        self.robot, self.q, self.errors = {}, {}, []
        cache: dict = {}
        for a in mission.agents:
            loc = f"agents.{a.name}.robot"
            try:
                if a.robot not in cache:
                    cache[a.robot] = robot_of(a.robot, dim)
                robot = cache[a.robot]
            except LtlabsError as exc:
                msg = exc.message if isinstance(exc, SpecError) else str(exc)
                self.errors.append((loc, f"{a.name}: cannot build the robot model: {msg}"))
                continue
            self.robot[a.name] = robot
            n_joints = robot.nq - robot.n_base
            if len(a.start_joints) != n_joints:
                self.errors.append(
                    (
                        f"agents.{a.name}.start.joints",
                        f"{a.name}: the robot has {_n(n_joints, 'joint')}, start.joints gives "
                        f"{len(a.start_joints)}",
                    )
                )
                continue
            self.q[a.name] = robot.q_from(np.asarray(a.start_base), np.asarray(a.start_joints))

    def base(self, a: AgentSpec) -> np.ndarray:
        return np.asarray(self.robot[a.name].base_position(self.q[a.name]), dtype=float)


def check_assumptions(mission: Mission) -> list[Check]:
    """Check the paper's assumptions on ``mission``; one :class:`Check` per named condition.

    Needs the robot models (:func:`ltlabs.robots.build_robot`) for d̄_B, the link ellipsoids and
    the manipulability of the start configurations. When a robot model cannot be built or the
    start joints do not fit it, the checks that need it are left out (that failure is fatal).
    """
    from ltlabs.geometry import Ellipsoid, separated, sphere

    ws, regions = mission.workspace, mission.regions
    r0 = ws.radius
    centers = {r.name: np.asarray(r.center, dtype=float) for r in regions}
    checks: list[Check] = []

    # Regions inside the (open) workspace ball: r0 − ‖p_k‖ ≥ r_k.
    fails, slack = [], []
    for r in regions:
        gap = r0 - float(np.linalg.norm(centers[r.name])) - r.radius
        slack.append((gap, r.name))
        if gap < -TOL:
            fails.append(
                (
                    f"regions.{r.name}",
                    f"{r.name} reaches {_m(-gap)} beyond the workspace "
                    f"(r0 − ‖p_k‖ = {_m(gap + r.radius)} < r_k = {_m(r.radius)})",
                )
            )
    gap, worst = min(slack)
    checks.append(
        _check(
            "regions inside workspace",
            fails,
            f"r0 − ‖p_k‖ − r_k ≥ {_m(gap)} ({worst})",
        )
    )

    agents = _Agents(mission)
    groups: dict[str, list[str]] = {}
    for a in mission.agents:
        if a.name in agents.robot:
            robot = agents.robot[a.name]
            n = len(robot.link_names) - 1
            kind = f"{a.robot.model} ({_n(n, 'link')}, d̄_B = {_m(robot.d_B_bar)})"
            groups.setdefault(kind, []).append(a.name)
    model_ok = "; ".join(f"{', '.join(names)}: {kind}" for kind, names in groups.items())
    checks.append(_check("robot models and start joints", agents.errors, model_ok, fatal=True))
    if agents.errors:
        return checks

    d_bar = {a.name: float(agents.robot[a.name].d_B_bar) for a in mission.agents}
    d_max = max(d_bar.values())

    # Assumption 2(ii), boundary part, as the paper writes it: r0 − ‖p_k‖ ≥ 2 max_i d̄_B_i.
    fails, slack = [], []
    for r in regions:
        margin = r0 - float(np.linalg.norm(centers[r.name]))
        slack.append((margin - 2 * d_max, r.name))
        if margin < 2 * d_max - TOL:
            fails.append(
                (
                    f"regions.{r.name}.center",
                    f"{r.name}: r0 − ‖p_k‖ = {_m(margin)} < 2 max d̄_B = {_m(2 * d_max)}",
                )
            )
    s, worst = min(slack)
    checks.append(
        _check(
            "region-boundary margin (Assumption 2(ii))",
            fails,
            f"r0 − ‖p_k‖ − 2 max d̄_B ≥ {_m(s)} ({worst})",
        )
    )

    # Assumption 2(ii): ‖p_k − p_k'‖ ≥ 2 max d̄_B + r_k + r_k' + ε_p, ε_p > 0 (strict).
    # Overlapping regions are fatal: an agent could then be in two regions at once, so T_i's
    # labels (one region's) would hide propositions that hold, and a plan would be unsound.
    fails, slack, overlap = [], [], False
    for a, b in combinations(regions, 2):
        dist = float(np.linalg.norm(centers[a.name] - centers[b.name]))
        need = 2 * d_max + a.radius + b.radius
        slack.append((dist - need, f"{a.name}–{b.name}"))
        if dist - need <= TOL:
            kind = "overlap" if dist <= a.radius + b.radius else "are too close"
            overlap |= kind == "overlap"
            fails.append(
                (
                    f"regions.{b.name}.center",
                    f"{a.name} and {b.name} {kind}: ‖p_k − p_k'‖ = {_m(dist)}, need more than "
                    f"2 max d̄_B + r_k + r_k' = {_m(need)}",
                )
            )
    detail = "one region"
    if slack:
        s, worst = min(slack)
        detail = f"‖p_k − p_k'‖ − (2 max d̄_B + r_k + r_k') ≥ {_m(s)} ({worst})"
    checks.append(
        _check("regions disjoint and separated (Assumption 2(ii))", fails, detail, fatal=overlap)
    )

    # Assumption 2(i), its one-agent part: the goal disc of Definition 1, shrunk by the
    # controller's ε (paper eq. gamma_i), is non-empty for every agent in every region.
    eps = mission.controller.epsilon
    fails = [
        (
            f"regions.{r.name}.radius",
            f"{a.name} does not fit in {r.name}: r_k − d̄_B = {_m(r.radius - d_bar[a.name])} "
            f"< controller.epsilon = {_m(eps)}",
        )
        for r in regions
        for a in mission.agents
        if r.radius - d_bar[a.name] < eps - TOL
    ]
    if ws.dim == 3:
        # The base keeps to its plane z = base_height: the goal disc is the plane's cut of
        # B(p_k, r_k − d̄_B − ε), empty when |z_k − base_height| exceeds that radius.
        from ltlabs.abstraction.feasibility import goal_discs

        for a in mission.agents:
            cut = goal_discs(mission, d_bar, a.name)[1]
            for k, r in enumerate(regions):
                rho = r.radius - d_bar[a.name] - eps
                if rho >= -TOL and cut[k] < 0:
                    h = a.robot.base_height
                    fails.append(
                        (
                            f"regions.{r.name}.center",
                            f"{a.name} cannot reach {r.name}: its base plane z = {h:g} is "
                            f"{_m(abs(r.center[2] - h))} from the centre, more than "
                            f"r_k − d̄_B − ε = {_m(rho)}",
                        )
                    )
    small = min(regions, key=lambda r: r.radius)
    checks.append(
        _check(
            "regions fit an agent (Assumption 2(i))",
            fails,
            f"r_k − max d̄_B − ε ≥ {_m(small.radius - d_max - eps)} ({small.name})",
        )
    )

    # Section III: d_con_i ≥ 2 max d̄_B + ε_d, ε_d > 0 (strict).
    fails = [
        (
            f"agents.{a.name}.sensing_radius",
            f"{a.name}: d_con = {_m(a.sensing_radius)}, need more than 2 max d̄_B = {_m(2 * d_max)}",
        )
        for a in mission.agents
        if a.sensing_radius - 2 * d_max <= TOL
    ]
    low = min(mission.agents, key=lambda a: a.sensing_radius)
    checks.append(
        _check(
            "sensing radius (Section III)",
            fails,
            f"d_con − 2 max d̄_B ≥ {_m(low.sensing_radius - 2 * d_max)} ({low.name})",
        )
    )

    # Definition 1: A_i(q_i(0)) ∈ π_k ⇔ ‖p_B − p_k‖ ≤ r_k − d̄_B (base form).
    fails, placed, start_region = [], [], {}
    for a in mission.agents:
        p = agents.base(a)
        dists = [(float(np.linalg.norm(p - centers[r.name])), r) for r in regions]
        inside = [(d, r) for d, r in dists if d <= r.radius - d_bar[a.name] + TOL]
        if inside:
            d, r = min(inside, key=lambda t: t[0])
            start_region[a.name] = r.name
            placed.append(f"{a.name} in {r.name} ({_m(d)} ≤ {_m(r.radius - d_bar[a.name])})")
        else:
            d, r = min(dists, key=lambda t: t[0] - t[1].radius)
            fails.append(
                (
                    f"agents.{a.name}.start.base",
                    f"{a.name} is in no region: nearest is {r.name}, base {_m(d)} from its "
                    f"centre, more than r_k − d̄_B = {_m(r.radius - d_bar[a.name])}",
                )
            )
    checks.append(
        _check("agents start in a region (Definition 1)", fails, ", ".join(placed), fatal=True)
    )

    # Link ellipsoids at the start, for the collision and region-intrusion checks.
    links: dict[str, list[Ellipsoid]] = {}
    for a in mission.agents:
        robot = agents.robot[a.name]
        kin = robot.kinematics(agents.q[a.name])
        links[a.name] = [
            Ellipsoid(
                semi_axes=np.asarray(robot.link_semi_axes[m], dtype=float),
                rotation=np.asarray(kin.rotations[m], dtype=float),
                center=np.asarray(kin.centers[m], dtype=float),
            )
            for m in range(len(robot.link_names))
        ]

    # Def. agent transition: no link meets a region other than the agent's own.
    fails = []
    for a in mission.agents:
        for r in regions:
            if r.name == start_region.get(a.name):
                continue
            ball = sphere(centers[r.name], r.radius)
            hit = [m for m, e in enumerate(links[a.name]) if not separated(e, ball)]
            if hit:
                names = ", ".join(agents.robot[a.name].link_names[m] for m in hit)
                fails.append(
                    (f"agents.{a.name}.start", f"{a.name} intrudes into {r.name} ({names})")
                )
    checks.append(
        _check(
            "start clear of other regions (Def. 3)",
            fails,
            "no link meets a region other than its agent's start region",
        )
    )

    # Problem 1: A_i ≢ A_j for i ≠ j, and non-adjacent links of one agent disjoint.
    fails = []
    for a, b in combinations(mission.agents, 2):
        for m, ea in enumerate(links[a.name]):
            for n, eb in enumerate(links[b.name]):
                if not separated(ea, eb):
                    fails.append(
                        (
                            f"agents.{b.name}.start",
                            f"{a.name}.{agents.robot[a.name].link_names[m]} and "
                            f"{b.name}.{agents.robot[b.name].link_names[n]} collide",
                        )
                    )
    # Within an agent: Robot.self_collision_pairs, the non-adjacent pairs minus those touching
    # at q = 0 (SRDF convention), the same set as the controller's β and the monitors.
    pairs = excluded = 0
    for a in mission.agents:
        robot = agents.robot[a.name]
        excluded += len(robot.touching_pairs)
        for m, n in robot.self_collision_pairs:
            pairs += 1
            if not separated(links[a.name][m], links[a.name][n]):
                fails.append(
                    (
                        f"agents.{a.name}.start.joints",
                        f"{a.name}: links {robot.link_names[m]} and {robot.link_names[n]} collide",
                    )
                )
    n_links = sum(len(v) for v in links.values())
    checks.append(
        _check(
            "start collision-free (Problem 1)",
            fails,
            f"{n_links} link ellipsoids: all pairs of different agents and "
            f"{_n(pairs, 'self-collision pair')} within agents separated"
            + (f" ({excluded} touching at q = 0 not monitored)" if excluded else ""),
        )
    )

    # Problem 1: det(J_i J_iᵀ) ≠ 0 at q_i(0).
    fails, dets = [], []
    for a in mission.agents:
        det = float(agents.robot[a.name].manipulability(agents.q[a.name])[0])
        dets.append((det, a.name))
        if not det > SINGULAR:
            fails.append(
                (
                    f"agents.{a.name}.start.joints",
                    f"{a.name} starts singular: det(J Jᵀ) = {det:.3g}",
                )
            )
    det, who = min(dets)
    checks.append(_check("start non-singular (Problem 1)", fails, f"det(J Jᵀ) ≥ {det:.3g} ({who})"))

    # Problem 1: Ñ_i ⊆ N_i(q(0)), symmetric: ‖p_Bi − p_Bj‖ ≤ min(d_con_i, d_con_j).
    fails, shown = [], []
    for i, j in mission.connectivity_pairs:
        ai, aj = mission.agent(i), mission.agent(j)
        dist = float(np.linalg.norm(agents.base(ai) - agents.base(aj)))
        d_con = min(ai.sensing_radius, aj.sensing_radius)
        shown.append(f"{i}–{j} {_m(dist)} ≤ {_m(d_con)}")
        if dist > d_con + TOL:
            owner = i if j in ai.declared_connected_to else j
            other = j if owner == i else i
            fails.append(
                (
                    f"agents.{owner}.connected_to",
                    f"{other} is {_m(dist)} from {owner} at the start, beyond the sensing "
                    f"radius {_m(d_con)}",
                )
            )
    checks.append(
        _check(
            "initial neighbours within sensing radius (Problem 1)",
            fails,
            ", ".join(shown) if shown else "no must-stay pairs",
            fatal=True,
        )
    )
    return checks


def require_valid(mission: Mission) -> list[Check]:
    """Run :func:`check_assumptions`; raise on a failure that makes planning meaningless.

    Raises
    ------
    SpecError
        naming the place in the spec file, for the first failed fatal check (robot model or
        joint count, an agent in no region, an initial neighbour out of range).
    """
    checks = check_assumptions(mission)
    for c in checks:
        if c.fatal and not c.passed:
            loc, msg = c.failures[0]
            raise SpecError(loc, f"{msg} ({c.name})", source=mission.source)
    return checks
