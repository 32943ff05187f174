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
(agent 2 of the paper, 3.0 m from the centre of π2 with d̄_B = 1.0 m) is in the region. The start
conditions the controller needs are checked with the controller's own strict inequalities: a
must-stay neighbour exactly at the sensing radius has β_ij,c = 0 (η_ij,c = d_con² − ‖p_Bi − p_Bj‖²
must be > 0), and a region touching the boundary of the open workspace ball is not inside it.

Each assumption is one function registered in :data:`ASSUMPTIONS` (in the order ``ltlabs check``
prints them); a fatal failure is one that makes planning or execution meaningless (the plan would
route into a region no agent can reach, or the run would end at t = 0): :func:`require_valid`
raises on it, so ``ltlabs check`` passes exactly the specs ``plan`` and ``run`` accept, and the
other failures are the warnings ``plan`` and ``run`` print.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ltlabs import rules
from ltlabs.abstraction.action_reach import action_reach
from ltlabs.abstraction.check_registry import (
    ASSUMPTIONS,
    Assumption,
    Check,
    Context,
    Outcome,
    assumption_check,
    plural,
)
from ltlabs.errors import SpecError
from ltlabs.robots.robot import SINGULAR  # det(J Jᵀ) ≤ SINGULAR: singular, as the run's monitor
from ltlabs.spec.model import Mission

__all__ = [
    "ASSUMPTIONS",
    "TOL",
    "Assumption",
    "Check",
    "check_assumptions",
    "require_valid",
    "warnings_of",
]

#: Rounding allowance of every comparison, in metres.
TOL = rules.TOL


def _m(x: float) -> str:
    return f"{x:.3f} m"


#: Most items a passed check lists in its detail (500 agents made one line of 20 kB).
MAX_LISTED = 10


def _listed(items: list[str]) -> str:
    """``items`` joined by commas, the first :data:`MAX_LISTED` of them and how many more."""
    if len(items) <= MAX_LISTED:
        return ", ".join(items)
    return ", ".join(items[:MAX_LISTED]) + f", … ({len(items) - MAX_LISTED} more)"


@assumption_check("regions inside workspace", fatal=True, needs_robots=False)
def _regions_inside(ctx: Context) -> Outcome:
    """π_k ⊂ W for the open ball W: r0 − ‖p_k‖ − r_k > 0 (a plan into a region outside W could
    never be executed)."""
    fails, slack = [], []
    for r in ctx.mission.regions:
        gap = ctx.r0 - float(np.linalg.norm(ctx.centers[r.name])) - r.radius
        slack.append((gap, r.name))
        if gap <= 0:
            if gap <= -2 * r.radius:
                where = "lies entirely outside the workspace"
            elif gap < 0:
                where = f"reaches {_m(-gap)} beyond the workspace"
            else:
                where = "touches the workspace boundary"
            fails.append(
                (
                    f"regions.{r.name}",
                    f"{r.name} {where} (r0 − ‖p_k‖ = {_m(gap + r.radius)}, need more than "
                    f"r_k = {_m(r.radius)})",
                )
            )
    gap, worst = min(slack)
    return Outcome(fails, f"r0 − ‖p_k‖ − r_k ≥ {_m(gap)} ({worst})")


@assumption_check("robot models and start joints", fatal=True, needs_robots=False)
def _robot_models(ctx: Context) -> Outcome:
    groups: dict[str, list[str]] = {}
    for a in ctx.mission.agents:
        if a.name in ctx.agents.robot:
            robot = ctx.agents.robot[a.name]
            n = len(robot.link_names) - 1
            held = len(getattr(robot, "held_joints", ()))  # robot.hold_joints (a hand)
            also = f", {plural(held, 'joint')} held rigid" if held else ""
            kind = f"{a.robot.model} ({plural(n, 'link')}{also}, d̄_B = {_m(robot.d_B_bar)})"
            groups.setdefault(kind, []).append(a.name)
    detail = "; ".join(f"{', '.join(names)}: {kind}" for kind, names in groups.items())
    return Outcome(ctx.agents.errors, detail)


@assumption_check("region-boundary margin (Assumption 2(ii))")
def _boundary_margin(ctx: Context) -> Outcome:
    """Assumption 2(ii), boundary part, as the paper writes it: r0 − ‖p_k‖ ≥ 2 max_i d̄_B_i."""
    fails, slack = [], []
    for r in ctx.mission.regions:
        margin = ctx.r0 - float(np.linalg.norm(ctx.centers[r.name]))
        slack.append((margin - 2 * ctx.d_max, r.name))
        if margin < 2 * ctx.d_max - TOL:
            fails.append(
                (
                    f"regions.{r.name}.center",
                    f"{r.name}: r0 − ‖p_k‖ = {_m(margin)} < 2 max d̄_B = {_m(2 * ctx.d_max)}",
                )
            )
    s, worst = min(slack)
    return Outcome(fails, f"r0 − ‖p_k‖ − 2 max d̄_B ≥ {_m(s)} ({worst})")


@assumption_check("regions disjoint and separated (Assumption 2(ii))")
def _regions_separated(ctx: Context) -> Outcome:
    """‖p_k − p_k'‖ ≥ 2 max d̄_B + r_k + r_k' + ε_p, ε_p > 0 (strict). Overlapping regions are
    fatal: an agent could then be in two regions at once, so T_i's labels (one region's) would
    hide propositions that hold, and a plan would be unsound."""
    fails, overlap = [], False
    regions, c, r = ctx.mission.regions, ctx.center_array, ctx.radii
    if len(regions) < 2:
        return Outcome([], "one region")
    # all pairs at once (K ≤ MAX_REGIONS = 1,000: 5·10⁵ pairs), in the order of combinations()
    ia, ib = np.triu_indices(len(regions), k=1)
    dist = np.linalg.norm(c[ia] - c[ib], axis=1)
    need = 2 * ctx.d_max + r[ia] + r[ib]
    slack = dist - need
    for n in np.flatnonzero(slack <= TOL):
        a, b = regions[ia[n]], regions[ib[n]]
        kind = "overlap" if dist[n] <= a.radius + b.radius else "are too close"
        overlap |= kind == "overlap"
        fails.append(
            (
                f"regions.{b.name}.center",
                f"{a.name} and {b.name} {kind}: ‖p_k − p_k'‖ = {_m(float(dist[n]))}, need more "
                f"than 2 max d̄_B + r_k + r_k' = {_m(float(need[n]))}",
            )
        )
    worst = int(np.argmin(slack))
    pair = f"{regions[ia[worst]].name}–{regions[ib[worst]].name}"
    detail = f"‖p_k − p_k'‖ − (2 max d̄_B + r_k + r_k') ≥ {_m(float(slack[worst]))} ({pair})"
    return Outcome(fails, detail, fatal=overlap)


@assumption_check("regions fit an agent (Assumption 2(i))", fatal=True)
def _regions_fit(ctx: Context) -> Outcome:
    """Assumption 2(i), its one-agent part: the goal disc of Definition 1, shrunk by the
    controller's ε (paper eq. gamma_i), is non-empty for every agent in every region. Fatal: T_i
    lets every agent enter every region, so a plan could send an agent where no goal exists.
    (Room for several agents at once depends on the plan's rounds: the planner keeps only rounds
    that :func:`ltlabs.abstraction.placement.place_round` places.)"""
    m, d_bar = ctx.mission, ctx.d_bar
    eps = m.controller.epsilon
    bars = np.array([d_bar[a.name] for a in m.agents])
    # (K, N), regions outer as before
    misfit = rules.definition1_radius(ctx.radii[:, None], bars[None, :]) < eps - TOL
    fails = []
    for k, i in np.argwhere(misfit):
        r, a = m.regions[k], m.agents[i]
        fails.append(
            (
                f"regions.{r.name}.radius",
                f"{a.name} does not fit in {r.name}: r_k − d̄_B = {r.radius:g} − "
                f"{d_bar[a.name]:.3f} = {_m(rules.definition1_radius(r.radius, d_bar[a.name]))}"
                f" < controller.epsilon = {_m(eps)}",
            )
        )
    if m.workspace.dim == 3:
        # The base keeps to its plane z = base_height: the goal disc is the plane's cut of
        # B(p_k, r_k − d̄_B − ε), empty when |z_k − base_height| exceeds that radius.
        from ltlabs.abstraction.feasibility import goal_discs

        for a in m.agents:
            cut = goal_discs(m, d_bar, a.name)[1]
            for k, r in enumerate(m.regions):
                rho = rules.goal_disc_radius(r.radius, d_bar[a.name], eps)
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
    small = min(m.regions, key=lambda r: r.radius)
    least = rules.goal_disc_radius(small.radius, ctx.d_max, eps)
    return Outcome(fails, f"r_k − max d̄_B − ε ≥ {_m(least)} ({small.name})")


@assumption_check("sensing radius (Section III)")
def _sensing_radius(ctx: Context) -> Outcome:
    """Section III: d_con_i ≥ 2 max d̄_B + ε_d, ε_d > 0 (strict)."""
    agents, d_max = ctx.mission.agents, ctx.d_max
    fails = [
        (
            f"agents.{a.name}.sensing_radius",
            f"{a.name}: d_con = {_m(a.sensing_radius)}, need more than 2 max d̄_B = {_m(2 * d_max)}",
        )
        for a in agents
        if a.sensing_radius - 2 * d_max <= TOL
    ]
    low = min(agents, key=lambda a: a.sensing_radius)
    return Outcome(fails, f"d_con − 2 max d̄_B ≥ {_m(low.sensing_radius - 2 * d_max)} ({low.name})")


@assumption_check("agents start in a region (Definition 1)", fatal=True)
def _start_in_region(ctx: Context) -> Outcome:
    """Definition 1: A_i(q_i(0)) ∈ π_k ⇔ ‖p_B − p_k‖ ≤ r_k − d̄_B (base form)."""
    fails, placed = [], []
    for a in ctx.mission.agents:
        p = ctx.agents.base(a)
        d_bar = ctx.d_bar[a.name]
        if a.name in ctx.start_region:
            r = ctx.mission.region(ctx.start_region[a.name])
            d = float(np.linalg.norm(p - ctx.centers[r.name]))
            limit = rules.definition1_radius(r.radius, d_bar)
            placed.append(f"{a.name} in {r.name} ({_m(d)} ≤ {_m(limit)})")
            continue
        dists = [(float(np.linalg.norm(p - ctx.centers[r.name])), r) for r in ctx.mission.regions]
        d, r = min(dists, key=lambda t: t[0] - t[1].radius)
        fails.append(
            (
                f"agents.{a.name}.start.base",
                f"{a.name} is in no region: nearest is {r.name}, base {_m(d)} from its "
                f"centre, more than r_k − d̄_B = {_m(rules.definition1_radius(r.radius, d_bar))}",
            )
        )
    return Outcome(fails, _listed(placed))


@assumption_check("start clear of other regions (Def. 3)", fatal=True)
def _start_clear_of_regions(ctx: Context) -> Outcome:
    """Def. agent transition: no link meets a region other than the agent's own (the run's
    region-intrusion monitor would stop at t = 0)."""
    from ltlabs.geometry import separated, sphere

    fails = []
    regions = ctx.mission.regions
    for a in ctx.mission.agents:
        centres, radii = ctx.link_spheres[a.name]
        # pre-filter (sound): a link whose bounding sphere misses the region's ball is disjoint
        # from it; the exact test runs only on the rest (500 agents × 1,000 regions: 5·10⁵ exact
        # tests took 321 s, with the filter ~10³)
        gap = np.linalg.norm(centres[:, None, :] - ctx.center_array[None, :, :], axis=2)
        near = gap <= radii[:, None] + ctx.radii[None, :] + _FILTER_MARGIN  # (L, K)
        for k in np.flatnonzero(near.any(axis=0)):
            r = regions[k]
            if r.name == ctx.start_region.get(a.name):
                continue
            ball = sphere(ctx.center_array[k], r.radius)
            hit = [
                m for m, e in enumerate(ctx.links[a.name]) if near[m, k] and not separated(e, ball)
            ]
            if hit:
                names = ", ".join(ctx.agents.robot[a.name].link_names[m] for m in hit)
                fails.append(
                    (f"agents.{a.name}.start", f"{a.name} intrudes into {r.name} ({names})")
                )
    return Outcome(fails, "no link meets a region other than its agent's start region")


#: Slack of the bounding-sphere pre-filters, in metres: pairs closer than this are tested exactly
#: (far above rounding, far below any clearance that matters).
_FILTER_MARGIN = 1e-6


def _near_link_pairs(ctx: Context) -> list[tuple[int, int, int, int]]:
    """(agent i, link m, agent j, link n) with i < j whose links' bounding spheres meet (the
    others are disjoint), in the order of the loops over agent pairs then links. Found on a grid
    of cells as wide as the largest sphere's diameter: two spheres meet only if their centres lie
    in the same or adjacent cells (numpy only: ``check`` does not load scipy)."""
    owner: list[int] = []
    index: list[int] = []
    centres: list[np.ndarray] = []
    radii: list[np.ndarray] = []
    for i, a in enumerate(ctx.mission.agents):
        c, r = ctx.link_spheres[a.name]
        owner += [i] * len(r)
        index += range(len(r))
        centres.append(c)
        radii.append(r)
    if not owner:
        return []
    C, R, who = np.vstack(centres), np.concatenate(radii), np.asarray(owner)
    size = 2 * float(R.max()) + _FILTER_MARGIN
    cells: dict[tuple[int, ...], list[int]] = {}
    for u, key in enumerate(map(tuple, np.floor(C / size).astype(np.int64).tolist())):
        cells.setdefault(key, []).append(u)
    members = {key: np.asarray(v) for key, v in cells.items()}
    offsets = [np.array(o) for o in np.ndindex(*(3,) * C.shape[1])]
    out = []
    for key, us in members.items():
        for off in offsets:
            other = tuple(int(k) for k in np.asarray(key) + off - 1)
            if other < key or other not in members:  # each pair of cells once
                continue
            vs = members[other]
            d = np.linalg.norm(C[us][:, None, :] - C[vs][None, :, :], axis=2)
            hit = (d <= R[us][:, None] + R[vs][None, :] + _FILTER_MARGIN) & (
                who[us][:, None] != who[vs][None, :]
            )
            for a, b in zip(*np.nonzero(hit), strict=True):
                u, v = int(us[a]), int(vs[b])
                if other == key and u >= v:
                    continue
                if owner[u] > owner[v]:
                    u, v = v, u
                out.append((owner[u], index[u], owner[v], index[v]))
    return sorted(out)


@assumption_check("start collision-free (Problem 1)", fatal=True)
def _start_collision_free(ctx: Context) -> Outcome:
    """Problem 1: A_i ≢ A_j for i ≠ j, and non-adjacent links of one agent disjoint (β_i = 0 on a
    colliding start, so the run could not begin)."""
    from ltlabs.geometry import separated

    agents, robot, links = ctx.mission.agents, ctx.agents.robot, ctx.links
    fails = []
    for i, m, j, n in _near_link_pairs(ctx):
        a, b = agents[i], agents[j]
        if not separated(links[a.name][m], links[b.name][n]):
            fails.append(
                (
                    f"agents.{b.name}.start",
                    f"{a.name}.{robot[a.name].link_names[m]} and "
                    f"{b.name}.{robot[b.name].link_names[n]} collide",
                )
            )
    # Within an agent: Robot.self_collision_pairs, the non-adjacent pairs minus those touching
    # at q = 0 (SRDF convention), the same set as the controller's β and the monitors.
    pairs = excluded = 0
    for a in agents:
        excluded += len(robot[a.name].touching_pairs)
        for m, n in robot[a.name].self_collision_pairs:
            pairs += 1
            if not separated(links[a.name][m], links[a.name][n]):
                names = robot[a.name].link_names
                fails.append(
                    (
                        f"agents.{a.name}.start.joints",
                        f"{a.name}: links {names[m]} and {names[n]} collide",
                    )
                )
    n_links = sum(len(v) for v in links.values())
    return Outcome(
        fails,
        f"{n_links} link ellipsoids: all pairs of different agents and "
        f"{plural(pairs, 'self-collision pair')} within agents separated"
        + (f" ({excluded} touching at q = 0 not monitored)" if excluded else ""),
    )


@assumption_check("start non-singular (Problem 1)", fatal=True)
def _start_non_singular(ctx: Context) -> Outcome:
    """Problem 1: det(J_i J_iᵀ) ≠ 0 at q_i(0) (β_i holds (det J Jᵀ)² as a factor)."""
    fails, dets = [], []
    for a in ctx.mission.agents:
        det = ctx.agents.robot[a.name].manipulability_det(ctx.agents.q[a.name])
        dets.append((det, a.name))
        if not det > SINGULAR:
            fails.append(
                (
                    f"agents.{a.name}.start.joints",
                    f"{a.name} starts singular: det(J Jᵀ) = {det:.3g}",
                )
            )
    det, who = min(dets)
    return Outcome(fails, f"det(J Jᵀ) ≥ {det:.3g} ({who})")


@assumption_check("initial neighbours within sensing radius (Problem 1)", fatal=True)
def _initial_neighbours(ctx: Context) -> Outcome:
    """Problem 1: Ñ_i ⊆ N_i(q(0)), symmetric, and strict as the controller needs it:
    η_ij,c = d_con² − ‖p_Bi − p_Bj‖² > 0 with d_con = min(d_con_i, d_con_j), else β_ij,c = 0."""
    m = ctx.mission
    fails, shown = [], []
    for i, j in m.connectivity_pairs:
        ai, aj = m.agent(i), m.agent(j)
        diff = ctx.agents.base(ai) - ctx.agents.base(aj)
        dist = float(np.linalg.norm(diff))
        d_con = rules.pair_d_con(ai.sensing_radius, aj.sensing_radius)
        shown.append(f"{i}–{j} {_m(dist)} < {_m(d_con)}")
        if not d_con * d_con - float(diff @ diff) > 0:
            owner = i if j in ai.declared_connected_to else j
            other = j if owner == i else i
            text = f"beyond the sensing radius {_m(d_con)}"
            if dist <= d_con:
                text = (
                    f"at the sensing radius {_m(d_con)} (a must-stay pair needs "
                    "‖p_Bi − p_Bj‖ < d_con)"
                )
            fails.append(
                (
                    f"agents.{owner}.connected_to",
                    f"{other} is {_m(dist)} from {owner} at the start, {text}",
                )
            )
    return Outcome(fails, _listed(shown) if shown else "no must-stay pairs")


def check_assumptions(
    mission: Mission, progress: Callable[[str, int, int], None] | None = None
) -> list[Check]:
    """Check the paper's assumptions on ``mission``; one :class:`Check` per entry of
    :data:`ASSUMPTIONS`. ``progress(name, k, total)`` is called before the k-th (from 1).

    Pairwise checks (region pairs, agent–region and link pairs) are vectorised, and the exact
    separation tests run only on pairs whose bounding spheres meet (a sound pre-filter): 500
    agents × 1,000 regions check in ~1.5 s of CPU (``benchmarks/check_bench.py``; 321 s before).

    Needs the robot models (:func:`ltlabs.robots.build_robot`) for d̄_B, the link ellipsoids and
    the manipulability of the start configurations. When a robot model cannot be built or the
    start joints do not fit it, the checks that need it are left out (that failure is fatal).
    """
    ctx = Context(mission)
    checks: list[Check] = []
    for k, assumption in enumerate(ASSUMPTIONS.values(), start=1):
        if progress is not None:
            progress(assumption.name, k, len(ASSUMPTIONS))
        if assumption.needs_robots and ctx.agents.errors:
            continue
        if assumption.only_with_actions and not mission.actions:
            continue  # the actions' check is listed only for a spec with actions
        checks.append(assumption.run(ctx))
    return checks


def require_valid(
    mission: Mission, progress: Callable[[str, int, int], None] | None = None
) -> list[Check]:
    """Run :func:`check_assumptions`; raise on a failure that makes planning meaningless.

    Raises
    ------
    SpecError
        naming the place in the spec file, for the first failed fatal check (a region outside
        the workspace, robot model or joint count, a region an agent does not fit in, an agent
        in no region, a start that meets another region, collides or is singular, an initial
        neighbour not strictly in range).
    """
    checks = check_assumptions(mission, progress)
    for c in checks:
        if c.fatal and not c.passed:
            loc, msg = c.failures[0]
            raise SpecError(loc, f"{msg} ({c.name})", source=mission.source)
    return checks


def warnings_of(checks: list[Check]) -> list[tuple[str, str, str]]:
    """(location, message, check name) of every non-fatal failure: what ``plan`` and ``run``
    print as warnings."""
    return [(loc, msg, c.name) for c in checks if not c.passed for loc, msg in c.failures]


# registered after every assumption above, so ``ltlabs check`` prints it last
assumption_check("actions reachable (inverse kinematics)", fatal=True, only_with_actions=True)(
    action_reach
)
